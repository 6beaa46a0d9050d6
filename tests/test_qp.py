"""Tests of the QP layer (wpg_gym.qp): both backends, statuses, accuracy contract."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import lsq_linear

import wpg_gym.qp.problem as qp_problem
from wpg_gym.qp import (
    FEAS_TOL,
    QP,
    Backend,
    DaqpBackend,
    OsqpBackend,
    QPResult,
    make_backend,
    max_violation,
    phase1_slack,
)

INF = np.inf


# --------------------------------------------------------------------------- helpers
def violation(qp: QP, x: np.ndarray) -> float:
    """Independent worst violation of bounds and rows (not the module's code)."""
    worst = 0.0
    for lo, hi, z in ((qp.lb_x, qp.ub_x, x), (qp.lb, qp.ub, qp.A @ x)):
        for i in range(z.shape[0]):
            worst = max(worst, lo[i] - z[i], z[i] - hi[i])
    return worst


def kkt_residual(qp: QP, x: np.ndarray, act_tol: float = 1e-7) -> float:
    """Smallest |Hx + g + C_act' lam|_inf over multipliers with the right signs.

    C = [I; A].  A constraint at its upper bound only may have lam >= 0, at its
    lower bound only lam <= 0, an equality any sign, an inactive one lam = 0.
    Also asserts primal feasibility to 1e-9.
    """
    assert violation(qp, x) <= 1e-9
    n = qp.n
    C = np.vstack((np.eye(n), qp.A))
    lo = np.concatenate((qp.lb_x, qp.lb))
    hi = np.concatenate((qp.ub_x, qp.ub))
    z = C @ x
    at_lo = np.abs(z - lo) <= act_tol
    at_hi = np.abs(z - hi) <= act_tol
    act = at_lo | at_hi
    r = qp.H @ x + qp.g
    if not act.any():
        return float(np.max(np.abs(r)))
    lam_lo = np.where(at_lo[act], -np.inf, 0.0)
    lam_hi = np.where(at_hi[act], np.inf, 0.0)
    # lsq_linear needs lo < hi strictly: an inactive-sign side gets a tiny box
    lam_hi = np.where(lam_lo == lam_hi, 1e-300, lam_hi)
    sol = lsq_linear(C[act].T, -r, bounds=(lam_lo, lam_hi), lsmr_tol="auto", tol=1e-14)
    return float(np.max(np.abs(C[act].T @ sol.x + r)))


def random_qp(rng: np.random.Generator, n: int, m: int, n_eq: int, n_fix: int) -> QP:
    """Strictly convex QP with a known feasible point and (likely) active constraints."""
    M = rng.standard_normal((n, n))
    H = M @ M.T / n + 0.1 * np.eye(n)
    x0 = 0.3 * rng.standard_normal(n)
    # unconstrained optimum far away -> bounds/rows become active
    g = -H @ (x0 + 3.0 * rng.standard_normal(n))
    A = rng.standard_normal((m, n))
    ax = A @ x0
    lb = ax - rng.random(m)
    ub = ax + rng.random(m)
    kind = rng.random(m)
    lb[kind < 0.3] = -INF
    ub[(kind >= 0.3) & (kind < 0.6)] = INF
    # keep at least one degree of freedom: a feasible set reduced to a point
    # by nearly dependent equalities is a known ADMM (OSQP) stall, not a test
    # of this layer
    n_eq = min(n_eq, m, n - 1)
    n_fix = min(n_fix, n - 1 - n_eq)
    lb[:n_eq] = ub[:n_eq] = ax[:n_eq]
    lb_x = x0 - 0.5 * rng.random(n)
    ub_x = x0 + 0.5 * rng.random(n)
    free = rng.random(n) < 0.2
    lb_x[free] = -INF
    ub_x[free] = INF
    fix = rng.choice(n, size=n_fix, replace=False)
    lb_x[fix] = ub_x[fix] = x0[fix]
    return QP(H, g, A, lb, ub, lb_x, ub_x).validate()


@pytest.fixture(scope="module")
def daqp_be():
    return DaqpBackend()


@pytest.fixture(scope="module")
def osqp_be():
    return OsqpBackend()


BACKENDS = ["daqp", "osqp"]


# --------------------------------------------------------------------------- agreement + KKT
@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 24),
    m=st.integers(0, 30),
    n_eq=st.integers(0, 3),
    n_fix=st.integers(0, 3),
)
def test_backends_agree_and_satisfy_kkt(daqp_be, osqp_be, seed, n, m, n_eq, n_fix):
    qp = random_qp(np.random.default_rng(seed), n, m, n_eq, n_fix)
    rd = daqp_be.solve(qp)
    ro = osqp_be.solve(qp)
    assert rd.ok and rd.status == "solved", rd
    assert ro.ok and ro.status == "solved", ro
    for r in (rd, ro):
        assert violation(qp, r.x) <= 1e-9
        assert r.max_violation == pytest.approx(max(violation(qp, r.x), 0.0), abs=1e-15)
        assert kkt_residual(qp, r.x) <= 1e-6 * (1.0 + np.abs(qp.g).max())
    np.testing.assert_allclose(rd.x, ro.x, rtol=0, atol=1e-7)


