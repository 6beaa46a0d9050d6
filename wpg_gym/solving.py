"""Solving one cycle's QPProblem: the hierarchy, lazy rows, and the measure of a failure (§4).

The hard rows and the soft levels go to :mod:`wpg_gym.hierarchy` (one QP
for one soft level, a lexicographic cascade for more). Lazy rows (far
obstacles, screened) are then checked on the solution; the violated ones
are added and the problem solved again, so an accepted solution satisfies
every row. An infeasible hard level is measured by a phase-1 QP
(``phase1_slack`` of the result: the least relaxation of every hard row that
makes them hold, the worst row's violation, L∞); measuring never raises.
"""

from __future__ import annotations

import numpy as np

from .forming import QPProblem
from .hierarchy import solve_hierarchy, solve_qp_level
from .qp import Backend, QPResult, phase1_measure
from .tasks import Rows

__all__ = ["solve_problem", "phase1_of", "measure_failure"]

#: the phase-1 status of a failed cycle the backend was told not to measure (Backend.measure_infeasible)
NOT_MEASURED = "not measured (Backend.measure_infeasible is off)"
#: the failed statuses measured by phase 1: a numerical error may hide an infeasible problem (DAQP reports
#: some badly scaled infeasible QPs as cycling), and the measure tells the two apart
MEASURED_STATUSES = ("infeasible", "numerical_error")

#: how an infeasible cycle is measured (qp.phase1_slack): the worst row's violation, one shared slack
PHASE1_NORM = "linf"
#: a lazy row counts as violated beyond this (absolute)
LAZY_TOL = 1e-12


def _solve_once(problem: QPProblem, backend: Backend) -> QPResult:
    p = problem
    if p.H is not None:
        return solve_qp_level(p.H, p.g, p.A, p.lb, p.ub, p.lb_x, p.ub_x, backend)
    return solve_hierarchy(p.n, [(p.A, p.lb, p.ub)], p.lb_x, p.ub_x, p.soft, backend, phase1_norm=PHASE1_NORM)


def _violated(lazy: list[Rows], x: np.ndarray) -> tuple[list[tuple[np.ndarray, np.ndarray, np.ndarray]], list[Rows]]:
    """(violated rows to add, rows still lazy)."""
    added, remaining = [], []
    for r in lazy:
        v = r.A @ x
        bad = (v < r.lb - LAZY_TOL) | (v > r.ub + LAZY_TOL)
        if bad.any():
            added.append((r.A[bad], r.lb[bad], r.ub[bad]))
            if not bad.all():
                keep = ~bad
                remaining.append(Rows(r.A[keep], r.lb[keep], r.ub[keep], lazy=True, label=r.label))
        else:
            remaining.append(r)
    return added, remaining


def solve_problem(problem: QPProblem, backend: Backend) -> QPResult:
    """Solve a cycle's problem; lazy rows violated by the solution are added and it is solved again.

    Adds the violated lazy rows to ``problem`` (so it describes what was
    solved). An infeasible hard level gets ``phase1_slack`` measured on
    every hard row, the lazy ones included.
    """
    res = _solve_once(problem, backend)
    total, iters = res.solve_time, res.iterations
    lazy = list(problem.lazy)
    while res.ok and lazy:
        added, lazy = _violated(lazy, res.x)
        if not added:
            break
        for A, lb, ub in added:
            problem.add_rows(A, lb, ub)
        res = _solve_once(problem, backend)
        total += res.solve_time
        iters += res.iterations
    res.solve_time, res.iterations = total, iters
    if not res.ok and not res.phase1_status:
        measure_failure(res, problem, lazy, backend)
    return res


def measure_failure(res: QPResult, problem: QPProblem, lazy: list[Rows], backend: Backend) -> None:
    """Set ``phase1_slack`` and ``phase1_status`` of a failed result (:data:`MEASURED_STATUSES`): the measure
    (:func:`phase1_of`), or None and why not (never NaN). Other failures keep slack 0.0 and status ""."""
    if res.status not in MEASURED_STATUSES:
        return
    if not backend.measure_infeasible:
        res.phase1_slack, res.phase1_status = None, NOT_MEASURED
    else:
        res.phase1_slack, res.phase1_status = phase1_of(problem, lazy, backend)


def phase1_of(problem: QPProblem, lazy: list[Rows], backend: Backend) -> tuple[float | None, str]:
    """By how much the hard rows of an infeasible problem (and its lazy rows) fail: the least amount t by
    which relaxing every row makes them hold (the worst row's violation, L∞, ``phase1_slack(norm="linf")``:
    a QP of n + 1 variables; the L1 total, a slack per row, cost 15 ms per failed cycle with obstacles, half
    of an env step's time on SafeWalk2 with a greedy policy). (slack, status) as
    :func:`~wpg_gym.qp.phase1_measure` gives them: None and why, if that fails too."""
    A_all = np.vstack([problem.A] + [r.A for r in lazy]) if lazy else problem.A
    lb_all = np.concatenate([problem.lb] + [r.lb for r in lazy]) if lazy else problem.lb
    ub_all = np.concatenate([problem.ub] + [r.ub for r in lazy]) if lazy else problem.ub
    return phase1_measure(A_all, lb_all, ub_all, problem.lb_x, problem.ub_x, backend, norm=PHASE1_NORM)
