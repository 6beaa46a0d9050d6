"""A newcomer's first hour on the command line (issue 17): no silent stalls, no raw tracebacks, no dead ends."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

import pytest
import yaml

from conftest import interrupt_training_at
from wpg_gym.cli import main

# --------------------------------------------------------------------------- no silent stalls


def _fresh_kernel(module: str):
    """An uncached numba function that claims to live in ``module`` (so that calling it compiles it)."""
    numba = pytest.importorskip("numba")
    scope: dict = {"__name__": module}
    exec("def probe(x):\n    return x + 1.0\n", scope)
    return numba.njit(cache=False)(scope["probe"])


def test_a_first_compile_of_the_kernels_is_announced_once(monkeypatch, caplog):
    import wpg_gym.compiled as compiled

    if compiled._listener is None:
        pytest.skip("numba is not installed")
    monkeypatch.setattr(compiled._listener, "announced", False)
    caplog.set_level(logging.INFO, logger="wpg_gym")
    _fresh_kernel("somewhere.else")(1.0)  # not one of ours: nothing said
    assert compiled.COMPILE_MESSAGE not in caplog.text
    _fresh_kernel("wpg_gym.compiled.probe_a")(1.0)
    _fresh_kernel("wpg_gym.compiled.probe_b")(1.0)
    said = [r for r in caplog.records if r.name == "wpg_gym" and r.getMessage() == compiled.COMPILE_MESSAGE]
    assert len(said) == 1 and said[0].levelno == logging.INFO
    assert "about 25 s" in compiled.COMPILE_MESSAGE and "cached after" in compiled.COMPILE_MESSAGE


def test_a_kernel_loaded_from_the_cache_is_not_announced(monkeypatch, caplog):
    import wpg_gym.compiled as compiled

    if compiled._listener is None:
        pytest.skip("numba is not installed")
    kernel = _fresh_kernel("wpg_gym.compiled.probe_c")
    monkeypatch.setattr(compiled._listener, "announced", True)
    kernel(1.0)  # compiled (and its signature known) ...
    monkeypatch.setattr(compiled._listener, "announced", False)
    caplog.set_level(logging.INFO, logger="wpg_gym")
    caplog.clear()
    kernel(2.0)  # ... so this call compiles nothing
    assert compiled.COMPILE_MESSAGE not in caplog.text


def test_the_cli_shows_the_library_info_messages_on_stderr(capsys):
    assert main(["configs"]) == 0
    capsys.readouterr()
    logging.getLogger("wpg_gym").info("compiling something")
    assert "compiling something" in capsys.readouterr().err
    handlers = logging.getLogger("wpg_gym").handlers
    assert main(["configs"]) == 0 and logging.getLogger("wpg_gym").handlers == handlers  # not one more each call


# --------------------------------------------------------------------------- train: what it does, what came out

#: a run small enough for the tests: SafeWalk1, 2 envs, PPO updates every 128 env steps (64 x 2)
TINY = {
    "env_id": "wpg_gym/SafeWalk1-v0",
    "algo": "PPO",
    "n_envs": 2,
    "vec_env": "dummy",
    "total_timesteps": 128,
    "max_episode_steps": 10,
    "eval_freq": 0,
    "eval_episodes": 2,
    "checkpoint_freq": 0,
    "tensorboard": False,
    "progress_bar": False,
    "hyperparameters": {"n_steps": 64, "batch_size": 32, "n_epochs": 1},
}


def _config(tmp_path: Path, **changes) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump({**TINY, "out": str(tmp_path / "run"), **changes}))
    return path


def test_train_says_what_it_does_first_and_ends_with_a_summary_and_the_next_commands(tmp_path, capsys, monkeypatch):
    pytest.importorskip("stable_baselines3")
    import agents.train as train_mod

    seen = {}
    real = train_mod.train

    def spy(cfg, resume=None):
        seen["err before training"] = capsys.readouterr().err
        return real(cfg, resume)

    monkeypatch.setattr(train_mod, "train", spy)
    assert main(["train", str(_config(tmp_path, total_timesteps=100))]) == 0
    first = seen["err before training"]
    assert "tiny.yaml" in first and "PPO" in first and "wpg_gym/SafeWalk1-v0" in first
    assert "100 env steps" in first and str(tmp_path / "run") in first
    out = capsys.readouterr()
    run = tmp_path / "run"
    assert "success 0." in out.out or "success 1." in out.out  # the last evaluation, in words
    assert f"model: {run / 'model.zip'}" in out.out
    for command in (f"wpg-gym eval {run}", f"wpg-gym render {run}", f"tensorboard --logdir {run}"):
        assert command in out.out, command
    assert "Traceback" not in out.err
    summary = json.loads((run / "summary.json").read_text())  # the JSON stays in the run folder
    assert summary["timesteps"] == 128 and summary["final"]["episodes"] == 2


def test_a_run_past_its_budget_says_so(tmp_path, capsys):
    """PPO trains in whole rollouts: a budget that is not a multiple of one is passed, and the run says by how much."""
    pytest.importorskip("stable_baselines3")
    assert main(["train", str(_config(tmp_path, total_timesteps=100))]) == 0
    out = capsys.readouterr()
    assert "128 env steps" in out.err and "28 past train.total_timesteps (100)" in out.err
    assert "128 env steps (28 past total_timesteps 100" in out.out


def test_resume_says_it_trains_past_the_budget(tmp_path, capsys, monkeypatch):
    pytest.importorskip("stable_baselines3")
    from agents.config import TrainConfig
    from agents.train import train

    cfg = TrainConfig(**{**TINY, "total_timesteps": 256, "out": str(tmp_path / "run")})
    interrupt_training_at(monkeypatch, 100)
    with pytest.raises(KeyboardInterrupt):
        train(cfg)
    monkeypatch.undo()
    capsys.readouterr()
    assert main(["train", "--resume", str(tmp_path / "run"), "--no-progress"]) == 0
    out = capsys.readouterr()
    assert "from 100 to 356 env steps, 100 past train.total_timesteps (256)" in out.err
    assert "whole rollouts of 128 env steps" in out.err
    assert "356 env steps (100 past total_timesteps 256" in out.out


# --------------------------------------------------------------------------- a missing extra, a run folder


def _fake_run(tmp_path: Path, algo: str = "PPO") -> Path:
    """A run folder as train leaves it, as far as finding its model goes (the model is not loaded)."""
    run = tmp_path / "my_run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"not loaded")
    (run / "config.yaml").write_text(yaml.safe_dump({"algo": algo, "env_id": "wpg_gym/SafeWalk1-v0"}))
    return run


@pytest.mark.parametrize(
    "argv",
    [
        ["eval", "{run}", "--episodes", "1"],
        ["eval", "{run}/model.zip", "--episodes", "1"],
        ["render", "{run}", "--out", "{tmp}/x.gif"],
        ["bench", "--checkpoint", "{run}", "--out", "{tmp}/bench"],
        ["bench", "--checkpoint", "{run}/model.zip", "--out", "{tmp}/bench"],
        ["train", "{tmp}/tiny.yaml"],
    ],
    ids=lambda argv: " ".join(a for a in argv if "{" not in a),
)
def test_without_the_rl_extra_a_command_names_it_and_exits_2(tmp_path, capsys, monkeypatch, argv):
    run = _fake_run(tmp_path)
    _config(tmp_path)
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # as if not installed: import raises
    argv = [a.format(run=run, tmp=tmp_path) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert 'pip install "wpg-gym[rl]"' in err and "stable-baselines3" in err
    assert "Traceback" not in err and "no such" not in err
    assert not (tmp_path / "bench").exists() and not (tmp_path / "x.gif").exists()


def test_without_ray_bench_ray_address_names_the_extra_and_exits_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    assert main(["bench", "--ray-address", "local", "--out", str(tmp_path / "bench"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "--ray-address" in err and 'pip install "wpg-gym[ray]"' in err and "Traceback" not in err
    assert not (tmp_path / "bench").exists()


def test_bench_checkpoint_takes_a_run_folder_as_eval_and_render_do(tmp_path):
    from agents.runs import resolve_model
    from wpg_gym.benchmark.cli import config_from_args
    from wpg_gym.cli import build_parser

    run = _fake_run(tmp_path, algo="SAC")
    for spec, name in (
        (str(run), "ckpt:my_run"),
        (str(run / "model.zip"), "ckpt:my_run"),
        (f"mine={run}", "ckpt:mine"),
    ):
        a = build_parser().parse_args(["bench", "--checkpoint", spec, "--gallery-policy", "goal"])
        (policy,) = [p for p in config_from_args(a).policies if p.trained]
        assert (policy.name, policy.checkpoint, policy.algo) == (name, str(resolve_model(run)), "SAC")
    a = build_parser().parse_args(["bench", "--checkpoint", str(run), "--algo", "PPO"])
    assert [p.algo for p in config_from_args(a).policies if p.trained] == ["PPO"]  # --algo still wins


def test_bench_checkpoint_refuses_a_folder_without_a_model_naming_it(tmp_path, capsys):
    (tmp_path / "empty_run").mkdir()
    assert main(["bench", "--checkpoint", str(tmp_path / "empty_run")]) == 2
    err = capsys.readouterr().err
    assert "--checkpoint" in err and "empty_run" in err and "model.zip" in err


# --------------------------------------------------------------------------- configs: whole sentences, the right lists


def _listing(capsys, monkeypatch, columns: int = 100) -> str:
    monkeypatch.setenv("COLUMNS", str(columns))
    assert main(["configs"]) == 0
    return capsys.readouterr().out


def test_configs_shows_whole_first_sentences_wrapped(capsys, monkeypatch):
    out = _listing(capsys, monkeypatch)
    assert all(len(line) <= 100 for line in out.splitlines())
    joined = " ".join(line.strip() for line in out.splitlines())
    # today cut at the end of the first comment line ("... y >= -0.6; normals", "... hierarchy v0: reproduces")
    assert "normals point to the free side) and a walk that turns left by 0.08 rad per step" in joined
    assert "hierarchy v0: reproduces tests/data/humoto/wpg04_default.csv (74 MPC cycles)." in joined
    # the first sentence only: the training configs' second comment line is not run into the first
    assert "wpg-gym train ppo_safewalk1 " in joined and "The hyperparameters" not in joined


def test_a_description_ends_at_the_first_sentence(tmp_path):
    from agents.cli import description

    path = tmp_path / "c.yaml"
    path.write_text(
        "# A walk at 0.6 m/s past wpg_gym.obstacles.Circle, then\n# a turn. More text.\n#\n# Not this.\nx: 1\n"
    )
    assert description(path) == "A walk at 0.6 m/s past wpg_gym.obstacles.Circle, then a turn."
    path.write_text("# The first line: no stop\n# The second line.\n")
    assert description(path) == "The first line: no stop"


@pytest.mark.parametrize(
    "argv, listed, not_listed",
    [
        (["configs", "zoo/nope"], ["zoo/ppo", "zoo/td3"], ["humoto_default", "ppo_safewalk1"]),
        (["configs", "train/nope"], ["ppo_safewalk1", "td3_safewalk1"], ["humoto_default", "zoo/ppo"]),
        (["configs", "nope"], ["humoto_default", "ppo_safewalk1", "zoo/ppo"], []),
        (["train", "nope"], ["ppo_safewalk1", "sac_safewalk1"], ["humoto_default", "corridor"]),
    ],
)
def test_a_name_not_found_lists_the_configs_of_the_kind_asked_for(argv, listed, not_listed, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "nope" in err and "Traceback" not in err
    for name in listed:
        assert name in err, name
    for name in not_listed:
        assert name not in err, name


def test_configs_finds_a_training_config_by_the_name_train_takes(capsys):
    assert main(["configs", "ppo_safewalk1"]) == 0
    assert capsys.readouterr().out.strip().endswith("ppo_safewalk1.yaml")


def test_an_unknown_env_id_is_named_with_the_registered_ids(tmp_path):
    import wpg_gym
    from agents.config import load_train_config
    from wpg_gym.config import ConfigError

    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump({"zoo": "zoo/ppo.yml", "env_id": "wpg_gym/SafeWalk9-v0"}))
    with pytest.raises(ConfigError) as exc:
        load_train_config(str(path))
    msg = str(exc.value)
    assert msg.startswith("train.env_id:") and "wpg_gym/SafeWalk9-v0" in msg and "train.zoo" not in msg
    assert all(env_id in msg for env_id in wpg_gym.ENV_IDS)


def test_eval_takes_a_crowd_setting_and_names_what_it_refuses(capsys):
    """wpg-gym eval --crowd: a crowd level's CrowdConfig fields (a sparser room), refused by name elsewhere."""
    assert (
        main(
            [
                "eval",
                "--policy",
                "goal",
                "--env",
                "wpg_gym/SafeWalk4-v0",
                "--crowd",
                '{"density": 0.05}',
                "--episodes",
                "1",
            ]
        )
        == 0
    )
    assert "SafeWalk4-v0" in capsys.readouterr().out
    assert main(["eval", "--policy", "goal", "--crowd", '{"density": 0.05}', "--episodes", "1"]) == 2
    assert "--crowd: only the crowd levels" in capsys.readouterr().err
    assert main(["eval", "--policy", "goal", "--env", "wpg_gym/SafeWalk4-v0", "--crowd", '{"densty": 1}']) == 2
    assert "'densty'" in capsys.readouterr().err
    assert main(["eval", "--policy", "goal", "--env", "wpg_gym/SafeWalk4-v0", "--crowd", "[1, 2]"]) == 2
    assert "a JSON mapping of CrowdConfig fields" in capsys.readouterr().err