def test_solution_is_optimal_against_closed_form(daqp_be, osqp_be):
    # min 1/2|x - c|^2  s.t. sum(x) = 1, 0 <= x  -> projection onto the simplex
    c = np.array([0.9, 0.5, -0.3, 0.2])
    qp = QP(np.eye(4), -c, np.ones((1, 4)), np.array([1.0]), np.array([1.0]), np.zeros(4), np.full(4, INF))
    u = np.sort(c)[::-1]
    css = np.cumsum(u) - 1
    k = np.nonzero(u - css / np.arange(1, 5) > 0)[0][-1]
    expected = np.maximum(c - css[k] / (k + 1), 0)
    for be in (daqp_be, osqp_be):
        r = be.solve(qp)
        assert r.ok
        np.testing.assert_allclose(r.x, expected, atol=1e-9)


# --------------------------------------------------------------------------- equalities
@pytest.mark.parametrize("name", BACKENDS)
def test_equality_rows_and_fixed_variables_hold(name):
    be = make_backend(name)
    rng = np.random.default_rng(7)
    n = 8
    H = np.eye(n) + 0.1 * np.ones((n, n))
    g = -5.0 * rng.standard_normal(n)
    A = rng.standard_normal((3, n))
    beq = np.array([0.3, -1.2, 2.0])
    lb_x = np.full(n, -2.0)
    ub_x = np.full(n, 2.0)
    lb_x[[1, 5]] = ub_x[[1, 5]] = [0.7, -0.25]  # fixed variables
    qp = QP(H, g, A, beq, beq, lb_x, ub_x).validate()
    r = be.solve(qp)
    assert r.ok, r
    assert np.max(np.abs(A @ r.x - beq)) <= 1e-9
    assert abs(r.x[1] - 0.7) <= 1e-9 and abs(r.x[5] + 0.25) <= 1e-9
    assert kkt_residual(qp, r.x) <= 1e-6


@pytest.mark.parametrize("name", BACKENDS)
def test_dependent_consistent_equalities_are_fine(name):
    be = make_backend(name)
    A = np.array([[1.0, 1.0], [2.0, 2.0], [1.0, 0.0]])
    b = np.array([1.0, 2.0, 0.25])
    r = be.solve(QP(np.eye(2), np.zeros(2), A, b, b))
    assert r.ok, r
    np.testing.assert_allclose(r.x, [0.25, 0.75], atol=1e-9)


# --------------------------------------------------------------------------- infeasibility
@pytest.mark.parametrize("name", BACKENDS)
def test_infeasible_rows_status_and_phase1_gap(name):
    be = make_backend(name)
    A = np.array([[1.0], [1.0]])  # x <= 0 and x >= 1
    lb = np.array([-INF, 1.0])
    ub = np.array([0.0, INF])
    r = be.solve(QP(np.eye(1), np.zeros(1), A, lb, ub))
    assert not r.ok and r.status == "infeasible" and r.x is None
    assert r.max_violation == np.inf
    slack, per_row = phase1_slack(A, lb, ub, None, None, be)
    assert slack == pytest.approx(1.0, abs=1e-7)
    assert per_row.shape == (2,) and per_row.sum() == pytest.approx(1.0, abs=1e-7)
    assert np.all(per_row >= 0)


@pytest.mark.parametrize("name", BACKENDS)
def test_inconsistent_equalities_are_infeasible(name):
    be = make_backend(name)
    A = np.array([[1.0, 1.0], [1.0, 1.0]])
    b = np.array([0.0, 1.0])
    r = be.solve(QP(np.eye(2), np.zeros(2), A, b, b))
    assert not r.ok and r.status == "infeasible"
    slack, _ = phase1_slack(A, b, b, None, None, be)
    assert slack == pytest.approx(1.0, abs=1e-7)


