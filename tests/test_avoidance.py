"""Collision avoidance (formulation §5–6): the scenario configs and the task's rows.

Scenarios (configs/*.yaml, DAQP): HuMoTo's obstacle test in HuMoTo's
semantics and in ours, an obstacle dead ahead, a crossing person, a
corridor. Unit tests: the linearised rows are conservative and keep the
previous plan feasible, degenerate and wall normals, settings validation,
lazy screening. Fallback: infeasible cycles, a failed solve mid-walk, and
the standing controller.

Geometry is recomputed here from positions (formulation §5), not read from
the library's clearance arrays, except where those arrays are under test.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from conftest import CONFIGS
from wpg_gym.avoidance import DEGENERATE_NORMAL, CollisionAvoidance
from wpg_gym.config import ConfigError, from_dict, load_config
from wpg_gym.mpc import Plan, WalkingMPC, WalkResult
from wpg_gym.obstacles import Circle, Person, Wall
from wpg_gym.qp import QPResult
from wpg_gym.tasks import CoMVelocity, CoPBounds, CoPPosition, CoPVelocity, FootstepBounds, Rows, TerminalConstraint

TOL = 1e-9

_RUNS: dict[str, tuple] = {}


def scenario(name: str):
    """(config, result) of a scenario config, run once per module."""
    if name not in _RUNS:
        cfg = load_config(CONFIGS / f"{name}.yaml")
        mpc = WalkingMPC(cfg)
        _RUNS[name] = (cfg, mpc.run())
    return _RUNS[name]


def positions(res: WalkResult) -> np.ndarray:
    """CoM (x, y) at every sample of a run: the start of each cycle and the final state."""
    return np.vstack([res.com[:, [0, 3]], res.final_com[[0, 3]][None]])


def first_exceeding(x: np.ndarray, value: float) -> int:
    above = np.flatnonzero(x > value)
    assert above.size, f"x never exceeds {value}"
    return int(above[0])


def _rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def cop_excess(cfg, rec, owner: str) -> float:
    """How far the applied CoP of a record lies outside the support of stance ``owner`` (≤ 0 inside)."""
    r = cfg.robot
    if owner == "LSS":
        c, yaw, half = rec.lfoot[:2], rec.lfoot[2], np.array([r.foot_length / 2, r.foot_width / 2])
    elif owner == "RSS":
        c, yaw, half = rec.rfoot[:2], rec.rfoot[2], np.array([r.foot_length / 2, r.foot_width / 2])
    else:
        c = 0.5 * (rec.lfoot[:2] + rec.rfoot[:2])
        yaw = 0.5 * (rec.lfoot[2] + rec.rfoot[2])
        half = np.array([r.foot_length / 2, (r.foot_width + r.feet_dist_default) / 2])
    local = _rot(yaw).T @ (np.asarray(rec.cop) - c)
    return float(np.max(np.abs(local) - half))


def failed_result() -> QPResult:
    return QPResult(
        x=None, status="numerical_error", ok=False, iterations=0, solve_time=0.0, max_violation=math.inf, backend="test"
    )


def fail_solves(mpc: WalkingMPC, when) -> list[int]:
    """Make the backend fail every solve of the cycles for which ``when(cycle)``; returns the failed cycles."""
    orig = mpc.backend.solve
    failed: list[int] = []

    def solve(qp):
        if when(mpc.cycle):
            failed.append(mpc.cycle)
            return failed_result()
        return orig(qp)

    mpc.backend.solve = solve
    return failed


def row_geometry(ctx, A: np.ndarray, lb: np.ndarray, N: int):
    """Position-space form nᵀp ≥ b of the rows of one obstacle block.

    Rows 0..N−1 act on the CoM position c_{k+1} = S_p X + s_p, row N (if
    present) on the capture point ξ_N. Returns (normals (R, 2), b (R,)):
    the normal is recovered from A = nᵀ S by least squares (and checked to
    reproduce A), b = lb + nᵀ s.
    """
    cond, w = ctx.cond, ctx.omega
    ns, bs = [], []
    for k in range(A.shape[0]):
        if k < N:
            S, s = cond.S_p[2 * k : 2 * k + 2], ctx.s_p[2 * k : 2 * k + 2]
        else:
            S, s = cond.S_p[-2:] + cond.S_v[-2:] / w, ctx.s_p[-2:] + ctx.s_v[-2:] / w
        n = np.linalg.lstsq(S.T, A[k], rcond=None)[0]
        np.testing.assert_allclose(n @ S, A[k], rtol=0, atol=1e-9, err_msg=f"row {k} is not nᵀS")
        ns.append(n)
        bs.append(lb[k] + n @ s)
    return np.array(ns), np.array(bs)


def stacked(rows) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The per-sample rows of every obstacle, stacked (the moving obstacles' path rows left out)."""
    rows = [r for r in rows if isinstance(r, Rows) and r.label == "CollisionAvoidance"]
    return (np.vstack([r.A for r in rows]), np.concatenate([r.lb for r in rows]), np.concatenate([r.ub for r in rows]))


# =========================================================================== 1. HuMoTo's obstacle test

CENTRES = np.array([[0.3, 0.05], [0.6, -0.1]])


def test_humoto_semantics_cycles_and_status():
    cfg, res = scenario("obstacles_humoto")
    assert res.n_cycles == 498
    assert all(r.ok and not r.fallback and r.status == "solved" for r in res.records)


