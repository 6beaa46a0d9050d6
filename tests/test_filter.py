"""The safety filter (formulation §6): MPCFilter and PassThroughFilter.

What is checked, on the filter itself (no Gymnasium env):

- free walking reaches the proposal's speed;
- ``certify`` never moves the robot, and reports NaN + fallback when no
  step can be certified;
- the certified footstep is the footstep that lands;
- every plan ends standing (last CoP at the landed foot's centre, ξ_N = z_N);
- a fallback (a genuinely infeasible step start, and a failing solver) is
  reported, the robot follows the committed plan exactly and ends standing;
- a standing start happens at reset and after a fallback, and a standing
  robot may swing either foot;
- the unfiltered mode lands the clipped proposal exactly;
- a non-finite proposal is rejected.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wpg_gym.config import ConfigError, FilterConfig
from wpg_gym.filter import MPCFilter, PassThroughFilter, RobotState
from wpg_gym.geometry import rot
from wpg_gym.obstacles import Circle
from wpg_gym.qp import QPResult

OTHER = {"left": "right", "right": "left"}
TOL = 1e-9


# --------------------------------------------------------------------------- helpers
def swing_of(f) -> str:
    """The foot that alternation swings next."""
    return OTHER[f.support]


def proposal_for(f, dx: float, dy: float = 0.19, dth: float = 0.0) -> tuple[float, float, float]:
    """(dx, ±dy, ±dth): dy (and dth) on the side of the foot alternation swings next."""
    side = 1.0 if swing_of(f) == "left" else -1.0
    return (dx, side * dy, side * dth)


def in_frame(pose: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """A foot pose (x, y, yaw) expressed in the frame of another foot pose."""
    xy = rot(float(ref[2])).T @ (np.asarray(pose[:2]) - np.asarray(ref[:2]))
    return np.array([xy[0], xy[1], pose[2] - ref[2]])


def landing(outcome) -> tuple[str, np.ndarray]:
    """(foot, pose) of the single landing of a policy step (it is the step's last cycle)."""
    landed = [r for r in outcome.records if r.landed is not None]
    assert len(landed) == 1, [r.landed for r in outcome.records]
    rec = landed[0]
    assert rec is outcome.records[-1], "the step must end at its landing"
    pose = rec.lfoot_next if rec.landed == "left" else rec.rfoot_next
    return rec.landed, np.array(pose, dtype=float)


def capture_point(com6: np.ndarray, w: float) -> np.ndarray:
    return np.array([com6[0] + com6[1] / w, com6[3] + com6[4] / w])


def assert_same_state(a: RobotState, b: RobotState) -> None:
    assert np.array_equal(a.com, b.com)
    assert np.array_equal(a.feet.left, b.feet.left)
    assert np.array_equal(a.feet.right, b.feet.right)
    assert a.support == b.support
    assert a.standing == b.standing
    assert a.plan is b.plan
    assert a.cycle == b.cycle
    assert a.time == b.time
    sa, sb = a.standing_state, b.standing_state
    assert (sa.standing, sa.fallen) == (sb.standing, sb.fallen)
    if sa.target is None:
        assert sb.target is None
    else:
        assert np.array_equal(sa.target, sb.target)


def walk_forward(f, n: int, dx: float = 0.15):
    return [f.step(proposal_for(f, dx)) for _ in range(n)]


def obstacle_beside_swing_side(f, offset: float, radius: float = 0.3) -> Circle:
    """A circle level with the support foot, on the side where the swing foot must land.

    With offset = required distance + c, the support foot's centre has
    clearance c; any landing of the swing foot (at least step_y_min further
    towards the circle) has less than the stop margin, so no step can be
    certified while the robot can still stand on its support foot.
    """
    s = f.feet.of(f.support)
    side = 1.0 if swing_of(f) == "left" else -1.0
    normal = rot(float(s[2])) @ np.array([0.0, side])
    c = s[:2] + offset * normal
    return Circle((float(c[0]), float(c[1])), radius)


class FailingSolves:
    """Wraps a backend's solve: the calls numbered in ``fail`` (1-based, while armed) fail as infeasible."""

    def __init__(self, backend, fail=(1,), every: bool = False) -> None:
        self.real = backend.solve
        self.fail = set(fail)
        self.every = every
        self.calls = 0
        self.armed = False

    def __call__(self, qp):
        if not self.armed:
            return self.real(qp)
        self.calls += 1
        if self.every or self.calls in self.fail:
            return QPResult(None, "infeasible", False, 0, 0.0, math.inf, "test", "forced by the test")
        return self.real(qp)


# --------------------------------------------------------------------------- free walking
def test_free_walk_reaches_the_proposal_speed():
    f = MPCFilter()
    outs = walk_forward(f, 31, dx=0.15)
    for o in outs:
        assert not o.report.fallback and o.report.infeasible_cycles == 0
        assert o.report.swing_foot is not None
    # CoM displacement from the start of step 10 to the end of step 30
    x0, t0 = outs[10].records[0].com[0], outs[10].records[0].time
    x1, t1 = f.com[0], f.time
    speed = (x1 - x0) / (t1 - t0)
    target = 0.15 / 0.8  # one 0.15 m step every 8 cycles of 0.1 s
    assert speed >= 0.95 * target, (speed, target)
    assert abs(f.com[3]) < 0.05  # straight ahead


# --------------------------------------------------------------------------- certify
@pytest.mark.parametrize("when", ["reset", "walking"])
def test_certify_does_not_move_the_robot(when):
    obstacles = [Circle((1.0, 0.4), 0.2)]
    f, twin = MPCFilter(), MPCFilter()
    for x in (f, twin):
        x.reset(obstacles=obstacles)
        if when == "walking":
            walk_forward(x, 3)
    before = f.state()
    for prop in [(0.2, 0.3, 0.4), (-0.2, -0.19, -0.4), (0.0, 0.25, 0.0)]:
        cert, report = f.certify(None, prop)
        assert report.proposal.tolist() == list(prop)
        assert np.array_equal(cert, report.certified)
        assert_same_state(before, f.state())
    # certifying at an explicit state gives the same answer and leaves the own state alone
    other = MPCFilter()
    other.reset(obstacles=obstacles)
    cert_other, _ = other.certify(f.state(), (0.1, 0.2, 0.1))
    cert_own, _ = f.certify(None, (0.1, 0.2, 0.1))
    assert np.array_equal(cert_other, cert_own)
    # the certifications left no trace: the next step equals the twin's, bit for bit
    prop = proposal_for(f, 0.12, 0.21, 0.1)
    a, b = f.step(prop), twin.step(prop)
    assert np.array_equal(a.com, b.com) and np.array_equal(a.cop, b.cop)
    assert np.array_equal(a.report.certified, b.report.certified)
    sa, sb = f.state(), twin.state()  # (their plans are distinct objects with equal contents)
    assert np.array_equal(sa.com, sb.com) and sa.support == sb.support and sa.cycle == sb.cycle
    assert np.array_equal(sa.plan.cop, sb.plan.cop) and np.array_equal(sa.plan.com, sb.plan.com)


def test_certify_infeasible_returns_nan_and_fallback():
    f = MPCFilter()
    walk_forward(f, 6)
    f.set_obstacles([obstacle_beside_swing_side(f, 0.65 + 0.2)])
    before = f.state()
    cert, report = f.certify(None, proposal_for(f, 0.15))
    assert cert.shape == (3,) and np.isnan(cert).all()
    assert report.fallback and report.intervened
    assert report.swing_foot is None
    assert report.status == "infeasible"
    assert report.correction == 0.0
    assert_same_state(before, f.state())


# --------------------------------------------------------------------------- certified == landed, plans end standing
def _varied_walk(f, n: int, seed: int = 3):
    """Steps with seeded proposals (some outside the kinematic box), through obstacles."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        sup = f.support
        feet0 = f.feet.copy()
        prop = proposal_for(f, rng.uniform(-0.05, 0.3), rng.uniform(0.15, 0.35), rng.uniform(-0.5, 0.5))
        o = f.step(prop)
        out.append((sup, feet0, prop, o))
    return out


@pytest.fixture(scope="module")
def varied_walk():
    f = MPCFilter()
    f.reset(obstacles=[Circle((1.0, 0.05), 0.25), Circle((1.8, -0.9), 0.3), Circle((2.2, 0.9), 0.2)])
    return f, _varied_walk(f, 30)


def test_certified_footstep_is_the_one_that_lands(varied_walk):
    f, walk = varied_walk
    corrected = 0
    for sup, feet0, prop, o in walk:
        r = o.report
        if r.fallback:
            continue
        foot, pose = landing(o)
        assert foot == r.swing_foot
        rel = in_frame(pose, feet0.of(OTHER[foot]))
        cert = r.certified.copy()
        if foot != OTHER[sup]:  # a mirrored start: the report speaks in the proposal's frame
            cert[1:] = -cert[1:]
        np.testing.assert_allclose(rel[:2], cert[:2], atol=TOL, rtol=0)
        assert abs(rel[2] - cert[2]) <= TOL
        assert r.correction == pytest.approx(float(np.hypot(*(r.certified[:2] - np.asarray(prop[:2])))), abs=1e-12)
        corrected += r.correction > 1e-2
    assert corrected >= 3, "the walk must include real corrections (out-of-box proposals, obstacles)"


def test_every_plan_ends_standing_on_the_landed_foot(varied_walk):
    f, walk = varied_walk
    w = f.mpc.omega
    checked = 0
    for _, _, _, o in walk:
        if o.report.fallback:
            continue
        _, pose = landing(o)
        for rec in o.records:
            plan = rec.plan
            assert plan is not None and rec.ok
            xi_n = capture_point(plan.com[-1], w)
            np.testing.assert_allclose(xi_n, plan.cop[-1], atol=TOL, rtol=0)
            np.testing.assert_allclose(plan.cop[-1], pose[:2], atol=TOL, rtol=0)
            checked += 1
    assert checked >= 200


def test_varied_walk_is_collision_free(varied_walk):
    from wpg_gym.audit import trajectory_clearance

    f, walk = varied_walk
    req = [ob.required(f.robot.robot_radius, f.robot.safety_margin) for ob in f.obstacles]
    for _, _, _, o in walk:
        _, between = trajectory_clearance(f.obstacles, req, o.times, o.com, o.cop, f.mpc.T, f.mpc.omega)
        assert between.min() >= -1e-9


# --------------------------------------------------------------------------- fallback
def test_fallback_on_an_infeasible_step_start():
    """Walking; an obstacle appears where the swing foot must land: no step, the committed plan is followed."""
    f = MPCFilter()
    walk_forward(f, 6)
    committed = f.mpc.plan
    support = f.support
    foot = f.feet.of(support).copy()
    f.set_obstacles([obstacle_beside_swing_side(f, 0.65 + 0.2)])
    o = f.step(proposal_for(f, 0.15))  # must not raise
    r = o.report
    assert r.fallback and r.intervened
    assert not r.started_from_standing
    assert r.status == "infeasible"
    assert math.isfinite(r.phase1_slack) and r.phase1_slack > 0.0
    assert np.isnan(r.certified).all() and r.swing_foot is None
    assert r.standing and f.standing
    assert r.cycles == 8 and len(o.records) == 8
    assert all(rec.landed is None for rec in o.records)
    # the committed plan's CoPs, exactly
    np.testing.assert_array_equal(o.cop, committed.cop[1:9])
    assert f.support == support
    np.testing.assert_array_equal(f.feet.of(support), foot)
    # ... which ends standing on the support foot
    w = f.mpc.omega
    np.testing.assert_allclose(committed.cop[-1], foot[:2], atol=TOL, rtol=0)
    np.testing.assert_allclose(capture_point(committed.com[-1], w), foot[:2], atol=TOL, rtol=0)

    # after the fallback the robot starts from standing; alternation would swing the foot next to
    # the obstacle, so the other foot steps
    o2 = f.step(proposal_for(f, 0.15))
    assert o2.report.started_from_standing
    assert not o2.report.fallback
    assert o2.report.swing_foot == support  # not the alternation's OTHER[support]
    assert o2.report.cycles == 14
    assert landing(o2)[0] == support


def test_fallback_robot_ends_standing_at_rest():
    """An obstacle closer still: no start is feasible either; the robot stands on its foot, at rest."""
    f = MPCFilter()
    walk_forward(f, 6)
    committed = f.mpc.plan
    foot = f.feet.of(f.support).copy()
    f.set_obstacles([obstacle_beside_swing_side(f, 0.65 + 0.1)])
    outs = [f.step(proposal_for(f, 0.15)) for _ in range(4)]
    assert [o.report.started_from_standing for o in outs] == [False, True, True, True]
    assert all(o.report.fallback and o.report.standing for o in outs)
    cops = np.concatenate([o.cop for o in outs])
    L = len(committed.cop)  # made at the step's last cycle: its landing, then walking_stop_cycles to rest
    assert L == 2 + f.config.walking_stop_cycles
    np.testing.assert_array_equal(cops[: L - 1], committed.cop[1:])  # the plan, to its end
    w = f.mpc.omega
    assert np.abs(capture_point(f.com, w) - foot[:2]).max() < 1e-6
    assert np.abs(f.com[[1, 4]]).max() < 1e-3
    # standing never collides with the obstacle that appeared beside it
    from wpg_gym.audit import trajectory_clearance

    req = [ob.required(f.robot.robot_radius, f.robot.safety_margin) for ob in f.obstacles]
    for o in outs:
        _, between = trajectory_clearance(f.obstacles, req, o.times, o.com, o.cop, f.mpc.T, f.mpc.omega)
        assert between.min() >= 0.0


@pytest.mark.parametrize("measure_fails", [False, True], ids=["phase1-ok", "phase1-fails"])
def test_fallback_when_the_solver_fails(monkeypatch, measure_fails):
    """The certifying QP fails at a step start (forced); the phase-1 measure may fail too."""
    f = MPCFilter()
    walk_forward(f, 5)
    committed = f.mpc.plan
    support = f.support
    fake = FailingSolves(f.mpc.backend, every=measure_fails)
    monkeypatch.setattr(f.mpc.backend, "solve", fake)
    fake.armed = True
    o = f.step(proposal_for(f, 0.15))
    fake.armed = False
    r = o.report
    assert r.fallback and r.status == "infeasible" and r.standing
    assert np.isnan(r.certified).all() and r.swing_foot is None
    if measure_fails:
        # the phase-1 QP failed as well: no figure (never NaN), and the status says why
        assert r.phase1_slack is None and r.phase1_status == "failed: infeasible (forced by the test)"
        assert r.as_dict()["phase1_slack"] is None
    else:
        # the forced failure hid a feasible QP: the measured slack is (about) zero
        assert fake.calls >= 2  # the certifying QP, then the phase-1 QP
        assert math.isfinite(r.phase1_slack) and 0.0 <= r.phase1_slack < 1e-6
        assert r.phase1_status == "measured"
    np.testing.assert_array_equal(o.cop, committed.cop[1:9])
    assert f.support == support
    # the next step starts from standing, with the alternation's foot (nothing is in the way)
    o2 = f.step(proposal_for(f, 0.15))
    assert o2.report.started_from_standing and not o2.report.fallback
    assert o2.report.swing_foot == OTHER[support]
    # and walking resumes
    o3 = f.step(proposal_for(f, 0.15))
    assert not o3.report.started_from_standing and not o3.report.fallback


# --------------------------------------------------------------------------- standing starts, free swing foot
def test_standing_start_at_reset():
    f = MPCFilter()
    f.reset()
    assert f.standing
    o1 = f.step(proposal_for(f, 0.1))
    assert o1.report.started_from_standing and not o1.report.fallback
    assert o1.report.cycles == 14  # 6 DS + TDS + 7 SS
    assert o1.report.swing_foot == "left"  # reset's support is the right foot
    o2 = f.step(proposal_for(f, 0.1))
    assert not o2.report.started_from_standing and o2.report.cycles == 8
    f.reset()
    assert f.step(proposal_for(f, 0.1)).report.started_from_standing


@pytest.mark.parametrize("support", ["right", "left"])
def test_standing_start_swings_the_other_foot_when_alternation_is_blocked(support):
    """An obstacle hugs the side of the alternation's swing foot: the other foot steps."""
    blocked = OTHER[support]
    side = 1.0 if blocked == "left" else -1.0
    f = MPCFilter()
    # clearance 0.1 at the start: ending over the blocked side's foot leaves less than the stop margin
    f.reset(obstacles=[Circle((0.0, side * 0.85), 0.4)], support=support)
    feet0 = f.feet.copy()
    prop = proposal_for(f, 0.05, 0.19)
    o = f.step(prop)
    r = o.report
    assert r.started_from_standing and not r.fallback
    assert r.swing_foot == support
    foot, pose = landing(o)
    assert foot == support and f.support == support
    # the report is in the proposal's frame: mirror it to get the landed pose beside the other foot
    rel = in_frame(pose, feet0.of(blocked))
    np.testing.assert_allclose(rel, [r.certified[0], -r.certified[1], -r.certified[2]], atol=TOL, rtol=0)
    # a swapped foot is an intervention; the correction is the proposed-to-actual landing distance
    assert r.swapped_foot and r.intervened
    ps = feet0.of(support)
    c, s_ = math.cos(ps[2]), math.sin(ps[2])
    proposed = ps[:2] + np.array([c * prop[0] - s_ * prop[1], s_ * prop[0] + c * prop[1]])
    assert r.correction == pytest.approx(float(np.hypot(*(pose[:2] - proposed))), abs=1e-9)
    assert r.correction > 0.1


def test_standing_start_first_option_failing_uses_the_other_foot(monkeypatch):
    f = MPCFilter()
    f.reset()
    fake = FailingSolves(f.mpc.backend, fail=(1,))
    monkeypatch.setattr(f.mpc.backend, "solve", fake)
    fake.armed = True
    o = f.step(proposal_for(f, 0.1))
    fake.armed = False
    assert o.report.started_from_standing and not o.report.fallback
    assert o.report.swing_foot == "right"  # alternation (support right) would have swung the left foot
    assert landing(o)[0] == "right"


def test_infeasible_start_at_reset_stands_still():
    """No start can be certified before any plan exists: the robot stands still between its feet.

    (Regression: standing feedback once clipped the CoP to the single support foot while the robot
    stood on both feet, and the CoM diverged, 0.38 m at 1.5 m/s in 0.8 s, into the obstacle.)
    """
    from wpg_gym.audit import trajectory_clearance

    f = MPCFilter()
    # both sides closed in: clearance 0.05 at the start, no start plan is feasible
    f.reset(obstacles=[Circle((0.0, 0.8), 0.4), Circle((0.0, -0.8), 0.4)])
    o = f.step((0.0, 0.19, 0.0))
    assert o.report.fallback and o.report.standing and o.report.started_from_standing
    assert np.abs(f.com[[1, 4]]).max() < 1e-3, f.com
    assert np.abs(f.com[[0, 3]]).max() < 1e-2, f.com
    req = [ob.required(f.robot.robot_radius, f.robot.safety_margin) for ob in f.obstacles]
    _, between = trajectory_clearance(f.obstacles, req, o.times, o.com, o.cop, f.mpc.T, f.mpc.omega)
    assert between.min() >= 0.0


# --------------------------------------------------------------------------- unfiltered mode
def test_pass_through_lands_the_clipped_proposal_exactly():
    f = PassThroughFilter()
    f.reset(obstacles=[Circle((0.6, 0.0), 0.1)])  # not avoided: nothing may move the footstep
    r_cfg = f.robot
    rng = np.random.default_rng(7)
    for _ in range(12):
        sup = f.support
        feet0 = f.feet.copy()
        prop = proposal_for(f, rng.uniform(-0.3, 0.35), rng.uniform(0.1, 0.4), rng.uniform(-0.6, 0.6))
        clipped = f.clip(prop, OTHER[sup])
        side = 1.0 if OTHER[sup] == "left" else -1.0
        assert r_cfg.step_x_min <= clipped[0] <= r_cfg.step_x_max
        assert r_cfg.step_y_min <= side * clipped[1] <= r_cfg.step_y_max
        assert abs(clipped[2]) <= r_cfg.step_yaw_max
        o = f.step(prop)
        r = o.report
        assert not r.fell and not r.fallback
        assert r.swing_foot == OTHER[sup]  # no free choice of foot without certification
        foot, pose = landing(o)
        assert foot == OTHER[sup]
        rel = in_frame(pose, feet0.of(sup))
        np.testing.assert_allclose(rel, clipped, atol=TOL, rtol=0)
        np.testing.assert_allclose(r.certified, clipped, atol=TOL, rtol=0)
    # an out-of-box proposal is exactly the box's corner
    f.reset()
    o = f.step((1.0, 1.0, 1.0))
    rel = in_frame(landing(o)[1], np.array([0.0, -r_cfg.feet_dist_default / 2, 0.0]))
    np.testing.assert_allclose(rel, [r_cfg.step_x_max, r_cfg.step_y_max, r_cfg.step_yaw_max], atol=TOL, rtol=0)


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("cls", [MPCFilter, PassThroughFilter])
@pytest.mark.parametrize("bad", [(math.nan, 0.19, 0.0), (0.1, math.inf, 0.0), (0.1, 0.19, -math.inf), (0.1, 0.2)])
def test_non_finite_proposal_raises(cls, bad):
    f = cls()
    before = f.state()
    with pytest.raises(ValueError, match="proposal"):
        f.step(bad)
    with pytest.raises(ValueError, match="proposal"):
        f.certify(None, bad)
    assert_same_state(before, f.state())
    # the filter still works afterwards
    assert not f.step(proposal_for(f, 0.1)).report.fallback


# --------------------------------------------------------------------------- review findings
def test_state_round_trip_restores_schedule_and_targets():
    f = MPCFilter()
    f.reset()
    for _ in range(3):
        f.step(proposal_for(f, 0.1))
    s0 = f.state()
    f.certify(None, proposal_for(f, 0.15))
    s1 = f.state()
    assert (s1.index, s1.elapsed, s1.schedule) == (s0.index, s0.elapsed, s0.schedule)
    for name in ("proposal", "fixed_landing"):
        np.testing.assert_array_equal(getattr(s1.targets, name), getattr(s0.targets, name))


def test_failure_inside_a_step_is_reported_as_an_intervention(monkeypatch):
    f = MPCFilter()
    f.reset()
    f.step(proposal_for(f, 0.1))
    orig = f.mpc.backend.solve
    calls = {"n": 0}

    def failing(qp):
        calls["n"] += 1
        if calls["n"] == 3:  # the third QP of the step: inside it, after certification
            from wpg_gym.qp import QPResult

            return QPResult(None, "numerical_error", False, 0, 0.0, math.inf, "test")
        return orig(qp)

    monkeypatch.setattr(f.mpc.backend, "solve", failing)
    r = f.step(proposal_for(f, 0.1)).report
    assert r.fallback and r.intervened and r.infeasible_cycles == 1
    assert r.status == "numerical_error"
    assert r.swing_foot is not None  # the committed plan still lands its footstep


def test_standing_gain_reaches_the_controller():
    from wpg_gym.config import FilterConfig

    f = MPCFilter(config=FilterConfig(standing_gain=2.5))
    assert f.mpc.fallback.gain == 2.5
    f.reset()
    xi = f.com[[0, 3]] + f.com[[1, 4]] / f.mpc.omega
    target = xi + np.array([0.01, 0.0])
    z = f.mpc.standing_cop(target)
    np.testing.assert_allclose(z, f.mpc.clip_to_support(xi + 2.5 * (xi - target)), atol=1e-15)


def _nan_paths(d, path=""):
    """Where a NaN sits in a nested dict / list of an env's info."""
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _nan_paths(v, f"{path}.{k}")
    elif isinstance(d, (list, tuple, np.ndarray)):
        for v in d:
            yield from _nan_paths(v, f"{path}[]")
    elif isinstance(d, (float, np.floating)) and math.isnan(d):
        yield path


def test_fast_robot_reports_figures_or_explained_statuses():
    """A faster robot (step_x_max 0.6) on SafeWalk1, seed 4, goal-seeking: from step 7 on most steps are
    infeasible; every report's phase-1 slack is then a measured, finite figure, and no figure of the info is
    NaN (the certified step alone is NaN, documented, when nothing lands)."""
    import gymnasium as gym

    import wpg_gym  # noqa: F401

    env = gym.make("wpg_gym/SafeWalk1-v0", robot={"step_x_max": 0.6})
    obs, _ = env.reset(seed=4)
    infeasible = 0
    for _ in range(12):
        gx, gy = float(obs[0]), float(obs[1])
        ang = math.atan2(gy, gx)
        obs, _, term, trunc, info = env.step(np.array([max(0.0, math.cos(ang)), -1.0, np.clip(ang / 0.4, -1, 1)]))
        f = info["filter"]
        assert [p for p in _nan_paths(info) if p != ".filter.certified[]"] == []
        if f["status"] == "infeasible":
            infeasible += 1
            assert f["phase1_status"] == "measured" and math.isfinite(f["phase1_slack"]) and f["phase1_slack"] > 0
        else:
            assert f["phase1_slack"] is not None and math.isfinite(f["phase1_slack"])
        assert not (term or trunc)
    assert infeasible >= 4


def _plan_lengths(out) -> list[int]:
    return [len(r.plan.com) for r in out.records if r.plan is not None]


def test_walking_plans_end_at_rest_walking_stop_cycles_after_their_landing():
    """From standing the preview is the horizon (6 DS, TDS, 7 SS, the landing TDS and 7 samples to rest: 22);
    walking, each plan ends 9 samples after its landing (18 at a step's first cycle, one fewer at each
    later one), and every plan ends at rest over its landed foot."""
    f = MPCFilter()
    k = f.config.walking_stop_cycles
    assert k == 9 and f.mpc.N == 22
    outs = walk_forward(f, 4)
    assert outs[0].report.started_from_standing and not outs[1].report.started_from_standing
    assert _plan_lengths(outs[0]) == [min(22, 15 - j + k) for j in range(14)]
    for o in outs[1:]:
        assert _plan_lengths(o) == [9 - j + k for j in range(8)]
    w = f.mpc.omega
    for o in outs:
        for r in o.records:
            c = r.plan.com[-1]
            assert np.abs(c[[1, 4, 2, 5]]).max() < 1e-8  # at rest: no velocity, no acceleration
            assert np.abs(capture_point(c, w) - r.plan.cop[-1]).max() < 1e-8


def test_walking_stop_cycles_none_keeps_every_plan_the_whole_horizon():
    f = MPCFilter(config=FilterConfig(walking_stop_cycles=None))
    outs = walk_forward(f, 3)
    assert {n for o in outs for n in _plan_lengths(o)} == {22}
    g = MPCFilter()
    g_outs = walk_forward(g, 3)
    # the same robot walks the same steps, ending each plan sooner
    for a, b in zip(outs, g_outs):
        np.testing.assert_allclose(a.report.certified, b.report.certified, atol=0.02)


@pytest.mark.parametrize("bad", [0, 51, 2.5, "9"])
def test_walking_stop_cycles_out_of_range_is_refused(bad):
    with pytest.raises(ConfigError, match="filter.walking_stop_cycles"):
        FilterConfig(walking_stop_cycles=bad)
