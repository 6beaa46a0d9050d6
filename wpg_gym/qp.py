"""Quadratic-programming layer behind a small backend interface.

Problem form
------------
Every QP handled here is dense, numpy ``float64``::

    minimise    0.5 x'Hx + g'x
    subject to  lb_x <= x   <= ub_x        (simple bounds, n entries)
                lb   <= A x <= ub          (general rows, m entries, m may be 0)

* ``H`` is ``(n, n)`` symmetric positive (semi)definite, ``g`` is ``(n,)``.
* Bounds may be ``-inf`` / ``+inf`` (absent) and may be equal (an equality
  row, or a fixed variable when ``lb_x[i] == ub_x[i]``).
* ``H``, ``g`` and ``A`` must be finite; ``NaN`` is never allowed anywhere.

Accuracy contract
-----------------
Every backend checks the status code of its solver **and** then measures, by
itself, the worst absolute violation of all simple bounds and rows at the
returned ``x`` (:func:`max_violation`).  A result is ``ok`` only if the solver
reported success *and* that violation is ``<= 1e-9`` (plain absolute
difference, no scaling).  A "solved" answer that violates the hard rows by more
becomes status ``"inaccurate"`` with ``ok=False``.  Backends never raise for a
solver failure: they return a :class:`QPResult` with ``ok=False`` and one of the
statuses

    ``"solved"``, ``"infeasible"``, ``"max_iter"``, ``"inaccurate"``,
    ``"numerical_error"``, ``"nonfinite_input"``

(``QPResult.raw_status`` keeps the solver's own wording, e.g. ``"unbounded"``
or ``"nonconvex"``, both reported as ``"numerical_error"``.)

Invalid input
-------------
:meth:`QP.validate` raises :class:`ValueError` (naming the field) for wrong
shapes, ``NaN`` anywhere, ``inf`` in ``H``/``g``/``A`` and an asymmetric ``H``.
It is *not* called on the fast path.  ``Backend.solve`` does its own cheap
check instead and returns ``status="nonfinite_input"`` (``ok=False``, solver
not called) when ``H``, ``g`` or ``A`` holds ``NaN``/``inf`` or a bound holds
``NaN``: the solvers never see ``NaN``.  Crossed bounds (``lb > ub``) are
reported as ``"infeasible"`` without calling the solver.

Backends
--------
* :class:`DaqpBackend` (``"daqp"``): dense active set, one ``daqp.solve`` call
  per QP, needs a positive-definite ``H`` (a singular ``H`` is reported as
  ``"numerical_error"``; :mod:`wpg_gym.hierarchy` regularises such levels).
* :class:`OsqpBackend` (``"osqp"``): ADMM + polishing, one cached solver per
  problem structure, values updated in place and warm started.

:func:`make_backend` builds one by name; :func:`phase1_slack` measures by how
much infeasible hard rows are infeasible.
"""

from __future__ import annotations

import abc
import math
import sys
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Optional

import numpy as np

__all__ = [
    "STATUSES",
    "FEAS_TOL",
    "QP",
    "QPResult",
    "Backend",
    "DaqpBackend",
    "OsqpBackend",
    "make_backend",
    "max_violation",
    "phase1_slack",
    "BACKENDS",
]

#: Every status string a backend may return.
STATUSES = ("solved", "infeasible", "max_iter", "inaccurate", "numerical_error", "nonfinite_input")

#: Accuracy contract: worst absolute bound/row violation accepted as "solved".
FEAS_TOL = 1e-9

_perf_counter = time.perf_counter
_isfinite = math.isfinite
_add_reduce = np.add.reduce
_max_reduce = np.maximum.reduce
_count_nonzero = np.count_nonzero


# --------------------------------------------------------------------------- #
# Problem / result containers
# --------------------------------------------------------------------------- #
def _as_f64(a) -> np.ndarray:
    # Returns the very same object for a float64 ndarray (no copy).
    if type(a) is np.ndarray and a.dtype == np.float64:
        return a
    return np.asarray(a, dtype=np.float64)