def test_humoto_semantics_waits_before_first_circle_and_passes_right():
    _, res = scenario("obstacles_humoto")
    t, x, y = res.time, res.com[:, 0], res.com[:, 3]
    sel = (t >= 4.0 - 1e-9) & (t <= 17.0 + 1e-9)
    assert sel.sum() == 131
    assert np.all((x[sel] >= 0.17) & (x[sel] <= 0.23)), (x[sel].min(), x[sel].max())
    i = first_exceeding(x, 0.3)
    assert y[i] < 0.05  # on the right of the centre (0.3, 0.05)
    # and by the required distance: beside the centre the CoM is ~0.1 to its right
    assert y[i] < 0.05 - 0.09, y[i]
    assert 17.0 < t[i] < 24.0


def test_humoto_semantics_waits_before_second_circle_and_passes_left():
    _, res = scenario("obstacles_humoto")
    t, x, y = res.time, res.com[:, 0], res.com[:, 3]
    sel = (t >= 24.0 - 1e-9) & (t <= 41.0 + 1e-9)
    assert np.all((x[sel] >= 0.47) & (x[sel] <= 0.53)), (x[sel].min(), x[sel].max())
    i = first_exceeding(x, 0.6)
    assert y[i] > -0.1  # on the left of the centre (0.6, −0.1)
    assert y[i] > -0.1 + 0.09, y[i]
    assert t[i] > 41.0


def test_humoto_semantics_final_position_and_min_distance():
    _, res = scenario("obstacles_humoto")
    assert abs(res.final_com[0] - 1.1) < 0.05
    p = positions(res)
    dist = np.linalg.norm(p[:, None, :] - CENTRES[None], axis=2)
    # HuMoTo reports 0.10003 (it is 0.100029 here)
    assert 0.1000 <= dist.min() <= 0.1001, dist.min()
    # the library's clearance at the samples is that distance minus d = 0.1 (states after each cycle)
    np.testing.assert_array_equal(res.required, [0.1, 0.1])
    d_next = np.linalg.norm(res.com_next[:, None, [0, 3]] - CENTRES[None], axis=2)
    np.testing.assert_allclose(res.clearance, d_next - 0.1, rtol=0, atol=1e-12)


def test_humoto_semantics_cuts_between_samples():
    """No δ in HuMoTo's semantics: rows hold at the samples only, the CoM cuts in between them (§5)."""
    _, res = scenario("obstacles_humoto")
    assert res.clearance.min() > -1e-9
    assert res.min_clearance.min() < 0.0  # measured: −0.14 mm
    assert res.min_clearance.min() > -0.001


def test_our_semantics_pass_sooner_and_keep_clearance():
    _, hum = scenario("obstacles_humoto")
    cfg, ours = scenario("obstacles_ours")
    assert ours.n_cycles == 498
    assert all(r.ok and not r.fallback for r in ours.records)
    t_h = hum.time[first_exceeding(hum.com[:, 0], 0.6)]
    t_o = ours.time[first_exceeding(ours.com[:, 0], 0.6)]
    assert t_o < t_h - 10.0, (t_o, t_h)  # measured 22.4 s vs 43.2 s
    assert t_o > 0
    # between samples (δ = 2 mm covers the cut) and at the samples (≥ δ: the rows are d + δ)
    assert np.all(ours.min_clearance >= 0.0), ours.min_clearance
    np.testing.assert_allclose(ours.min_clearance, ours.clearance_between.min(axis=0), rtol=0, atol=0)
    assert ours.clearance.min() >= cfg.avoidance.delta - TOL
    p = positions(ours)
    dist = np.linalg.norm(p[:, None, :] - CENTRES[None], axis=2)
    assert dist.min() >= 0.1 + cfg.avoidance.delta - TOL
    assert ours.final_com[0] > hum.final_com[0] + 1.0


# =========================================================================== 2. dead ahead


def test_dead_ahead_stops_before_the_obstacle():
    cfg, res = scenario("dead_ahead")
    assert [(r.iteration, r.status) for r in res.records if not r.ok or r.fallback] == []
    x = positions(res)[:, 0]
    assert x.max() < 1.0 - 0.5, x.max()
    assert np.all(res.clearance >= cfg.avoidance.delta - TOL)
    assert np.all(res.clearance_between >= 0.0), res.clearance_between.min()
    # independent distance to (1, 0) at every sample, required 0.15 + 0.3 + 0.05
    p = positions(res)
    assert np.min(np.hypot(p[:, 0] - 1.0, p[:, 1])) >= 0.5
    late = res.time >= 8.0
    assert late.sum() > 100
    assert np.ptp(res.com[late, 0]) < 0.02
    # it went forward first (it is not stuck at the start)
    assert x.max() > 0.3


# =========================================================================== 3. crossing person, corridor


def test_crossing_person_keeps_clearance_between_samples():
    cfg, res = scenario("crossing_person")
    assert res.obstacles[0].moving
    assert all(r.ok and not r.fallback for r in res.records)
    assert np.all(res.clearance_between >= 0.0), res.clearance_between.min()
    # the person's path (x = 2) is reached only after the person has passed: gives way, walks on
    assert res.final_com[0] > 1.0
    # independent check at the samples: the person at (2, −3 + 0.15 t), required 0.8 + 0.35
    p = np.vstack([res.com_next[:, [0, 3]]])
    t = res.time + cfg.mpc.T
    m = np.column_stack([np.full_like(t, 2.0), -3.0 + 0.15 * t])
    assert np.min(np.linalg.norm(p - m, axis=1)) >= 0.8 + 0.35 - TOL