@pytest.mark.parametrize("name", BACKENDS)
def test_phase1_keeps_simple_bounds_hard(name):
    be = make_backend(name)
    # rows: x0 >= 2, x0 + x1 <= -1 ; box: 0 <= x0 <= 0.5, -1 <= x1 <= 1
    A = np.array([[1.0, 0.0], [1.0, 1.0]])
    lb = np.array([2.0, -INF])
    ub = np.array([INF, -1.0])
    lb_x, ub_x = np.array([0.0, -1.0]), np.array([0.5, 1.0])
    r = be.solve(QP(np.eye(2), np.zeros(2), A, lb, ub, lb_x, ub_x))
    assert r.status == "infeasible" and not r.ok
    slack, per_row = phase1_slack(A, lb, ub, lb_x, ub_x, be)
    # with x1 = -1 the total is (2 - x0) + x0 = 2 for every x0 in the box; the
    # split between the rows is not unique, the total is
    assert slack == pytest.approx(2.0, abs=1e-6)
    assert per_row.sum() == pytest.approx(slack) and np.all(per_row >= 0)
    assert per_row[0] >= 1.5 - 1e-7  # x0 <= 0.5 is hard
    assert phase1_slack(A, lb, ub, None, None, be)[0] == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("name", BACKENDS)
def test_crossed_bounds_are_infeasible_without_solver(name):
    be = make_backend(name)
    r = be.solve(QP(np.eye(2), np.zeros(2), None, None, None, np.array([1.0, 0.0]), np.array([0.0, 1.0])))
    assert not r.ok and r.status == "infeasible" and r.x is None


def test_phase1_feasible_rows_give_zero(daqp_be):
    A = np.array([[1.0, 2.0], [3.0, -1.0]])
    s, per_row = phase1_slack(A, np.array([-1.0, -INF]), np.array([1.0, 4.0]), None, None, daqp_be)
    assert s == pytest.approx(0.0, abs=1e-8)
    assert np.all(np.abs(per_row) <= 1e-8)


# --------------------------------------------------------------------------- non-finite input
NAN_CASES = ["H", "g", "A", "lb", "ub_x"]


def _qp_with_nan(field: str) -> QP:
    qp = QP(np.eye(2), np.ones(2), np.ones((1, 2)), np.array([-1.0]), np.array([1.0]), -np.ones(2), np.ones(2))
    arr = getattr(qp, field).copy()
    arr.flat[0] = np.nan
    setattr(qp, field, arr)
    return qp


@pytest.mark.parametrize("field", NAN_CASES)
def test_validate_rejects_nan_naming_field(field):
    with pytest.raises(ValueError, match=rf"QP\.{field}\b.*NaN"):
        _qp_with_nan(field).validate()


def test_validate_rejects_inf_in_data_and_bad_shapes():
    with pytest.raises(ValueError, match=r"QP\.H .*inf"):
        QP(np.array([[np.inf, 0], [0, 1]]), np.zeros(2)).validate()
    with pytest.raises(ValueError, match=r"QP\.H must have shape"):
        QP(np.eye(3), np.zeros(2)).validate()
    with pytest.raises(ValueError, match=r"QP\.A must have shape"):
        QP(np.eye(2), np.zeros(2), np.ones((1, 3)), np.zeros(1), np.ones(1)).validate()
    with pytest.raises(ValueError, match=r"QP\.ub must have shape"):
        QP(np.eye(2), np.zeros(2), np.ones((2, 2)), np.zeros(2), np.ones(3)).validate()
    with pytest.raises(ValueError, match=r"QP\.lb_x must have shape"):
        QP(np.eye(2), np.zeros(2), None, None, None, np.zeros(3), np.ones(2)).validate()
    with pytest.raises(ValueError, match=r"QP\.H must be symmetric"):
        QP(np.array([[1.0, 0.5], [0.0, 1.0]]), np.zeros(2)).validate()
    # infinite bounds are fine
    QP(
        np.eye(2), np.zeros(2), np.ones((1, 2)), np.array([-INF]), np.array([INF]), np.full(2, -INF), np.full(2, INF)
    ).validate()


@pytest.mark.parametrize("field", NAN_CASES)
def test_daqp_never_sees_nan(field):
    be = DaqpBackend()

    def boom(*args, **kwargs):  # pragma: no cover - must not be reached
        raise AssertionError("daqp.solve called with non-finite input")

    be._daqp_solve = boom
    r = be.solve(_qp_with_nan(field))
    assert not r.ok and r.status == "nonfinite_input" and r.x is None


