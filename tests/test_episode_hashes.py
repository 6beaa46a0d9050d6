"""Pinned episodes: a refactoring must not change what the environments do.

A few seeded episodes of each env and filter, with seeded random actions,
are reduced to the values a user sees (observations, rewards, terminations,
the filter's report), recorded in ``data/episode_values.npz``; they must stay
the same to 1e-6 relative (1e-8 absolute).

Why values with a tolerance and not a hash of their digits: the last bits of
a sum depend on the CPU's BLAS kernels and on the library versions a fresh
install picks up, and a hash flips on any of them (the first pinned hashes,
recorded before the architecture pass, stopped matching on an AMD machine
with NumPy 2.4 although nothing in the project had changed). A change of
behaviour moves these values by far more than 1e-6. The actions come from
NumPy's seeded generator, not from ``action_space.sample()``, whose stream
is Gymnasium's to change.

To re-record after a deliberate change of behaviour:
``python tests/test_episode_hashes.py --record`` (and say why in the commit).
"""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401

DATA = Path(__file__).parent / "data" / "episode_values.npz"
CASES = [
    (env_id, filt)
    for env_id in ("wpg_gym/SafeWalk0-v0", "wpg_gym/SafeWalk1-v0", "wpg_gym/SafeWalk2-v0")
    for filt in ("mpc", "none")
]
SEEDS = (0, 1)
STEPS = 20


def episode_values(env_id: str, filt: str, seed: int) -> np.ndarray:
    """Everything a user sees of one seeded episode, as one float array."""
    env = gym.make(env_id, safety_filter=filt, mpc={"engine": "numpy"})  # the reference path
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, (STEPS, 3))
    obs, _ = env.reset(seed=seed)
    vals = [obs]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        f = info["filter"]
        vals += [
            obs,
            [r, term, trunc, info["min_clearance"] if np.isfinite(info["min_clearance"]) else 1e9],
            f["certified"],
            [f["correction"], f["fallback"], f["standing"], f["cycles"]],
        ]
        if term or trunc:
            obs, _ = env.reset()
            vals.append(obs)
    env.close()
    return np.concatenate([np.asarray(v, dtype=float).ravel() for v in vals])


def _key(env_id: str, filt: str, seed: int) -> str:
    return f"{env_id.split('/')[1]}|{filt}|{seed}"


@pytest.mark.parametrize("env_id,filt", CASES)
def test_pinned_episodes_unchanged(env_id, filt):
    pinned = np.load(DATA)
    for seed in SEEDS:
        got, want = episode_values(env_id, filt, seed), pinned[_key(env_id, filt, seed)]
        assert got.shape == want.shape, (env_id, filt, seed, "the episode took another course")
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-8, err_msg=f"{env_id} {filt} seed {seed}")


def test_the_pinned_values_tell_episodes_apart():
    """The check can fail: other seeds, or the other filter, give other values."""
    pinned = np.load(DATA)
    a, b = pinned[_key(*CASES[2], 0)], pinned[_key(*CASES[2], 1)]
    assert a.shape != b.shape or not np.allclose(a, b, rtol=1e-6, atol=1e-8)
    c, d = pinned[_key(*CASES[2], 0)], pinned[_key(*CASES[3], 0)]
    assert c.shape != d.shape or not np.allclose(c, d, rtol=1e-6, atol=1e-8)


if __name__ == "__main__" and "--record" in sys.argv:
    DATA.parent.mkdir(exist_ok=True)
    out = {_key(e, f, s): episode_values(e, f, s) for e, f in CASES for s in SEEDS}
    np.savez_compressed(DATA, **out)
    print(f"wrote {len(out)} episodes to {DATA}")
