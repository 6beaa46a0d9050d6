"""The compiled engine against the numpy reference path, on identical inputs.

Single cycles: the same QP (Hessian, gradient, bounds, every hard row and
lazy row) and the same plan from the same solution, to 1e-12 relative, on
HuMoTo's walks, the obstacle scenarios (circles, moving people, walls) and
the safety filter's cycles (starts from standing with the hull of both
feet, pinned landings, rest, path rows). Long rollouts are not compared bit
for bit (discrete thresholds amplify rounding): their rates are, within
sampling noise. The environment's compiled audit and observation agree
with theirs too.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401
from tests.conftest import CONFIGS, random_rollouts
from wpg_gym.avoidance import path_anchor
from wpg_gym.compiled.engine import CompiledEngine, supports
from wpg_gym.config import MPCConfig, load_config
from wpg_gym.mpc import WalkingMPC
from wpg_gym.tasks import CoMVelocity, CoPBounds, CoPPosition, CoPVelocity, FootstepBounds, Rows, Task

RTOL = 1e-12


def assert_close(a: np.ndarray, b: np.ndarray, what: str) -> None:
    assert a.shape == b.shape, (what, a.shape, b.shape)
    fin = np.isfinite(a)
    assert np.array_equal(fin, np.isfinite(b)), what
    assert np.array_equal(a[~fin], b[~fin]), what
    if fin.any():
        scale = max(1.0, float(np.abs(a[fin]).max()))
        assert float(np.abs(a[fin] - b[fin]).max()) <= RTOL * scale, (what, float(np.abs(a[fin] - b[fin]).max()))


class CycleChecker:
    """Wraps an MPC's prepare: before each cycle, forms it both ways and compares (then runs as usual)."""

    def __init__(self, mpc: WalkingMPC) -> None:
        self.mpc = mpc
        self.engine = mpc.engine or CompiledEngine(mpc)
        self.cycles = 0
        self.with_rows = 0
        self.lengths: set[int] = set()  # the horizons' lengths met (a filter's shrink towards its landing)
        self.prepare = mpc.prepare
        mpc.prepare = self

    def __call__(self, force_fallback: bool = False):
        m = self.mpc
        h = m.horizon()
        if h is not None and not force_fallback:
            p0 = m.support_position(m.index + h.owner0)
            ctx = m.context(h, p0)
            ref = m.former.form(ctx)
            got, data = self.engine.form(m, h, p0)
            # the engine's path anchor and side point: path_anchor's, as the same floats
            anchor, side = path_anchor(h, m.feet, m.targets)
            pts = [(True, float(p[0]), float(p[1])) if p is not None else (False, 0.0, 0.0) for p in (anchor, side)]
            assert self.engine.options(m, h)[-6:] == (*pts[0], *pts[1])
            for name in ("H", "g", "lb_x", "ub_x", "A", "lb", "ub"):
                assert_close(getattr(ref, name), getattr(got, name), name)
            assert len(ref.lazy) == len(got.lazy)
            for r1, r2 in zip(ref.lazy, got.lazy):
                assert_close(r1.A, r2.A, "lazy A")
                assert_close(r1.lb, r2.lb, "lazy lb")
            x = np.random.default_rng(self.cycles).normal(size=h.nvar) * 0.05
            p1 = m.plan_of(_Pending(h, ctx), x)
            p2 = self.engine.plan(h, data, m.cycle, x)
            for name in ("com", "cop", "steps"):
                assert_close(getattr(p1, name), getattr(p2, name), f"plan.{name}")
            self.cycles += 1
            self.with_rows += len(ref.A) > 0
            self.lengths.add(h.N)
        return self.prepare(force_fallback)


@dataclasses.dataclass
class _Pending:
    horizon: object
    plan_data: object


@pytest.mark.parametrize(
    "name",
    [
        "humoto_default",
        "humoto_terminal",
        "obstacles_ours",
        "obstacles_humoto",
        "crossing_person",
        "corridor",
        "dead_ahead",
        "walk_turning",
    ],
)
def test_walk_cycles_match(name):
    cfg = load_config(CONFIGS / f"{name}.yaml")
    mpc = WalkingMPC(cfg)
    assert mpc.engine is not None  # auto: every shipped config runs compiled
    chk = CycleChecker(mpc)
    mpc.run(max_cycles=150)
    assert chk.cycles >= 70


