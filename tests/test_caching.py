"""One switch turns every cache off: cached and uncached runs are the same (to rounding where a Hessian
is reused by relative yaws, bit for bit in the pinned env episode)."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np

import wpg_gym  # noqa: F401
from tests.conftest import CONFIGS
from wpg_gym import caching
from wpg_gym.config import load_config
from wpg_gym.mpc import WalkingMPC


def _episode(seed: int) -> list[np.ndarray]:
    env = gym.make("wpg_gym/SafeWalk1-v0", mpc={"engine": "numpy"})
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(12):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out += [obs, np.array([r, info["min_clearance"]])]
        if term or trunc:
            break
    return out


def test_walks_identical_with_and_without_caches():
    cfg = load_config(CONFIGS / "walk_turning.yaml")
    cfg = cfg.with_changes(mpc=dataclasses.replace(cfg.mpc, engine="numpy"))  # the numpy path's memos
    WalkingMPC(cfg).run()
    before = caching.stats()
    cached = WalkingMPC(cfg).run()  # a second MPC reuses the process-wide memos
    after = caching.stats()
    for name in ("mpc.condensed", "forming.hessians", "gait.skeletons"):
        assert after[name][1] > before[name][1], name
    with caching.disabled():
        assert not caching.enabled()
        plain = WalkingMPC(cfg).run()
        assert all(entries == 0 for entries, _, _ in caching.stats().values())
    assert caching.enabled()
    # a Hessian reused by relative yaws was built at another absolute yaw: equal up to rounding only
    np.testing.assert_allclose(cached.com, plain.com, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cached.cop, plain.cop, rtol=0, atol=1e-12)
    assert [r.status for r in cached.records] == [r.status for r in plain.records]


def test_env_episodes_identical_with_and_without_caches():
    a = _episode(3)
    with caching.disabled():
        b = _episode(3)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_memo_is_bounded():
    m = caching.Memo("test.bounded", size=4)
    for k in range(10):
        assert m.get(k, lambda k=k: k * k) == k * k
        assert len(m) <= 4
    assert m.misses == 10 and m.get(9, lambda: -1) == 81 and m.hits == 1


def test_the_filter_keeps_few_horizons_and_walks_keep_theirs():
    """The filter's stances never repeat: its MPC keeps at most 16 horizons however long it runs (a memo
    of hundreds that never come again crowds the caches). A walk keeps the default memo and reuses it."""
    from wpg_gym.config import humoto_hrp2

    env = gym.make("wpg_gym/SafeWalk1-v0").unwrapped
    env.reset(seed=0)
    env.action_space.seed(0)
    mpc = env.filter.mpc
    seen = 0
    for _ in range(150):
        *_, term, trunc, _ = env.step(env.action_space.sample())
        seen = max(seen, len(mpc._horizons))
        if term or trunc:
            env.reset()
    assert mpc.horizons_kept == 16 and 0 < seen <= 16
    assert mpc.engine._hessians.size <= 16
    walk = WalkingMPC(humoto_hrp2())
    walk.run()
    misses = walk._horizons.misses
    walk.reset()
    walk.run()
    assert walk.horizons_kept == caching.DEFAULT_SIZE and walk._horizons.misses == misses  # all hits
