"""The configs (the top-level configs/ folder) ship in the package and the CLI finds them by name."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO
from wpg_gym.cli import main
from wpg_gym.config import CONFIG_DIR, ConfigError, find_config, shipped_configs


def test_names_resolve_to_the_shipped_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # outside the checkout
    walk = CONFIG_DIR / "humoto_default.yaml"
    assert find_config("humoto_default") == walk
    assert find_config("humoto_default.yaml") == walk
    assert find_config("configs/humoto_default.yaml") == walk  # the checkout's former layout
    assert find_config("ppo_safewalk1", "train") == CONFIG_DIR / "train" / "ppo_safewalk1.yaml"
    assert find_config("train/ppo_safewalk1") == CONFIG_DIR / "train" / "ppo_safewalk1.yaml"
    assert find_config("zoo/td3") == CONFIG_DIR / "zoo" / "td3.yml"
    mine = tmp_path / "humoto_default.yaml"
    mine.write_text("walk: {num_steps: 3}\n")
    assert find_config("humoto_default.yaml") == Path("humoto_default.yaml")  # a file of that name comes first


def test_an_unknown_name_lists_the_shipped_ones(tmp_path):
    with pytest.raises(ConfigError, match="nope: no such file.*humoto_default"):
        find_config("nope")
    with pytest.raises(ConfigError, match="ppo_safewalk1"):
        find_config("nope", "train")
    with pytest.raises(ConfigError, match="not a file"):
        find_config(str(tmp_path))


def test_shipped_lists():
    assert "humoto_default" in shipped_configs()
    assert {"train/ppo_safewalk1", "train/ppo_safewalk2"} <= set(shipped_configs("train"))
    assert shipped_configs("zoo") == ["zoo/ppo", "zoo/sac", "zoo/td3"]


def test_walk_and_configs_by_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["walk", "humoto_default"]) == 0
    assert "cycles            74" in capsys.readouterr().out
    assert main(["configs"]) == 0
    listing = capsys.readouterr().out
    assert (
        "training (wpg-gym train NAME):\n  ppo_safewalk1 " in listing
        and "zoo/ppo" in listing
        and "humoto_default" in listing
    )
    assert main(["configs", "zoo/ppo"]) == 0
    assert capsys.readouterr().out.strip() == str(CONFIG_DIR / "zoo" / "ppo.yml")
    assert main(["configs", "nope"]) == 2
    assert main(["walk", "nope"]) == 2
    assert "humoto_hrp2" in capsys.readouterr().err  # the presets are named too


def test_the_configs_are_the_top_level_folder():
    """One copy in the tree: configs/ at the top, found as the package wpg_gym.configs (editable or not)."""
    assert CONFIG_DIR.resolve() == (REPO / "configs").resolve()
    assert not (REPO / "wpg_gym" / "configs").exists()
    assert (REPO / "configs" / "humoto_default.yaml").is_file()


def test_a_checkout_without_an_install_finds_the_folder(tmp_path):
    """With only the checkout on sys.path (no install, no editable finder), the folder beside the package."""
    code = (
        "import sys; sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in repr(f)]; "
        "sys.path[:] = [p for p in sys.path if p]; "
        "import wpg_gym.config as c; print(c.CONFIG_DIR); print(c.find_config('zoo/sac'))"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    folder, sac = out.stdout.split()
    assert Path(folder).resolve() == (REPO / "configs").resolve()
    assert Path(sac).resolve() == (REPO / "configs" / "zoo" / "sac.yml").resolve()


def test_a_second_checkout_reads_its_own_configs(tmp_path):
    """A checkout on sys.path (a git worktree, say) reads its own configs/, not those of the checkout installed
    in editable mode (whose folder the package name wpg_gym.configs is mapped to); a folder that only looks
    like one (another project's pyproject.toml beside the package) is not taken for it."""
    import shutil

    def checkout(where: Path, pyproject: str) -> Path:
        ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc")
        shutil.copytree(REPO / "wpg_gym", where / "wpg_gym", ignore=ignore)
        shutil.copytree(REPO / "configs", where / "configs", ignore=ignore)
        (where / "pyproject.toml").write_text(pyproject)
        return where

    code = "import wpg_gym.config as c; print(c.CONFIG_DIR)"
    ours = checkout(tmp_path / "checkout", (REPO / "pyproject.toml").read_text())
    stray = checkout(tmp_path / "site", '[project]\nname = "another"\n')
    for where, expected in ((ours, ours / "configs"), (stray, CONFIG_DIR)):
        env = {**os.environ, "PYTHONPATH": str(where)}
        out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        assert Path(out.stdout.strip()) == expected, (where, out.stdout)