@dataclass(eq=False)
class QP:
    """A dense QP ``min 0.5 x'Hx + g'x  s.t.  lb_x <= x <= ub_x, lb <= Ax <= ub``.

    ``A``, ``lb``, ``ub``, ``lb_x`` and ``ub_x`` may be ``None``: no general rows
    (``A`` becomes ``(0, n)``) and/or infinite bounds.  Array inputs are turned
    into ``float64`` arrays; ``float64`` ndarrays are kept as they are (no copy),
    so do not mutate them while a solve is running.
    """

    H: np.ndarray
    g: np.ndarray
    A: Optional[np.ndarray] = None
    lb: Optional[np.ndarray] = None
    ub: Optional[np.ndarray] = None
    lb_x: Optional[np.ndarray] = None
    ub_x: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        self.H = _as_f64(self.H)
        self.g = _as_f64(self.g)
        n = self.g.shape[0] if self.g.ndim == 1 else self.H.shape[0]
        self.A = np.zeros((0, n)) if self.A is None else _as_f64(self.A)
        m = self.A.shape[0] if self.A.ndim == 2 else 0
        self.lb = np.full(m, -np.inf) if self.lb is None else _as_f64(self.lb)
        self.ub = np.full(m, np.inf) if self.ub is None else _as_f64(self.ub)
        self.lb_x = np.full(n, -np.inf) if self.lb_x is None else _as_f64(self.lb_x)
        self.ub_x = np.full(n, np.inf) if self.ub_x is None else _as_f64(self.ub_x)

    @property
    def n(self) -> int:
        return self.g.shape[0]

    @property
    def m(self) -> int:
        return self.A.shape[0]

    def validate(self) -> "QP":
        """Check shapes and values; raise ``ValueError`` naming the bad field.

        Rejects: wrong shapes, ``NaN`` in any field, ``±inf`` in ``H``, ``g`` or
        ``A`` (infinite values are allowed only in the bounds) and an ``H`` that
        is not symmetric (the backends read different triangles of ``H``).
        Crossed bounds are *not* an input error (they make the QP infeasible).
        Returns ``self``.
        """
        if self.g.ndim != 1:
            raise ValueError(f"QP.g must be 1-D, got shape {self.g.shape}")
        n = self.g.shape[0]
        if self.H.shape != (n, n):
            raise ValueError(f"QP.H must have shape ({n}, {n}), got {self.H.shape}")
        if self.A.ndim != 2 or self.A.shape[1] != n:
            raise ValueError(f"QP.A must have shape (m, {n}), got {self.A.shape}")
        m = self.A.shape[0]
        for name, size in (("lb", m), ("ub", m), ("lb_x", n), ("ub_x", n)):
            arr = getattr(self, name)
            if arr.shape != (size,):
                raise ValueError(f"QP.{name} must have shape ({size},), got {arr.shape}")
        for name in ("H", "g", "A"):
            arr = getattr(self, name)
            if np.isnan(arr).any():
                raise ValueError(f"QP.{name} contains NaN")
            if not np.isfinite(arr).all():
                raise ValueError(f"QP.{name} contains inf (only bounds may be infinite)")
        for name in ("lb", "ub", "lb_x", "ub_x"):
            if np.isnan(getattr(self, name)).any():
                raise ValueError(f"QP.{name} contains NaN")
        scale = max(1.0, float(np.max(np.abs(self.H)))) if n else 1.0
        if n and float(np.max(np.abs(self.H - self.H.T))) > 1e-12 * scale:
            raise ValueError("QP.H must be symmetric")
        return self


@dataclass(eq=False)
class QPResult:
    """Outcome of one backend solve.

    ``x`` is ``None`` when no usable point exists (infeasible, numerical error,
    non-finite input); for ``"inaccurate"`` / ``"max_iter"`` it holds the
    solver's last point (``ok`` is still ``False``).  ``solve_time`` is the
    wall time (``time.perf_counter``) spent in the solver library calls
    (setup/update + solve).  ``max_violation`` is computed by us
    (:func:`max_violation`), ``inf`` if ``x`` is ``None``.  ``raw_status`` is the
    solver's own status wording (extra diagnostic field).
    """

    x: Optional[np.ndarray]
    status: str
    ok: bool
    iterations: int
    solve_time: float
    max_violation: float
    backend: str
    raw_status: str = ""


# --------------------------------------------------------------------------- #
# Helpers
# --------------------------------------------------------------------------- #
def max_violation(qp: QP, x: Optional[np.ndarray]) -> float:
    """Worst absolute violation of simple bounds and rows of ``qp`` at ``x``.

    ``0.0`` when everything holds, ``inf`` if ``x`` is ``None`` or not finite.
    """
    if x is None:
        return math.inf
    bl = np.concatenate((qp.lb_x, qp.lb))
    bu = np.concatenate((qp.ub_x, qp.ub))
    return _violation(np.asarray(x, dtype=np.float64), qp.A, bl, bu)


