"""Pinned episodes: a refactoring must not change what the environments do.

A few seeded episodes of each env and filter, with seeded random actions,
are reduced to a hash of everything a user sees (observations, rewards,
terminations, the filter's report). The hashes in ``data/episode_hashes.json``
were recorded before the architecture pass; they must stay identical.
Values are hashed at 10 significant digits, so the check is on behaviour,
not on the last bits of a reordered sum.

To re-record after a deliberate change of behaviour:
``python tests/test_episode_hashes.py --record`` (and say why in the commit).
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401

DATA = Path(__file__).parent / "data" / "episode_hashes.json"
CASES = [
    (env_id, filt)
    for env_id in ("wpg_gym/SafeWalk0-v0", "wpg_gym/SafeWalk1-v0", "wpg_gym/SafeWalk2-v0")
    for filt in ("mpc", "none")
]
SEEDS = (0, 1)
STEPS = 20


def _digest(values) -> str:
    h = hashlib.sha256()
    for v in values:
        a = np.asarray(v, dtype=float).ravel()
        h.update(" ".join(f"{x:.9e}" for x in a).encode())
    return h.hexdigest()


def episode_hash(env_id: str, filt: str, seed: int) -> str:
    env = gym.make(env_id, safety_filter=filt, mpc={"engine": "numpy"})  # the reference path
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    vals = [obs]
    for _ in range(STEPS):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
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
    return _digest(vals)


def _key(env_id: str, filt: str, seed: int) -> str:
    return f"{env_id}|{filt}|{seed}"


@pytest.mark.parametrize("env_id,filt", CASES)
def test_pinned_episodes_unchanged(env_id, filt):
    pinned = json.loads(DATA.read_text())
    for seed in SEEDS:
        assert episode_hash(env_id, filt, seed) == pinned[_key(env_id, filt, seed)], (env_id, filt, seed)


if __name__ == "__main__" and "--record" in sys.argv:
    DATA.parent.mkdir(exist_ok=True)
    out = {_key(e, f, s): episode_hash(e, f, s) for e, f in CASES for s in SEEDS}
    DATA.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {len(out)} hashes to {DATA}")