@pytest.mark.parametrize("env_id", ["wpg_gym/SafeWalk1-v0", "wpg_gym/SafeWalk2-v0"])
def test_filter_cycles_match(env_id):
    """Starts from standing (hull rows), pinned landings, rest and path rows, screening: random proposals."""
    env = gym.make(env_id).unwrapped
    chk = CycleChecker(env.filter.mpc)
    random_rollouts(env, range(3), 25)
    assert chk.cycles > 300 and chk.with_rows > 300
    assert chk.lengths == set(range(11, 23))  # walking plans end 9 samples after their landing: 18 down to 11


def test_hessians_shared_by_left_and_right_steps_are_the_fresh_ones():
    """The engine reuses a Hessian across steps of the same timing and relative yaws, left or right: on a
    turning walk each reused one equals the Hessian the kernel computes afresh for that cycle, and reuse
    happens on most cycles of the walk's steady part."""
    from wpg_gym.compiled import kernels

    cfg = load_config(CONFIGS / "walk_turning.yaml")
    mpc = WalkingMPC(cfg)
    eng = mpc.engine
    reused = cycles = 0
    sides = set()
    while (h := mpc.horizon()) is not None and cycles < 150:
        p0 = mpc.support_position(mpc.index + h.owner0)
        entry = eng._hessians.lookup(h.rotation_signature())
        known = None if entry is None else entry[0]
        problem, _ = eng.form(mpc, h, p0)
        if known is not None:
            reused += 1
            sides.add(mpc.stance.type.value)
            fresh = np.empty_like(problem.H)
            kernels.hessian(
                eng.G, eng.C, eng.D, h.yaw, h.step_start, h.step_frame_yaw, eng.w_z, h.landing, eng.w_p, fresh
            )
            assert problem.H is known
            assert_close(fresh, problem.H, "reused H")
        mpc.step()
        cycles += 1
    assert cycles >= 70
    assert reused >= 0.4 * cycles, (reused, cycles)
    assert {"LSS", "RSS"} <= sides  # reused on both feet


def test_same_solution_and_status():
    """Both engines solve the same QP: the same solution (DAQP on the same data) and status."""
    cfg = load_config(CONFIGS / "obstacles_ours.yaml")
    runs = {}
    for engine in ("numpy", "compiled"):
        mpc = WalkingMPC(cfg.with_changes(mpc=dataclasses.replace(cfg.mpc, engine=engine)))
        runs[engine] = mpc.run(max_cycles=120)
    a, b = runs["numpy"], runs["compiled"]
    assert [r.status for r in a.records] == [r.status for r in b.records]
    np.testing.assert_allclose(a.com, b.com, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.cop, b.cop, rtol=0, atol=1e-9)


def test_env_audit_and_observation_match():
    env = gym.make("wpg_gym/SafeWalk2-v0", safety_filter="none").unwrapped
    assert env._compiled
    contacts = 0
    layouts = [dict(seed=seed) for seed in range(5)]
    # and one that surely collides: a person head-on, the unfiltered robot striding at it
    layouts.append(dict(seed=0, options={"obstacles": [(1.5, 0.0, 0.3, -0.5, 0.0)], "goal": (3.0, 0.0)}))
    for i, layout in enumerate(layouts):
        env.reset(**layout)
        env.action_space.seed(i)
        for _ in range(30):
            action = env.action_space.sample() if "options" not in layout else np.array([1.0, -1.0, 0.0])
            obs, _, term, trunc, _ = env.step(action)
            fast = env._audit(env.last_outcome)
            env._compiled = False
            ref_obs, ref = env._obs(), env._audit(env.last_outcome)
            env._compiled = True
            np.testing.assert_array_equal(obs, ref_obs)
            assert (fast.contact, fast.moving_contact) == (ref.contact, ref.moving_contact)
            np.testing.assert_allclose(fast.per_obstacle, ref.per_obstacle, rtol=0, atol=1e-12)
            assert abs(fast.contact_speed - ref.contact_speed) < 1e-12
            contacts += fast.contact
            if term or trunc:
                break
    assert contacts >= 1  # the unfiltered robot collides: the contact branch is compared too