def test_corridor_keeps_off_the_walls():
    cfg, res = scenario("corridor")
    assert all(r.ok and not r.fallback for r in res.records)
    assert np.all(res.clearance_between >= 0.0), res.clearance_between.min()
    y = np.concatenate([positions(res)[:, 1], res.com_next[:, 3]])
    assert y.max() <= 0.25 + 1e-9, y.max()
    assert y.min() >= -0.25 - 1e-9
    # the walk turns left, so the left wall is the one that binds
    assert y.max() > 0.1


# =========================================================================== 4. unit: the rows


def _mpc_at(name: str, cycles: int = 0, **avoidance) -> WalkingMPC:
    cfg = load_config(CONFIGS / f"{name}.yaml")
    mpc = WalkingMPC(cfg)
    for k, v in avoidance.items():
        setattr(mpc.avoidance, k, v)
    for _ in range(cycles):
        assert mpc.step().ok
    return mpc


def _fake_plan(ctx, com_xy: np.ndarray, cycle: int) -> Plan:
    N = ctx.horizon.N
    com = np.zeros((N, 6))
    com[:, 0], com[:, 3] = com_xy[:, 0], com_xy[:, 1]
    return Plan(cycle, np.zeros((N, 2)), com, np.zeros((0, 2)), ctx.horizon, np.zeros(ctx.nvar))


def test_linearised_rows_are_conservative():
    """Random reference points and circles: every point meeting a half-plane row lies outside its circle."""
    rng = np.random.default_rng(1)
    mpc = _mpc_at("dead_ahead", cycles=20)
    av = CollisionAvoidance(robot_radius=0.0, safety_margin=0.0, delta=0.0, stop_margin=0.0, screen_distance=1e9)
    N, w = mpc.N, mpc.omega
    base = mpc.context(mpc.horizon())
    c0 = mpc.com[[0, 3]]
    satisfied = violated = 0
    for _ in range(20):
        circles = [Circle(tuple(c0 + rng.uniform(-0.3, 0.3, 2)), float(rng.uniform(0.0, 0.15))) for _ in range(3)]
        ref = c0 + rng.uniform(-0.4, 0.4, (N, 2))
        ctx = dataclasses.replace(base, plan=_fake_plan(base, ref, base.cycle), obstacles=tuple(circles))
        A, lb, ub = stacked(av.form(ctx))
        assert A.shape == (3 * (N + 1), ctx.nvar) and np.all(ub == np.inf)
        per = N + 1
        for i, ob in enumerate(circles):
            n, b = row_geometry(ctx, A[i * per : (i + 1) * per], lb[i * per : (i + 1) * per], N)
            np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=0, atol=1e-9)
            # rows 0..N−2: the normal at the reference point (formula of §5)
            diff = ref[:-1] - np.asarray(ob.center)
            np.testing.assert_allclose(n[:-2], diff / np.linalg.norm(diff, axis=1, keepdims=True), rtol=0, atol=1e-9)
            np.testing.assert_allclose(b, n @ np.asarray(ob.center) + ob.radius, rtol=0, atol=1e-9)
        # sampled decision vectors: rows satisfied ⇒ circle constraint holds at that point
        X = rng.normal(0.0, 0.15, (400, ctx.nvar))
        P = X @ ctx.cond.S_p.T + ctx.s_p  # (S, 2N) positions c_1..c_N
        XI = X @ (ctx.cond.S_p[-2:] + ctx.cond.S_v[-2:] / w).T + (ctx.s_p[-2:] + ctx.s_v[-2:] / w)
        pts = np.concatenate([P.reshape(len(X), N, 2), XI[:, None, :]], axis=1)  # (S, N+1, 2)
        val = X @ A.T - lb  # (S, rows)
        for i, ob in enumerate(circles):
            v = val[:, i * per : (i + 1) * per]
            dist = np.linalg.norm(pts - np.asarray(ob.center), axis=2) - ob.radius
            ok = v >= 0
            assert np.all(dist[ok] >= -1e-9), dist[ok].min()
            satisfied += int(ok.sum())
            violated += int((~ok).sum())
    assert satisfied > 10000 and violated > 10000  # both sides were sampled


def _reference_values(mpc: WalkingMPC, av: CollisionAvoidance):
    """The next cycle's rows evaluated at the previous plan, shifted one sample (held at its end).

    Returns (values (K, N+1) of nᵀp − b, i.e. ≥ 0 where the row holds, and
    the clearance nᵀ(p − m) − d of the same points).
    """
    N, w = mpc.N, mpc.omega
    ctx = mpc.context(mpc.horizon())
    A, lb, _ = stacked(av.form(ctx))
    prev = mpc.plan
    ref = prev.com[np.minimum(np.arange(N) + 1, N - 1)][:, [0, 3]]
    xi = prev.com[-1][[0, 3]] + prev.com[-1][[1, 4]] / w
    pts = np.vstack([ref, xi[None]])
    per = N + (1 if av.capture_point_row else 0)
    pts = pts[:per]
    times = ctx.time + ctx.T * np.minimum(np.arange(1, per + 1), N)
    vals, clear = [], []
    for i, ob in enumerate(ctx.obstacles):
        n, b = row_geometry(ctx, A[i * per : (i + 1) * per], lb[i * per : (i + 1) * per], N)
        vals.append(np.einsum("kc,kc->k", n, pts) - b)
        m = ob.position(times)
        clear.append(np.einsum("kc,kc->k", n, pts - m) - av.required(ob))
    return np.array(vals), np.array(clear)