@pytest.mark.parametrize("field", NAN_CASES)
def test_osqp_never_sees_nan(field):
    be = OsqpBackend()
    r = be.solve(_qp_with_nan(field))
    assert not r.ok and r.status == "nonfinite_input" and r.x is None
    assert be.setups == 0 and be.reuses == 0


@pytest.mark.parametrize("name", BACKENDS)
def test_inf_in_gradient_is_nonfinite_input(name):
    r = make_backend(name).solve(QP(np.eye(2), np.array([np.inf, 0.0])))
    assert r.status == "nonfinite_input" and not r.ok


# --------------------------------------------------------------------------- shared checks (Backend.solve)
class _Recording(Backend):
    """A backend whose solver only records that it was called."""

    name = "recording"

    def __init__(self):
        self.calls = []

    def _solve(self, qp, bl, bu):
        self.calls.append((qp, bl.copy(), bu.copy()))
        return QPResult(np.zeros(qp.n), "solved", True, 0, 0.0, 0.0, self.name)


def _bad_qp(case: str) -> QP:
    """A 2-variable QP with one row, spoilt as ``case`` says (or clean: "ok")."""
    qp = QP(np.eye(2), np.ones(2), np.ones((1, 2)), np.array([-1.0]), np.array([1.0]), -np.ones(2), np.ones(2))
    if case == "ok":
        return qp
    field, value = case.split("=")
    arr = getattr(qp, field).copy()
    arr.flat[0] = float(value)
    setattr(qp, field, arr)
    return qp


BAD_INPUT = [(f"{f}={v}", "nonfinite_input") for f in ("H", "g", "A") for v in ("nan", "inf", "-inf")]
BAD_INPUT += [(f"{f}=nan", "nonfinite_input") for f in ("lb", "ub", "lb_x", "ub_x")]
BAD_INPUT += [("lb=2", "infeasible"), ("lb_x=1.5", "infeasible")]  # crossed row and crossed box


@pytest.mark.parametrize("case, status", BAD_INPUT)
def test_shared_checks_answer_without_calling_the_solver(case, status):
    be = _Recording()
    r = be.solve(_bad_qp(case))
    assert be.calls == []
    assert r.status == status and not r.ok and r.x is None and r.backend == "recording"
    assert r.max_violation == np.inf and r.iterations == 0 and r.solve_time == 0.0


def test_shared_checks_hand_stacked_bounds_to_the_solver():
    be = _Recording()
    qp = _bad_qp("ok")
    r = be.solve(qp)
    assert r.ok and len(be.calls) == 1
    got, bl, bu = be.calls[0]
    assert got is qp
    np.testing.assert_array_equal(bl, [-1.0, -1.0, -1.0])
    np.testing.assert_array_equal(bu, [1.0, 1.0, 1.0])


def test_backend_needs_a_solve_hook():
    class NoHook(Backend):
        pass

    with pytest.raises(TypeError, match="_solve"):
        NoHook()


@pytest.mark.parametrize("name", BACKENDS)
@pytest.mark.parametrize("case, status", [("ok", "solved")] + BAD_INPUT)
def test_each_backend_checks_once_in_the_base_class(monkeypatch, name, case, status):
    be = make_backend(name)
    assert type(be).solve is Backend.solve  # no backend repeats the checks
    seen, calls = [], []
    real_check = qp_problem._checked_input
    real_solve = be._solve

    def counting_check(qp, backend):
        seen.append(backend)
        return real_check(qp, backend)

    def recording_solve(qp, bl, bu):
        calls.append(qp)
        return real_solve(qp, bl, bu)

    monkeypatch.setattr(qp_problem, "_checked_input", counting_check)
    be._solve = recording_solve
    r = be.solve(_bad_qp(case))
    assert seen == [name]
    assert r.status == status and r.ok == (status == "solved") and r.backend == name
    assert len(calls) == (1 if case == "ok" else 0)


# --------------------------------------------------------------------------- shapes
def _daqp_never_called() -> DaqpBackend:
    be = DaqpBackend()

    def boom(*args, **kwargs):  # pragma: no cover - must not be reached
        raise AssertionError("daqp.solve called with a wrong shape")

    be._daqp_solve = boom
    return be


def test_daqp_wrong_shaped_a_raises_before_the_solver():
    qp = QP(np.eye(2), np.zeros(2), np.ones((1, 3)), np.zeros(1), np.ones(1))
    with pytest.raises(ValueError, match=r"QP\.A must have shape \(m, 2\), got \(1, 3\)"):
        _daqp_never_called().solve(qp)


