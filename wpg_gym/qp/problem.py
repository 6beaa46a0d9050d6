"""The QP, its result, the accuracy contract and the input checks every backend shares.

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

Shapes are checked on every solve too (a few tuple comparisons): a field whose
shape does not fit (``H`` ``(n, n)``, ``g`` ``(n,)``, ``A`` ``(m, n)``, ``lb``/``ub``
``(m,)``, ``lb_x``/``ub_x`` ``(n,)``) makes ``Backend.solve`` raise
:class:`ValueError` naming the field, before any solver call.  This is the one
case where ``solve`` raises: a wrong shape is a programming error of the
caller, not a property of the problem data, and it must never reach DAQP,
which checks no shape and reads past the end of an array that is too short
(an ``A`` with one column too many gave a 3-entry ``x`` for a 2-variable QP,
its last entry read from beyond ``H`` and ``g``).

These checks are made once, in :meth:`Backend.solve`, before it hands the
problem to the backend's own :meth:`Backend._solve`.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["STATUSES", "FEAS_TOL", "QP", "QPResult", "Backend", "max_violation"]

#: Every status string a backend may return.
STATUSES = ("solved", "infeasible", "max_iter", "inaccurate", "numerical_error", "nonfinite_input")

#: Accuracy contract: worst absolute bound/row violation accepted as "solved".
FEAS_TOL = 1e-9

_isfinite = math.isfinite
_add_reduce = np.add.reduce
_max_reduce = np.maximum.reduce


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
    A: np.ndarray | None = None
    lb: np.ndarray | None = None
    ub: np.ndarray | None = None
    lb_x: np.ndarray | None = None
    ub_x: np.ndarray | None = None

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

    def validate(self) -> QP:
        """Check shapes and values; raise ``ValueError`` naming the bad field.

        Rejects: wrong shapes, ``NaN`` in any field, ``±inf`` in ``H``, ``g`` or
        ``A`` (infinite values are allowed only in the bounds) and an ``H`` that
        is not symmetric (the backends read different triangles of ``H``).
        Crossed bounds are *not* an input error (they make the QP infeasible).
        Returns ``self``.
        """
        n = _check_shapes(self)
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

    ``phase1_slack`` is by how much the hard rows failed
    (:func:`~wpg_gym.qp.phase1_slack`: the minimal total violation from
    :func:`wpg_gym.hierarchy.solve_hierarchy` by default, the minimal worst-row
    violation in the MPC's cycles) when the problem was infeasible and a caller
    measured it; ``0.0`` otherwise. ``None`` (never NaN) when it was not measured, and then
    ``phase1_status`` says why: ``"not measured"`` (``Backend.measure_infeasible`` off) or
    ``"failed: ..."`` (the phase-1 QP's own status); ``"measured"`` or ``"empty box"`` with a
    figure; ``""`` when nothing was to be measured.  A backend never measures it.  Every
    field is a plain attribute, present on every result (no ``getattr`` with a default needed).
    """

    x: np.ndarray | None
    status: str
    ok: bool
    iterations: int
    solve_time: float
    max_violation: float
    backend: str
    raw_status: str = ""
    phase1_slack: float | None = 0.0
    phase1_status: str = ""

    @classmethod
    def skipped(cls, backend: str = "none") -> QPResult:
        """The result of a cycle that was not solved (e.g. one following the committed plan).

        Status ``"skipped"`` (a caller's status, not one a backend returns, so
        not in :data:`STATUSES`), ``ok=False``, ``x=None``, 0 iterations, 0.0
        time and ``max_violation=inf``.
        """
        return cls(None, "skipped", False, 0, 0.0, math.inf, backend, "not solved")


# --------------------------------------------------------------------------- #
# Violation and input checks
# --------------------------------------------------------------------------- #
def max_violation(qp: QP, x: np.ndarray | None) -> float:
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