@pytest.mark.parametrize("name", ["dead_ahead", "corridor", "obstacles_ours", "crossing_person"])
def test_previous_plan_satisfies_next_rows(name):
    """§5: n_k from the previous plan's ĉ_k, so n_kᵀ(ĉ_k − m_k) = ‖ĉ_k − m_k‖ ≥ d there.

    Checked at every cycle whose previous cycle was accepted, on the next
    cycle's rows with their full bounds: static obstacles, every row (d + δ
    at the samples, + stop_margin at c_N and ξ_N; the terminal normal keeps
    the reference segment [c_N, ξ_N] in one half-plane); moving obstacles,
    the rows 1..N−1 (the held last sample is not the plan's).
    """
    mpc = _mpc_at(name, screen_distance=1e9)
    av, N = mpc.avoidance, mpc.N
    checked = 0
    while mpc.horizon() is not None:
        if mpc.plan is not None and mpc.plan.cycle == mpc.cycle - 1:
            vals, clear = _reference_values(mpc, av)
            for i, ob in enumerate(mpc.obstacles):
                rows = slice(0, N - 1) if ob.moving else slice(None)
                assert np.all(vals[i, rows] >= -TOL), (mpc.cycle, i, vals[i, rows].min())
                assert np.all(clear[i, rows] >= -TOL), (mpc.cycle, i, clear[i, rows].min())
            checked += 1
        rec = mpc.step()
        assert rec.ok, (rec.iteration, rec.status)
    assert checked > 200


def test_segment_normal_needs_the_capture_point_row():
    """Without the capture-point row (obstacles_ours) the terminal row uses the normal at c_N."""
    mpc = _mpc_at("obstacles_ours", cycles=60, screen_distance=1e9)
    av, N = mpc.avoidance, mpc.N
    assert av.terminal_normal == "segment" and not av.capture_point_row
    ctx = mpc.context(mpc.horizon())
    A, lb, _ = stacked(av.form(ctx))
    assert A.shape[0] == 2 * N
    ref = mpc.plan.com[np.minimum(np.arange(N) + 1, N - 1)][:, [0, 3]]
    for i, ob in enumerate(ctx.obstacles):
        n, _ = row_geometry(ctx, A[i * N : (i + 1) * N], lb[i * N : (i + 1) * N], N)
        d = ref[-1] - np.asarray(ob.center)
        np.testing.assert_allclose(n[-1], d / np.linalg.norm(d), rtol=0, atol=1e-9)


def test_degenerate_normal_on_the_centre():
    mpc = _mpc_at("dead_ahead", cycles=20)
    N = mpc.N
    base = mpc.context(mpc.horizon())
    c = mpc.com[[0, 3]].copy()
    av = CollisionAvoidance(screen_distance=1e9)
    # a plan whose sample 5 sits exactly on the centre of a circle
    ref = c + np.outer(np.arange(1, N + 1), [0.01, 0.0])
    centre = ref[5].copy()
    ctx = dataclasses.replace(base, plan=_fake_plan(base, ref, base.cycle), obstacles=(Circle(tuple(centre), 0.1),))
    A, lb, _ = stacked(av.form(ctx))
    assert np.all(np.isfinite(A)) and np.all(np.isfinite(lb))
    n, b = row_geometry(ctx, A, lb, N)
    np.testing.assert_array_equal(DEGENERATE_NORMAL, [-1.0, 0.0])
    np.testing.assert_allclose(n[5], DEGENERATE_NORMAL, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b[5], DEGENERATE_NORMAL @ centre + 0.1 + 0.3 + 0.05 + 0.002, rtol=0, atol=1e-12)
    others = [k for k in range(N - 1) if k != 5]
    d = ref[others] - centre
    np.testing.assert_allclose(n[others], d / np.linalg.norm(d, axis=1, keepdims=True), rtol=0, atol=1e-9)


def test_degenerate_normal_on_the_first_cycle():
    """First cycle (rows from the current CoM) with a circle centred on the CoM: every normal degenerate."""
    cfg = load_config(CONFIGS / "dead_ahead.yaml")
    mpc = WalkingMPC(cfg)
    mpc.set_obstacles([Circle((0.0, 0.0), 0.2)])
    av = mpc.avoidance
    ctx = mpc.context(mpc.horizon())
    assert ctx.plan is None
    A, lb, _ = stacked(av.form(ctx))
    assert A.shape[0] == mpc.N + 1
    assert np.all(np.isfinite(A)) and np.all(np.isfinite(lb))
    n, _ = row_geometry(ctx, A, lb, mpc.N)
    np.testing.assert_allclose(n, np.tile(DEGENERATE_NORMAL, (mpc.N + 1, 1)), rtol=0, atol=1e-12)
    rec = mpc.step()  # infeasible, but nothing is NaN
    assert not rec.ok and rec.fallback
    assert np.all(np.isfinite(rec.cop)) and np.all(np.isfinite(rec.com_next))


