"""A cycle that takes the last cycle's tail (``CompiledEngine.reuse_tails``) walks the episodes a solve walks.

Within a walking step the filter's plans keep their last sample, so a cycle's QP is the last one's over the
remaining intervals; when no avoidance row was active, the last solution's tail is its optimum and the
compiled engine takes it instead of solving (``CompiledEngine._tail_of``; ``tests/test_daqp_c.py`` solves
each such QP with DAQP too and finds the same point to 1e-10). Seeded rollouts with and without it, and on
the numpy engine (which solves every cycle), must agree on everything a user sees.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401
from wpg_gym.compiled.engine import TAIL_STATUS, CompiledEngine

TOL = 1e-9


def rollout(
    env_id: str, reuse: bool, monkeypatch, engine: str = "compiled", seed: int = 0, steps: int = 60, filt: str = "mpc"
):
    monkeypatch.setattr(CompiledEngine, "reuse_tails", reuse)
    env = gym.make(env_id, mpc={"engine": engine}, safety_filter=filt)
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, (steps, 3))
    obs, _ = env.reset(seed=seed)
    seen, tails, cycles = [obs], 0, 0
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out = env.unwrapped.last_outcome
        seen += [obs, [r, term, trunc], info["filter"]["certified"], out.com.ravel(), out.cop.ravel()]
        for rec in out.records:
            cycles += 1
            tails += rec.status == "solved" and rec.iterations == 0
        if term or trunc:
            obs, _ = env.reset()
            seen.append(obs)
    env.close()
    flat = [np.nan_to_num(np.asarray(v, float).ravel(), nan=7.0) for v in seen]
    is_obs = [isinstance(v, np.ndarray) and v.dtype == np.float32 for v in seen]
    obs32 = np.concatenate([f for f, o in zip(flat, is_obs) if o])
    rest = np.concatenate([f for f, o in zip(flat, is_obs) if not o])
    return (obs32, rest), tails, cycles


def assert_same(a, b):
    """The float64 quantities (rewards, footsteps, CoM and CoP paths) to TOL; the float32 observations to TOL
    or two of their ulps (a float64 difference of 1e-15 can round a float32 to its neighbour)."""
    assert a[0].shape == b[0].shape and a[1].shape == b[1].shape
    np.testing.assert_allclose(a[1], b[1], rtol=0, atol=TOL)
    np.testing.assert_allclose(a[0], b[0], rtol=2.0 * np.finfo(np.float32).eps, atol=TOL)


@pytest.mark.parametrize("env_id", [f"wpg_gym/SafeWalk{k}-v0" for k in range(5)])
def test_tails_walk_the_episodes_a_solve_walks(env_id, monkeypatch):
    taken, n_tails, n_cycles = rollout(env_id, True, monkeypatch)
    solved, none, _ = rollout(env_id, False, monkeypatch)
    reference, _, _ = rollout(env_id, True, monkeypatch, engine="numpy")
    assert none == 0
    assert_same(taken, solved)
    assert_same(taken, reference)
    if env_id.endswith(("3-v0", "4-v0")):  # a crowd's people move between cycles: every cycle's obstacles are new
        assert n_tails == 0
    else:
        assert n_tails > 0.5 * n_cycles, (n_tails, n_cycles)


def test_a_tail_is_reported_as_such(monkeypatch):
    monkeypatch.setattr(CompiledEngine, "reuse_tails", True)
    env = gym.make("wpg_gym/SafeWalk0-v0")
    env.reset(seed=0)
    statuses = set()
    eng = env.unwrapped.filter.mpc.engine
    real = eng.cycle

    def cycle(*a):
        out = real(*a)
        statuses.add(out[2].raw_status)
        return out

    eng.cycle = cycle
    for _ in range(4):
        env.step(np.array([1.0, -1.0, 0.3], dtype=np.float32))
    assert TAIL_STATUS in statuses and "optimal" in statuses


@pytest.mark.parametrize(
    "kwargs", [{"avoidance": {"shift": False}}, {"filter_config": {"rest": False}}], ids=["no shift", "no rest"]
)
def test_no_tail_where_the_argument_does_not_cover_the_rows(kwargs, monkeypatch):
    """Rows linearised around the unshifted last plan, or plans that do not end at rest (their stop and
    capture points apart): every cycle solves."""
    monkeypatch.setattr(CompiledEngine, "reuse_tails", True)
    env = gym.make("wpg_gym/SafeWalk1-v0", **kwargs)
    env.reset(seed=0)
    tails = 0
    for a in np.random.default_rng(0).uniform(-1.0, 1.0, (30, 3)):
        *_, term, trunc, _ = env.step(a)
        tails += sum(r.status == "solved" and r.iterations == 0 for r in env.unwrapped.last_outcome.records)
        if term or trunc:
            env.reset()
    assert tails == 0


def test_targets_changed_in_place_make_the_next_cycle_solve(monkeypatch):
    """The targets are compared by value: a proposal changed in place between two cycles of a step (the filter
    always makes new ones; a user's code might not) is not taken for the last cycle's."""
    from wpg_gym.filter import MPCFilter

    monkeypatch.setattr(CompiledEngine, "reuse_tails", True)
    f = MPCFilter()
    f.reset()
    seen = []

    def hook(rec):
        seen.append(rec.iterations)
        if len(seen) == 20:  # inside the second step: the next cycle would take a tail
            f.mpc.targets.proposal[0] += 1e-3

    f.on_cycle = hook
    f.step((0.1, -0.2, 0.0))
    f.step((0.1, 0.2, 0.0))
    assert seen[18] == 0 and seen[20] > 0, seen  # a tail before the change; after it, a solve


@pytest.mark.parametrize("filt", ["none", "footstep"])
def test_the_other_filters_take_tails_too(filt, monkeypatch):
    """Without an avoidance task (the pass-through filter) or with the footstep check, plans still end at rest
    and keep their last sample within a step: tails, and the same episodes as solving every cycle."""
    taken, n_tails, n_cycles = rollout("wpg_gym/SafeWalk1-v0", True, monkeypatch, filt=filt)
    solved, _, _ = rollout("wpg_gym/SafeWalk1-v0", False, monkeypatch, filt=filt)
    assert_same(taken, solved)
    assert n_tails > 0.5 * n_cycles, (n_tails, n_cycles)