def _check_shapes(qp: QP) -> int:
    """Raise ``ValueError`` naming the first field whose shape does not fit; return ``n``.

    ``g`` is ``(n,)``, ``H`` ``(n, n)``, ``A`` ``(m, n)``, ``lb``/``ub`` ``(m,)`` and
    ``lb_x``/``ub_x`` ``(n,)``.  A handful of tuple comparisons: cheap enough for
    every solve (DAQP checks no shape; see the module docstring).
    """
    g = qp.g
    if g.ndim != 1:
        raise ValueError(f"QP.g must be 1-D, got shape {g.shape}")
    n = g.shape[0]
    if qp.H.shape != (n, n):
        raise ValueError(f"QP.H must have shape ({n}, {n}), got {qp.H.shape}")
    A = qp.A
    if A.ndim != 2 or A.shape[1] != n:
        raise ValueError(f"QP.A must have shape (m, {n}), got {A.shape}")
    m = A.shape[0]
    rows, cols = (m,), (n,)
    if qp.lb.shape != rows or qp.ub.shape != rows or qp.lb_x.shape != cols or qp.ub_x.shape != cols:
        for name, shape in (("lb", rows), ("ub", rows), ("lb_x", cols), ("ub_x", cols)):
            got = getattr(qp, name).shape
            if got != shape:
                raise ValueError(f"QP.{name} must have shape {shape}, got {got}")
    return n


def _nonfinite_data(H: np.ndarray, g: np.ndarray, A: np.ndarray) -> bool:
    """True if H, g or A holds NaN/inf.

    The sum of finite numbers is finite unless it overflows, and any NaN/inf
    term makes it non-finite, so one sum per array is an exact test up to
    overflow; an overflowing sum falls back to the element-wise test.
    """
    if _isfinite(_add_reduce(H, None) + _add_reduce(g) + _add_reduce(A, None)):
        return False
    return not (np.isfinite(H).all() and np.isfinite(g).all() and np.isfinite(A).all())


def _bounds_problem(bl: np.ndarray, bu: np.ndarray) -> str | None:
    """Call only when ``(bl <= bu).all()`` failed: NaN bound or crossed bounds."""
    if np.isnan(bl).any() or np.isnan(bu).any():
        return "nonfinite_input"
    return "infeasible"


def _checked_input(qp: QP, backend: str):
    """(lower, upper) bounds stacked [simple; rows], or the failed result for bad input.

    Non-finite H, g or A and NaN or crossed bounds never reach a solver; a
    wrong shape raises ``ValueError`` (see :func:`_check_shapes`).
    """
    _check_shapes(qp)
    if _nonfinite_data(qp.H, qp.g, qp.A):
        return _fail("nonfinite_input", backend, "H, g or A is not finite")
    bl = np.concatenate((qp.lb_x, qp.lb))
    bu = np.concatenate((qp.ub_x, qp.ub))
    if not (bl <= bu).all():
        status = _bounds_problem(bl, bu)
        return _fail(status, backend, "NaN bound" if status == "nonfinite_input" else "crossed bounds (lb > ub)")
    return bl, bu


def _fail(
    status: str, backend: str, raw: str, x=None, iterations: int = 0, solve_time: float = 0.0, viol: float = math.inf
) -> QPResult:
    return QPResult(x, status, False, iterations, solve_time, viol, backend, raw)


# --------------------------------------------------------------------------- #
# Backend interface
# --------------------------------------------------------------------------- #
class Backend(abc.ABC):
    """A QP solver behind a uniform interface.

    ``solve`` never raises for a solver failure; it returns a
    :class:`QPResult` whose ``ok`` is ``True`` only when the solver reported
    success and :func:`max_violation` ``<= feas_tol`` (default ``1e-9``).
    It raises :class:`ValueError` for a wrong shape (a programming error).

    ``solve`` is a template: it makes the shared input checks (see the module
    docstring) once and only then calls the backend's :meth:`_solve`, which is
    all a backend implements.
    """

    name: str = "backend"
    feas_tol: float = FEAS_TOL
    #: whether the MPC measures an infeasible cycle by phase 1 (``phase1_slack``; a QP as large again, the
    #: cost of a failed cycle in a crowd): set False on an instance to leave it unmeasured (``phase1_slack``
    #: None, ``phase1_status`` "not measured")
    measure_infeasible: bool = True

    def solve(self, qp: QP) -> QPResult:
        """Solve ``qp``; bad input is answered here without calling the solver."""
        checked = _checked_input(qp, self.name)
        if isinstance(checked, QPResult):
            return checked
        return self._solve(qp, *checked)

    @abc.abstractmethod
    def _solve(self, qp: QP, bl: np.ndarray, bu: np.ndarray) -> QPResult:  # pragma: no cover - interface
        """Solve a checked ``qp``: ``H``, ``g``, ``A`` finite, ``bl <= bu`` with no ``NaN``.

        ``bl``/``bu`` are the bounds stacked ``[lb_x; lb]`` / ``[ub_x; ub]``,
        fresh arrays that the backend may change in place.
        """