def test_a_person_s_stop_rows_keep_no_stop_margin():
    """A person and a moving circle in the same place have the same rows, but on c_N and ξ_N the person's
    carry ``people_stop_margin`` (0) and the circle's the stop margin (0.1 m): room to start again."""
    mpc = _mpc_at("dead_ahead", cycles=20)
    N = mpc.N
    base = mpc.context(mpc.horizon())
    where, v = (float(mpc.com[0]) + 1.5, float(mpc.com[3]) + 0.2), (-0.5, 0.0)
    av = CollisionAvoidance(screen_distance=1e9)
    assert (av.stop_margin, av.people_stop_margin) == (0.1, 0.0)
    ctx = dataclasses.replace(base, obstacles=(Circle(where, 0.3, v), Person(where, 0.3, v)))
    A, lb, _ = stacked(av.form(ctx))
    R = N + 1
    np.testing.assert_allclose(A[:R], A[R : 2 * R], rtol=0, atol=1e-12)
    expected = np.zeros(R)
    expected[N - 1 :] = av.stop_margin
    np.testing.assert_allclose(lb[:R] - lb[R : 2 * R], expected, rtol=0, atol=1e-12)
    assert CollisionAvoidance(people_stop_margin=None).people_stop_margin == 0.1  # None: the stop margin


