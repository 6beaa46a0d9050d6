"""Lexicographic hierarchical least squares on top of :mod:`wpg_gym.qp`.

Formulation
-----------
* **Hard level.**  All hard rows ``lb <= A x <= ub`` (any number of blocks,
  stacked) and the simple bounds ``lb_x <= x <= ub_x`` go into every QP as
  constraints.  They must hold to ``1e-9`` (the :mod:`wpg_gym.qp` accuracy
  contract).
* **Soft levels.**  Level ``k`` is a list of :class:`Objective` terms, summed::

      f_k(x) = sum_j  1/2 | W_j (A_j x - b_j) |^2,   W_j = gain_j (scalar or per-row)

  Levels are solved as a strict lexicographic cascade: level 1 minimises
  ``f_1`` subject to the hard rows; level ``k+1`` minimises ``f_{k+1}``
  subject to the hard rows *and* every higher level held at its optimum.
  Holding a least-squares level at its optimum is done by fixing
  ``W_k A_k x = W_k A_k x_k*``: the optimal "image" ``W_k A_k x*`` of a least
  squares level is unique over the (convex) feasible set, so this keeps the
  optimal value exactly.  The rows actually added are an orthonormal basis of
  the new part of the row space of ``W_k A_k`` (same constraint set, but
  linearly independent and well conditioned).  Once the held rows span all
  of ``R^n`` the remaining levels cannot move ``x`` and are not solved.
* **One soft level** (the common case) is a single QP with
  ``H = sum_j A_j' W_j^2 A_j`` and ``g = -sum_j A_j' W_j^2 b_j``.
  :func:`solve_qp_level` accepts a precomputed ``H``/``g`` (e.g. cached per
  gait phase) and skips everything else.

Conditioning and singular levels
--------------------------------
Each level's ``(H, g)`` is divided by ``max(diag(H))`` (same minimiser, makes
the solver tolerances scale free).  ``regularization`` (default ``0``) is an
absolute ``regularization * I`` added to the *last* level's ``H`` only (the
earlier levels are held by their image, where a regulariser would only bias the
held value).  If a level's normalised ``H`` is still not safely positive
definite (Cholesky fails or a pivot is below ``1e-10``) then ``1e-9 * I`` (in
normalised units, i.e. ``1e-9 * max(diag(H))``) is added: DAQP requires a
positive-definite ``H`` (its pivot threshold is ``~4e-11``).  The level is then
re-solved with the same ``H`` and the regulariser re-centred at the last answer
(``g - 1e-9 * x_k``): proximal-point steps, at most ``PROX_MAX_STEPS``, until a
step moves ``x`` by less than ``1e-12 (1 + |x|)``.  The first solve is off the
level's optimum by ``O(1e-9 |x| / sigma^2)`` along a direction with (normalised)
curvature ``sigma^2``; each step shrinks that by ``1e-9 / (sigma^2 + 1e-9)``, so
the level's optimal value -- and the image that is held for the lower levels --
is kept to rounding error while the free directions stay near the first
answer.  The amount added is reported in
:attr:`LevelResult.added_regularization`.

Solver failures never raise.  If the first QP (hard rows + level 1) is
infeasible, :func:`wpg_gym.qp.phase1_slack` measures by how much the hard rows
are infeasible; the result has ``ok=False``, ``status="infeasible"`` and
``phase1_slack`` set (it is ``0.0`` on every other result).  If a later level
fails, ``x`` is the solution of the last successful level (it satisfies the
hard rows), ``ok=False`` and ``status`` is the failing level's status (an
"infeasible" later level, which can only be numerical, is reported as
``"numerical_error"``).  The result, :class:`HierarchyResult`, is a
:class:`~wpg_gym.qp.QPResult` (``max_violation`` over the hard rows and
simple bounds, ``backend``, ``phase1_slack``) with the per-level results added.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg.lapack import dpotrf

from .qp import QP, Backend, QPResult, make_backend, max_violation, phase1_slack

__all__ = [
    "Objective",
    "Constraints",
    "LevelResult",
    "HierarchyResult",
    "objective_terms",
    "stack_constraints",
    "condition_hessian",
    "solve_qp_level",
    "solve_hierarchy",
]

#: Pivot threshold (relative to max(diag H)) below which H is treated as singular.
PIVOT_TOL = 1e-10
#: Regularisation (relative to max(diag H)) added to a singular level.
SINGULAR_REG = 1e-9
#: Proximal-point steps after regularising a singular level: at most this many,
#: stopping once a step moves x by less than PROX_TOL * (1 + |x|_inf).
PROX_MAX_STEPS = 6
PROX_TOL = 1e-12
#: Relative singular-value threshold for the row space of a held level.
RANK_TOL = 1e-10
#: When a solver calls a lower, singular level infeasible (x_prev itself is feasible: a numerical failure
#: of the LDP's factor of H + SINGULAR_REG·I, seen with DAQP), the level is solved once more with this
#: regulariser (relative) and up to RETRY_PROX_STEPS proximal steps, which remove its bias.
RETRY_REG = 1e-4
RETRY_PROX_STEPS = 40


@dataclass(eq=False)
class Objective:
    """``gain^2/2 * |A x - b|^2``; ``gain`` is a scalar or one gain per row.

    With per-row gains ``w`` the term is ``1/2 * sum_i w_i^2 (A_i x - b_i)^2``.
    """

    A: np.ndarray
    b: np.ndarray
    gain: float | np.ndarray = 1.0

    def __post_init__(self) -> None:
        self.A = np.atleast_2d(np.asarray(self.A, dtype=np.float64))
        self.b = np.asarray(self.b, dtype=np.float64).reshape(-1)
        if self.b.shape[0] != self.A.shape[0]:
            raise ValueError(f"Objective.b must have {self.A.shape[0]} entries, got {self.b.shape[0]}")
        if np.ndim(self.gain) == 0:
            self.gain = float(self.gain)
        else:
            self.gain = np.asarray(self.gain, dtype=np.float64).reshape(-1)
            if self.gain.shape[0] != self.A.shape[0]:
                raise ValueError(f"Objective.gain must be a scalar or have {self.A.shape[0]} entries")

    def weighted(self):
        """``(W A, W b)`` with ``W = diag(gain)``."""
        return _weighted(self)

    def value(self, x: np.ndarray) -> float:
        """``1/2 |W (A x - b)|^2``."""
        return _objective_value(self, x)


def _weighted(obj):
    """``(W A, W b)`` of any object with ``A``, ``b`` and ``gain`` attributes."""
    A = np.asarray(obj.A, dtype=np.float64)
    if A.ndim == 1:
        A = A[None, :]
    b = np.asarray(obj.b, dtype=np.float64).reshape(-1)
    gain = obj.gain
    if np.ndim(gain) == 0:
        w = float(gain)
        return w * A, w * b
    w = np.asarray(gain, dtype=np.float64).reshape(-1)
    return w[:, None] * A, w * b


def _objective_value(obj, x: np.ndarray) -> float:
    WA, Wb = _weighted(obj)
    r = WA @ x - Wb
    return 0.5 * float(r @ r)


@dataclass(eq=False)
class Constraints:
    """General hard rows ``lb <= A x <= ub`` (``lb``/``ub`` may be infinite)."""

    A: np.ndarray
    lb: np.ndarray
    ub: np.ndarray

    def __post_init__(self) -> None:
        self.A = np.atleast_2d(np.asarray(self.A, dtype=np.float64))
        m = self.A.shape[0]
        self.lb = np.broadcast_to(np.asarray(self.lb, dtype=np.float64), (m,))
        self.ub = np.broadcast_to(np.asarray(self.ub, dtype=np.float64), (m,))


@dataclass(eq=False)
class LevelResult:
    """Outcome of one soft level of the cascade."""

    level: int
    status: str
    ok: bool
    iterations: int
    solve_time: float
    objective: float  # level objective at this level's solution (nan if none)
    added_regularization: float = 0.0  # absolute multiple of I added to H
    qp: QPResult | None = None  # None when the level needed no solve
    note: str = ""


@dataclass(eq=False)
class HierarchyResult(QPResult):
    """Outcome of :func:`solve_hierarchy`: a :class:`~wpg_gym.qp.QPResult` of the whole cascade.

    ``solve_time`` is total wall time and ``iterations`` the sum over the
    levels.  ``max_violation`` is the worst violation of the hard rows and
    simple bounds at ``x`` (``inf`` if ``x`` is ``None``), ``backend`` the
    backend's name and ``raw_status`` the raw status of the last QP solved
    (the failing one on failure).  ``phase1_slack`` is the minimal total
    violation of the hard rows when the first level is infeasible (``None`` if
    that measurement failed, ``phase1_status`` then saying why) and ``0.0`` otherwise; ``phase1_per_row`` its
    split per row, ``None`` unless measured.  ``level_results`` holds one
    :class:`LevelResult` per level reached.
    """

    level_results: list = field(default_factory=list)
    phase1_per_row: np.ndarray | None = None


# --------------------------------------------------------------------------- #
# Building blocks
# --------------------------------------------------------------------------- #
def objective_terms(objectives: Sequence[Objective], n: int):
    """``(H, g, WA, Wb)`` of a summed level: one matmul per block for ``H``.

    ``WA``/``Wb`` are the stacked weighted rows (used to hold the level).
    """
    H = np.zeros((n, n))
    g = np.zeros(n)
    was, wbs = [], []
    for obj in objectives:
        WA, Wb = _weighted(obj)
        if WA.shape[1] != n or Wb.shape[0] != WA.shape[0]:
            raise ValueError(f"Objective.A must be (r, {n}) with r entries in b, got {WA.shape}, {Wb.shape}")
        H += WA.T @ WA
        g -= WA.T @ Wb
        was.append(WA)
        wbs.append(Wb)
    WA = np.vstack(was) if was else np.zeros((0, n))
    Wb = np.concatenate(wbs) if wbs else np.zeros(0)
    return H, g, WA, Wb


def stack_constraints(hard, n: int):
    """Stack hard row blocks (``Constraints`` or ``(A, lb, ub)`` tuples)."""
    blocks = [b if isinstance(b, Constraints) else Constraints(*b) for b in (hard or ())]
    for b in blocks:
        if b.A.shape[1] != n:
            raise ValueError(f"hard block A must have {n} columns, got {b.A.shape[1]}")
    if not blocks:
        return np.zeros((0, n)), np.zeros(0), np.zeros(0)
    if len(blocks) == 1:
        b = blocks[0]
        return b.A, np.array(b.lb), np.array(b.ub)
    return (
        np.vstack([b.A for b in blocks]),
        np.concatenate([b.lb for b in blocks]),
        np.concatenate([b.ub for b in blocks]),
    )


def condition_hessian(H: np.ndarray, g: np.ndarray, regularization: float = 0.0):
    """Normalise ``(H, g)`` and make ``H`` safely positive definite.

    Returns ``(Hn, gn, scale, added)``: ``Hn = (H + regularization I)/scale
    (+ SINGULAR_REG I if needed)``, ``gn = g/scale`` with
    ``scale = max(diag(H + regularization I))`` (1 if that is not positive), and
    ``added`` the absolute multiple of ``I`` added to ``H`` in total.  The
    minimiser of ``(Hn, gn)`` is the minimiser of the regularised ``(H, g)``.
    Useful to precompute a cached ``H`` for :func:`solve_qp_level`.
    """
    Hn, gn, scale, added, _ = _condition(H, g, regularization)
    return Hn, gn, scale, added


def _condition(H: np.ndarray, g: np.ndarray, regularization: float):
    n = H.shape[0]
    Hr = H + regularization * np.eye(n) if regularization else H
    d = np.diagonal(Hr)
    scale = float(d.max()) if n else 1.0
    if not (scale > 0.0 and np.isfinite(scale)):
        scale = 1.0
    Hn = Hr * (1.0 / scale)
    gn = g * (1.0 / scale)
    added = float(regularization)
    singular = False
    if n:
        c, info = dpotrf(Hn, lower=0, clean=0, overwrite_a=0)
        if info != 0 or float(np.min(np.abs(np.diagonal(c)))) ** 2 < PIVOT_TOL:
            Hn[np.diag_indices(n)] += SINGULAR_REG
            added += SINGULAR_REG * scale
            singular = True
    return Hn, gn, scale, added, singular


def _solve_level(be: Backend, qp: QP, reg: float, steps: int) -> QPResult:
    """Solve a level; with a regularised (singular) H, proximal-point steps (same H, the regulariser
    re-centred at the last answer) then remove the regulariser's bias on the level's optimal value."""
    res = be.solve(qp)
    if not (res.ok and reg):
        return res
    for _ in range(steps):
        prev = res
        res = be.solve(QP(qp.H, qp.g - reg * prev.x, qp.A, qp.lb, qp.ub, qp.lb_x, qp.ub_x))
        if not res.ok:
            return prev
        res.iterations += prev.iterations
        res.solve_time += prev.solve_time
        step = float(np.max(np.abs(res.x - prev.x)))
        if step <= PROX_TOL * (1.0 + float(np.max(np.abs(res.x)))):
            break
    return res


_DEFAULT_BACKENDS: dict = {}


def _resolve_backend(backend: str | Backend) -> Backend:
    """A backend instance; names map to one shared default instance per name."""
    if isinstance(backend, Backend):
        return backend
    if isinstance(backend, str):
        be = _DEFAULT_BACKENDS.get(backend)
        if be is None:
            be = _DEFAULT_BACKENDS[backend] = make_backend(backend)
        return be
    raise TypeError(f"backend must be a Backend or a name, got {type(backend).__name__}")


def solve_qp_level(H, g, A, lb, ub, lb_x, ub_x, backend: str | Backend) -> QPResult:
    """Fast path: solve one QP level with a precomputed ``H``/``g``.

    No copies, no regularisation, no validation: ``H`` must be positive
    definite for DAQP (see :func:`condition_hessian`).  Never raises for a
    solver failure.
    """
    return _resolve_backend(backend).solve(QP(H, g, A, lb, ub, lb_x, ub_x))


def _extend_held_rows(E: np.ndarray, WA: np.ndarray) -> np.ndarray:
    """Orthonormal rows spanning rowspace([E; WA]) (``E`` has orthonormal rows)."""
    if WA.shape[0] == 0:
        return E
    scale = float(np.linalg.norm(WA))
    if scale == 0.0:
        return E
    R = WA - (WA @ E.T) @ E if E.shape[0] else WA
    _, s, Vt = np.linalg.svd(R, full_matrices=False)
    new = Vt[s > RANK_TOL * scale]
    if new.shape[0] == 0:
        return E
    if E.shape[0]:
        # Re-orthogonalise against E once more (classical Gram-Schmidt is not
        # exactly orthogonal after one pass) and renormalise.
        new = new - (new @ E.T) @ E
        new /= np.linalg.norm(new, axis=1, keepdims=True)
        return np.vstack((E, new))
    return new


# --------------------------------------------------------------------------- #
# Cascade
# --------------------------------------------------------------------------- #
def solve_hierarchy(
    n: int,
    hard,
    lb_x,
    ub_x,
    soft_levels: Sequence[Sequence[Objective]],
    backend: str | Backend,
    regularization: float = 0.0,
    phase1_norm: str = "l1",
) -> HierarchyResult:
    """Solve hard rows + lexicographic soft levels (see module docstring).

    Parameters
    ----------
    n : number of variables.
    hard : list of hard row blocks, each a :class:`Constraints` or ``(A, lb, ub)``.
    lb_x, ub_x : simple bounds (``None`` = unbounded).
    soft_levels : list of levels, highest priority first; each a list of
        :class:`Objective` (summed; any object with ``A``, ``b`` and ``gain``
        attributes works).  Empty levels are skipped.  With no
        non-empty level the minimum-norm point satisfying the hard rows is
        returned.
    backend : a :class:`~wpg_gym.qp.Backend` or a backend name.
    regularization : absolute ``regularization * I`` added to the last level's
        ``H`` (default 0; use it to pick a unique solution when the last level
        leaves directions free).
    phase1_norm : how an infeasible hard level is measured (:func:`~wpg_gym.qp.phase1_slack`): "l1",
        the minimal total violation, or "linf", the minimal worst-row violation (the MPC's cycles).
    """
    t_start = time.perf_counter()
    be = _resolve_backend(backend)
    A_h, lb_h, ub_h = stack_constraints(hard, n)
    lb_x = np.full(n, -np.inf) if lb_x is None else np.asarray(lb_x, dtype=np.float64)
    ub_x = np.full(n, np.inf) if ub_x is None else np.asarray(ub_x, dtype=np.float64)

    levels = []
    for k, objs in enumerate(soft_levels):
        objs = list(objs)
        if objs:
            levels.append((k, objs, objective_terms(objs, n)))
    if not levels:  # pure feasibility: minimum-norm feasible point
        levels = [(-1, [], (np.eye(n), np.zeros(n), np.zeros((0, n)), np.zeros(0)))]

    results = []
    iterations = 0
    x: np.ndarray | None = None
    first_qp: QP | None = None  # level 1's QP: its rows and bounds are exactly the hard ones
    raw = ""
    E = np.zeros((0, n))  # orthonormal held rows:  E x = E x_prev
    last = len(levels) - 1
    for j, (k, objs, (H, g, WA, _)) in enumerate(levels):
        if E.shape[0] >= n and x is not None:
            results.append(
                LevelResult(k, "solved", True, 0, 0.0, _level_value(objs, x), note="x fixed by higher levels")
            )
            continue
        Hn, gn, _, added, singular = _condition(H, g, regularization if j == last else 0.0)
        if E.shape[0]:
            e = E @ x
            A_k = np.vstack((A_h, E))
            lb_k = np.concatenate((lb_h, e))
            ub_k = np.concatenate((ub_h, e))
        else:
            A_k, lb_k, ub_k = A_h, lb_h, ub_h
        qp_k = QP(Hn, gn, A_k, lb_k, ub_k, lb_x, ub_x)
        if first_qp is None:
            first_qp = qp_k
        res = _solve_level(be, qp_k, SINGULAR_REG if singular else 0.0, PROX_MAX_STEPS)
        if not res.ok and singular and E.shape[0] and res.status == "infeasible":
            # x_prev satisfies every row of this level: "infeasible" is the solver's numerical failure
            Hr = Hn + (RETRY_REG - SINGULAR_REG) * np.eye(n)
            retry = _solve_level(be, QP(Hr, gn, A_k, lb_k, ub_k, lb_x, ub_x), RETRY_REG, RETRY_PROX_STEPS)
            if retry.ok:
                retry.iterations += res.iterations
                res = retry
        iterations += res.iterations
        status = res.status
        raw = res.raw_status
        note = ""
        if not res.ok and j > 0 and status == "infeasible":
            status, note = "numerical_error", "held higher levels + hard rows reported infeasible"
        results.append(
            LevelResult(k, status, res.ok, res.iterations, res.solve_time, _level_value(objs, res.x), added, res, note)
        )
        if not res.ok:
            slack, per_row, measured = 0.0, None, ""
            if j == 0 and status == "infeasible":
                why: list[str] = []
                slack, per_row = phase1_slack(A_h, lb_h, ub_h, lb_x, ub_x, be, norm=phase1_norm, why=why)
                if math.isnan(slack):  # no figure: None, and the phase-1 QP's status says why
                    slack, measured = None, f"failed: {why[0] if why else 'no point'}"
                else:
                    measured = "empty box" if math.isinf(slack) else "measured"
            return HierarchyResult(
                x,
                status,
                False,
                iterations,
                time.perf_counter() - t_start,
                max_violation(first_qp, x),
                be.name,
                raw,
                slack if slack is None else float(slack),
                measured,
                level_results=results,
                phase1_per_row=per_row,
            )
        x = res.x
        if j < last:
            E = _extend_held_rows(E, WA)
    return HierarchyResult(
        x,
        "solved",
        True,
        iterations,
        time.perf_counter() - t_start,
        max_violation(first_qp, x),
        be.name,
        raw,
        level_results=results,
    )


def _level_value(objs: Sequence[Objective], x: np.ndarray | None) -> float:
    if x is None:
        return float("nan")
    return float(sum(_objective_value(o, x) for o in objs))
