"""The filter's lean cycles (``SafetyFilter.lean_cycles``): the same walk as the full path, records made later.

An accepted cycle of the fused call is applied as a :class:`~wpg_gym.mpc.CycleRow` and becomes its
CycleRecord when ``StepOutcome.records`` is read; every other cycle (the numpy engine, a failed or refused
solve, a filter with an ``on_cycle`` hook that reads records) takes the full path. Seeded rollouts with lean
cycles on and off must agree on everything a user sees and on every field of every record (wall-clock times
aside).
"""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401
from wpg_gym.filter import MPCFilter, SafetyFilter
from wpg_gym.mpc import CycleRecord, CycleRow
from wpg_gym.obstacles import Circle
from wpg_gym.qp import QPResult

TOL = 1e-9
#: wall-clock fields: they differ between any two runs
_CLOCK = {"form_time", "solve_time"}


def _values(v) -> np.ndarray | str | None:
    if v is None or isinstance(v, (str, bool)):
        return v
    return np.asarray(v, dtype=float)


def assert_records_equal(a: CycleRecord, b: CycleRecord) -> None:
    for f in dataclasses.fields(CycleRecord):
        if f.name in _CLOCK:
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "plan":
            assert (x is None) == (y is None)
            if x is not None:
                assert x.cycle == y.cycle
                for k in ("cop", "com", "steps", "x"):
                    np.testing.assert_allclose(getattr(x, k), getattr(y, k), rtol=0, atol=TOL)
            continue
        x, y = _values(x), _values(y)
        if isinstance(x, np.ndarray):
            np.testing.assert_allclose(x, y, rtol=0, atol=TOL, err_msg=f.name)
        else:
            assert x == y, (f.name, x, y)


def rollout(env_id: str, lean: bool, monkeypatch, seed: int = 0, steps: int = 60):
    monkeypatch.setattr(SafetyFilter, "lean_cycles", lean)
    env = gym.make(env_id)
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, (steps, 3))
    obs, _ = env.reset(seed=seed)
    seen, outcomes = [obs], []
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        o = env.unwrapped.last_outcome
        rows = list(o._rows)  # before records are read
        seen += [obs, [r, term, trunc], info["filter"]["certified"], [info["filter"]["correction"]]]
        seen += [o.times, o.com.ravel(), o.cop.ravel()]
        outcomes.append((rows, o.records))
        if term or trunc:
            obs, _ = env.reset()
            seen.append(obs)
    env.close()
    return np.concatenate([np.nan_to_num(np.asarray(v, dtype=float).ravel(), nan=7.0) for v in seen]), outcomes


@pytest.mark.parametrize("env_id", [f"wpg_gym/SafeWalk{k}-v0" for k in range(4)])
def test_lean_cycles_walk_the_same_episodes(env_id, monkeypatch):
    lean, lean_out = rollout(env_id, True, monkeypatch)
    full, full_out = rollout(env_id, False, monkeypatch)
    assert lean.shape == full.shape
    np.testing.assert_allclose(lean, full, rtol=0, atol=TOL)
    for (_, recs), (full_rows, full_recs) in zip(lean_out, full_out):
        assert not any(type(r) is CycleRow for r in full_rows)
        assert len(recs) == len(full_recs)
        for a, b in zip(recs, full_recs):
            assert type(a) is CycleRecord
            assert_records_equal(a, b)
    n_rows = sum(type(r) is CycleRow for rows, _ in lean_out for r in rows)
    # a crowd level's hook moves its people after every cycle and takes rows; it refuses more proposals
    share = 0.5 if env_id.endswith("3-v0") else 0.8
    assert n_rows > share * sum(len(rows) for rows, _ in lean_out)


def _walk(f: SafetyFilter, steps: int = 6):
    outs = []
    for k in range(steps):
        o = f.step((0.15, 0.2 if f.support == "right" else -0.2, 0.1 * (-1) ** k))
        outs.append((list(o._rows), o.records))
    return outs


def _same(a, b) -> None:
    for (_, ra), (_, rb) in zip(a, b):
        assert len(ra) == len(rb)
        for x, y in zip(ra, rb):
            assert_records_equal(x, y)


def _filter(lean: bool, **kw) -> MPCFilter:
    f = MPCFilter(**kw)
    f.lean_cycles = lean
    f.reset(obstacles=[Circle((1.0, 0.5), 0.25)])
    return f


def test_numpy_engine_takes_the_full_path():
    from wpg_gym.config import MPCConfig

    f, g = _filter(True, mpc=MPCConfig(N=22, engine="numpy")), _filter(False, mpc=MPCConfig(N=22, engine="numpy"))
    a, b = _walk(f), _walk(g)
    assert all(type(r) is CycleRecord for rows, _ in a for r in rows)
    _same(a, b)