def test_daqp_wrong_length_lb_raises_before_the_solver():
    qp = QP(np.eye(2), np.zeros(2), np.ones((2, 2)), np.zeros(3), np.ones(2))
    with pytest.raises(ValueError, match=r"QP\.lb must have shape \(2,\), got \(3,\)"):
        _daqp_never_called().solve(qp)


SHAPE_CASES = [
    ("H", dict(H=np.eye(3)), r"QP\.H must have shape \(2, 2\)"),
    ("g", dict(g=np.zeros((2, 1))), r"QP\.g must be 1-D"),
    ("A", dict(A=np.ones(2)), r"QP\.A must have shape \(m, 2\)"),
    ("ub", dict(ub=np.ones(2)), r"QP\.ub must have shape \(1,\)"),
    ("lb_x", dict(lb_x=-np.ones(3)), r"QP\.lb_x must have shape \(2,\)"),
    ("ub_x", dict(ub_x=np.ones((2, 1))), r"QP\.ub_x must have shape \(2,\)"),
]


@pytest.mark.parametrize("name", BACKENDS)
@pytest.mark.parametrize("field, bad, message", SHAPE_CASES, ids=[c[0] for c in SHAPE_CASES])
def test_wrong_shape_raises_naming_the_field(name, field, bad, message):
    qp = QP(np.eye(2), np.zeros(2), np.ones((1, 2)), np.zeros(1), np.ones(1), -np.ones(2), np.ones(2))
    for f, v in bad.items():
        setattr(qp, f, v)
    be = make_backend(name)
    with pytest.raises(ValueError, match=message):
        be.solve(qp)
    with pytest.raises(ValueError, match=message):
        qp.validate()  # the same check, the same words


# --------------------------------------------------------------------------- status mapping
def test_daqp_singular_hessian_is_reported_not_hidden():
    r = DaqpBackend().solve(QP(np.diag([1.0, 0.0]), np.ones(2), None, None, None, -np.ones(2), np.ones(2)))
    assert not r.ok and r.status == "numerical_error" and "nonconvex" in r.raw_status


def test_daqp_iteration_limit_maps_to_max_iter():
    r = DaqpBackend(iter_limit=2).solve(QP(np.eye(5), -10 * np.ones(5), None, None, None, -np.ones(5), np.ones(5)))
    assert not r.ok and r.status == "max_iter"


def test_osqp_unbounded_and_nonconvex_are_numerical_errors(capfd):
    be = OsqpBackend()
    r = be.solve(QP(np.zeros((2, 2)), np.array([-1.0, 0.0])))  # unbounded below
    assert not r.ok and r.status == "numerical_error" and "dual infeasible" in r.raw_status
    r = be.solve(QP(np.diag([1.0, -1.0]), np.zeros(2), None, None, None, -np.ones(2), np.ones(2)))
    assert not r.ok and r.status == "numerical_error"
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_osqp_loose_solution_is_inaccurate_not_solved():
    # without polishing and with loose tolerances the ADMM point violates the
    # active row by far more than 1e-9: the contract turns "solved" into "inaccurate"
    qp = QP(np.eye(3) + 0.5, -5.0 * np.ones(3), np.ones((1, 3)), np.array([-INF]), np.array([1.0]))
    r = OsqpBackend(polish=False, eps_abs=1e-3, eps_rel=1e-3, fallback={}).solve(qp)
    assert not r.ok and r.status == "inaccurate"
    assert r.x is not None and r.max_violation > FEAS_TOL
    assert r.max_violation == pytest.approx(violation(qp, r.x))


# --------------------------------------------------------------------------- OSQP cache + silence
def _structured(rng, n=6, m=4, pattern=None):
    M = rng.standard_normal((n, n))
    H = M @ M.T + np.eye(n)
    A = rng.standard_normal((m, n))
    if pattern is not None:
        A = A * pattern
    return QP(H, rng.standard_normal(n) * 3, A, np.full(m, -INF), rng.random(m), -np.ones(n), np.ones(n))


