"""The wheel carries everything a user runs: installed into a fresh venv, the commands work from an empty folder.

The venv is made without the system's site-packages: a ``.pth`` file in it lists the site directories of
the interpreter running the tests (a venv's, a conda env's or a system Python's), so numpy, torch and
stable-baselines3 resolve without a reinstall or a network, whatever that interpreter is (``--system-site-packages``
would give the *base* interpreter's packages when the tests run in a venv). A ``.pth`` file only adds
directories: the ``.pth`` files inside them (an editable install's finder among them) are not run, so the
wheel, installed without dependencies, is the only ``wpg_gym``. Every command runs with no PYTHONPATH from an
empty folder, so ``wpg_gym``, ``agents`` and the shipped configs can only come from the installed wheel.
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import REPO

pytest.importorskip("stable_baselines3")  # the tiny training needs the "rl" extra


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float = 240) -> str:
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))}\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def _offline_build() -> list[str]:
    """Build with the installed setuptools when it is recent enough (no download of a build environment)."""
    try:
        import setuptools
    except ImportError:
        return []
    return ["--no-build-isolation"] if int(setuptools.__version__.split(".")[0]) >= 68 else []


def _site_dirs() -> list[str]:
    """The running interpreter's site directories (where the test dependencies are), never the checkout."""
    dirs = list(site.getsitepackages())
    if site.ENABLE_USER_SITE:
        dirs.append(site.getusersitepackages())
    dirs += [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages")]
    repo = REPO.resolve()
    out = [d for d in dict.fromkeys(dirs) if Path(d).is_dir() and Path(d).resolve() != repo]
    assert out, f"no site directory found on {sys.path}"
    return out


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, dict[str, str], Path]:
    """(the venv's bin folder, an environment without PYTHONPATH, the wheel) with the freshly built wheel installed."""
    tmp = tmp_path_factory.mktemp("install")
    src = tmp / "src"  # build from a copy: the build's own folders stay out of the checkout
    shutil.copytree(
        REPO,
        src,
        ignore=shutil.ignore_patterns(
            ".git", "build", "*.egg-info", "runs", "__pycache__", ".pytest_cache", ".hypothesis", "logs", "results"
        ),
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    wheels = tmp / "wheels"
    _run(
        [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", *_offline_build(), "-q", "-w", str(wheels)],
        tmp,
        env,
    )
    (wheel,) = wheels.glob("wpg_gym-*.whl")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], tmp, env)
    python = venv / "bin" / "python"
    purelib = _run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp, env)
    (Path(purelib.strip()) / "_wpg_gym_test_dependencies.pth").write_text("".join(f"{d}\n" for d in _site_dirs()))
    _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "-q", str(wheel)], tmp, env)
    return venv / "bin", env, wheel


def test_the_wheel_runs_walk_train_eval_from_an_empty_folder(installed, tmp_path):
    bin_dir, env, _ = installed
    work = tmp_path / "empty"
    work.mkdir()
    where = _run(
        [
            str(bin_dir / "python"),
            "-c",
            "import agents, wpg_gym, wpg_gym.config as c; "
            "print(agents.__file__); print(wpg_gym.__file__); print(c.find_config('train/ppo_safewalk1'))",
        ],
        work,
        env,
    ).split()
    venv = bin_dir.parent.resolve()
    assert all(Path(p).resolve().is_relative_to(venv) for p in where), where

    wpg = str(bin_dir / "wpg-gym")
    out = _run([wpg, "walk", "humoto_default"], work, env)
    assert "cycles            74" in out and "failed cycles     0" in out
    # a shipped training config by name, cut down: one PPO rollout (16 robots x 64 steps in the native vector
    # env, its worker processes started from the installed wheel)
    _run(
        [
            wpg,
            "train",
            "ppo_safewalk1",
            "--timesteps",
            "1024",
            "--out",
            "run",
            "--eval-freq",
            "0",
            "--eval-episodes",
            "1",
            "--checkpoint-freq",
            "1024",
            "--no-progress",
        ],
        work,
        env,
    )
    summary = json.loads((work / "run" / "summary.json").read_text())
    assert summary["timesteps"] == 1024 and summary["config"]["n_envs"] == 16
    assert summary["config"]["vec_env"] == "native" and summary["config"]["measure_infeasible"] is False
    assert (work / "run" / "vecnormalize.pkl").is_file() and (work / "run" / "checkpoints").is_dir()
    _run([wpg, "eval", "run", "--episodes", "1", "--max-steps", "5", "--json", "eval.json"], work, env)
    res = json.loads((work / "eval.json").read_text())
    assert res["env"] == "wpg_gym/SafeWalk1-v0" and res["episodes"] == 1 and res["mean_length"] == 5
    assert sorted(p.name for p in work.iterdir()) == ["eval.json", "run"]


def test_the_wheel_holds_every_module_and_every_config(installed):
    """pyproject lists the packages and maps configs/ to wpg_gym.configs: nothing of the checkout is left out."""
    _, _, wheel = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {
        p.relative_to(REPO).as_posix()
        for pkg in ("wpg_gym", "agents")
        for p in (REPO / pkg).rglob("*.py")
        if "__pycache__" not in p.parts
    }
    expected |= {
        "wpg_gym/configs/" + p.relative_to(REPO / "configs").as_posix()
        for p in (REPO / "configs").rglob("*")
        if p.is_file() and p.suffix in (".py", ".yaml", ".yml")
    }
    assert {"wpg_gym/configs/humoto_default.yaml", "wpg_gym/configs/zoo/ppo.yml"} <= expected
    assert expected - names == set()
    assert not any(n.startswith("configs/") for n in names)  # one package, no top-level "configs" in site-packages


def test_the_wheel_finds_its_configs_by_name_from_an_empty_folder(installed, tmp_path):
    bin_dir, env, _ = installed
    venv = bin_dir.parent.resolve()
    wpg = str(bin_dir / "wpg-gym")
    for name, file in (("zoo/ppo", "zoo/ppo.yml"), ("train/ppo_safewalk1", "train/ppo_safewalk1.yaml")):
        path = Path(_run([wpg, "configs", name], tmp_path, env).strip())
        assert path.resolve().is_relative_to(venv) and path.as_posix().endswith("wpg_gym/configs/" + file), path
        assert path.read_text() == (REPO / "configs" / file).read_text()
    listing = _run([wpg, "configs"], tmp_path, env)
    assert (
        "humoto_default" in listing
        and "training (wpg-gym train NAME):\n  ppo_safewalk1 " in listing
        and "zoo/td3" in listing
    )
    out = _run([wpg, "walk", "configs/walk_turning.yaml"], tmp_path, env)  # the checkout's spelling, from elsewhere
    assert "failed cycles     0" in out
    assert list(tmp_path.iterdir()) == []