def _violation(x: np.ndarray, A: np.ndarray, bl: np.ndarray, bu: np.ndarray) -> float:
    """max(bl - [x; Ax], [x; Ax] - bu, 0) with the bounds already stacked."""
    if bl.shape[0] == 0:
        return 0.0
    z = np.concatenate((x, A @ x)) if A.shape[0] else x
    v = max(_max_reduce(bl - z), _max_reduce(z - bu))
    if v != v:  # NaN (non-finite x)
        return math.inf
    return float(v) if v > 0.0 else 0.0


def _nonfinite_data(H: np.ndarray, g: np.ndarray, A: np.ndarray) -> bool:
    """True if H, g or A holds NaN/inf.

    The sum of finite numbers is finite unless it overflows, and any NaN/inf
    term makes it non-finite, so one sum per array is an exact test up to
    overflow; an overflowing sum falls back to the element-wise test.
    """
    if _isfinite(_add_reduce(H, None) + _add_reduce(g) + _add_reduce(A, None)):
        return False
    return not (np.isfinite(H).all() and np.isfinite(g).all() and np.isfinite(A).all())


def _bounds_problem(bl: np.ndarray, bu: np.ndarray) -> Optional[str]:
    """Call only when ``(bl <= bu).all()`` failed: NaN bound or crossed bounds."""
    if np.isnan(bl).any() or np.isnan(bu).any():
        return "nonfinite_input"
    return "infeasible"


def _checked_input(qp: "QP", backend: str):
    """(lower, upper) bounds stacked [simple; rows], or the failed result for bad input.

    Non-finite H, g or A and NaN or crossed bounds never reach a solver.
    """
    if _nonfinite_data(qp.H, qp.g, qp.A):
        return _fail("nonfinite_input", backend, "H, g or A is not finite")
    bl = np.concatenate((qp.lb_x, qp.lb))
    bu = np.concatenate((qp.ub_x, qp.ub))
    if not (bl <= bu).all():
        status = _bounds_problem(bl, bu)
        return _fail(status, backend, "NaN bound" if status == "nonfinite_input" else "crossed bounds (lb > ub)")
    return bl, bu


def _fail(status: str, backend: str, raw: str, x=None, iterations: int = 0,
          solve_time: float = 0.0, viol: float = math.inf) -> QPResult:
    return QPResult(x, status, False, iterations, solve_time, viol, backend, raw)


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


# --------------------------------------------------------------------------- #
# Backend interface
# --------------------------------------------------------------------------- #
class Backend(abc.ABC):
    """A QP solver behind a uniform interface.

    ``solve`` never raises for a solver failure; it returns a
    :class:`QPResult` whose ``ok`` is ``True`` only when the solver reported
    success and :func:`max_violation` ``<= feas_tol`` (default ``1e-9``).
    """

    name: str = "backend"
    feas_tol: float = FEAS_TOL

    @abc.abstractmethod
    def solve(self, qp: QP) -> QPResult:  # pragma: no cover - interface
        ...


# --------------------------------------------------------------------------- #
# DAQP
# --------------------------------------------------------------------------- #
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

    def __init__(self, primal_tol: float = 1e-9, iter_limit: int = 10000,
                 eps_prox: float = 0.0, feas_tol: float = FEAS_TOL, **settings) -> None:
        import daqp  # imported lazily so the module loads without the solver

        self._solve = daqp.solve
        self.feas_tol = float(feas_tol)
        self.settings = dict(primal_tol=float(primal_tol), iter_limit=int(iter_limit),
                             eps_prox=float(eps_prox), **settings)

    def solve(self, qp: QP) -> QPResult:
        H = qp.H
        g = qp.g
        A = qp.A
        checked = _checked_input(qp, self.name)
        if isinstance(checked, QPResult):
            return checked
        bl, bu = checked
        np.minimum(bu, DAQP_INF, out=bu)
        np.maximum(bl, -DAQP_INF, out=bl)
        eq = bl == bu
        sense = None
        if _count_nonzero(eq):
            sense = eq.astype(np.intc)
            sense *= _DAQP_EQUALITY

        t0 = _perf_counter()
        x, _fval, flag, info = self._solve(H, g, A, bu, bl, sense, **self.settings)
        dt = _perf_counter() - t0

        status, raw = _DAQP_STATUS.get(flag, ("numerical_error", f"exitflag {flag}"))
        iters = int(info["iterations"])
        if status == "solved":
            viol = _violation(x, A, bl, bu)
            if viol <= self.feas_tol:
                return QPResult(x, "solved", True, iters, dt, viol, self.name, raw)
            return _fail("inaccurate", self.name, f"{raw}; max_violation {viol:.3g}",
                         x, iters, dt, viol)
        if status in ("max_iter",):
            return _fail(status, self.name, raw, x, iters, dt, _violation(x, A, bl, bu))
        return _fail(status, self.name, raw, None, iters, dt)


