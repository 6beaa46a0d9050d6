"""The ``wpg-gym`` command line and the YAML configs in ``configs/``."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import CONFIGS, REFERENCE, REPO
from wpg_gym.cli import main
from wpg_gym.config import WalkRunConfig, load_config

REFERENCE_CSV = REFERENCE / "wpg04_default.csv"
DEFAULT_YAML = CONFIGS / "humoto_default.yaml"
ALL_YAML = sorted(CONFIGS.glob("*.yaml"))


def _read(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path, newline="") as f:
        rd = csv.DictReader(f)
        rows = list(rd)
        return list(rd.fieldnames or []), rows


# --------------------------------------------------------------------------- walk


def test_walk_default_writes_the_reference_columns(tmp_path, capsys):
    out = tmp_path / "sub" / "walk.csv"
    assert main(["walk", str(DEFAULT_YAML), "--csv", str(out), "--quiet"]) == 0
    assert capsys.readouterr().out == ""  # --quiet
    header, rows = _read(out)
    ref_header, ref_rows = _read(REFERENCE_CSV)
    missing = [c for c in ref_header if c not in header]
    assert not missing, f"columns missing from the CLI's CSV: {missing}"
    assert len(rows) == 74 == len(ref_rows)
    # the same walk, not just the same shape
    for col in ("com_x", "com_y", "cop_x", "cop_y"):
        ours = np.array([float(r[col]) for r in rows])
        ref = np.array([float(r[col]) for r in ref_rows])
        np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-8, err_msg=col)
    assert [r["stance"] for r in rows] == [r["stance"] for r in ref_rows]


def test_walk_plot_writes_a_png(tmp_path):
    png = tmp_path / "walk.png"
    assert main(["walk", str(DEFAULT_YAML), "--plot", str(png), "--quiet"]) == 0
    data = png.read_bytes()
    assert len(data) > 1000
    assert data[:8] == b"\x89PNG\r\n\x1a\n"


def test_walk_summary_and_preset(capsys):
    assert main(["walk", "humoto_hrp2"]) == 0
    out = capsys.readouterr().out
    assert "humoto_hrp2" in out
    assert "cycles            74" in out
    assert "steps landed      7" in out
    assert "failed cycles     0" in out


def test_walk_solver_override(capsys):
    assert main(["walk", "humoto_hrp2", "--solver", "osqp"]) == 0
    out = capsys.readouterr().out
    assert "solver osqp" in out
    assert "failed cycles     0" in out


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "text, fields",
    [
        ("walk:\n  num_stepz: 3\n", ["walk", "num_stepz"]),
        ("colour: red\n", ["colour"]),
        ("mpc: {N: 1}\n", ["mpc.N"]),
        ("hierarchy:\n  - [FootstepBounds, CoPBounds]\n  - [CoMVelocity, Dance]\n", ["Dance"]),
        ("walk: [1, 2\n", ["not valid YAML"]),
        # task options are checked when the task is built, before the walk runs
        (
            "hierarchy:\n  - [FootstepBounds, CoPBounds]\n  - [{task: CoMVelocity, options: {foo: 1}}]\n",
            ["CoMVelocity", "foo"],
        ),
    ],
)
def test_bad_config_exits_2_and_names_the_field(tmp_path, capsys, text, fields):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    csv_out = tmp_path / "never.csv"
    assert main(["walk", str(bad), "--csv", str(csv_out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ")
    for f in fields:
        assert f in err
    assert not csv_out.exists()


def test_missing_config_exits_2(tmp_path, capsys):
    assert main(["walk", str(tmp_path / "nope.yaml")]) == 2
    assert "nope.yaml" in capsys.readouterr().err


def test_usage_errors_return_2(capsys):
    assert main([]) == 2
    assert main(["walk"]) == 2
    assert main(["walk", "humoto_hrp2", "--solver", "qpoases"]) == 2
    assert main(["--help"]) == 0
    capsys.readouterr()


# --------------------------------------------------------------------------- configs/


def test_configs_exist():
    names = {p.stem for p in ALL_YAML}
    for want in ("humoto_default", "humoto_terminal", "walk_fast", "walk_sideways", "walk_turning"):
        assert want in names


@pytest.mark.parametrize("path", ALL_YAML, ids=[p.stem for p in ALL_YAML])
def test_every_config_loads(path):
    assert path.read_text().lstrip().startswith("#"), "each config starts with a comment saying what it shows"
    cfg = load_config(path)
    assert isinstance(cfg, WalkRunConfig)
    assert cfg.name == path.stem


def test_humoto_configs_are_the_reference_hierarchies():
    v0 = load_config(CONFIGS / "humoto_default.yaml")
    assert [[t.task for t in lvl] for lvl in v0.hierarchy] == [
        ["FootstepBounds", "CoPBounds"],
        ["CoMVelocity", "CoPVelocity", "CoPPosition"],
    ]
    v2 = load_config(CONFIGS / "humoto_terminal.yaml")
    assert [[t.task for t in lvl] for lvl in v2.hierarchy] == [
        ["FootstepBounds", "CoPBounds", "TerminalConstraint"],
        ["CoMVelocity", "CoPVelocity", "CoPPosition"],
    ]


def test_python_dash_m(tmp_path):
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    out = tmp_path / "m.csv"
    proc = subprocess.run(
        [sys.executable, "-m", "wpg_gym", "walk", "humoto_hrp2", "--csv", str(out), "--quiet"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert out.is_file()
