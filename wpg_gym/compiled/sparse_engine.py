"""The compiled engine whose solve is OSQP on the sparse (non-condensed) form (see :mod:`wpg_gym.sparse`)."""

from __future__ import annotations

from collections import OrderedDict
from typing import TYPE_CHECKING

import numpy as np

from ..forming import QPProblem
from ..gait import Horizon
from ..geometry import feet_corners, hull_halfplanes
from ..qp import Backend, OsqpBackend, QPResult
from ..qp.osqp_sparse import SparseOsqpSolver, SparseQP, SparseSolution
from ..solving import measure_failure, solve_problem
from . import kernels
from .engine import CompiledEngine
from .sparse_kernels import active_rows, cholesky, condensed_polish, sparse_cycle

if TYPE_CHECKING:
    from ..mpc import WalkingMPC

__all__ = ["SparseEngine"]

_EMPTY_PLAN = np.zeros((0, 6))


class SparseEngine(CompiledEngine):
    """The compiled engine whose solve is OSQP on the sparse form (see :mod:`wpg_gym.sparse`).

    solver: the :class:`~wpg_gym.qp.osqp_sparse.SparseOsqpSolver` (built
    with ``solver_settings``); the solutions of the last few solves are kept
    (by their X, which the plan holds) to warm start the cycle after the plan
    they made; failures: sparse solves that failed and went to the condensed
    path.
    """

    def __init__(self, mpc: WalkingMPC, **solver_settings) -> None:
        super().__init__(mpc)
        self._fused = None  # its own form and solve (OSQP on the sparse QP)
        self.A, self.B = np.ascontiguousarray(mpc.pred.A), np.ascontiguousarray(mpc.pred.B)
        self.solver = SparseOsqpSolver(**solver_settings)
        self._solutions: OrderedDict[int, tuple[np.ndarray, SparseSolution]] = OrderedDict()
        self._sparse: SparseQP | None = None
        self._warm: tuple[SparseSolution | None, int] = (None, 1)
        self._data: tuple = ()
        self._N = 0
        self._horizon: Horizon | None = None
        self.failures = 0  # sparse solves that failed (and went to the condensed path)

    def form(self, mpc: WalkingMPC, h: Horizon, p0: np.ndarray, args: tuple | None = None) -> tuple[QPProblem, tuple]:
        """The condensed QPProblem (as the compiled engine forms it) and, kept for solve, its sparse form."""
        problem, data = super().form(mpc, h, p0, args)
        self._data, self._N, self._horizon = (*self._condensed, p0), h.N, h
        self._sparse = self._sparse_qp(mpc, h, p0, problem)
        self._warm = self._warm_start(mpc)
        return problem, data

    def _sparse_qp(self, mpc: WalkingMPC, h: Horizon, p0: np.ndarray, problem: QPProblem) -> SparseQP:
        plan = mpc.plan
        rows_on, off = self._avoidance(mpc)
        obs = self._obstacle_arrays(mpc.obstacle_set)
        hull_k = h.hull_intervals if self.hull is not None else h.hull_intervals[:0]
        n_edges = self._hull_edges(mpc) if len(hull_k) else 0
        prop = mpc.targets.proposal
        out = sparse_cycle(
            self.A,
            self.B,
            self.omega,
            self.T,
            mpc.com,
            p0,
            h.yaw,
            h.step_start,
            h.step_frame_yaw,
            h.vref.ravel(),
            problem.lb_x,
            problem.ub_x,
            hull_k,
            n_edges,
            problem.A,
            problem.ub,
            self.w_v,
            self.w_zd,
            self.w_z,
            self.w_p,
            h.landing,
            np.zeros(2) if prop is None else prop,
            prop is not None,
            self.terminal,
            self.rest,
            rows_on,
            plan.com if plan is not None else _EMPTY_PLAN,
            plan is not None,
            off,
            float(mpc.time),
            obs,
            self.options(mpc, h),
        )
        Ar, Ac, Av, Pr, Pc, Pv, q, l, u, vcode, vcap, rcode, rcap = out
        N, M = h.N, h.M
        key = (
            N,
            M,
            tuple(hull_k.tolist()),
            n_edges,
            self.terminal,
            self.rest,
            len(obs[0]) if rows_on else 0,
            len(l),
            len(Av),
        )
        return SparseQP(key, len(q), 2 * N + 2 * M, Ar, Ac, Av, Pr, Pc, Pv, q, l, u, vcode, vcap, rcode, rcap)

    def _hull_edges(self, mpc: WalkingMPC) -> int:
        """The number of edges of the feet's hull (the condensed problem's first rows are its half-planes)."""
        return len(hull_halfplanes(feet_corners(mpc.feet, self.hull.half))[1])

    def _warm_start(self, mpc: WalkingMPC) -> tuple[SparseSolution | None, int]:
        """The solution the current plan came from, and the cycles since (None: a cold start)."""
        plan = mpc.plan
        if plan is None:
            return None, 1
        kept = self._solutions.get(id(plan.x))
        if kept is None or kept[0] is not plan.x:
            return None, 1
        return kept[1], max(1, mpc.cycle - plan.cycle)

    def solve(self, problem: QPProblem, backend: Backend) -> QPResult:
        """OSQP on the sparse form, its X checked on every row of the condensed problem (lazy ones too)."""
        clean = self._prepared[3]
        qp = self._sparse
        if qp is None or not clean or not isinstance(backend, OsqpBackend) or "solve" in backend.__dict__:
            return solve_problem(problem, backend)
        A = problem.A
        bl, bu = np.concatenate((problem.lb_x, problem.lb)), np.concatenate((problem.ub_x, problem.ub))
        lazy = problem.lazy

        def measure(x: np.ndarray) -> float:
            v = kernels.violation(x, A, bl, bu)
            for r in lazy:
                v = max(v, float(np.max(r.lb - r.A @ x, initial=0.0)))
            return v

        warm, off = self._warm
        polish = self._polisher(problem, qp) if self.solver.polish == "condensed" else None
        res, sol = self.solver.solve(qp, measure, warm, off, polish)
        if res.ok:
            self._keep(res.x, sol)
            return res
        if res.status == "infeasible":
            measure_failure(res, problem, lazy, backend)
            return res
        self.failures += 1
        fallback = solve_problem(problem, backend)
        fallback.solve_time += res.solve_time
        fallback.iterations += res.iterations
        return fallback

    def _polisher(self, problem: QPProblem, qp: SparseQP):
        """polish(v, y): the condensed problem solved on the active set the iterate guesses, or None.

        The rows the iterate (v, y) guesses active, written on X
        (:func:`~wpg_gym.compiled.sparse_kernels.active_rows`), are imposed as
        equalities and the condensed KKT system solved exactly
        (:func:`~wpg_gym.compiled.sparse_kernels.condensed_polish`); the answer
        stands when every multiplier has its sign (the caller measures
        feasibility). H's Cholesky factor is computed on the first call and
        kept on the horizon (H depends on it only: the engine's weights are fixed).
        """
        S, s, p0 = self._data
        H, g, nX, N, h = problem.H, problem.g, qp.nX, self._N, self._horizon
        rowptr = np.zeros(qp.m + 1, dtype=np.int64)
        np.cumsum(np.bincount(qp.A_rows, minlength=qp.m), out=rowptr[1:])

        def polish(v: np.ndarray, y: np.ndarray) -> np.ndarray | None:
            L = h.cache.get("sparse.chol")
            if L is None:
                try:
                    L = h.cache["sparse.chol"] = cholesky(H)
                except np.linalg.LinAlgError:  # H not positive definite: no exact polish
                    return None
            E, b, side = active_rows(qp.l, qp.u, v, y, qp.row_codes, nX, rowptr, qp.A_cols, qp.A_vals, S, s, p0, N)
            X, ok = condensed_polish(L, g, E, b, side)
            return X if ok else None

        return polish

    def _keep(self, x: np.ndarray, sol: SparseSolution) -> None:
        self._solutions[id(x)] = (x, sol)
        while len(self._solutions) > 8:
            self._solutions.popitem(last=False)
