"""DAQP backend (``"daqp"``): dense active set, one ``daqp.solve`` call per QP.

It needs a positive-definite ``H``: a singular ``H`` is reported as
``"numerical_error"``; :mod:`wpg_gym.hierarchy` regularises such levels.
"""

from __future__ import annotations

import collections
import time
import weakref
from collections.abc import Callable

import numpy as np

from .problem import FEAS_TOL, QP, Backend, QPResult, _fail, _violation

__all__ = ["DaqpBackend", "DAQP_INF"]

_perf_counter = time.perf_counter
_count_nonzero = np.count_nonzero

# DAQP exit flags (daqp C API, DAQP_EXIT_*):
#   2 soft optimal, 1 optimal, -1 infeasible, -2 cycling, -3 unbounded,
#   -4 iteration limit, -5 nonconvex (Cholesky of H failed), -6 overdetermined
#   initial working set (inconsistent equalities), -7 time limit.
_DAQP_STATUS = {
    1: ("solved", "optimal"),
    # Soft-optimal only arises with soft constraints (sense 8), which we never
    # set; treat it like "optimal" and let the violation check decide.
    2: ("solved", "soft optimal"),
    -1: ("infeasible", "infeasible"),
    -2: ("numerical_error", "cycling"),
    -3: ("numerical_error", "unbounded"),
    -4: ("max_iter", "iteration limit"),
    -5: ("numerical_error", "nonconvex (H not positive definite)"),
    # DAQP returns -6 when the equalities it puts in the initial working set
    # are inconsistent, i.e. the equality constraints cannot hold together.
    -6: ("infeasible", "overdetermined initial working set (inconsistent equalities)"),
    -7: ("max_iter", "time limit"),
}

#: DAQP's own "infinity" (DAQP_INF): bounds at or beyond it are treated as absent.
DAQP_INF = 1e30
#: DAQP sense code: DAQP_ACTIVE (1) | DAQP_IMMUTABLE (4) = 5, documented as "equality".
_DAQP_EQUALITY = 5