def test_an_on_cycle_hook_gets_every_record():
    f, g = _filter(True), _filter(False)
    seen = []
    f.on_cycle = seen.append
    a, b = _walk(f), _walk(g)
    assert all(type(r) is CycleRecord for rows, _ in a for r in rows)
    assert len(seen) == sum(len(rows) for rows, _ in a) and all(type(r) is CycleRecord for r in seen)
    _same(a, b)


def test_a_hook_that_takes_rows_gets_the_accepted_cycles_as_rows():
    f, g = _filter(True), _filter(False)
    seen, full = [], []
    f.on_cycle, f.on_cycle_takes_rows = seen.append, True
    g.on_cycle = full.append
    a, b = _walk(f), _walk(g)
    assert sum(type(r) is CycleRow for r in seen) > 0.8 * len(seen)
    assert len(seen) == len(full) == sum(len(rows) for rows, _ in a)
    for r, q in zip(seen, full):  # what a row carries is the record's
        assert r.time == q.time and r.ok == q.ok and r.fallen == q.fallen and r.landed == q.landed
        np.testing.assert_allclose(r.com, q.com, rtol=0, atol=TOL)
        np.testing.assert_allclose(r.cop, q.cop, rtol=0, atol=TOL)
    _same(a, b)


def test_a_failed_cycle_inside_a_step_takes_the_full_path():
    """Cycle 3 of step 2 fails (forced): the robot follows its committed plan, on both paths alike."""

    def failing(f: SafetyFilter) -> None:
        eng = f.mpc.engine
        real = eng.cycle
        count = [0]

        def cycle(mpc, h, p0, backend):
            count[0] += 1
            out = real(mpc, h, p0, backend)
            if count[0] == 20:  # inside the second step (the first, from standing, runs 14 cycles)
                res = QPResult(None, "infeasible", False, 0, 0.0, math.inf, "test", "forced by the test")
                res.phase1_slack, res.phase1_status = None, "not measured (the test)"
                return out[0], out[1], res, out[3]
            return out

        eng.cycle = cycle

    f, g = _filter(True), _filter(False)
    failing(f)
    failing(g)
    a, b = _walk(f), _walk(g)
    failed = [(rows, k) for rows, recs in a for k, r in enumerate(recs) if not r.ok]
    assert len(failed) == 1, "the forced failure must show in one record"
    rows, k = failed[0]
    assert k > 0 and type(rows[k]) is CycleRecord  # inside a step, made by the full path as the cycle ran
    assert any(type(r) is CycleRow for rows, _ in a for r in rows)
    _same(a, b)
    assert [o[1][-1].landed for o in a] == [o[1][-1].landed for o in b]


@pytest.mark.parametrize("env_id", [f"wpg_gym/SafeWalk{k}-v0" for k in range(3)])
def test_a_chain_of_tails_is_the_cycles_it_stands_for(env_id, monkeypatch):
    """WalkingMPC.step_tails applies a stance's tail cycles in one go, each row's horizon, result and plan made
    when its record is read: the same episodes, and every record field, as the cycles taken one by one."""
    from wpg_gym.mpc import WalkingMPC

    chained, chained_out = rollout(env_id, True, monkeypatch)
    n_chain = sum(
        r._lazy is not None or r._pending.result.iterations == 0
        for rows, _ in chained_out
        for r in rows
        if type(r) is CycleRow
    )
    monkeypatch.setattr(WalkingMPC, "step_tails", lambda self, limit: [])
    single, single_out = rollout(env_id, True, monkeypatch)
    np.testing.assert_allclose(chained, single, rtol=0, atol=0)  # bit for bit
    for (_, recs), (_, recs1) in zip(chained_out, single_out):
        assert len(recs) == len(recs1)
        for a, b in zip(recs, recs1):
            assert_records_equal(a, b)
            assert a.iterations == b.iterations and a.status == b.status
    assert n_chain > 0.5 * sum(len(rows) for rows, _ in chained_out), n_chain


def test_a_chain_leaves_the_memos_as_the_cycles_one_by_one(monkeypatch):
    """After an earlier episode in the same env (the horizon memos full of its steps), a chain of tails still
    walks what the cycles one by one walk, bit for bit: it makes each horizon through the MPC's memos."""
    from agents.baselines import hostile_policy
    from wpg_gym.mpc import WalkingMPC

    def run():
        env = gym.make("wpg_gym/SafeWalk1-v0")
        coms = []
        for seed in (0, 1):
            obs, _ = env.reset(seed=seed)
            policy = hostile_policy()
            for _ in range(40):
                obs, _, term, trunc, _ = env.step(policy(obs))
                coms.append(env.unwrapped.filter.mpc.com.copy())
                if term or trunc:
                    break
        env.close()
        return np.array(coms)

    chained = run()
    monkeypatch.setattr(WalkingMPC, "step_tails", lambda self, limit: [])
    single = run()
    assert chained.shape == single.shape
    assert np.array_equal(chained, single)
