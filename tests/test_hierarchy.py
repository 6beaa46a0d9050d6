"""Tests of the lexicographic hierarchy (wpg_gym.hierarchy) on both backends."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wpg_gym.hierarchy import (
    Constraints,
    HierarchyResult,
    Objective,
    condition_hessian,
    objective_terms,
    solve_hierarchy,
    solve_qp_level,
)
from wpg_gym.qp import QP, DaqpBackend, OsqpBackend, QPResult, make_backend

INF = np.inf
BACKENDS = ["daqp", "osqp"]


@pytest.fixture(params=BACKENDS)
def be(request):
    return make_backend(request.param)


# --------------------------------------------------------------------------- single level
def test_single_level_is_one_qp(be):
    rng = np.random.default_rng(0)
    n = 6
    objs = [
        Objective(rng.standard_normal((4, n)), rng.standard_normal(4), 2.0),
        Objective(rng.standard_normal((5, n)), rng.standard_normal(5), rng.random(5) + 0.5),
    ]
    hard = [Constraints(rng.standard_normal((3, n)), np.full(3, -INF), np.full(3, 0.1))]
    lb_x, ub_x = -0.4 * np.ones(n), 0.4 * np.ones(n)
    res = solve_hierarchy(n, hard, lb_x, ub_x, [objs], be)
    assert res.ok and res.status == "solved" and res.phase1_slack == 0.0 and res.phase1_per_row is None
    assert len(res.level_results) == 1 and res.iterations >= 1 and res.solve_time > 0
    # the same QP built by hand: H = sum W^2 A'A, g = -sum A' W^2 b
    H = sum(
        (np.diag(np.broadcast_to(o.gain, (o.A.shape[0],))) @ o.A).T
        @ (np.diag(np.broadcast_to(o.gain, (o.A.shape[0],))) @ o.A)
        for o in objs
    )
    g = -sum(o.A.T @ (np.broadcast_to(o.gain, (o.A.shape[0],)) ** 2 * o.b) for o in objs)
    H2, g2, _, _ = objective_terms(objs, n)
    np.testing.assert_allclose(H2, H, atol=1e-12)
    np.testing.assert_allclose(g2, g, atol=1e-12)
    direct = solve_qp_level(H, g, hard[0].A, hard[0].lb, hard[0].ub, lb_x, ub_x, DaqpBackend())
    assert direct.ok
    np.testing.assert_allclose(res.x, direct.x, atol=1e-7)
    assert np.all(hard[0].A @ res.x <= 0.1 + 1e-9)
    assert np.all(np.abs(res.x) <= 0.4 + 1e-9)


def test_solve_qp_level_accepts_backend_name():
    r = solve_qp_level(
        np.eye(2),
        np.array([-1.0, 1.0]),
        np.zeros((0, 2)),
        np.zeros(0),
        np.zeros(0),
        -0.5 * np.ones(2),
        0.5 * np.ones(2),
        "daqp",
    )
    assert r.ok
    np.testing.assert_allclose(r.x, [0.5, -0.5], atol=1e-12)


# --------------------------------------------------------------------------- cascades (analytic)
def test_level_two_only_acts_in_null_space_of_level_one(be):
    # level 1: x0 + x1 = 2 (rank 1), level 2: x close to (3, 0)
    # null space of level 1 is (1, -1): x = (1, 1) + t (1, -1), best t = 1.5
    L1 = [Objective(np.array([[1.0, 1.0]]), np.array([2.0]), 10.0)]
    L2 = [Objective(np.eye(2), np.array([3.0, 0.0]), 1000.0)]  # big gain: still lower priority
    res = solve_hierarchy(2, [], None, None, [L1, L2], be)
    assert res.ok
    np.testing.assert_allclose(res.x, [2.5, -0.5], atol=1e-8)
    assert res.level_results[0].objective == pytest.approx(0.0, abs=1e-12)
    # a weighted sum would have traded level 1 away
    assert abs(res.x.sum() - 2.0) <= 1e-9


def test_rank_deficient_level_holds_only_its_row_space(be):
    # level 1 has 3 rows but rank 1: it must leave the direction (1, -1) free
    L1 = [Objective(np.array([[1.0, 1.0], [2.0, 2.0], [1.0, 1.0]]), np.array([2.0, 4.0, 2.0]))]
    L2 = [Objective(np.eye(2), np.array([3.0, 0.0]))]
    res = solve_hierarchy(2, [], None, None, [L1, L2], be)
    assert res.ok
    np.testing.assert_allclose(res.x, [2.5, -0.5], atol=1e-8)


def test_cascade_with_active_hard_bound(be):
    L1 = [Objective(np.array([[1.0, 1.0]]), np.array([2.0]))]
    L2 = [Objective(np.eye(2), np.array([3.0, 0.0]))]
    # x1 >= 0 is hard: on the line x0 + x1 = 2 the closest point to (3, 0) is (2, 0)
    res = solve_hierarchy(2, [], np.array([-INF, 0.0]), None, [L1, L2], be)
    assert res.ok
    np.testing.assert_allclose(res.x, [2.0, 0.0], atol=1e-8)


def test_level_one_residual_is_held_not_zeroed(be):
    # level 1 wants x0 = 5 but the hard row says x0 <= 1 -> x0 = 1 (residual 4);
    # level 2 (x0 + x1 = 10, x1 = 0) may then only move x1: min (x1 - 9)^2 + x1^2 -> 4.5
    L1 = [Objective(np.array([[1.0, 0.0]]), np.array([5.0]))]
    L2 = [Objective(np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([10.0, 0.0]))]
    hard = [(np.array([[1.0, 0.0]]), np.array([-INF]), np.array([1.0]))]
    res = solve_hierarchy(2, hard, None, None, [L1, L2], be)
    assert res.ok
    np.testing.assert_allclose(res.x, [1.0, 4.5], atol=1e-8)
    assert res.level_results[0].objective == pytest.approx(8.0, abs=1e-8)


def test_full_rank_level_fixes_x_and_later_levels_are_skipped(be):
    L1 = [Objective(np.array([[1.0, 1.0], [1.0, -1.0]]), np.array([1.0, 0.0]))]
    L2 = [Objective(np.eye(2), np.array([9.0, 9.0]))]
    L3 = [Objective(np.eye(2), np.array([-9.0, 9.0]))]
    res = solve_hierarchy(2, [], None, None, [L1, L2, L3], be)
    assert res.ok
    np.testing.assert_allclose(res.x, [0.5, 0.5], atol=1e-9)
    assert [lr.qp is None for lr in res.level_results] == [False, True, True]


def _null_space(M, tol=1e-12):
    _, s, Vt = np.linalg.svd(M)
    rank = int(np.sum(s > tol * s.max()))
    return Vt[rank:].T


@settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 10))
def test_random_unconstrained_cascade_matches_null_space_solution(be, seed, n):
    rng = np.random.default_rng(seed)
    r1 = int(rng.integers(1, n))
    A1, b1 = rng.standard_normal((r1, n)), rng.standard_normal(r1)
    A2, b2 = rng.standard_normal((n + 2, n)), rng.standard_normal(n + 2)
    g2 = rng.random(n + 2) + 0.5
    res = solve_hierarchy(n, [], None, None, [[Objective(A1, b1, 3.0)], [Objective(A2, b2, g2)]], be)
    assert res.ok, res.level_results
    # analytic: x = x_p + N z, x_p = pinv(A1) b1, z = argmin |W (A2 (x_p + N z) - b2)|
    xp = np.linalg.lstsq(A1, b1, rcond=None)[0]
    N = _null_space(A1)
    z = np.linalg.lstsq((g2[:, None] * A2) @ N, g2 * (b2 - A2 @ xp), rcond=None)[0]
    np.testing.assert_allclose(res.x, xp + N @ z, atol=1e-7)


def _constrained_cascade():
    """(n, hard rows, three levels, lb_x, ub_x): 4 rows x ≤ 0.2, two 3-row levels, then a small regulariser."""
    rng = np.random.default_rng(5)
    n = 8
    hard = [(rng.standard_normal((4, n)), np.full(4, -INF), np.full(4, 0.2))]
    levels = [
        [Objective(rng.standard_normal((3, n)), rng.standard_normal(3) * 3, 2.0)],
        [Objective(rng.standard_normal((3, n)), rng.standard_normal(3) * 3)],
        [Objective(np.eye(n), np.zeros(n), 0.1)],
    ]
    return n, hard, levels, -np.ones(n), np.ones(n)


def test_backends_agree_on_constrained_cascade():
    n, hard, levels, lb_x, ub_x = _constrained_cascade()
    xs = []
    for name in BACKENDS:
        res = solve_hierarchy(n, hard, lb_x, ub_x, levels, name)
        assert res.ok
        assert np.all(hard[0][0] @ res.x <= 0.2 + 1e-9)
        xs.append(res.x)
    np.testing.assert_allclose(xs[0], xs[1], atol=1e-7)
    # strict priority: level 1 alone reaches the same level-1 value
    alone = solve_hierarchy(n, hard, lb_x, ub_x, levels[:1], "daqp")
    assert levels[0][0].value(xs[0]) == pytest.approx(levels[0][0].value(alone.x), rel=1e-9, abs=1e-9)


# --------------------------------------------------------------------------- singular levels
def test_psd_last_level_is_exact_and_backends_agree():
    # only x0 + x1 is asked for: H is rank 1; box keeps it bounded
    objs = [Objective(np.array([[1.0, 1.0, 0.0]]), np.array([4.0]))]
    xs = []
    for name in BACKENDS:
        res = solve_hierarchy(3, [], -np.ones(3), np.ones(3), [objs], name)
        assert res.ok
        assert res.level_results[0].added_regularization > 0
        xs.append(res.x)
    for x in xs:
        np.testing.assert_allclose(x, [1.0, 1.0, 0.0], atol=1e-9)


def test_psd_level_optimum_not_biased_by_regularisation(be):
    # level 1 optimum x0 + x1 = 2 exactly reachable; level 2 picks along the line
    L1 = [Objective(np.array([[1.0, 1.0]]), np.array([2.0]), 1e-3)]  # tiny scale on purpose
    res = solve_hierarchy(2, [], None, None, [L1], be)
    assert res.ok
    assert abs(res.x.sum() - 2.0) <= 1e-10


def test_regularization_matches_closed_form(be):
    rng = np.random.default_rng(2)
    A, b = rng.standard_normal((2, 4)), rng.standard_normal(2)  # rank 2 < 4
    rho = 0.3
    res = solve_hierarchy(4, [], None, None, [[Objective(A, b)]], be, regularization=rho)
    assert res.ok
    np.testing.assert_allclose(res.x, np.linalg.solve(A.T @ A + rho * np.eye(4), A.T @ b), atol=1e-8)
    assert res.level_results[0].added_regularization == pytest.approx(rho)


def test_condition_hessian_scales_and_regularises():
    H = np.diag([4.0, 0.0])
    Hn, gn, scale, added = condition_hessian(H, np.array([2.0, 0.0]))
    assert scale == 4.0 and added == pytest.approx(4e-9)
    np.testing.assert_allclose(np.diag(Hn), [1.0 + 1e-9, 1e-9])
    np.testing.assert_allclose(gn, [0.5, 0.0])
    Hn, _, _, added = condition_hessian(np.eye(2), np.zeros(2))
    assert added == 0.0 and np.array_equal(Hn, np.eye(2))


# --------------------------------------------------------------------------- failures
def test_infeasible_hard_rows_report_phase1_slack(be):
    hard = [(np.array([[1.0], [1.0]]), np.array([-INF, 1.0]), np.array([0.0, INF]))]  # x<=0, x>=1
    res = solve_hierarchy(1, hard, None, None, [[Objective(np.eye(1), np.zeros(1))]], be)
    assert not res.ok and res.status == "infeasible" and res.x is None
    assert res.phase1_slack == pytest.approx(1.0, abs=1e-7)
    assert res.phase1_per_row.sum() == pytest.approx(1.0, abs=1e-7)


def test_infeasible_against_bounds_gap(be):
    # row x0 + x1 >= 5 with the box [-1, 1]^2: best is 2, gap 3
    hard = [Constraints(np.array([[1.0, 1.0]]), np.array([5.0]), np.array([INF]))]
    res = solve_hierarchy(2, hard, -np.ones(2), np.ones(2), [[Objective(np.eye(2), np.zeros(2))]], be)
    assert res.status == "infeasible" and not res.ok
    assert res.phase1_slack == pytest.approx(3.0, abs=1e-6)


def test_nonfinite_objective_does_not_raise(be):
    res = solve_hierarchy(2, [], None, None, [[Objective(np.eye(2), np.array([np.nan, 0.0]))]], be)
    assert not res.ok and res.status == "nonfinite_input" and res.x is None


class _FailWithRows(DaqpBackend):
    """DAQP that reports a given status for every QP with general rows."""

    def __init__(self, status):
        super().__init__()
        self.status = status

    def solve(self, qp):
        r = super().solve(qp)
        if qp.m:
            r.status, r.ok, r.x = self.status, False, None
        return r


@pytest.mark.parametrize("status, reported", [("max_iter", "max_iter"), ("infeasible", "numerical_error")])
def test_failure_on_a_lower_level_keeps_last_good_x(status, reported):
    L1 = [Objective(np.array([[1.0, 1.0]]), np.array([2.0]))]
    L2 = [Objective(np.eye(2), np.array([3.0, 0.0]))]
    # no hard rows: only level 2 (level 1 held as an equality row) has rows
    res = solve_hierarchy(2, [], None, None, [L1, L2], _FailWithRows(status))
    assert not res.ok and res.status == reported and res.phase1_slack == 0.0 and res.phase1_per_row is None
    assert res.x is not None and abs(res.x.sum() - 2.0) <= 1e-9  # level 1's answer
    assert [lr.ok for lr in res.level_results] == [True, False]


def _hard_violation(hard, lb_x, ub_x, x):
    """Independent worst violation of one hard block and the box at x."""
    A, lb, ub = hard
    ax = A @ x
    return float(
        max(
            np.max(lb - ax, initial=0.0),
            np.max(ax - ub, initial=0.0),
            np.max(lb_x - x, initial=0.0),
            np.max(x - ub_x, initial=0.0),
        )
    )


def test_hierarchy_result_is_a_qp_result(be):
    assert issubclass(HierarchyResult, QPResult)
    rng = np.random.default_rng(4)
    n = 5
    hard = (rng.standard_normal((3, n)), np.full(3, -INF), np.full(3, 0.1))
    lb_x, ub_x = -0.5 * np.ones(n), 0.5 * np.ones(n)
    levels = [[Objective(rng.standard_normal((2, n)), 3 * rng.standard_normal(2))], [Objective(np.eye(n), np.ones(n))]]
    res = solve_hierarchy(n, [hard], lb_x, ub_x, levels, be)
    assert isinstance(res, QPResult) and isinstance(res, HierarchyResult)
    assert res.ok and res.backend == be.name and res.raw_status
    assert isinstance(res.phase1_slack, float) and res.phase1_slack == 0.0
    # the hard rows and the box only (not the rows holding level 1)
    assert res.max_violation == pytest.approx(_hard_violation(hard, lb_x, ub_x, res.x), abs=1e-15)
    assert res.max_violation <= 1e-9
    assert len(res.level_results) == 2


def test_infeasible_hierarchy_result_fields(be):
    hard = (np.array([[1.0], [1.0]]), np.array([-INF, 1.0]), np.array([0.0, INF]))
    res = solve_hierarchy(1, [hard], None, None, [[Objective(np.eye(1), np.zeros(1))]], be)
    assert res.status == "infeasible" and res.x is None and res.max_violation == INF
    assert res.backend == be.name and isinstance(res.phase1_slack, float)


class _AlwaysInfeasible(DaqpBackend):
    """Reports every QP infeasible (the phase-1 QP too), without a point."""

    def _solve(self, qp, bl, bu):
        return QPResult(None, "infeasible", False, 0, 0.0, INF, self.name, "forced by the test")


def test_failed_phase1_measurement_is_none_and_explained():
    hard = (np.array([[1.0, 0.0]]), np.array([0.0]), np.array([1.0]))
    res = solve_hierarchy(2, [hard], None, None, [[Objective(np.eye(2), np.zeros(2))]], _AlwaysInfeasible())
    assert res.status == "infeasible" and not res.ok
    assert res.phase1_slack is None and res.phase1_status == "failed: infeasible (forced by the test)"
    assert res.phase1_per_row.shape == (1,) and np.isnan(res.phase1_per_row).all()


def test_failure_on_a_lower_level_measures_the_kept_x():
    L1 = [Objective(np.array([[1.0, 1.0]]), np.array([2.0]))]
    L2 = [Objective(np.eye(2), np.array([3.0, 0.0]))]
    box = (np.array([-INF, 0.5]), np.array([INF, INF]))
    res = solve_hierarchy(2, [], *box, [L1, L2], _FailWithRows("max_iter"))
    assert res.status == "max_iter" and res.x is not None
    assert res.max_violation == pytest.approx(
        _hard_violation((np.zeros((0, 2)), np.zeros(0), np.zeros(0)), *box, res.x), abs=1e-15
    )
    assert res.max_violation <= 1e-9 and res.backend == "daqp"


def test_no_soft_level_gives_min_norm_feasible_point(be):
    hard = [(np.array([[1.0, 1.0]]), np.array([2.0]), np.array([INF]))]
    res = solve_hierarchy(2, hard, None, None, [], be)
    assert res.ok
    np.testing.assert_allclose(res.x, [1.0, 1.0], atol=1e-8)


def test_duck_typed_objectives_and_tuple_blocks(be):
    obj = SimpleNamespace(A=np.array([[1.0, 0.0], [0.0, 1.0]]), b=np.array([3.0, -3.0]), gain=2.0)
    hard = [(np.array([[1.0, 0.0]]), np.array([-INF]), np.array([1.0])), Constraints(np.array([[0.0, 1.0]]), -2.0, INF)]
    res = solve_hierarchy(2, hard, None, None, [[obj]], be)
    assert res.ok
    np.testing.assert_allclose(res.x, [1.0, -2.0], atol=1e-8)


def test_objective_validation():
    with pytest.raises(ValueError, match="Objective.b"):
        Objective(np.eye(2), np.zeros(3))
    with pytest.raises(ValueError, match="Objective.gain"):
        Objective(np.eye(2), np.zeros(2), np.ones(3))


def test_osqp_backend_reused_across_cycles():
    # the MPC calls the hierarchy every cycle with the same structure
    be = OsqpBackend()
    rng = np.random.default_rng(9)
    A = rng.standard_normal((5, 4))
    hard = [(np.eye(4)[:2], -0.5 * np.ones(2), 0.5 * np.ones(2))]
    for _ in range(6):
        b = rng.standard_normal(5)
        res = solve_hierarchy(4, hard, None, None, [[Objective(A, b)]], be)
        ref = solve_hierarchy(4, hard, None, None, [[Objective(A, b)]], DaqpBackend())
        assert res.ok
        np.testing.assert_allclose(res.x, ref.x, atol=1e-7)
    assert be.setups == 1 and be.reuses == 5


def test_qp_result_is_writable_for_callers():
    # the MPC accumulates times/iterations and may attach phase1_slack
    r = solve_qp_level(
        np.eye(1), np.zeros(1), np.zeros((0, 1)), np.zeros(0), np.zeros(0), -np.ones(1), np.ones(1), DaqpBackend()
    )
    r.solve_time, r.iterations = 1.0, 3
    r.phase1_slack = 0.0
    assert isinstance(QP(np.eye(1), np.zeros(1)).A, np.ndarray)


class _FailsOnNearSingular(DaqpBackend):
    """DAQP that calls a lower level (held rows beside the 4 hard ones) infeasible when its H is only
    SINGULAR_REG-regularised, as DAQP 0.11 did on an AMD machine for the cascade above: the hierarchy's
    second solve must recover the level."""

    def solve(self, qp):
        if qp.A.shape[0] > 4 and np.linalg.eigvalsh(qp.H)[0] < 1e-8:
            return QPResult(None, "infeasible", False, 0, 0.0, 0.0, self.name, "infeasible (forced)")
        return super().solve(qp)


def test_a_singular_lower_level_called_infeasible_is_solved_again():
    n, hard, levels, lb_x, ub_x = _constrained_cascade()
    levels = levels[:2]
    res = solve_hierarchy(n, hard, lb_x, ub_x, levels, _FailsOnNearSingular())
    assert res.ok, res.level_results
    ref = solve_hierarchy(n, hard, lb_x, ub_x, levels, "osqp")
    for objs in levels:
        assert objs[0].value(res.x) == pytest.approx(objs[0].value(ref.x), rel=1e-6, abs=1e-8)
    assert np.all(hard[0][0] @ res.x <= 0.2 + 1e-9)


@pytest.mark.parametrize("norm, total", [("l1", 1.0), ("linf", 0.5)])
def test_phase1_measures_the_total_or_the_worst_row(be, norm, total):
    from wpg_gym.qp import phase1_slack

    # x <= 0 and x >= 1: relaxing both rows by 0.5 (L∞), or one row by 1 in all (L1), makes them hold
    A, lb, ub = np.array([[1.0], [1.0]]), np.array([-INF, 1.0]), np.array([0.0, INF])
    slack, per_row = phase1_slack(A, lb, ub, np.full(1, -INF), np.full(1, INF), be, norm=norm)
    assert slack == pytest.approx(total, abs=1e-6)
    assert (per_row.sum() if norm == "l1" else per_row.max()) == pytest.approx(total, abs=1e-6)
    res = solve_hierarchy(1, [(A, lb, ub)], None, None, [[Objective(np.eye(1), np.zeros(1))]], be, phase1_norm=norm)
    assert res.status == "infeasible" and res.phase1_slack == pytest.approx(total, abs=1e-6)
    with pytest.raises(ValueError, match="norm: must be 'l1' or 'linf', got 'l2'"):
        phase1_slack(A, lb, ub, None, None, be, norm="l2")