# --------------------------------------------------------------------------- #
# OSQP
# --------------------------------------------------------------------------- #
class _OsqpEntry:
    """One cached OSQP solver and the fixed sparsity pattern it was set up with."""

    __slots__ = ("solver", "n", "m", "maskH", "maskA", "h_flat", "h_comp",
                 "c_template", "a_pos", "a_flat", "a_comp", "P", "C",
                 "last_px", "last_ax")


def _build_pattern(H: np.ndarray, A: np.ndarray, base: Optional[_OsqpEntry]) -> _OsqpEntry:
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

    def __init__(self, eps_abs: float = 1e-7, eps_rel: float = 1e-7, polish: bool = True,
                 max_iter: int = 20000, warm_start: bool = True, feas_tol: float = FEAS_TOL,
                 max_cached: int = 8, fallback: Optional[dict] = None, **settings) -> None:
        import osqp  # imported lazily

        self._osqp = osqp
        self.feas_tol = float(feas_tol)
        self.polish = bool(polish)
        self.warm_start = bool(warm_start)
        self.max_cached = int(max_cached)
        self.settings = dict(verbose=False, eps_abs=float(eps_abs), eps_rel=float(eps_rel),
                             polishing=self.polish, max_iter=int(max_iter),
                             warm_starting=self.warm_start, **settings)
        # settings of the last-resort retry (see solve); {} or False disables it
        if fallback is None:
            fallback = {} if "rho" in settings else {"rho": 1.0}
        self.fallback = dict(fallback) if fallback else {}
        self._cache: "OrderedDict[tuple, _OsqpEntry]" = OrderedDict()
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

    def solve(self, qp: QP) -> QPResult:
        H = qp.H
        g = qp.g
        A = qp.A
        checked = _checked_input(qp, self.name)
        if isinstance(checked, QPResult):
            return checked
        l, u = checked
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
            return _fail("numerical_error", self.name, f"OSQP set-up error {code}",
                         solve_time=_perf_counter() - t0)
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
            return _fail("inaccurate", self.name, f"{raw}{why}; max_violation {viol:.3g}",
                         x, iters, dt, viol)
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
        if (float(np.max(np.abs(H @ xu + g), initial=0.0)) > 1e-9 * gscale
                or _violation(xu, A, l, u) > self.feas_tol):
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


# --------------------------------------------------------------------------- #
# Factory and phase 1
# --------------------------------------------------------------------------- #
BACKENDS = {"daqp": DaqpBackend, "osqp": OsqpBackend}


def make_backend(name: str, **kwargs) -> Backend:
    """Backend by name (``"daqp"`` or ``"osqp"``); ``kwargs`` go to its constructor."""
    cls = BACKENDS.get(name.lower()) if isinstance(name, str) else None
    if cls is None:
        raise ValueError(f"unknown QP backend {name!r}; allowed: {', '.join(sorted(BACKENDS))}")
    return cls(**kwargs)


