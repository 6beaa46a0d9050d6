"""OSQP backend (``"osqp"``): ADMM + polishing.

One cached solver per problem structure, values updated in place and warm
started (see :class:`OsqpBackend`).
"""

from __future__ import annotations

import sys
import time
from collections import OrderedDict

import numpy as np

from .problem import FEAS_TOL, QP, Backend, QPResult, _fail, _violation

__all__ = ["OsqpBackend"]

_perf_counter = time.perf_counter


class _NullWriter:
    """Text sink used to swallow OSQP's prints (see :class:`OsqpBackend`).

    ``written`` records whether anything but white space arrived since it was
    last cleared: with ``verbose=False`` OSQP only prints from ``update`` when
    the update failed (its return code is dropped by the Python wrapper).
    """

    written = False

    def write(self, s: str) -> int:
        if s and not s.isspace():
            self.written = True
        return len(s)

    def flush(self) -> None:
        pass


_SINK = _NullWriter()


class _OsqpEntry:
    """One cached OSQP solver and the fixed sparsity pattern it was set up with."""

    __slots__ = (
        "solver",
        "n",
        "m",
        "maskH",
        "maskA",
        "h_flat",
        "h_comp",
        "c_template",
        "a_pos",
        "a_flat",
        "a_comp",
        "P",
        "C",
        "last_px",
        "last_ax",
    )


def _build_pattern(H: np.ndarray, A: np.ndarray, base: _OsqpEntry | None) -> _OsqpEntry:
    """Fixed CSC patterns for triu(H) and C = [I; A] (union with ``base``)."""
    import scipy.sparse as sp

    n = H.shape[0]
    m = A.shape[0]
    maskH = np.triu(H != 0)
    maskH[np.diag_indices(n)] = True  # diagonal always present (stable under regularisation)
    maskA = A != 0
    if base is not None:
        maskH |= base.maskH
        maskA |= base.maskA
    e = _OsqpEntry()
    e.n, e.m, e.maskH, e.maskA = n, m, maskH, maskA

    # P: column-major traversal of the upper-triangular mask = CSC order.
    colsH, rowsH = np.nonzero(maskH.T)
    e.h_flat = rowsH * n + colsH
    e.h_comp = np.flatnonzero(np.triu(~maskH))
    indptrH = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(colsH, minlength=n), out=indptrH[1:])

    # C = [I; A]: in every column the identity entry (row j) comes first.
    colsA, rowsA = np.nonzero(maskA.T)
    counts = 1 + np.bincount(colsA, minlength=n)
    indptrC = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=indptrC[1:])
    nnzC = int(indptrC[-1])
    id_pos = indptrC[:-1]
    is_a = np.ones(nnzC, dtype=bool)
    is_a[id_pos] = False
    e.a_pos = np.flatnonzero(is_a)
    indicesC = np.empty(nnzC, dtype=np.int64)
    indicesC[id_pos] = np.arange(n)
    indicesC[e.a_pos] = n + rowsA
    e.a_flat = rowsA * n + colsA
    e.a_comp = np.flatnonzero(~maskA)
    e.c_template = np.zeros(nnzC)
    e.c_template[id_pos] = 1.0

    px = np.take(H, e.h_flat)
    cx = e.c_template.copy()
    cx[e.a_pos] = np.take(A, e.a_flat)
    # Built from (data, indices, indptr): scipy keeps explicit zeros, so the
    # pattern is exactly the mask above.
    e.P = sp.csc_matrix((px, rowsH.astype(np.int64), indptrH), shape=(n, n))
    e.C = sp.csc_matrix((cx, indicesC, indptrC), shape=(n + m, n))
    e.last_px = px
    e.last_ax = cx
    return e