def test_osqp_reuses_solver_for_same_structure_and_resets_on_change():
    rng = np.random.default_rng(3)
    be, ref = OsqpBackend(), DaqpBackend()
    pattern = (rng.random((4, 6)) < 0.6).astype(float)
    pattern[:, 0] = 1.0
    for _ in range(5):  # new H, g, A values and bounds, same structure
        qp = _structured(rng, pattern=pattern)
        r = be.solve(qp)
        assert r.ok, r
        np.testing.assert_allclose(r.x, ref.solve(qp).x, atol=1e-7)
    assert be.setups == 1 and be.reuses == 4
    sub = pattern.copy()
    sub[:, 0] = 0.0  # a subset of the cached pattern: explicit zeros, no new set-up
    qp = _structured(rng, pattern=sub)
    r = be.solve(qp)
    assert r.ok and be.setups == 1
    np.testing.assert_allclose(r.x, ref.solve(qp).x, atol=1e-7)
    # a non-zero outside the pattern -> new set-up with the union pattern
    qp = _structured(rng, pattern=np.ones((4, 6)))
    r = be.solve(qp)
    assert r.ok and be.setups == 2
    np.testing.assert_allclose(r.x, ref.solve(qp).x, atol=1e-7)
    r = be.solve(_structured(rng, pattern=pattern))  # now covered by the union
    assert r.ok and be.setups == 2
    r = be.solve(_structured(rng, m=5))  # different number of rows
    assert r.ok and be.setups == 3


def test_osqp_cold_retry_when_reuse_fails():
    # problem 2 has a nearly flat direction (curvature 1e-9): warm-started from
    # problem 1 with problem 1's scaling, ADMM stalls; the backend must retry cold.
    # (without the retry OSQP 1.1.3 reports a false "dual infeasible" here)
    be = OsqpBackend()
    A = -np.array([[1.0, 1.0]]) / np.sqrt(2.0)
    e = np.array([-np.sqrt(2.0)])
    r = be.solve(QP(np.eye(2), np.array([-3.0, 0.0]), A, e, e, np.array([-INF, 0.0]), None))
    assert r.ok
    qp = QP(np.diag([1.0, 1e-9]), np.array([-5.0, 0.0]), np.array([[1.0, 0.0]]), np.array([-INF]), np.array([1.0]))
    r = be.solve(qp)
    assert r.ok, r
    np.testing.assert_allclose(r.x, [1.0, 0.0], atol=1e-7)
    assert be.setups == 2  # the cold retry


def test_osqp_new_hessian_nonzero_triggers_setup():
    be, ref = OsqpBackend(), DaqpBackend()
    box = (None, None, None, -np.ones(3), np.ones(3))
    g = np.array([-0.4, 0.9, 0.2])
    assert be.solve(QP(np.diag([1.0, 2.0, 3.0]), g, *box)).ok
    H = np.array([[2.0, 0.9, 0.0], [0.9, 2.0, 0.5], [0.0, 0.5, 1.0]])
    r = be.solve(QP(H, g, *box))
    assert r.ok and be.setups == 2
    np.testing.assert_allclose(r.x, ref.solve(QP(H, g, *box)).x, atol=1e-7)


def test_osqp_fallback_rho_rescues_adaptive_rho_stall():
    # small problem with a fixed variable and an equality row on which OSQP
    # 1.1.3's default adaptive rho stalls far from the optimum (max_iter)
    qp = random_qp(np.random.default_rng(1562 + 10**6), 3, 2, 1, 2)
    ref = DaqpBackend().solve(qp)
    stalled = OsqpBackend(fallback={}).solve(qp)
    assert not stalled.ok and stalled.status == "max_iter"
    be = OsqpBackend()
    r = be.solve(qp)
    assert r.ok and be.retries == 1
    np.testing.assert_allclose(r.x, ref.x, atol=1e-7)


def test_osqp_pattern_keeps_diagonal_so_regularising_does_not_reset():
    be = OsqpBackend()
    H = np.array([[1.0, 0.0], [0.0, 0.0]])
    box = (None, None, None, -np.ones(2), np.ones(2))
    assert be.solve(QP(H, np.array([-0.5, 0.3]), *box)).ok
    r = be.solve(QP(H + 1e-3 * np.eye(2), np.array([-0.5, 0.3]), *box))
    assert r.ok and be.setups == 1 and be.reuses == 1
    np.testing.assert_allclose(r.x, [0.5 / 1.001, -1.0], atol=1e-7)


def test_osqp_prints_nothing(capfd):
    be = OsqpBackend()
    # interior optimum: OSQP 1.1.3 prints "Polishing not needed ..." here
    r = be.solve(QP(np.eye(2), np.array([-0.2, -0.2]), None, None, None, -np.ones(2), np.ones(2)))
    assert r.ok
    # update path (same structure), then a set-up error (non-convex P)
    be.solve(QP(np.eye(2), np.array([-2.0, -0.2]), None, None, None, -np.ones(2), np.ones(2)))
    OsqpBackend().solve(QP(np.diag([1.0, -1.0]), np.zeros(2), None, None, None, -np.ones(2), np.ones(2)))
    out, err = capfd.readouterr()
    assert out == "" and err == ""