class Custom(Task):
    name, hard, structural = "CustomForCompiledTest", True, False

    def form(self, ctx):
        return [Rows(ctx.cond.S_px[:1], np.full(1, -np.inf), np.full(1, 10.0))]


def test_unknown_task_falls_back_to_numpy_or_is_refused():
    from wpg_gym.config import humoto_hrp2

    objectives = [CoMVelocity(0.7), CoPVelocity(0.2), CoPPosition(12.0)]
    levels = [[FootstepBounds(), CoPBounds(), Custom()], objectives]
    mpc = WalkingMPC(humoto_hrp2(), levels=levels)
    assert mpc.engine is None and "CustomForCompiledTest" in supports(mpc)
    assert mpc.run().ok.all()
    cfg = humoto_hrp2().with_changes(mpc=MPCConfig(engine="compiled"))
    with pytest.raises(ValueError, match="'compiled' cannot run this hierarchy: hard task CustomForCompiledTest"):
        WalkingMPC(cfg, levels=levels)
    two_levels = [[FootstepBounds(), CoPBounds()], [CoMVelocity(0.7)], [CoMVelocity(0.1)]]
    with pytest.raises(ValueError, match="one soft level"):
        WalkingMPC(cfg, levels=two_levels)


def test_rates_agree_over_seeded_episodes():
    """20 seeded SafeWalk2 episodes of random proposals: the same success, collision and fallback counts
    within sampling noise (rollouts are not compared bit for bit)."""
    rates = {}
    for engine in ("numpy", "compiled"):
        env = gym.make("wpg_gym/SafeWalk2-v0", mpc={"engine": engine}, max_episode_steps=25)
        tot = np.zeros(4)
        for seed in range(20):
            env.reset(seed=seed)
            env.action_space.seed(seed)
            while True:
                _, _, term, trunc, info = env.step(env.action_space.sample())
                tot += [info["is_success"], info["collision"], info["filter"]["fallback"], 1]
                if term or trunc:
                    break
        rates[engine] = tot
    a, b = rates["numpy"], rates["compiled"]
    assert abs(a[3] - b[3]) <= 0.05 * a[3]  # steps
    assert abs(a[0] - b[0]) <= 2 and a[1] == b[1] == 0 and abs(a[2] - b[2]) <= max(3, 0.3 * a[2])


def test_the_engine_is_chosen_above_the_loop():
    """WalkingMPC's default factory is the one wpg_gym.compiled registers; a caller's factory replaces it."""
    from wpg_gym import engines
    from wpg_gym.compiled import choose_engine
    from wpg_gym.config import humoto_hrp2

    assert engines.default_factory() is choose_engine
    cfg = humoto_hrp2()
    assert type(WalkingMPC(cfg).engine) is CompiledEngine
    made = []
    mpc = WalkingMPC(cfg, engine_factory=lambda m: made.append(m))  # returns None: the numpy path
    assert mpc.engine is None and made == [mpc]
    rec, ref = mpc.step(), WalkingMPC(cfg).step()  # the numpy path's first cycle, and the compiled one's
    assert rec.ok and ref.ok and np.allclose(rec.cop, ref.cop, atol=1e-9)
    compiled = dataclasses.replace(cfg, mpc=dataclasses.replace(cfg.mpc, engine="compiled"))
    with pytest.raises(ValueError, match="'compiled' needs the compiled engine"):
        WalkingMPC(compiled, engine_factory=engines.numpy_only)


def test_the_engine_vouches_only_for_its_fused_solution():
    """The MPC skips its finiteness check (x.sum()) only for the solution the fused call accepted this cycle."""
    cfg = load_config(CONFIGS / "humoto_default.yaml")
    mpc = WalkingMPC(cfg)
    eng = mpc.engine
    if eng._fused is None:
        pytest.skip("the fused cycle needs DAQP's C layout")
    pending = mpc.prepare()
    x = pending.result.x
    assert pending.problem is None and pending.result.ok
    assert eng.finite_solution(x)
    assert not eng.finite_solution(x.copy())
    mpc.commit(pending)
    mpc.prepare()
    assert not eng.finite_solution(x)  # the next cycle's call: only its own solution is vouched for
