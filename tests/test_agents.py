"""The agents: baselines, evaluation and a short SB3 training run (skipped without stable-baselines3)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.baselines import BASELINES
from agents.evaluate import evaluate
from agents.evaluate import main as evaluate_main
from agents.train import TrainConfig, load_train_config, train
from wpg_gym.config import ConfigError


def test_goal_baseline_reaches_the_goal_on_safewalk0():
    res = evaluate(BASELINES["goal"](), "wpg_gym/SafeWalk0-v0", "mpc", episodes=2)
    assert res["success_rate"] == 1.0 and res["collision_rate"] == 0.0 and res["falls"] == 0


@pytest.mark.parametrize("safety_filter", ["none", "mpc"])
def test_batched_evaluation_sums_what_one_at_a_time_does(safety_filter):
    """The episodes side by side (one policy call per step) give the same figures as one after another
    when the policy acts row by row: episodes of different lengths, collisions and successes included."""
    policy = BASELINES["goal"]()
    calls = []

    def rows(obs):
        calls.append(len(obs))
        return np.stack([policy(o) for o in obs])

    kw = dict(episodes=4, max_steps=40, seed0=3)
    one = evaluate(policy, "wpg_gym/SafeWalk1-v0", safety_filter, **kw)
    side = evaluate(rows, "wpg_gym/SafeWalk1-v0", safety_filter, batched=True, **kw)
    assert side.keys() == one.keys()
    for k, v in one.items():  # the float sums are added in another order
        assert side[k] == (pytest.approx(v, rel=1e-12) if isinstance(v, float) else v), k
    assert one["collision_rate"] > 0 or one["success_rate"] > 0  # the sums have something to compare
    assert calls[0] == 4 and all(a >= b for a, b in zip(calls, calls[1:]))  # finished episodes leave the batch
    assert sum(calls) == round(one["mean_length"] * 4)  # one row per live episode per step


def test_batched_evaluation_refuses_a_policy_that_acts_on_one_row():
    with pytest.raises(ValueError, match=r"one action per row, shape \(2, n\)"):
        evaluate(lambda obs: np.zeros(3), "wpg_gym/SafeWalk0-v0", "mpc", episodes=2, batched=True)


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_baselines_return_valid_actions(name):
    import gymnasium as gym

    env = gym.make("wpg_gym/SafeWalk1-v0")
    obs, _ = env.reset(seed=0)
    a = np.asarray(BASELINES[name]()(obs))
    assert a.shape == (3,) and env.action_space.contains(a.astype(np.float32))


def test_evaluate_cli_writes_json(tmp_path, capsys):
    out = tmp_path / "eval.json"
    assert (
        evaluate_main(
            [
                "--policy",
                "forward",
                "--env",
                "wpg_gym/SafeWalk0-v0",
                "--episodes",
                "1",
                "--max-steps",
                "5",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    res = json.loads(out.read_text())
    assert res["episodes"] == 1 and res["mean_length"] == 5
    assert evaluate_main(["--episodes", "0"]) == 2


def test_train_config_is_validated(tmp_path):
    with pytest.raises(ConfigError, match="train.algo"):
        TrainConfig(algo="DQN")
    p = tmp_path / "t.yaml"
    p.write_text("bogus: 1\n")
    with pytest.raises(ConfigError, match="bogus"):
        load_train_config(str(p))


def test_short_ppo_run_saves_and_evaluates(tmp_path):
    pytest.importorskip("stable_baselines3")  # the optional "rl" extra: `pip install -e ".[rl]"`
    cfg = TrainConfig(
        total_timesteps=128,
        n_envs=1,
        vec_env="dummy",
        max_episode_steps=20,
        eval_episodes=1,
        out=str(tmp_path / "run"),
        hyperparameters={"n_steps": 64, "batch_size": 32, "n_epochs": 1},
        progress_bar=False,
    )
    res = train(cfg)
    assert (tmp_path / "run" / "model.zip").is_file()
    assert res.final["episodes"] == 1 and res.final["collision_rate"] == 0.0


def test_evaluation_skips_the_phase1_measure_and_gets_the_same_figures():
    """evaluate() reads nothing of the phase-1 measure: off (its default) or on, the same figures (SafeWalk2's
    goal-seeker, whose certifications are often infeasible)."""
    kw = dict(episodes=3, max_steps=40, seed0=2)
    off = evaluate(BASELINES["goal"](), "wpg_gym/SafeWalk2-v0", "mpc", **kw)
    on = evaluate(BASELINES["goal"](), "wpg_gym/SafeWalk2-v0", "mpc", measure_infeasible=True, **kw)
    assert off == on and off["fallbacks_per_step"] > 0