_OSQP_STATUS = {
    1: "solved",  # OSQP_SOLVED
    2: "inaccurate",  # OSQP_SOLVED_INACCURATE
    3: "infeasible",  # OSQP_PRIMAL_INFEASIBLE
    4: "infeasible",  # OSQP_PRIMAL_INFEASIBLE_INACCURATE
    5: "numerical_error",  # OSQP_DUAL_INFEASIBLE (unbounded)
    6: "numerical_error",  # OSQP_DUAL_INFEASIBLE_INACCURATE
    7: "max_iter",  # OSQP_MAX_ITER_REACHED
    8: "max_iter",  # OSQP_TIME_LIMIT_REACHED
    9: "numerical_error",  # OSQP_NON_CVX
    10: "numerical_error",  # OSQP_SIGINT
    11: "numerical_error",  # OSQP_UNSOLVED
}
# OSQP polish status: 1 success, 2 no active set (polish skipped, not an error;
# see OsqpBackend._unconstrained_step), 0 not performed, -1 failed,
# -2 linear-system error.
_POLISH_OK = (1, 2)


class OsqpBackend(Backend):
    """ADMM solver OSQP 1.x with a per-structure solver cache.

    * Simple bounds are identity rows stacked over ``A``: ``C = [I; A]``,
      ``l = [lb_x; lb]``, ``u = [ub_x; ub]``; ``P`` is the upper triangle of ``H``.
    * **Fixed sparsity pattern.**  The pattern of ``triu(H)`` (diagonal always
      included) and of ``A`` is taken from the structural non-zeros (``!= 0``)
      of the dense matrices at set-up.  Entries of the pattern that are zero in
      a later call are stored as explicit zeros, so a problem whose non-zeros
      are a *subset* of the cached pattern reuses the solver.  A non-zero
      outside the pattern triggers a new set-up with the *union* pattern, so
      patterns only grow and settle (no set-up thrashing when coefficients
      cross zero).  The cache is keyed by ``(n, m)`` and holds at most
      ``max_cached`` solvers (LRU).
    * **Reuse.**  On a cache hit only values are updated (``q``, ``l``, ``u``;
      ``Px``/``Ax`` only when they changed, since a matrix update refactors the
      KKT system) and OSQP warm-starts from its previous iterate
      (``warm_starting``).  A new set-up for an already seen ``(n, m)`` is warm
      started from the last solution.  If a reused solver fails, the problem
      is solved once more from a cold set-up (a reused solver keeps the
      scaling, ``rho`` and iterate of earlier data).  An update that OSQP
      rejects (e.g. a new ``P`` making the KKT matrix not quasi-definite; the
      wrapper drops that return code, OSQP prints an error instead, which is
      how it is detected) leads to a fresh set-up, never to a solve of stale
      data.  After a failed solve the iterate is reset to zero; after a
      non-convexity error the solver is dropped.  A "max_iter" or
      "inaccurate" failure is retried once more with the ``fallback`` settings
      (default ``{"rho": 1.0}``; OSQP 1.1.3's adaptive rho was seen to stall
      for good on small degenerate problems that this solves at once).
      Counters: ``setups`` (solver set-ups), ``reuses`` (successful value
      updates) and ``retries``.
    * **Silence.**  With ``verbose=False`` OSQP 1.1.3 still prints, e.g.
      "Polishing not needed - no active set detected at optimal point" during
      ``solve`` and "ERROR in ..." lines on set-up/update failures.  These go
      through Python's ``sys.stdout`` (the bindings print via Python), not the
      C-level fd 1, so an ``os.dup2`` redirect would not catch them reliably;
      ``sys.stdout`` is swapped for a null sink around every OSQP call
      (process-wide for that instant: another thread printing at the same
      moment would lose its output).
    * **Accuracy.**  ``eps_abs``/``eps_rel`` drive ADMM; polishing (on by
      default) is what brings the hard rows to ``1e-9``.  When polishing finds
      no active constraint (``status_polish == 2``) the unconstrained
      minimiser ``-H^{-1} g`` replaces the ``eps``-accurate ADMM point if it is
      feasible and stationary (then it is the exact optimum).  If the polish status
      is a failure and the violation exceeds ``feas_tol`` the result is
      ``"inaccurate"``; a violation above ``feas_tol`` is always ``"inaccurate"``.
    """

    name = "osqp"

    def __init__(
        self,
        eps_abs: float = 1e-7,
        eps_rel: float = 1e-7,
        polish: bool = True,
        max_iter: int = 20000,
        warm_start: bool = True,
        feas_tol: float = FEAS_TOL,
        max_cached: int = 8,
        fallback: dict | None = None,
        **settings,
    ) -> None:
        import osqp  # imported lazily

        self._osqp = osqp
        self.feas_tol = float(feas_tol)
        self.polish = bool(polish)
        self.warm_start = bool(warm_start)
        self.max_cached = int(max_cached)
        self.settings = dict(
            verbose=False,
            eps_abs=float(eps_abs),
            eps_rel=float(eps_rel),
            polishing=self.polish,
            max_iter=int(max_iter),
            warm_starting=self.warm_start,
            **settings,
        )
        # settings of the last-resort retry (see solve); {} or False disables it
        if fallback is None:
            fallback = {} if "rho" in settings else {"rho": 1.0}
        self.fallback = dict(fallback) if fallback else {}
        self._cache: OrderedDict[tuple, _OsqpEntry] = OrderedDict()
        self._last: dict = {}  # (n, m) -> (x, y) of the last successful solve
        self.setups = 0
        self.reuses = 0
        self.retries = 0

    def clear_cache(self) -> None:
        """Forget all cached solvers (counters are kept)."""
        self._cache.clear()
        self._last.clear()

    # -- internals ---------------------------------------------------------
    def _setup(self, key, H, A, g, l, u, base, warm, extra=None):
        e = _build_pattern(H, A, base)
        solver = self._osqp.OSQP()
        settings = {**self.settings, **extra} if extra else self.settings
        out = sys.stdout
        sys.stdout = _SINK
        try:
            solver.setup(e.P, g, e.C, l, u, **settings)
            if warm and self.warm_start and key in self._last:
                xw, yw = self._last[key]
                solver.warm_start(x=xw, y=yw)
        finally:
            sys.stdout = out
        e.solver = solver
        self.setups += 1
        self._cache[key] = e
        self._cache.move_to_end(key)
        while len(self._cache) > self.max_cached:
            self._cache.popitem(last=False)
        return e

    def _update(self, e: _OsqpEntry, H, A, g, l, u) -> bool:
        """Update values in place; False if OSQP rejected the update."""
        kw = {"q": g, "l": l, "u": u}
        px = np.take(H, e.h_flat)
        if not np.array_equal(px, e.last_px):
            kw["Px"] = px
            e.last_px = px
        ax = e.c_template.copy()
        ax[e.a_pos] = np.take(A, e.a_flat)
        if not np.array_equal(ax, e.last_ax):
            kw["Ax"] = ax
            e.last_ax = ax
        out = sys.stdout
        sys.stdout = _SINK
        _SINK.written = False
        try:
            e.solver.update(**kw)
        finally:
            sys.stdout = out
        if _SINK.written:
            # e.g. "new KKT matrix is not quasidefinite": the solver kept its
            # old data, so solving now would answer the previous problem.
            return False
        self.reuses += 1
        return True

    def _solve(self, qp: QP, l: np.ndarray, u: np.ndarray) -> QPResult:
        H = qp.H
        g = qp.g
        A = qp.A
        key = (g.shape[0], A.shape[0])
        e = self._cache.get(key)
        reuse = e is not None and not (np.take(H, e.h_comp).any() or np.take(A, e.a_comp).any())
        warm_used = reuse or (self.warm_start and key in self._last)
        res = self._run(key, e, reuse, H, A, g, l, u, warm=True)
        if res.ok:
            return res
        # Retries (rare path):
        # 1. a reused solver keeps the Ruiz scaling, rho and iterate of an
        #    earlier problem, and a new set-up is warm started from the last
        #    solution of that size; when that fails (a false "dual infeasible"
        #    was observed for nearly flat directions) retry from a cold set-up;
        # 2. OSQP 1.1.3's adaptive rho was observed to stall for good (max_iter,
        #    far from the optimum) on small problems with fixed variables and
        #    equality rows, which the same set-up with rho=1 solves at once:
        #    retry a "max_iter"/"inaccurate" failure with ``fallback`` settings
        #    (never a non-convexity error: a larger rho can make the KKT matrix
        #    of a non-convex P factorisable and hide it).
        attempts = []
        if warm_used:
            attempts.append({})
        if self.fallback:
            attempts.append(self.fallback)
        for extra in attempts:
            if extra and res.status not in ("max_iter", "inaccurate"):
                break
            first = res
            self.retries += 1
            self._cache.pop(key, None)
            res = self._run(key, e, False, H, A, g, l, u, warm=False, extra=extra)
            res.solve_time += first.solve_time
            res.iterations += first.iterations
            if res.ok:
                break
        return res

    def _run(self, key, e, reuse, H, A, g, l, u, warm, extra=None) -> QPResult:
        n, m = key
        t0 = _perf_counter()
        try:
            if not (reuse and self._update(e, H, A, g, l, u)):
                self._cache.pop(key, None)
                e = self._setup(key, H, A, g, l, u, e, warm, extra)
            out = sys.stdout
            sys.stdout = _SINK
            try:
                res = e.solver.solve(raise_error=False)
            finally:
                sys.stdout = out
        except self._osqp.OSQPException as exc:  # set-up failure (e.g. non-convex P)
            self._cache.pop(key, None)
            code = exc.args[0] if exc.args else None
            return _fail("numerical_error", self.name, f"OSQP set-up error {code}", solve_time=_perf_counter() - t0)
        dt = _perf_counter() - t0

        info = res.info
        sv = int(info.status_val)
        iters = int(info.iter)
        status = _OSQP_STATUS.get(sv, "numerical_error")
        raw = str(info.status)
        if status == "solved":
            x = np.array(res.x)
            if int(info.status_polish) == 2:
                x = self._unconstrained_step(H, g, A, l, u, x)
            viol = _violation(x, A, l, u)
            if viol <= self.feas_tol:
                if self.warm_start:
                    self._last[key] = (x, np.array(res.y))
                return QPResult(x, "solved", True, iters, dt, viol, self.name, raw)
            polish = int(info.status_polish)
            why = "" if (not self.polish or polish in _POLISH_OK) else f"; polish failed (status_polish={polish})"
            self._reset(e, n, m)
            return _fail("inaccurate", self.name, f"{raw}{why}; max_violation {viol:.3g}", x, iters, dt, viol)
        if sv == 9:  # non-convex: the solver state is unusable
            self._cache.pop(key, None)
            return _fail(status, self.name, raw, None, iters, dt)
        self._reset(e, n, m)
        if status in ("inaccurate", "max_iter"):
            x = np.array(res.x)
            return _fail(status, self.name, raw, x, iters, dt, _violation(x, A, l, u))
        return _fail(status, self.name, raw, None, iters, dt)

    def _unconstrained_step(self, H, g, A, l, u, x_admm):
        """Exact answer when OSQP's polish found no active constraint.

        Polishing is then skipped and the ADMM point is only ``eps``-accurate.
        If the unconstrained minimiser ``-H^{-1} g`` is feasible (to
        ``feas_tol``) and stationary (``|Hx + g| <= 1e-9 (1 + |g|)``), it *is*
        the constrained optimum; otherwise the ADMM point is kept.
        """
        try:
            xu = np.linalg.solve(H, -g)
        except np.linalg.LinAlgError:
            return x_admm
        if not np.isfinite(xu).all():
            return x_admm
        gscale = 1.0 + float(np.max(np.abs(g), initial=0.0))
        if float(np.max(np.abs(H @ xu + g), initial=0.0)) > 1e-9 * gscale or _violation(xu, A, l, u) > self.feas_tol:
            return x_admm
        return xu

    def _reset(self, e: _OsqpEntry, n: int, m: int) -> None:
        """Zero the iterate after a failure so it does not poison the next warm start."""
        out = sys.stdout
        sys.stdout = _SINK
        try:
            e.solver.warm_start(x=np.zeros(n), y=np.zeros(n + m))
        except Exception:  # pragma: no cover - defensive: drop the solver instead
            self._cache.pop((n, m), None)
        finally:
            sys.stdout = out