def phase1_slack(A, lb, ub, lb_x, ub_x, backend: Backend, eps: float = 1e-6, prox_steps: int = 2):
    """Minimum total (L1) violation needed to make ``lb <= A x <= ub`` feasible.

    Simple bounds ``lb_x <= x <= ub_x`` stay hard.  Every finite row side gets
    its own slack ``s >= 0`` (``A_i x + s_lo >= lb_i``, ``A_i x - s_up <= ub_i``)
    and ``min sum(s)`` is solved as a QP with the small quadratic term
    ``eps/2 |z - z_c|^2`` (``z = (x, s)``) that makes ``H = eps I`` positive
    definite.  The centre ``z_c`` starts at 0 and is then moved to the last
    answer for ``prox_steps`` proximal-point steps, which removes the bias of
    the quadratic term (an LP is solved exactly by a few proximal steps; the
    first answer is off by at most ``eps/2 |z*|^2``).  ``eps`` is not taken
    tiny on purpose: with ``eps = 1e-9`` DAQP was observed to fail (cycling,
    undocumented exit flag 4) on MPC-sized phase-1 problems, with ``1e-6`` and
    one proximal step it matched an LP solver (HiGHS) to ~1e-14.

    Returns ``(total, per_row)``: ``per_row[i]`` is the violation of row ``i``
    at the phase-1 point, ``max(lb_i - A_i x, 0) + max(A_i x - ub_i, 0)``
    (for a row with crossed bounds this is at least ``lb_i - ub_i``), and
    ``total = per_row.sum()`` is the minimal total violation (unique, unlike
    the split between rows, which the L1 objective leaves free; use
    ``per_row.max()`` for the worst single row).  Returns ``(inf, nan...)`` when
    the box itself is empty (``lb_x > ub_x``) and ``(nan, nan...)`` if the
    phase-1 QP fails (it never raises for a solver failure).  The measure is
    taken at the phase-1 point clipped to the box; an ``"inaccurate"`` phase-1
    answer (e.g. OSQP's polishing failing on this degenerate, LP-like problem)
    is still used, since any box point gives an upper bound that is tight up
    to the solver's accuracy.
    """
    A = np.atleast_2d(np.asarray(A, dtype=np.float64))
    m, n = A.shape
    lb = np.full(m, -np.inf) if lb is None else np.asarray(lb, dtype=np.float64)
    ub = np.full(m, np.inf) if ub is None else np.asarray(ub, dtype=np.float64)
    lb_x = np.full(n, -np.inf) if lb_x is None else np.asarray(lb_x, dtype=np.float64)
    ub_x = np.full(n, np.inf) if ub_x is None else np.asarray(ub_x, dtype=np.float64)
    if m == 0:
        return 0.0, np.zeros(0)
    if np.any(lb_x > ub_x):
        return math.inf, np.full(m, np.nan)
    lo_rows = np.flatnonzero(np.isfinite(lb))
    up_rows = np.flatnonzero(np.isfinite(ub))
    k = lo_rows.size + up_rows.size
    N = n + k
    # Rows: [A_lo  I  0] z >= lb_lo ;  [A_up  0  -I] z <= ub_up
    Ap = np.zeros((k, N))
    Ap[: lo_rows.size, :n] = A[lo_rows]
    Ap[lo_rows.size:, :n] = A[up_rows]
    Ap[np.arange(lo_rows.size), n + np.arange(lo_rows.size)] = 1.0
    Ap[lo_rows.size + np.arange(up_rows.size), n + lo_rows.size + np.arange(up_rows.size)] = -1.0
    plb = np.concatenate((lb[lo_rows], np.full(up_rows.size, -np.inf)))
    pub = np.concatenate((np.full(lo_rows.size, np.inf), ub[up_rows]))
    zlb = np.concatenate((lb_x, np.zeros(k)))
    zub = np.concatenate((ub_x, np.full(k, np.inf)))
    H = eps * np.eye(N)
    c = np.concatenate((np.zeros(n), np.ones(k)))

    best = None
    z = None
    for step in range(1 + max(0, int(prox_steps))):
        g = c if z is None else c - eps * z
        res = backend.solve(QP(H, g, Ap, plb, pub, zlb, zub))
        if res.x is None or res.status not in ("solved", "inaccurate"):
            break
        z = res.x
        # The phase-1 QP is LP-like and often degenerate (OSQP's polishing may
        # then fail and leave ~1e-8 errors).  Any point of the box gives an
        # upper bound on the minimal violation: clip to the hard box, measure.
        x = np.minimum(np.maximum(z[:n], lb_x), ub_x)
        ax = A @ x
        per_row = np.maximum(lb - ax, 0.0) + np.maximum(ax - ub, 0.0)
        total = float(per_row.sum())
        converged = best is not None and best[0] - total <= 1e-12 * (1.0 + total)
        if best is None or total < best[0]:
            best = (total, per_row)
        if converged:
            break
    if best is None:
        return math.nan, np.full(m, np.nan)
    return best