@pytest.mark.parametrize("cycles", [0, 40])
def test_wall_rows_use_the_wall_normal(cycles):
    mpc = _mpc_at("corridor", cycles=cycles, screen_distance=1e9)
    av, N = mpc.avoidance, mpc.N
    ctx = mpc.context(mpc.horizon())
    walls = ctx.obstacles
    assert [ob.kind for ob in walls] == ["wall", "wall"]
    A, lb, _ = stacked(av.form(ctx))
    per = N + 1
    assert A.shape[0] == 2 * per
    d = 0.3 + 0.05
    for i, ob in enumerate(walls):
        n, b = row_geometry(ctx, A[i * per : (i + 1) * per], lb[i * per : (i + 1) * per], N)
        np.testing.assert_allclose(n, np.tile(ob.normal, (per, 1)), rtol=0, atol=1e-12)
        wp = np.asarray(ob.normal) @ np.asarray(ob.point)
        expected = np.full(per, wp + d + av.delta)
        expected[N - 1] += av.stop_margin  # c_N
        expected[N] = wp + d + av.delta + av.stop_margin  # ξ_N: the same margins as c_N
        np.testing.assert_allclose(b, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(walls[0].normal, [0.0, -1.0])


def test_wall_normal_is_normalised():
    w = Wall((0.0, 1.0), (0.0, -3.0))
    assert w.normal == (0.0, -1.0)
    with pytest.raises(ValueError):
        Wall((0.0, 1.0), (0.0, 0.0))


@pytest.mark.parametrize("field", ["delta", "stop_margin", "robot_radius", "safety_margin", "screen_distance"])
@pytest.mark.parametrize("value", [-0.001, math.nan, math.inf])
def test_settings_validation(field, value):
    with pytest.raises(ValueError, match=f"CollisionAvoidance.{field}"):
        CollisionAvoidance(**{field: value})


def test_settings_validation_terminal_normal_and_config():
    with pytest.raises(ValueError, match="terminal_normal"):
        CollisionAvoidance(terminal_normal="nearest")
    with pytest.raises(ConfigError, match="avoidance.delta"):
        from_dict({"avoidance": {"delta": -0.002}})
    with pytest.raises(ConfigError, match="avoidance.stop_margin"):
        from_dict({"avoidance": {"stop_margin": -1.0}})
    with pytest.raises(ConfigError, match="avoidance.terminal_normal"):
        from_dict({"avoidance": {"terminal_normal": "x"}})
    with pytest.raises(ConfigError, match="avoidance"):
        from_dict({"avoidance": {"dleta": 0.1}})
    with pytest.raises(ConfigError, match="obstacles"):
        from_dict({"obstacles": [{"kind": "circle", "center": [1.0, 0.0], "radius": -0.1}]})
    with pytest.raises(ConfigError, match="CollisionAvoidance"):
        from_dict({"hierarchy": [["FootstepBounds", "CoPBounds"], ["CoMVelocity", "CollisionAvoidance"]]})
    with pytest.raises(ValueError, match="Circle.radius"):
        Circle((0.0, 0.0), -1.0)


# --------------------------------------------------------------------------- lazy screening


def test_far_obstacle_is_lazy_and_changes_nothing():
    cfg = load_config(CONFIGS / "obstacles_ours.yaml")
    far = Circle((10.0, 0.0), 0.0)
    mpc = WalkingMPC(cfg)
    base = mpc.obstacles
    mpc.set_obstacles((far,))
    rows = mpc.avoidance.form(mpc.context(mpc.horizon()))
    assert [(r.lazy, r.A.shape[0]) for r in rows] == [(True, mpc.N)]  # no capture-point row in this config
    mpc.set_obstacles(base + (far,))
    with_far = mpc.run()
    _, without = scenario("obstacles_ours")
    assert with_far.n_cycles == without.n_cycles
    np.testing.assert_allclose(with_far.com, without.com, rtol=0, atol=1e-12)
    np.testing.assert_allclose(with_far.cop, without.cop, rtol=0, atol=1e-12)
    assert with_far.min_clearance[2] > 6.0


def _levels(cfg, screen_distance: float):
    a, r = cfg.avoidance, cfg.robot
    av = CollisionAvoidance(
        shift=a.shift,
        first_cycle_rows=a.first_cycle_rows,
        delta=a.delta,
        stop_margin=a.stop_margin,
        terminal_normal=a.terminal_normal,
        capture_point_row=a.capture_point_row,
        robot_radius=r.robot_radius,
        safety_margin=r.safety_margin,
        screen_distance=screen_distance,
    )
    hard = [FootstepBounds(), CoPBounds()]
    if "TerminalConstraint" in cfg.task_names:
        hard.append(TerminalConstraint())
    soft_specs = {t.task: t.effective_gain for t in cfg.hierarchy[1]}
    soft = [
        CoMVelocity(soft_specs["CoMVelocity"]),
        CoPVelocity(soft_specs["CoPVelocity"]),
        CoPPosition(soft_specs["CoPPosition"]),
    ]
    return [hard + [av], soft]


@pytest.mark.parametrize("name", ["obstacles_ours", "dead_ahead"])
def test_lazy_rows_violated_are_added(name):
    """screen_distance 0: every obstacle is lazy; violated rows are added and solved again."""
    cfg = load_config(CONFIGS / f"{name}.yaml")
    runs = {}
    solves = {}
    for sd in (0.0, 1e9):
        mpc = WalkingMPC(cfg, levels=_levels(cfg, sd))
        rows = mpc.avoidance.form(mpc.context(mpc.horizon()))
        assert all(r.lazy == (sd == 0.0) for r in rows)
        orig, count = mpc.backend.solve, [0]

        def solve(qp, orig=orig, count=count):
            count[0] += 1
            return orig(qp)

        mpc.backend.solve = solve
        runs[sd] = mpc.run()
        solves[sd] = count[0]
    lazy, full = runs[0.0], runs[1e9]
    assert all(r.ok and not r.fallback for r in lazy.records)
    assert lazy.n_cycles == full.n_cycles
    assert solves[1e9] == full.n_cycles
    assert solves[0.0] > lazy.n_cycles + 10  # rows were violated and added
    assert np.all(lazy.clearance_between >= 0.0)
    assert np.all(lazy.clearance >= cfg.avoidance.delta - TOL)
    # the same QP optimum, to the solver's accuracy: positions and CoPs to 1e-9 (the
    # accelerations, ~1 m/s², to 1e-9 relative)
    np.testing.assert_allclose(lazy.com[:, [0, 3]], full.com[:, [0, 3]], rtol=0, atol=1e-9)
    np.testing.assert_allclose(lazy.cop, full.cop, rtol=0, atol=1e-9)
    np.testing.assert_allclose(lazy.com, full.com, rtol=0, atol=1e-9 * max(1.0, np.abs(full.com).max()))


# =========================================================================== 5. fallback


def test_obstacle_spawned_on_the_robot_at_the_start():
    cfg = load_config(CONFIGS / "dead_ahead.yaml")
    mpc = WalkingMPC(cfg)
    mpc.set_obstacles([Circle((0.0, 0.0), 0.2)])
    res = mpc.run(max_cycles=30)  # never raises
    assert res.n_cycles == 30
    for r in res.records:
        assert r.status == "infeasible" and not r.ok
        assert r.fallback and r.standing
        assert math.isfinite(r.phase1_slack) and r.phase1_slack > 0.0
        assert r.plan is None and r.landed is None
        assert r.stance == "DS"
        assert cop_excess(cfg, r, "DS") <= TOL
    # standing at rest at the start: it stays there
    np.testing.assert_allclose(res.final_com, np.zeros(6), rtol=0, atol=1e-12)
    assert [row["solver_status"] for row in res.rows()][:1] == ["infeasible"]
    assert res.summary()["fallback_cycles"] == 30


def _spawn_mid_walk(cycles_before: int = 30, cycles_after: int = 40):
    cfg = load_config(CONFIGS / "dead_ahead.yaml")
    mpc = WalkingMPC(cfg)
    before = [mpc.step() for _ in range(cycles_before)]
    assert all(r.ok for r in before)
    plan = mpc.plan
    mpc.set_obstacles([Circle(tuple(mpc.com[[0, 3]]), 0.2)])
    after = [mpc.step() for _ in range(cycles_after)]
    return cfg, mpc, plan, after


def test_obstacle_spawned_on_the_robot_mid_walk():
    cfg, mpc, plan, after = _spawn_mid_walk()
    N = mpc.N
    for r in after:
        assert r.status == "infeasible" and not r.ok and r.fallback
        k = r.iteration - plan.cycle
        if k < N:  # follows the committed plan
            assert not r.standing
            np.testing.assert_array_equal(r.cop, plan.cop[k])
        else:
            assert r.standing
            assert r.landed is None
    assert sum(r.standing for r in after) == len(after) - (N - 1)
    # the phase-1 slack measures the infeasibility on every cycle, standing or not: at first the CoM is at
    # the obstacle's centre, so the worst row is short of its required distance (0.2 + 0.35 m) by about that
    slack = np.array([r.phase1_slack for r in after])
    assert 0.5 < slack[0] <= 0.55 + 1e-9
    assert np.all(np.isfinite(slack) & (slack > 0.0)), slack
    # it comes to rest where the plan stopped (terminal constraint: ξ_N reached and held;
    # the CoM converges to it with e^{−ωt})
    w = mpc.omega
    xi_N = plan.com[-1][[0, 3]] + plan.com[-1][[1, 4]] / w
    np.testing.assert_allclose(mpc.com[[0, 3]] + mpc.com[[1, 4]] / w, xi_N, rtol=0, atol=1e-9)
    np.testing.assert_allclose(mpc.com[[0, 3]], xi_N, rtol=0, atol=1e-4)
    assert np.all(np.abs(mpc.com[[1, 4]]) < 1e-4)


def test_failed_solve_mid_walk_follows_the_plan():
    cfg = load_config(CONFIGS / "dead_ahead.yaml")
    mpc = WalkingMPC(cfg)
    FAIL = {40, 60, 61, 62}  # a mid-SS cycle, and three in a row
    failed = fail_solves(mpc, lambda c: c in FAIL)
    res = mpc.run()
    assert sorted(set(failed)) == sorted(FAIL)
    _, ref = scenario("dead_ahead")
    assert res.n_cycles == ref.n_cycles  # the walk continues to its end
    A, B = mpc.pred.A, mpc.pred.B
    for i, r in enumerate(res.records):
        if i in FAIL:
            assert not r.ok and r.fallback and not r.standing
            assert r.status == "numerical_error"
            assert r.plan is None
            last = next(q.plan for q in reversed(res.records[:i]) if q.plan is not None)
            k = i - last.cycle
            assert k == (1 if i == 40 else i - 59)
            np.testing.assert_array_equal(r.cop, last.cop[k])
            # the applied CoP drives the state: ĉ ← A ĉ + B z
            np.testing.assert_allclose(r.com_next[0:3], A @ r.com[0:3] + B * r.cop[0], rtol=0, atol=1e-14)
            np.testing.assert_allclose(r.com_next[3:6], A @ r.com[3:6] + B * r.cop[1], rtol=0, atol=1e-14)
        else:
            assert r.ok and not r.fallback and r.status == "solved", (i, r.status)
    assert int(res.fallback.sum()) == len(FAIL)
    assert [row["fallback"] for row in res.rows()].count(1) == len(FAIL)
    assert np.all(res.clearance_between >= 0.0)
    # the undisturbed walk up to the first failure (to rounding: a replaced backend.solve takes the generic
    # solve path, whose cold DAQP calls may differ in the last bits from the thin path's kept factors)
    np.testing.assert_allclose(res.com[:41], ref.com[:41], rtol=0, atol=1e-12)


def test_failed_solve_on_the_landing_cycle_lands_the_planned_step():
    cfg = load_config(CONFIGS / "dead_ahead.yaml")
    # the last SS cycle of some step: the swing foot lands at its end
    _, ref = scenario("dead_ahead")
    landing = [i for i, r in enumerate(ref.records) if r.landed and i > 30][0]
    mpc = WalkingMPC(cfg)
    fail_solves(mpc, lambda c: c == landing)
    res = mpc.run()
    r = res.records[landing]
    assert r.fallback and not r.ok and r.landed in ("left", "right")
    last = res.records[landing - 1].plan
    pose = r.lfoot_next if r.landed == "left" else r.rfoot_next
    np.testing.assert_array_equal(pose[:2], last.steps[0])
    np.testing.assert_array_equal(r.cop, last.cop[1])
    assert all(q.ok for i, q in enumerate(res.records) if i != landing)
    assert res.n_cycles == ref.n_cycles


def test_standing_controller_converges_after_the_plan_runs_out():
    """Every solve fails from cycle C: the plan is followed, then capture-point feedback holds the robot.

    The plan (terminal constraint) ends with ξ_N reached; a push at the
    start of standing must decay: |ξ − ξ_N| converges to 0.
    """
    cfg = load_config(CONFIGS / "dead_ahead.yaml")
    mpc = WalkingMPC(cfg)
    C = 45
    fail_solves(mpc, lambda c: c >= C)
    recs = [mpc.step() for _ in range(C)]
    assert all(r.ok for r in recs)
    plan = mpc.plan
    w, N = mpc.omega, mpc.N
    target = plan.com[-1][[0, 3]] + plan.com[-1][[1, 4]] / w
    while True:
        recs.append(mpc.step())
        if recs[-1].standing:
            break
    first = len(recs) - 1
    assert first == plan.cycle + N  # the plan's 16 CoPs were applied, then standing
    assert all(r.fallback and not r.standing for r in recs[C:first])
    stance = recs[first].stance
    xi = lambda c: c[[0, 3]] + c[[1, 4]] / w  # noqa: E731
    assert np.linalg.norm(xi(mpc.com) - target) < 1e-9  # followed the plan to its end
    # a push
    mpc.com[1] += 0.01
    mpc.com[4] -= 0.005
    errs = [np.linalg.norm(xi(mpc.com) - target)]
    for _ in range(60):
        r = mpc.step()
        assert r.standing and r.fallback and r.landed is None and r.stance == stance
        owner = r.stance
        assert cop_excess(cfg, r, owner) <= TOL
        errs.append(np.linalg.norm(xi(mpc.com) - target))
    errs = np.array(errs)
    assert errs[0] > 1e-3
    # the discrete closed loop (CoP ramped over each interval) is a damped oscillation, spectral
    # radius ≈ 0.71 per cycle: the error is not monotone cycle to cycle, but its envelope decays
    k = np.arange(len(errs))
    assert np.all(errs <= 2.0 * errs[0] * 0.8**k + 1e-12), errs
    window = errs[:50].reshape(5, 10).max(axis=1)
    assert np.all(np.diff(window) < 0), window
    assert errs[-1] < 1e-6 * errs[0]
    assert np.all(np.abs(mpc.com[[1, 4]]) < 1e-6)


def _plan_end_before_a_tds(ref, N: int, after: int = 40) -> int:
    """A cycle P whose plan's horizon (cycles P..P+N−1) ends just before a TDS: the swing foot lands at P+N."""
    return next(p for p in range(after, ref.n_cycles - N) if ref.records[p + N].stance == "TDS")


def test_standing_after_a_plan_that_ends_mid_step():
    """Control for the test below: a plan ending inside a step, then standing, holds ξ_N."""
    cfg = load_config(CONFIGS / "dead_ahead.yaml")
    _, ref = scenario("dead_ahead")
    N = cfg.mpc.N
    P = _plan_end_before_a_tds(ref, N) + 2
    mpc = WalkingMPC(cfg)
    fail_solves(mpc, lambda c: c > P)
    res = mpc.run(max_cycles=P + N + 60)
    plan = res.records[P].plan
    w = mpc.omega
    xi_N = plan.com[-1][[0, 3]] + plan.com[-1][[1, 4]] / w
    np.testing.assert_allclose(res.final_com[[0, 3]] + res.final_com[[1, 4]] / w, xi_N, rtol=0, atol=1e-9)
    assert np.all(res.clearance_between >= 0.0)


def test_standing_after_a_plan_that_ends_at_a_landing():
    """dead_ahead, every solve failing after cycle 43: the plan of cycle 43 covers cycles 43..58.

    At cycle 58 (its last CoP, on the right foot) the left swing foot lands,
    "aligned beside" the right one since the plan has no step there; the
    robot then stands in the TDS (owner LSS): the CoP is clipped into the
    left foot while ξ_N sits at the right one, and the capture point
    diverges. Expected: the robot stands on a support that contains ξ_N
    (e.g. both feet, or no landing the plan did not make) and ξ → ξ_N.
    """
    cfg = load_config(CONFIGS / "dead_ahead.yaml")
    _, ref = scenario("dead_ahead")
    N = cfg.mpc.N
    P = _plan_end_before_a_tds(ref, N)  # 43: plan covers cycles 43..58, the left foot lands at 59
    mpc = WalkingMPC(cfg)
    fail_solves(mpc, lambda c: c > P)
    res = mpc.run(max_cycles=P + N + 60)
    assert all(r.standing for r in res.records[P + N + 1 :])
    plan = res.records[P].plan
    w = mpc.omega
    xi_N = plan.com[-1][[0, 3]] + plan.com[-1][[1, 4]] / w
    xi_end = res.final_com[[0, 3]] + res.final_com[[1, 4]] / w
    assert np.all(np.isfinite(res.final_com))
    assert np.linalg.norm(xi_end - xi_N) < 1e-6, (xi_end, xi_N)


@pytest.mark.skipif(not hasattr(__import__("signal"), "setitimer"), reason="needs signal.setitimer")
def test_run_is_capped_when_standing_for_ever():
    import signal

    class Timeout(Exception):
        pass

    def alarm(signum, frame):
        raise Timeout

    cfg = load_config(CONFIGS / "dead_ahead.yaml")
    mpc = WalkingMPC(cfg)
    mpc.set_obstacles([Circle((0.0, 0.0), 0.2)])
    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, 3.0)
    try:
        res = mpc.run()
    except Timeout:
        pytest.fail("run() still running after 3 s (a normal walk of this config takes ~0.1 s)")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)
    assert res.fallback.all() and all(r.standing for r in res.records)
    # capped at twice the stance sequence's length, + 100 cycles
    assert res.n_cycles == 2 * sum(st.duration for st in mpc.stances) + 100


@pytest.mark.parametrize("name,start", [("obstacles_ours", 30), ("humoto_default", 45)])
def test_uncapturable_standing_is_reported_as_a_fall(name, start):
    """Without the terminal constraint a plan need not end capturable: the walk stops at a reported fall."""
    mpc = WalkingMPC(load_config(CONFIGS / f"{name}.yaml"))
    fail_solves(mpc, lambda c: c >= start)
    res = mpc.run(max_cycles=400)
    assert res.records[-1].fallen and res.records[-1].status == "fallen"
    assert res.summary()["fallen"]
    assert res.n_cycles < 400 and np.all(np.isfinite(res.com_next))
    assert np.abs(res.com_next[:, [0, 3]]).max() < 2.0  # stopped before the CoM ran away


def test_dead_ahead_standing_with_terminal_rows_never_falls():
    mpc = WalkingMPC(load_config(CONFIGS / "dead_ahead.yaml"))
    fail_solves(mpc, lambda c: c >= 44)
    res = mpc.run(max_cycles=300)
    assert not any(r.fallen for r in res.records) and res.n_cycles == 300
