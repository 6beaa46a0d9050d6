"""Properties of walks among random static circles (hypothesis, derandomised).

Layouts: 1–4 circles, centres x ∈ [0.6, 2.5], y ∈ [−1, 1], radii ∈ [0, 0.3];
layouts whose start CoM lies within required distance + 0.15 of a circle
are rejected. v_ref: vx ∈ [0, 0.25], vy ∈ [−0.05, 0.05]; the start CoM has a
small random velocity; hierarchy: [FootstepBounds, CoPBounds,
TerminalConstraint, CollisionAvoidance] then [CoMVelocity, CoPVelocity,
CoPPosition]; 12 steps (114 cycles). Asserted for every run:

- accepted (non-fallback) cycles: clearance at the sample they reach ≥ δ
  (the rows are d + δ; ≥ −1e-9 would be the bare claim), the applied CoP
  inside its support;
- every landed footstep inside its step box;
- with δ on (the default, 2 mm) the whole run stays at the required
  distance between the samples too (clearance_between ≥ −1e-9).

Supports and step boxes are derived here from the feet (formulation §2, §4).
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, assume, event, given, settings, target
from hypothesis import strategies as st

from test_walks import support_of
from wpg_gym.config import from_dict
from wpg_gym.mpc import WalkingMPC, WalkResult
from wpg_gym.qp import QPResult

TOL = 1e-9
ROBOT_RADIUS, MARGIN = 0.3, 0.05  # the defaults (§7)

HIERARCHY = [
    ["FootstepBounds", "CoPBounds", "TerminalConstraint", "CollisionAvoidance"],
    ["CoMVelocity", "CoPVelocity", "CoPPosition"],
]

circle = st.tuples(st.floats(0.6, 2.5), st.floats(-1.0, 1.0), st.floats(0.0, 0.3))
layouts = st.lists(circle, min_size=1, max_size=4)
vref = st.tuples(st.floats(0.0, 0.25), st.floats(-0.05, 0.05))
start_velocity = st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05))

PROPERTY = settings(
    deadline=None,
    max_examples=25,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def _rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def support(cfg, rec, owner: str):
    """(centre, yaw, half-sizes) of the CoP support of stance type ``owner`` (shared with test_walks)."""
    return support_of(cfg, rec, owner)


def run_recorded(mpc: WalkingMPC, max_cycles: int = 200) -> tuple[WalkResult, list[str]]:
    """Run a walk cycle by cycle; also the owner stance of each cycle (a TDS belongs to the next stance).

    At most ``max_cycles``: a robot that stands never reaches the end of its stance sequence.
    """
    records, owners = [], []
    while len(records) < max_cycles:
        h = mpc.horizon()
        if h is None:
            break
        st_ = mpc.stances[mpc.index]
        owner = mpc.stances[mpc.index + 1] if st_.type.value == "TDS" else st_
        rec = mpc.step()
        records.append(rec)
        owners.append(owner.type.value)
    return WalkResult.from_records(
        records, T=mpc.T, omega=mpc.omega, obstacles=mpc.obstacles, required=mpc.required_distances()
    ), owners


def landing_violations(cfg, res: WalkResult) -> list[str]:
    """Landed feet outside the step box relative to the support foot (§4)."""
    r = cfg.robot
    bad = []
    for i, rec in enumerate(res.records):
        moved = [
            f
            for f, a, b in (("left", rec.lfoot, rec.lfoot_next), ("right", rec.rfoot, rec.rfoot_next))
            if not np.array_equal(a, b)
        ]
        if not moved:
            continue
        if len(moved) != 1 or rec.stance not in ("LSS", "RSS") or rec.stance_next != "TDS":
            bad.append(f"cycle {i}: {moved} moved in {rec.stance} -> {rec.stance_next}")
            continue
        foot = moved[0]
        if foot != ("right" if rec.stance == "LSS" else "left"):
            bad.append(f"cycle {i}: the support foot moved")
        pose = rec.lfoot_next if foot == "left" else rec.rfoot_next
        sup = rec.rfoot_next if foot == "left" else rec.lfoot_next
        rel = _rot(sup[2]).T @ (pose[:2] - sup[:2])
        y_lo, y_hi = (r.step_y_min, r.step_y_max) if foot == "left" else (-r.step_y_max, -r.step_y_min)
        if not (r.step_x_min - TOL <= rel[0] <= r.step_x_max + TOL and y_lo - TOL <= rel[1] <= y_hi + TOL):
            bad.append(f"cycle {i}: {foot} step {rel} outside the box")
    return bad


def walk_among(circles, v, v0, fail=None):
    """A 12-step walk among circles from a CoM moving at v0; solves fail on the cycles where ``fail(cycle)``."""
    cfg = from_dict(
        {
            "walk": {"com_velocity": list(v), "num_steps": 12},
            "hierarchy": HIERARCHY,
            "obstacles": [{"kind": "circle", "center": [cx, cy], "radius": rad} for cx, cy, rad in circles],
        }
    )
    mpc = WalkingMPC(cfg)
    com = np.zeros(6)
    com[1], com[4] = v0
    mpc.reset(com=com)
    if fail is not None:
        orig = mpc.backend.solve

        def solve(qp):
            if fail(mpc.cycle):
                return QPResult(
                    x=None,
                    status="numerical_error",
                    ok=False,
                    iterations=0,
                    solve_time=0.0,
                    max_violation=math.inf,
                    backend="test",
                )
            return orig(qp)

        mpc.backend.solve = solve
    res, owners = run_recorded(mpc)
    return cfg, res, owners


def _admissible(circles) -> bool:
    return all(math.hypot(cx, cy) > rad + ROBOT_RADIUS + MARGIN + 0.15 for cx, cy, rad in circles)


@PROPERTY
@given(layouts, vref, start_velocity)
def test_random_static_layouts_are_safe(circles, v, v0):
    assume(_admissible(circles))
    cfg, res, owners = walk_among(circles, v, v0)
    delta = cfg.avoidance.delta
    assert delta == 0.002
    assert res.n_cycles == 3 + 8 * 12 + 1 + (29 - 16 + 1)
    np.testing.assert_allclose(res.required, [rad + ROBOT_RADIUS + MARGIN for _, _, rad in circles])
    accepted = ~res.fallback.astype(bool)
    assert accepted[0], res.records[0].status  # the start is far enough from every circle
    # accepted cycles: at the sample reached, clearance ≥ δ (≥ −1e-9 is the bare claim)
    assert np.all(res.clearance[accepted] >= delta - TOL), res.clearance[accepted].min()
    # ... recomputed from positions
    p = res.com_next[accepted][:, [0, 3]]
    for cx, cy, rad in circles:
        dist = np.hypot(p[:, 0] - cx, p[:, 1] - cy)
        assert np.all(dist >= rad + ROBOT_RADIUS + MARGIN - TOL)
    assert np.all(np.isfinite(res.com)) and np.all(np.isfinite(res.cop))
    for i, rec in enumerate(res.records):
        if not rec.fallback:
            assert rec.ok and rec.status == "solved"
        # accepted cycles apply the plan's CoP, fallback cycles the committed plan's or the standing
        # controller's: inside the support either way
        centre, yaw, half = support(cfg, rec, owners[i])
        local = _rot(yaw).T @ (rec.cop - centre)
        assert np.all(np.abs(local) <= half + TOL), (i, owners[i], local, half)
    assert landing_violations(cfg, res) == []
    # with δ on, between the samples too, for the whole run (fallback cycles included)
    assert np.all(res.clearance_between >= -TOL), res.clearance_between.min()
    target(-float(res.clearance_between.min()), label="closeness")  # steer towards close passes
    # the rows were binding (the stop margin keeps c_N 0.1 m beyond d + δ): shown with --hypothesis-show-statistics
    event("avoidance engaged" if res.clearance_between.min() < 0.15 else "free walk")


failure_window = st.tuples(st.integers(1, 100), st.integers(1, 6))


@PROPERTY
@given(layouts, vref, start_velocity, failure_window)
def test_failed_solves_follow_the_committed_plan_safely(circles, v, v0, window):
    """Solves fail on cycles [c0, c0 + L) (L ≤ 6): the robot follows the committed plan, then walks on.

    Passive safety (§5): the committed plan kept its rows, so the fallback
    cycles keep the clearance too (≥ δ at the samples, ≥ 0 between them).
    """
    assume(_admissible(circles))
    c0, L = window
    cfg, res, owners = walk_among(circles, v, v0, fail=lambda c: c0 <= c < c0 + L)
    fb = res.fallback.astype(bool)
    injected = np.array([c0 <= r.iteration < c0 + L for r in res.records])
    np.testing.assert_array_equal(fb, injected)  # no other cycle failed: the walk resumed
    assert res.n_cycles == 3 + 8 * 12 + 1 + (29 - 16 + 1)
    last = None
    for i, rec in enumerate(res.records):
        if rec.plan is not None:
            last = rec.plan
            continue
        assert rec.status == "numerical_error" and not rec.standing
        np.testing.assert_array_equal(rec.cop, last.cop[rec.iteration - last.cycle])
        centre, yaw, half = support(cfg, rec, owners[i])
        local = _rot(yaw).T @ (rec.cop - centre)
        assert np.all(np.abs(local) <= half + TOL), (i, owners[i], local, half)
    assert np.all(res.clearance >= cfg.avoidance.delta - TOL), res.clearance.min()
    assert np.all(res.clearance_between >= -TOL), res.clearance_between.min()
    assert landing_violations(cfg, res) == []