class DaqpBackend(Backend):
    """Dense active-set solver DAQP (``daqp.solve``), one call per solve.

    Conventions (checked against ``help(daqp.solve)`` and the DAQP sources):

    * Simple bounds are the first ``n`` entries of ``bupper``/``blower`` and ``A``
      holds only the general rows.
    * Infinite bounds are clipped to ``±1e30`` (``DAQP_INF``): DAQP treats
      values at or beyond it as "no bound", and clipping keeps ``inf`` out of its
      internal arithmetic (row scaling, equality reduction).
    * ``lb == ub`` (rows and fixed variables) is passed with ``sense=5``
      (ACTIVE|IMMUTABLE, DAQP's documented equality code): the constraint starts
      in the working set and is never dropped, so it holds to machine precision
      and the active set cannot flip between its two coinciding sides.  Crossed
      bounds never reach DAQP (with sense 5 it would only enforce the upper
      value); they are reported "infeasible" up front.
    * ``eps_prox=0`` by default: DAQP's automatic proximal mode for a singular
      ``H`` was observed to stop early with a clearly sub-optimal "optimal"
      answer when ``H`` is small in scale, so a non positive-definite ``H`` is
      reported as ``"numerical_error"`` (raw ``"nonconvex"``) instead.  The
      hierarchy layer regularises singular levels itself.

    Extra keyword arguments are passed to ``daqp.solve`` as settings.
    """

    name = "daqp"

    def __init__(
        self,
        primal_tol: float = 1e-9,
        iter_limit: int = 10000,
        eps_prox: float = 0.0,
        feas_tol: float = FEAS_TOL,
        **settings,
    ) -> None:
        import daqp  # imported lazily so the module loads without the solver

        self._daqp_solve = daqp.solve
        self._daqp_model = daqp.Model
        #: DAQP workspaces that hold the factor of a Hessian the caller will pass again (see solve_prepared)
        self._workspaces: collections.OrderedDict = collections.OrderedDict()
        self.feas_tol = float(feas_tol)
        self.settings = dict(
            primal_tol=float(primal_tol), iter_limit=int(iter_limit), eps_prox=float(eps_prox), **settings
        )

    def _solve(self, qp: QP, bl: np.ndarray, bu: np.ndarray) -> QPResult:
        A = qp.A
        np.minimum(bu, DAQP_INF, out=bu)
        np.maximum(bl, -DAQP_INF, out=bl)
        eq = bl == bu
        sense = None
        if _count_nonzero(eq):
            sense = eq.astype(np.intc)
            sense *= _DAQP_EQUALITY
        return self.solve_prepared(qp.H, qp.g, A, bl, bu, sense, lambda x: _violation(x, A, bl, bu))

    def solve_prepared(
        self,
        H: np.ndarray,
        g: np.ndarray,
        A: np.ndarray,
        bl: np.ndarray,
        bu: np.ndarray,
        sense: np.ndarray | None,
        measure: Callable[[np.ndarray], float],
        keep_factor: bool = False,
    ) -> QPResult:
        """One DAQP call on inputs already checked and stacked (the compiled engine's thin path).

        bl / bu: [simple; rows], clipped to ±DAQP_INF; sense: 5 on equalities
        (or None); measure(x): the worst violation of every bound and row at
        x, checked against feas_tol as in :meth:`solve`.

        keep_factor: ``H`` is a structural matrix the caller keeps unchanged and
        will pass again (the compiled engine's Hessian cached with its horizon):
        DAQP's workspace for it is kept, so that its factor (the Cholesky factor
        and its inverse, about two thirds of a cold call) is computed once; the
        next call with the same ``H`` object and the same sizes only updates the
        gradient, the rows, the bounds and the senses. The answer is DAQP's on
        the same data: the factor is the one a cold call computes.

        Cycling (exit flag -2) is answered by one more cold call on the same QP with H and g divided by
        max diag H (the same minimiser): DAQP was seen to cycle on badly scaled infeasible QPs (a faster
        robot's, ``step_x_max`` 0.6: H up to 1.6e6, rows of norm 2500) that it then reports infeasible.
        The raw status says so ("cycling; rescaled: infeasible").
        """
        t0 = _perf_counter()
        if keep_factor:
            x, flag, iters = self._solve_kept(H, g, A, bl, bu, sense)
        else:
            x, _fval, flag, info = self._daqp_solve(H, g, A, bu, bl, sense, **self.settings)
            iters = info["iterations"]
        note = ""
        if flag == -2:
            scale = float(np.max(np.diag(H)))
            if 0.0 < scale < np.inf and scale != 1.0:
                x, _fval, flag, info = self._daqp_solve(H / scale, g / scale, A, bu, bl, sense, **self.settings)
                iters += info["iterations"]
                note = "cycling; rescaled: "
        dt = _perf_counter() - t0
        status, raw = _DAQP_STATUS.get(flag, ("numerical_error", f"exitflag {flag}"))
        raw = note + raw
        iters = int(iters)
        if status == "solved":
            viol = float(measure(x))
            if viol <= self.feas_tol:
                return QPResult(x, "solved", True, iters, dt, viol, self.name, raw)
            return _fail("inaccurate", self.name, f"{raw}; max_violation {viol:.3g}", x, iters, dt, viol)
        if status in ("max_iter",):
            return _fail(status, self.name, raw, x, iters, dt, float(measure(x)))
        return _fail(status, self.name, raw, None, iters, dt)

    def __getstate__(self) -> dict:
        """Pickled without the kept workspaces (C objects; rebuilt on first use)."""
        state = dict(self.__dict__)
        state["_workspaces"] = collections.OrderedDict()
        return state

    #: DAQP workspaces kept (one per structural Hessian and sizes; the oldest is dropped)
    KEPT_WORKSPACES = 128

    def _solve_kept(self, H, g, A, bl, bu, sense) -> tuple[np.ndarray, int, int]:
        """Solve on a kept DAQP workspace of this H (see solve_prepared): (x, exit flag, iterations).

        A workspace lives as long as its H: it holds a weak reference to H (DAQP's model is set up on a
        copy, since it keeps its arrays), and is dropped when the caller's caches release H. Holding H
        itself kept every Hessian the compiled engine's memos had let go (a filter's, never repeating),
        with its DAQP workspace, until KEPT_WORKSPACES of them were held: resident memory grew by about
        0.7 MB per 10,000 env steps.
        """
        n, mA, m = H.shape[0], A.shape[0], bu.shape[0]
        if sense is None:
            sense = np.zeros(m, dtype=np.intc)
        # DAQP's update ignores an array of another size without a word: every size is part of the key
        key = (id(H), n, mA, m)
        kept = self._workspaces.get(key)
        if kept is None or kept[0]() is not H:
            model = self._daqp_model()
            model.settings = self.settings
            flag, _ = model.setup(H.copy(), g, A, bu, bl, sense)
            if flag < 0:
                return np.full(n, np.nan), int(flag), 0
            self._workspaces[key] = (weakref.ref(H, _dropper(self._workspaces, key)), model)
            if len(self._workspaces) > self.KEPT_WORKSPACES:
                self._workspaces.popitem(last=False)
        else:
            model = kept[1]
            self._workspaces.move_to_end(key)
            if mA:
                flag = model.update(f=g, A=A, bupper=bu, blower=bl, sense=sense)
            else:
                flag = model.update(f=g, bupper=bu, blower=bl, sense=sense)
            if flag < 0:
                return np.full(n, np.nan), int(flag), 0
        x, _fval, flag, info = model.solve()
        return x, int(flag), info["iterations"]


def _dropper(workspaces: collections.OrderedDict, key: tuple) -> Callable:
    """The weak reference's callback: drops the workspace of a Hessian nothing holds any more."""

    def drop(ref: weakref.ref) -> None:
        kept = workspaces.get(key)
        if kept is not None and kept[0] is ref:
            del workspaces[key]

    return drop