# --------------------------------------------------------------------------- factory + misc
def test_make_backend_names():
    assert isinstance(make_backend("daqp"), DaqpBackend)
    assert isinstance(make_backend("osqp"), OsqpBackend)
    with pytest.raises(ValueError, match=r"foo.*daqp.*osqp"):
        make_backend("foo")


def test_max_violation_and_result_fields(daqp_be):
    qp = QP(
        np.eye(2),
        np.zeros(2),
        np.array([[1.0, 1.0]]),
        np.array([1.0]),
        np.array([2.0]),
        np.array([-INF, 0.0]),
        np.array([INF, 0.5]),
    )
    assert max_violation(qp, np.array([0.5, 0.5])) == 0.0
    assert max_violation(qp, np.array([2.0, 0.75])) == pytest.approx(0.75)
    assert max_violation(qp, None) == np.inf
    r = daqp_be.solve(qp)
    assert r.ok and r.backend == "daqp" and r.iterations >= 1 and r.solve_time > 0
    np.testing.assert_allclose(r.x, [0.5, 0.5], atol=1e-12)


def test_result_has_phase1_slack_field_zero_by_default(daqp_be):
    r = daqp_be.solve(QP(np.eye(1), np.zeros(1)))
    assert r.ok and r.phase1_slack == 0.0
    r = daqp_be.solve(QP(np.eye(1), np.zeros(1), np.ones((2, 1)), np.array([-INF, 1.0]), np.array([0.0, INF])))
    assert r.status == "infeasible" and r.phase1_slack == 0.0  # a backend does not measure it
    assert QPResult(None, "infeasible", False, 0, 0.0, INF, "test").phase1_slack == 0.0


def test_skipped_result():
    r = QPResult.skipped()
    assert type(r) is QPResult
    assert (r.status, r.ok, r.x, r.iterations, r.solve_time, r.backend) == ("skipped", False, None, 0, 0.0, "none")
    assert r.max_violation == INF and r.phase1_slack == 0.0
    assert QPResult.skipped("daqp").backend == "daqp"
    assert QPResult.skipped() is not QPResult.skipped()  # callers may write to it


def test_inputs_not_modified(daqp_be, osqp_be):
    qp = random_qp(np.random.default_rng(11), 6, 5, 1, 1)
    copies = {f: getattr(qp, f).copy() for f in ("H", "g", "A", "lb", "ub", "lb_x", "ub_x")}
    daqp_be.solve(qp)
    osqp_be.solve(qp)
    for f, c in copies.items():
        np.testing.assert_array_equal(getattr(qp, f), c)


def test_daqp_kept_factor_gives_the_cold_answer():
    """solve_prepared(keep_factor=True) reuses DAQP's workspace for the same H object: same answers as cold
    calls, for other gradients, rows, bounds and row counts, and an infeasible problem still reported."""
    from wpg_gym.compiled import kernels

    rng = np.random.default_rng(3)
    n = 12
    L = rng.standard_normal((n, n))
    H = L @ L.T + n * np.eye(n)
    be = DaqpBackend()
    for trial in range(12):
        m = (2, 5, 0)[trial % 3]
        A = rng.standard_normal((m, n))
        g = rng.standard_normal(n) * 10
        bl = np.concatenate((-np.ones(n), np.full(m, -1e30)))
        bu = np.concatenate((np.ones(n), rng.uniform(-0.5, 0.5, m)))
        sense = None
        if trial == 7:  # crossed by an equality on both sides of a bound: infeasible
            A = np.zeros((2, n))
            A[0, 0] = A[1, 0] = 1.0
            bl, bu = np.concatenate((-np.ones(n), [0.5, -0.5])), np.concatenate((np.ones(n), [0.5, -0.5]))
            sense = np.concatenate((np.zeros(n), [5, 5])).astype(np.intc)

        def measure(x, A=A, bl=bl, bu=bu):
            return kernels.violation(x, A, bl, bu)

        cold = be.solve_prepared(H, g, A, bl.copy(), bu.copy(), sense, measure)
        kept = be.solve_prepared(H, g, A, bl.copy(), bu.copy(), sense, measure, keep_factor=True)
        assert kept.status == cold.status, trial
        if cold.ok:
            np.testing.assert_allclose(kept.x, cold.x, rtol=1e-10, atol=1e-12)
    assert 1 <= len(be._workspaces) <= 3  # one per size of this H


