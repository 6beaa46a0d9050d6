"""The set extractor (agents.sets): order-free, blind to absent slots, trainable on a crowd level."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

import wpg_gym  # noqa: E402, F401
from agents.sets import SLOT, SetExtractor, split_layout  # noqa: E402


def _obs(space: gym.spaces.Box, n: int, rng: np.random.Generator, present: int) -> np.ndarray:
    obs = rng.uniform(-1, 1, (n, space.shape[0])).astype(np.float32)
    k = split_layout(space.shape[0])
    slots = obs[:, 14 : 14 + SLOT * k].reshape(n, k, SLOT)
    slots[:, :, SLOT - 1] = 0.0
    slots[:, :present, SLOT - 1] = 1.0
    slots[:, present:, : SLOT - 1] = 0.0
    return obs


@pytest.mark.parametrize("pooling", ["attention", "mean"])
def test_the_features_ignore_the_order_of_the_slots_and_the_absent_ones(pooling: str) -> None:
    space = gym.make("wpg_gym/SafeWalk4-v0").observation_space
    k = split_layout(space.shape[0])
    assert k == 14  # 6 obstacle slots and 8 people
    torch.manual_seed(0)
    fx = SetExtractor(space, pooling=pooling, hidden=16, features_dim=32)
    rng = np.random.default_rng(0)
    obs = _obs(space, 5, rng, present=6)
    base = fx(torch.as_tensor(obs))
    assert base.shape == (5, 32) and torch.isfinite(base).all()
    # the present slots in another order
    perm = rng.permutation(6)
    shuffled = obs.copy()
    s = shuffled[:, 14 : 14 + SLOT * k].reshape(5, k, SLOT)
    s[:, :6] = s[:, perm]
    torch.testing.assert_close(fx(torch.as_tensor(shuffled)), base, atol=1e-5, rtol=1e-5)
    # garbage in the absent slots (present flag 0) changes nothing
    noisy = obs.copy()
    s = noisy[:, 14 : 14 + SLOT * k].reshape(5, k, SLOT)
    s[:, 6:, : SLOT - 1] = rng.uniform(-5, 5, (5, k - 6, SLOT - 1))
    torch.testing.assert_close(fx(torch.as_tensor(noisy)), base, atol=1e-5, rtol=1e-5)
    # a slot that is present does change the features
    moved = obs.copy()
    moved[:, 14] += 1.0
    assert not torch.allclose(fx(torch.as_tensor(moved)), base)
    # no slot present: finite features, and gradients that are numbers
    empty = torch.as_tensor(_obs(space, 3, rng, present=0), dtype=torch.float32).requires_grad_(True)
    out = fx(empty)
    out.sum().backward()
    assert torch.isfinite(out).all() and torch.isfinite(empty.grad).all()


def test_bad_settings_are_named() -> None:
    space = gym.make("wpg_gym/SafeWalk1-v0").observation_space
    with pytest.raises(ValueError, match="pooling"):
        SetExtractor(space, pooling="max")
    with pytest.raises(ValueError, match="features_dim"):
        SetExtractor(space, features_dim=0)
    with pytest.raises(ValueError, match="17 \\+ 6·K"):
        SetExtractor(gym.spaces.Box(-1, 1, (20,)))


def test_a_set_policy_trains_on_a_crowd_level(tmp_path) -> None:
    """The shipped crowd config's policy, a few updates on SafeWalk3: a model that reloads and acts."""
    from stable_baselines3 import PPO

    from agents.config import load_train_config
    from agents.train import train

    cfg = load_train_config(
        "ppo_safewalk4_sets",
        env_id="wpg_gym/SafeWalk3-v0",
        n_envs=1,
        vec_env="dummy",
        total_timesteps=64,
        max_episode_steps=8,
        eval_freq=0,
        checkpoint_freq=0,
        tensorboard=False,
        progress_bar=False,
        out=str(tmp_path / "run"),
    )
    hp = {**cfg.hyperparameters, "n_steps": 32, "batch_size": 16, "n_epochs": 1}
    cfg = type(cfg)(**{**cfg.to_dict(), "hyperparameters": hp, "normalize": None})
    res = train(cfg)
    # the crowd level's moving contacts told apart: those with a person inside the declared model (never)
    assert res.tally["collisions_moving_in_model"] == 0 <= res.tally["collisions_moving"]
    model = PPO.load(res.model, device="cpu")
    assert type(model.policy.features_extractor).__name__ == "SetExtractor"
    obs = gym.make("wpg_gym/SafeWalk3-v0").reset(seed=0)[0]
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (3,) and np.isfinite(action).all()
