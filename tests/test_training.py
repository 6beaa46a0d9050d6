"""Training as a user runs it: config checks, train with checkpoints, resume, eval, render, results."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
import yaml

import wpg_gym
from agents.config import TrainConfig, load_train_config, load_zoo_entry
from conftest import interrupt_training_at
from wpg_gym.cli import main
from wpg_gym.config import ConfigError, find_config, shipped_configs

pytest.importorskip("stable_baselines3")  # the optional "rl" extra: pip install -e ".[rl]"

#: a run small enough for the tests: SafeWalk1, 2 envs, PPO updates every 128 env steps
TINY = {
    "env_id": "wpg_gym/SafeWalk1-v0",
    "algo": "PPO",
    "n_envs": 2,
    "vec_env": "dummy",
    "total_timesteps": 256,
    "max_episode_steps": 10,
    "eval_freq": 128,
    "eval_episodes": 2,
    "checkpoint_freq": 128,
    "normalize": True,
    "progress_bar": False,
    "hyperparameters": {"n_steps": 64, "batch_size": 32, "n_epochs": 1},
}


def _write(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data))
    return path


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# --------------------------------------------------------------------------- config checks


@pytest.mark.parametrize(
    "data, named, accepted",
    [
        ({"hyperparameters": {"n_stepz": 64}}, "'n_stepz'", "n_steps"),
        ({"algo": "SAC", "hyperparameters": {"n_epochs": 3}}, "'n_epochs'", "buffer_size"),
        ({"hyperparameters": {"policy_kwargs": {"net_arc": [64]}}}, "'net_arc'", "net_arch"),
        ({"hyperparameters": {"noise_std": 0.1}}, "'noise_std'", "ent_coef"),  # action noise: off-policy only
        ({"env_config": {"goal_bonuss": 1}}, "goal_bonuss", "goal_bonus"),
        ({"normalize": {"norm_ob": True}}, "'norm_ob'", "norm_obs"),
        ({"eval_freqq": 10}, "'eval_freqq'", "eval_freq"),
    ],
)
def test_a_typo_names_the_key_and_the_accepted_ones(tmp_path, data, named, accepted):
    path = _write(tmp_path / "t.yaml", data)
    with pytest.raises(ConfigError) as exc:
        load_train_config(str(path))
    assert named in str(exc.value) and accepted in str(exc.value)


@pytest.mark.parametrize(
    "data, field",
    [
        ({"hyperparameters": {"seed": 3}}, "train.hyperparameters.seed"),
        ({"policy": "CnnPolicyy"}, "train.policy"),
        ({"hyperparameters": {"learning_rate": "cos_3e-4"}}, "train.hyperparameters.learning_rate"),
        ({"algo": "TD3", "hyperparameters": {"noise_type": "pink"}}, "train.hyperparameters.noise_type"),
        ({"hyperparameters": {"policy_kwargs": {"activation_fn": "swish"}}}, "activation_fn"),
        ({"env_config": {"n_static": [5, 2]}}, "train.env_config.n_static"),
        ({"env_config": {"n_obs_obstacles": 3}}, "train.env_config.n_obs_obstacles"),
        ({"total_timesteps": 0}, "train.total_timesteps"),
        ({"n_envs": 1.5}, "train.n_envs"),
        ({"tensorboard": "yes"}, "train.tensorboard"),
        ({"zoo": "zoo/ppo.yml", "env_id": "wpg_gym/SafeWalk9-v0"}, "SafeWalk9"),
        ({"zoo": "zoo/nope.yml"}, "zoo/nope.yml"),
        ({"vec_env": "threads"}, "train.vec_env"),
        (
            {"hyperparameters": {"policy_kwargs": {"features_extractor_class": "transformer"}}},
            "features_extractor_class",
        ),
        (
            {
                "hyperparameters": {
                    "policy_kwargs": {"features_extractor_class": "sets", "features_extractor_kwargs": {"pool": 1}}
                }
            },
            "features_extractor_kwargs",
        ),
        (
            {
                "hyperparameters": {
                    "policy_kwargs": {
                        "features_extractor_class": "sets",
                        "features_extractor_kwargs": {"pooling": "max"},
                    }
                }
            },
            "features_extractor_kwargs.pooling",
        ),
        ({"vec_env": "native", "prior": "gap"}, "train.vec_env"),
    ],
)
def test_bad_values_name_the_field(tmp_path, data, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        load_train_config(str(_write(tmp_path / "t.yaml", data)))


def test_the_cli_refuses_a_typo_before_any_worker_starts(tmp_path, capsys, monkeypatch):
    import agents.train as train_mod

    def no_env(*a, **k):
        raise AssertionError("an env was made before the config was checked")

    monkeypatch.setattr(train_mod, "make_env", no_env)
    path = _write(tmp_path / "t.yaml", {"hyperparameters": {"batch_sise": 64}})
    assert main(["train", str(path)]) == 2
    err = capsys.readouterr().err
    assert "'batch_sise'" in err and "batch_size" in err and "Traceback" not in err
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("name", shipped_configs("train"))
def test_every_shipped_training_config_is_valid(name):
    cfg = load_train_config(name)
    assert cfg.zoo and cfg.hyperparameters and cfg.total_timesteps >= 100_000
    assert Path(cfg.out).name == Path(name).name  # runs/<config name>


@pytest.mark.parametrize(
    "path", sorted((Path(__file__).parents[1] / "experiments").glob("*.yaml")), ids=lambda p: p.stem
)
def test_every_experiment_config_is_valid(path):
    assert Path(load_train_config(str(path)).out).name == path.stem


@pytest.mark.parametrize("zoo", shipped_configs("zoo"))
def test_every_zoo_entry_is_valid_for_its_algorithm(zoo):
    algo = Path(zoo).name.upper()
    data = yaml.safe_load(find_config(zoo).read_text())
    base = {"wpg_gym/SafeWalk0-v0", "wpg_gym/SafeWalk1-v0", "wpg_gym/SafeWalk2-v0"}
    assert base <= set(data) <= base | set(wpg_gym.CROWD_ENV_IDS)  # PPO's also has the crowd levels
    for env_id in data:
        fields = load_zoo_entry(zoo, env_id)
        TrainConfig(env_id=env_id, algo=algo, **{k: v for k, v in fields.items() if k != "zoo"})


def test_zoo_entry_then_file_then_overrides(tmp_path):
    path = _write(tmp_path / "t.yaml", {"zoo": "zoo/ppo.yml", "n_envs": 1, "hyperparameters": {"ent_coef": 0.01}})
    cfg = load_train_config(str(path), total_timesteps=1000)
    assert cfg.total_timesteps == 1000 and cfg.n_envs == 1
    assert cfg.hyperparameters["ent_coef"] == 0.01 and cfg.hyperparameters["n_steps"] == 512
    assert cfg.normalize is not None and cfg.normalize.norm_obs


# --------------------------------------------------------------------------- end to end


def test_train_checkpoint_resume_eval_render(tmp_path, capsys):
    run = tmp_path / "run"
    cfg = _write(tmp_path / "tiny.yaml", {**TINY, "out": str(run)})
    assert main(["train", str(cfg)]) == 0
    summary = json.loads((run / "summary.json").read_text())
    assert summary["timesteps"] == 256 and summary["final"]["episodes"] == 2
    assert summary["tally"]["steps"] == 256 and summary["tally"]["collisions_moving"] == 0
    for name in (
        "config.yaml",
        "model.zip",
        "vecnormalize.pkl",
        "best_model.zip",
        "best_vecnormalize.pkl",
        "checkpoints/model_128_steps.zip",
        "checkpoints/vecnormalize_128_steps.pkl",
        "checkpoints/tally_128_steps.json",
        "checkpoints/model_256_steps.zip",
    ):
        assert (run / name).is_file(), name
    assert [r["timesteps"] for r in _rows(run / "evals.csv")] == ["0", "128", "256"]
    logged = _rows(run / "logs" / "run" / "progress.csv")
    for key in (
        "safewalk/success_rate",
        "safewalk/collisions_moving",
        "safewalk/collisions_at_rest",
        "safewalk/interventions_per_step",
        "safewalk/correction_m",
        "safewalk/fallbacks_per_step",
        "eval/success_rate",
        "rollout/ep_rew_mean",
        "train/value_loss",
    ):
        assert key in logged[0], key
    assert list((run / "logs" / "run").glob("events.out.tfevents.*"))  # TensorBoard

    # resume from the run's latest checkpoint, for 128 more env steps
    assert main(["train", "--resume", str(run), "--timesteps", "384"]) == 0
    summary = json.loads((run / "summary.json").read_text())
    assert summary["timesteps"] == 384 and summary["resumed_from"].endswith("model_256_steps.zip")
    assert summary["tally"]["steps"] == 384  # the tally goes on from the checkpoint's
    assert [r["timesteps"] for r in _rows(run / "evals.csv")] == ["0", "128", "256", "384"]
    assert (run / "logs" / "resume_256" / "progress.csv").is_file()
    assert main(["train", "--resume", str(run), "--timesteps", "384"]) == 2  # nothing left to do
    capsys.readouterr()

    out = tmp_path / "eval.json"
    assert main(["eval", str(run), "--filter", "both", "--episodes", "2", "--max-steps", "10", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert [r["filter"] for r in res] == ["mpc", "none"] and all(r["episodes"] == 2 for r in res)
    assert res[0]["env"] == "wpg_gym/SafeWalk1-v0" and res[0]["collisions_moving"] == 0

    gif = tmp_path / "ep.gif"
    assert (
        main(
            [
                "render",
                str(run),
                "--which",
                "best",
                "--out",
                str(gif),
                "--max-steps",
                "4",
                "--width",
                "160",
                "--strip-frames",
                "3",
            ]
        )
        == 0
    )
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames == 5 and im.size[0] == 160  # the layout after reset, then 4 steps
    with Image.open(tmp_path / "ep_strip.png") as im:  # 3 frames of 400 x 400 in a row, a legend below
        assert im.size[0] == 3 * 400 + 2 * 6 and im.size[1] > 400
    assert "video" in capsys.readouterr().out


def test_off_policy_checkpoints_keep_the_replay_buffer(tmp_path):
    from agents.train import train

    cfg = TrainConfig(
        algo="TD3",
        n_envs=1,
        vec_env="dummy",
        total_timesteps=96,
        max_episode_steps=10,
        eval_freq=0,
        eval_episodes=0,
        checkpoint_freq=48,
        progress_bar=False,
        tensorboard=False,
        out=str(tmp_path / "td3"),
        hyperparameters={"buffer_size": 500, "learning_starts": 32, "batch_size": 16, "noise_type": "normal"},
    )
    train(cfg)
    ckpt = tmp_path / "td3" / "checkpoints"
    assert [p.name for p in ckpt.glob("replay_buffer_*")] == ["replay_buffer_96_steps.pkl"]  # the latest only
    res = train(TrainConfig(**{**cfg.to_dict(), "total_timesteps": 128}), resume=tmp_path / "td3")
    assert res.timesteps == 128 and res.final is None


def test_results_table_and_learning_curve(tmp_path):
    from agents.results import run_results

    cfg = _write(tmp_path / "tiny.yaml", {**TINY, "total_timesteps": 128, "eval_freq": 64})
    rows, runs = run_results([str(cfg)], [0, 1], tmp_path / "res", episodes=2, baselines=["forward"], models=["final"])
    assert len(runs) == 2 and {r.files.root.name for r in runs} == {"seed0", "seed1"}
    trained = [r for r in rows if r.policy == "tiny"]
    assert [(r.filter, r.seeds) for r in trained] == [("mpc", 2), ("none", 2)]
    assert [r.policy for r in rows if r.model == "baseline"] == ["forward", "forward"]
    table = (tmp_path / "res" / "results.md").read_text()
    assert "| SafeWalk1-v0 | tiny | final | mpc | 2 |" in table and "forward" in table
    assert len(_rows(tmp_path / "res" / "results.csv")) == len(rows)
    png = (tmp_path / "res" / "learning_curve.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    # a second call reuses the runs and the cached evaluations
    again, _ = run_results([str(cfg)], [0, 1], tmp_path / "res", episodes=2, baselines=["forward"], models=["final"])
    assert again == rows


def test_the_same_seed_gives_the_same_run(tmp_path):
    from agents.train import train

    def curve(name: str, seed: int) -> list[list[str]]:
        cfg = TrainConfig(
            **{
                **TINY,
                "total_timesteps": 128,
                "eval_freq": 64,
                "checkpoint_freq": 0,
                "tensorboard": False,
                "seed": seed,
                "out": str(tmp_path / name),
            }
        )
        train(cfg)
        return [[v for k, v in row.items() if k != "wall_seconds"] for row in _rows(tmp_path / name / "evals.csv")]

    a = curve("a", 0)
    assert curve("b", 0) == a
    assert curve("c", 1) != a


def test_the_native_vector_env_trains_as_the_dummy_one(tmp_path):
    """train.vec_env native (two worker processes) collects the rollouts DummyVecEnv does: the same run."""
    from agents.train import train

    def run(name: str, vec_env: str) -> tuple[list[list[str]], dict]:
        cfg = TrainConfig(
            **{
                **TINY,
                "total_timesteps": 128,
                "eval_freq": 64,
                "checkpoint_freq": 0,
                "tensorboard": False,
                "vec_env": vec_env,
                "out": str(tmp_path / name),
            }
        )
        res = train(cfg)
        rows = [[v for k, v in row.items() if k != "wall_seconds"] for row in _rows(tmp_path / name / "evals.csv")]
        return rows, res.tally

    assert run("native", "native") == run("dummy", "dummy")


@pytest.mark.parametrize("inside_numba", [False, True])
def test_ctrl_c_saves_a_checkpoint_to_resume_from(tmp_path, monkeypatch, capsys, inside_numba):
    """Ctrl-C saves a checkpoint, also when it landed inside a numba call (a SystemError caused by it)."""
    from agents.train import train

    cfg = TrainConfig(
        **{**TINY, "checkpoint_freq": 0, "eval_freq": 0, "tensorboard": False, "out": str(tmp_path / "run")}
    )
    interrupt_training_at(monkeypatch, 100, inside_numba)
    with pytest.raises(KeyboardInterrupt):
        train(cfg)
    assert "wpg-gym train --resume" in capsys.readouterr().err
    assert (tmp_path / "run" / "checkpoints" / "model_100_steps.zip").is_file()
    monkeypatch.undo()
    res = train(cfg, resume=tmp_path / "run")
    assert res.timesteps == 100 + 2 * 128  # PPO goes on in whole rollouts (2 envs x 64 steps)
    assert abs(res.tally["steps"] - res.timesteps) <= cfg.n_envs  # the interrupted call may not be counted


def test_eval_and_render_usage_errors_name_the_option(tmp_path, capsys):
    assert main(["eval", "--episodes", "1"]) == 2  # neither a model nor a --policy
    assert "--policy" in capsys.readouterr().err
    assert main(["eval", "--policy", "goal", "--episodes", "0"]) == 2
    assert "--episodes" in capsys.readouterr().err
    assert main(["eval", str(tmp_path / "nope")]) == 2
    assert "nope" in capsys.readouterr().err
    assert main(["render", "--policy", "goal", "--out", str(tmp_path / "x.avi")]) == 2
    assert ".gif or .mp4" in capsys.readouterr().err
    import importlib.util

    if importlib.util.find_spec("imageio_ffmpeg") is None and importlib.util.find_spec("av") is None:
        assert main(["render", "--policy", "goal", "--out", str(tmp_path / "x.mp4")]) == 2
        assert "imageio-ffmpeg" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_a_baseline_renders_to_a_gif_and_a_strip(tmp_path, capsys):
    gif = tmp_path / "goal.gif"
    assert (
        main(
            [
                "render",
                "--policy",
                "goal",
                "--env",
                "wpg_gym/SafeWalk2-v0",
                "--episodes",
                "2",
                "--max-steps",
                "3",
                "--width",
                "200",
                "--out",
                str(gif),
            ]
        )
        == 0
    )
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames == 2 * 4 and im.size[0] == 200
    assert (tmp_path / "goal_strip.png").is_file()
    assert capsys.readouterr().out.count("episode seed") == 2


def test_a_warm_start_begins_from_the_source_weights_and_statistics(tmp_path):
    import pickle

    import torch
    from stable_baselines3 import PPO

    from agents.train import train

    src = load_train_config(
        _write(tmp_path / "src.yaml", {**TINY, "env_id": "wpg_gym/SafeWalk0-v0"}), out=str(tmp_path / "seed3"), seed=5
    )
    train(src)
    # {seed} is this run's seed (the source folder is seed3, its run seeded 5: other initial weights);
    # a zero learning rate leaves the weights where the source left them
    cfg = load_train_config(
        _write(tmp_path / "dst.yaml", {**TINY, "hyperparameters": {**TINY["hyperparameters"], "learning_rate": 0.0}}),
        out=str(tmp_path / "dst"),
        seed=3,
        init_from=str(tmp_path / "seed{seed}"),
        eval_episodes=0,
    )
    res = train(cfg)
    a = PPO.load(tmp_path / "seed3" / "model.zip", device="cpu").policy.state_dict()
    b = PPO.load(res.model, device="cpu").policy.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    # the observation statistics go on from the source's count: 256 steps and the 2 envs' first observations
    before = pickle.loads((tmp_path / "seed3" / "vecnormalize.pkl").read_bytes()).obs_rms.count
    after = pickle.loads((tmp_path / "dst" / "vecnormalize.pkl").read_bytes()).obs_rms.count
    assert after == pytest.approx(before + 258)
    assert yaml.safe_load((tmp_path / "dst" / "config.yaml").read_text())["init_from"] == str(tmp_path / "seed{seed}")


def test_a_warm_start_is_checked_before_any_worker(tmp_path):
    from agents.train import train

    with pytest.raises(ConfigError, match=r"train\.init_from: .*nowhere: no such model file or run folder"):
        train(
            load_train_config(
                _write(tmp_path / "a.yaml", TINY), out=str(tmp_path / "a"), init_from=str(tmp_path / "nowhere")
            )
        )
    assert not (tmp_path / "a").exists()  # refused before the run folder is made
    src = load_train_config(_write(tmp_path / "b.yaml", TINY), out=str(tmp_path / "b"))
    train(src)
    with pytest.raises(ConfigError, match=r"train\.init_from: .*trained with prior=None, this config has prior='gap'"):
        train(
            load_train_config(
                _write(tmp_path / "c.yaml", {**TINY, "prior": "gap"}),
                out=str(tmp_path / "c"),
                init_from=str(tmp_path / "b"),
            )
        )


def test_measure_infeasible_reaches_the_training_envs_only():
    """train.measure_infeasible sets the training envs' mpc.measure_infeasible (the periodic evaluations make
    the registered env, which measures); a value that is not a boolean is refused, naming the field."""
    from agents.train import make_env

    for value, expected in ((False, False), (None, True)):
        env = make_env(TrainConfig(**{**TINY, "measure_infeasible": value}), 0)
        inner = env
        while hasattr(inner, "venv"):
            inner = inner.venv
        assert [e.unwrapped.filter.mpc.backend.measure_infeasible for e in inner.envs] == [expected] * 2
        env.close()
    with pytest.raises(ConfigError, match="train.measure_infeasible: expected true or false"):
        TrainConfig(**{**TINY, "measure_infeasible": "no"})