# --------------------------------------------------------------------------- soak: kept workspaces, cycling
def test_kept_workspace_lives_no_longer_than_its_hessian():
    """A kept DAQP workspace holds its H weakly: once the caller's caches drop H, the workspace goes too.

    It used to hold H itself, so every Hessian the compiled engine's memos had let go stayed alive with its
    workspace (the filter's never repeat): resident memory grew by ~0.7 MB per 10,000 env steps."""
    import gc

    be = DaqpBackend()
    rng = np.random.default_rng(0)
    n, mA = 6, 3
    A = rng.normal(size=(mA, n))
    bl, bu = np.full(n + mA, -1.0), np.full(n + mA, 1.0)
    hessians = [np.eye(n) * (2.0 + k) for k in range(5)]
    for H in hessians:
        for _ in range(2):  # set up, then updated on the kept factor
            r = be.solve_prepared(H, rng.normal(size=n), A, bl, bu, None, lambda x: 0.0, keep_factor=True)
            assert r.ok
    assert len(be._workspaces) == 5
    kept = hessians[2]
    del H, r
    hessians.clear()
    gc.collect()
    assert [k[0] for k in be._workspaces] == [id(kept)]
    g = rng.normal(size=n)
    warm = be.solve_prepared(kept, g, A, bl, bu, None, lambda x: 0.0, keep_factor=True)
    cold = be.solve_prepared(kept, g, A, bl, bu, None, lambda x: 0.0)
    np.testing.assert_array_equal(warm.x, cold.x)  # the kept factor is a cold call's


def _cycling_qp() -> QP:
    """A QP DAQP cycles on (exit flag -2): a cycle of SafeWalk2 with step_x_max 0.6, infeasible (its worst row
    off by 54 in its units), H up to 1.6e6 and rows of norm up to 2500 (tests/data/daqp_cycling_qp.npz)."""
    from pathlib import Path

    d = np.load(Path(__file__).parent / "data" / "daqp_cycling_qp.npz")
    H, g, A, bl, bu = d["H"], d["g"], d["A"], d["bl"], d["bu"]
    n = H.shape[0]
    lb, ub = bl[n:].copy(), bu[n:].copy()
    lb[lb <= -1e30], ub[ub >= 1e30] = -np.inf, np.inf
    return QP(H, g, A, lb, ub, bl[:n], bu[:n])


def test_daqp_cycling_is_solved_again_rescaled():
    """DAQP's cycling on a badly scaled QP is answered by the same QP with H and g divided by max diag H:
    this one is then reported infeasible (what it is), its raw status saying how it was found."""
    import daqp

    from wpg_gym.qp.daqp import DAQP_INF

    qp = _cycling_qp()
    bu = np.concatenate([qp.ub_x, np.minimum(qp.ub, DAQP_INF)])
    bl = np.concatenate([qp.lb_x, np.maximum(qp.lb, -DAQP_INF)])
    sense = np.where(bl == bu, 5, 0).astype(np.intc)
    assert daqp.solve(qp.H, qp.g, qp.A, bu, bl, sense, primal_tol=1e-9, eps_prox=0.0)[2] == -2  # DAQP cycles
    r = DaqpBackend().solve(qp)
    assert r.status == "infeasible" and r.raw_status == "cycling; rescaled: infeasible" and r.x is None


def test_failed_cycle_measure_is_a_figure_or_an_explained_status():
    """solve_problem measures an infeasible (or numerically failed) cycle by phase 1: a finite figure with
    status "measured"; with measuring off, None and "not measured (...)"; never NaN."""
    from wpg_gym.forming import QPProblem
    from wpg_gym.solving import NOT_MEASURED, solve_problem

    qp = _cycling_qp()

    def problem():
        return QPProblem(qp.A, qp.lb, qp.ub, qp.lb_x, qp.ub_x, [], [], qp.H, qp.g)

    be = DaqpBackend()
    r = solve_problem(problem(), be)
    assert r.status == "infeasible" and r.phase1_status == "measured"
    assert np.isfinite(r.phase1_slack) and r.phase1_slack == pytest.approx(54.083, abs=1e-3)
    be.measure_infeasible = False
    r = solve_problem(problem(), be)
    assert r.phase1_slack is None and r.phase1_status == NOT_MEASURED
