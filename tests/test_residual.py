"""Residual policies: the action is the prior's, corrected by the model's (agents.residual)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml

from agents.baselines import BASELINES
from agents.config import TrainConfig
from agents.residual import ResidualAction, compose, residual_action
from wpg_gym.config import ConfigError


def test_residual_action_adds_the_scaled_correction_and_clips():
    a = residual_action(np.array([0.5, -1.0, 0.2]), np.array([0.2, -0.4, 2.0]), 0.5)
    np.testing.assert_allclose(a, [0.6, -1.0, 1.0], rtol=1e-6)  # -1.2 and 1.2 clipped
    assert a.dtype == np.float32


def test_the_prior_and_its_scale_are_checked():
    with pytest.raises(ConfigError, match=r"train\.prior: must be one of \['forward', 'goal', 'sidestep', 'gap'\]"):
        TrainConfig(prior="sidestpe")
    with pytest.raises(ConfigError, match=r"train\.prior_scale"):
        TrainConfig(prior="sidestep", prior_scale=0.0)
    assert TrainConfig(prior="goal").prior == "goal"


class _Recorder(gym.Wrapper):
    """Keeps the actions the wrapped env receives."""

    def __init__(self, env):
        super().__init__(env)
        self.actions = []

    def step(self, action):
        self.actions.append(np.asarray(action, dtype=float))
        return self.env.step(action)


def test_the_training_wrapper_steps_the_prior_when_the_policy_says_zero():
    rec = _Recorder(gym.make("wpg_gym/SafeWalk1-v0"))
    env = ResidualAction(rec, prior="sidestep", scale=0.5)
    prior = BASELINES["sidestep"]()
    obs, _ = env.reset(seed=3)
    for k in range(4):
        want = prior(obs)
        obs, *_ = env.step(np.zeros(3) if k % 2 == 0 else np.array([1.0, 0.0, -1.0]))
        expected = want if k % 2 == 0 else np.clip(want + 0.5 * np.array([1.0, 0.0, -1.0]), -1, 1)
        np.testing.assert_allclose(rec.actions[-1], expected, rtol=1e-6)
    with pytest.raises(RuntimeError, match="before reset"):
        ResidualAction(gym.make("wpg_gym/SafeWalk1-v0")).step(np.zeros(3))


def test_a_residual_run_is_loaded_with_its_prior(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3")
    from agents.runs import load_policy

    env = gym.make("wpg_gym/SafeWalk1-v0")
    model = sb3.PPO("MlpPolicy", env, seed=0, device="cpu")
    model.save(tmp_path / "model.zip")
    (tmp_path / "config.yaml").write_text(yaml.safe_dump({"algo": "PPO", "prior": "sidestep", "prior_scale": 0.5}))
    act = load_policy(tmp_path).act
    obs, _ = env.reset(seed=1)
    raw = model.predict(obs, deterministic=True)[0]
    np.testing.assert_allclose(act(obs), residual_action(BASELINES["sidestep"]()(obs), raw, 0.5), rtol=1e-6)
    assert not np.allclose(act(obs), raw)  # the prior is there
    np.testing.assert_allclose(compose(lambda o: np.zeros(3), "goal", 0.5)(obs), BASELINES["goal"]()(obs))

    # wpg-gym bench --checkpoint composes the same action from the run's config
    from wpg_gym.benchmark.episodes import PolicySpec, build_policy

    bench_act = build_policy(PolicySpec("ckpt", checkpoint=str(tmp_path / "model.zip")), seed=0)
    np.testing.assert_allclose(bench_act(obs), act(obs), rtol=1e-6)
