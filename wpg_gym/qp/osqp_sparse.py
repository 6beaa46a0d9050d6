"""OSQP on a sparse QP of fixed pattern, warm started from the previous cycle (the MPC's sparse path).

:class:`SparseQP` is a QP in OSQP's own form, ``min ½ vᵀPv + qᵀv  s.t.
l ≤ A v ≤ u``, given as triplets in a fixed order for its pattern ``key``,
with a tag per variable and per row (kind, item, component, sample) so that
a solution can be shifted onto the next cycle's problem. Its first ``nX``
variables are the condensed X: the caller measures the accuracy contract on
them (``measure``: the worst violation of the condensed problem's rows).

:class:`SparseOsqpSolver`:

* **One OSQP object per pattern** (LRU, ``max_cached`` = 64, about 0.25 MB
  each at the filter's sizes; SafeWalk2's random episodes meet 63 patterns):
  set up once, then only values are updated (``q``, ``l``, ``u``; ``Ax`` /
  ``Px`` when they changed, which refactors the KKT matrix).
* **Warm start** of the primal solution, and of the dual with
  ``warm_dual=True``, from the solution the previous plan came from,
  shifted by the cycles elapsed (each entry continues the previous cycle's
  entry one sample later, held at the end); zeros without one. The start
  and ``rho`` are set explicitly every solve, so the result depends on the
  data and that solution only, never on what the object solved before.
  Measured (mean ADMM iterations per cycle): no warm start 123 on HuMoTo's
  obstacle test, 85 on ours; primal 25 and 18; primal and dual 27 and 20
  (the filter: 10 either way). With the stiff rho below, the shifted
  multipliers do not help: the dual starts at zero by default.
* **No Ruiz scaling** and a **large fixed rho** (``scaling=0``, ``rho=30``):
  measured on these problems, OSQP's equilibration slows ADMM down (with
  OSQP's own polish and rho, 30 of 258 cycles of the corridor walk hit the
  iteration limit with it, none without), and from a warm start a stiff
  rho finds the active set in a fraction of the iterations OSQP's
  residual-balancing rho takes (on HuMoTo's obstacle test a mean of 25
  ADMM iterations per cycle against 205 with OSQP's rho 0.1, 147 with
  rho 1, 82 with Ruiz scaling; carrying OSQP's rho estimate from cycle to
  cycle was worse too). Adaptive rho stays on for long solves.
* **Polishing**, two ways (``polish``):

  - ``"condensed"`` (the default): ADMM runs in short chunks (``chunks``);
    after each, the active set OSQP's polish would guess from the iterate
    (lower-active when z − l < −y, upper-active when u − z < y) is handed to
    the caller's ``polish(v, y)``, which solves the *condensed* problem with
    those rows as equalities exactly (a small dense KKT system, see
    :mod:`wpg_gym.compiled.sparse_engine`; a guessed row whose multiplier
    has the wrong sign is dropped once) and keeps it only if every
    multiplier has its sign. The answer stands when the condensed rows hold
    to ``feas_tol``: it is then the exact optimum (KKT conditions met).
  - ``"osqp"``: OSQP's own polish on the sparse problem, with an eps ladder
    (``ladder``: ADMM to 1e-3, polish; if that fails, on to 1e-4 from where
    it stopped, ...). A polished point is accepted only if OSQP says solved
    and polished, its dual residual is at rounding level (OSQP counts a
    polish a success when it merely improves on ADMM's residuals), every
    row of the sparse problem holds (the model's equalities too), the
    condensed rows hold and the multipliers have their signs. Measured on
    HuMoTo's obstacle test: OSQP's polish costs 120–200 µs a cycle (a new
    reduced KKT factorisation, and refinement steps, about 4 µs each, that
    the unstable model needs: with 30 one polished X was still 4e-8 from the
    optimum, with 100 1e-13), the condensed polish 10–20 µs; the ladder
    needs 68 ADMM iterations a cycle on average, the chunks 25.

  Either way, a failure from the warm start is retried once from a cold
  start; then it is reported (``"inaccurate"``, ``"max_iter"``, ...), never
  raised. Primal infeasibility (OSQP's certificate) ends the solve
  (``"infeasible"``).
"""

from __future__ import annotations

import math
import sys
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..compiled.sparse_kernels import shifted
from .osqp import _OSQP_STATUS, _SINK
from .problem import FEAS_TOL, QPResult, _fail

__all__ = ["SparseQP", "SparseSolution", "SparseOsqpSolver", "LADDER", "CHUNKS", "RHO"]

_perf_counter = time.perf_counter

#: polish="osqp": the tolerances ADMM is run to, in turn, until a polished answer passes every check
LADDER = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7)
#: polish="condensed": ADMM iterations between two attempts at the condensed polish (5940 in all)
CHUNKS = (10, 10, 10, 20, 25, 25, 50, 50, 50, 100, 100, 200, 400, 800, 1600, 2500)
#: the ADMM step (see the module docstring)
RHO = 30.0
#: OSQP_SOLVED, OSQP_PRIMAL_INFEASIBLE(_INACCURATE), polish success
_SOLVED, _INFEASIBLE, _POLISHED = 1, (3, 4), 1
#: OSQP's infinity (bounds beyond it are absent), as its wrapper clips them
_OSQP_INF = 1e30
#: polish="osqp": a polished point is stationary, OSQP's dual residual ≤ this × (1 + |q|∞)
_DUAL_TOL = 1e-9


@dataclass(eq=False)
class SparseQP:
    """``min ½ vᵀPv + qᵀv  s.t.  l ≤ A v ≤ u`` as triplets in the fixed order of pattern ``key``.

    A's triplets come row by row; P holds the upper triangle. var_codes /
    row_codes and their caps: the tags of :mod:`wpg_gym.compiled.sparse_kernels`
    (what shifts onto what). nX: the leading variables that are the condensed X.
    """

    key: tuple
    n: int
    nX: int
    A_rows: np.ndarray
    A_cols: np.ndarray
    A_vals: np.ndarray
    P_rows: np.ndarray
    P_cols: np.ndarray
    P_vals: np.ndarray
    q: np.ndarray
    l: np.ndarray
    u: np.ndarray
    var_codes: np.ndarray
    var_caps: np.ndarray
    row_codes: np.ndarray
    row_caps: np.ndarray

    @property
    def m(self) -> int:
        return self.l.shape[0]


@dataclass(eq=False)
class SparseSolution:
    """An accepted solution, kept to warm start the next cycle: all variables, multipliers and their tags."""

    x: np.ndarray
    y: np.ndarray
    var_codes: np.ndarray
    row_codes: np.ndarray


class _Osqp:
    """One OSQP object of a pattern, the permutations from triplet order to its CSC data, what it holds.

    OSQP's Python wrapper builds a namespace of some twenty fields on every
    ``solve`` and loops over every setting on ``update_settings`` (together
    about 50 µs a cycle here); its extension object is called directly when
    it has the methods the wrapper itself calls, the public methods otherwise.
    """

    __slots__ = ("obj", "core", "permA", "permP", "A", "Px", "rho", "eps", "max_iter")

    def run(self) -> tuple:
        """Solve; (info, x, y) with info's status_val, status, iter, status_polish, dual_res, rho_updates."""
        core = self.core
        if core is not None:
            core.solve()
            sol = core.solution
            return core.info, sol.x, sol.y
        out = self.obj.solve(raise_error=False)
        return out.info, out.x, out.y

    def update(
        self, q: np.ndarray, l: np.ndarray, u: np.ndarray, Ax: np.ndarray | None = None, Px: np.ndarray | None = None
    ) -> bool:
        """New values; False if OSQP refused them (it then keeps the old data).

        As the wrapper does, l and u are clipped to OSQP's infinity. The
        wrapper drops the return codes (OSQP prints an error instead, which
        is how the public path detects a refusal).
        """
        core = self.core
        if core is None:
            kw = {k: v for k, v in (("Ax", Ax), ("Px", Px)) if v is not None}
            _SINK.written = False
            self.obj.update(q=q, l=l, u=u, **kw)
            return not _SINK.written
        inf = _OSQP_INF
        if core.update_data_vec(q=q, l=np.maximum(l, -inf), u=np.minimum(u, inf)):
            return False
        return not (Ax is not None or Px is not None) or not core.update_data_mat(P_x=Px, P_i=None, A_x=Ax, A_i=None)

    def set(self, **settings) -> None:
        core = self.core
        if core is None:
            self.obj.update_settings(**settings)
            return
        rho = settings.pop("rho", None)
        if rho is not None:
            core.update_rho(rho)
        if settings:
            for k, v in settings.items():
                setattr(self.obj.settings, k, v)
            self.obj.raises_error(core.update_settings, self.obj.settings)


def _csc(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, shape: tuple[int, int]):
    """The CSC matrix of triplets (explicit zeros kept) and the permutation from triplet order to its data."""
    import scipy.sparse as sp

    perm = np.lexsort((rows, cols))
    r, c = rows[perm], cols[perm]
    if len(r) > 1 and np.any((np.diff(c) == 0) & (np.diff(r) == 0)):
        raise ValueError("sparse QP: a (row, column) entry appears twice")
    indptr = np.zeros(shape[1] + 1, dtype=np.int64)
    np.cumsum(np.bincount(c, minlength=shape[1]), out=indptr[1:])
    return sp.csc_matrix((vals[perm], r.astype(np.int64), indptr), shape=shape), perm


class SparseOsqpSolver:
    """OSQP on :class:`SparseQP` problems (see the module docstring).

    polish: "condensed" or "osqp"; chunks / ladder: their schedules; rho:
    the ADMM step every solve starts from; warm_dual: shift the previous
    multipliers too (else the dual starts at zero); max_iter: per rung of the ladder
    (the chunks set their own); settings: more OSQP settings. Counters:
    setups, solves, cold_retries, rungs (how many solves ended on each chunk
    or rung).
    """

    name = "osqp"

    def __init__(
        self,
        polish: str = "condensed",
        chunks: tuple[int, ...] = CHUNKS,
        ladder: tuple[float, ...] = LADDER,
        rho: float = RHO,
        warm_dual: bool = False,
        max_iter: int = 4000,
        polish_refine_iter: int = 30,
        feas_tol: float = FEAS_TOL,
        max_cached: int = 64,
        **settings,
    ) -> None:
        import osqp  # imported lazily

        if polish not in ("condensed", "osqp"):
            raise ValueError(f"polish: must be 'condensed' or 'osqp', got {polish!r}")
        self._osqp = osqp
        self.polish = polish
        self.chunks = tuple(int(c) for c in chunks)
        self.ladder = tuple(float(e) for e in ladder)
        self.rho = float(rho)
        self.warm_dual = bool(warm_dual)
        self.feas_tol = float(feas_tol)
        self.max_cached = int(max_cached)
        eps = 1e-7 if polish == "condensed" else self.ladder[0]
        self.settings = dict(
            verbose=False,
            warm_starting=True,
            scaling=0,
            polishing=polish == "osqp",
            check_termination=10 if polish == "condensed" else 25,
            max_iter=self.chunks[0] if polish == "condensed" else int(max_iter),
            polish_refine_iter=int(polish_refine_iter),
            eps_abs=eps,
            eps_rel=eps,
        )
        self.settings.update(settings)
        self._cache: OrderedDict[tuple, _Osqp] = OrderedDict()
        self.setups = 0
        self.solves = 0
        self.cold_retries = 0
        self.rungs = [0] * (len(self.chunks) if polish == "condensed" else len(self.ladder))

    # ------------------------------------------------------------------ objects
    def _object(self, qp: SparseQP) -> _Osqp:
        ob = self._cache.get(qp.key)
        if ob is not None:
            self._cache.move_to_end(qp.key)
            return ob
        ob = _Osqp()
        ob.A, ob.permA = _csc(qp.A_rows, qp.A_cols, qp.A_vals, (qp.m, qp.n))
        P, ob.permP = _csc(qp.P_rows, qp.P_cols, qp.P_vals, (qp.n, qp.n))
        ob.Px = P.data.copy()
        ob.obj = self._osqp.OSQP()
        with _silenced():
            ob.obj.setup(P, qp.q, ob.A, qp.l, qp.u, rho=self.rho, **self.settings)
        core = getattr(ob.obj, "_solver", None)
        ob.core = (
            core
            if all(
                hasattr(core, a)
                for a in (
                    "solve",
                    "info",
                    "solution",
                    "update_rho",
                    "update_settings",
                    "update_data_vec",
                    "update_data_mat",
                )
            )
            else None
        )
        ob.rho, ob.eps, ob.max_iter = self.rho, self.settings["eps_abs"], self.settings["max_iter"]
        self.setups += 1
        self._cache[qp.key] = ob
        while len(self._cache) > self.max_cached:
            self._cache.popitem(last=False)
        return ob

    def _load(self, ob: _Osqp, qp: SparseQP) -> _Osqp:
        """This cycle's values into the object (a matrix update refactors its KKT system).

        An update OSQP refuses leaves its old data: the object is then set up anew.
        """
        kw = {"q": qp.q, "l": qp.l, "u": qp.u}
        ax = np.take(qp.A_vals, ob.permA)
        if not np.array_equal(ax, ob.A.data):
            ob.A.data[:] = ax
            kw["Ax"] = ax
        px = np.take(qp.P_vals, ob.permP)
        if not np.array_equal(px, ob.Px):
            ob.Px = px
            kw["Px"] = px
        with _silenced():
            if ob.update(**kw):
                return ob
        self._cache.pop(qp.key, None)
        return self._object(qp)

    def _start(self, ob: _Osqp, qp: SparseQP, warm: SparseSolution | None, off: int) -> None:
        """The first iterate (the shifted warm start, or zeros) and rho, set explicitly."""
        if warm is None:
            x0, y0 = np.zeros(qp.n), np.zeros(qp.m)
        else:
            x0, y0 = shifted(
                warm.x,
                warm.y,
                warm.var_codes,
                warm.row_codes,
                qp.var_codes,
                qp.var_caps,
                qp.row_codes,
                qp.row_caps,
                off,
            )
            if not self.warm_dual:
                y0[:] = 0.0
        with _silenced():
            if ob.rho != self.rho:
                ob.set(rho=self.rho)
                ob.rho = self.rho
            ob.obj.warm_start(x=x0, y=y0)

    # ------------------------------------------------------------------ solve
    def solve(
        self,
        qp: SparseQP,
        measure: Callable[[np.ndarray], float],
        warm: SparseSolution | None = None,
        off: int = 1,
        polish: Callable[[np.ndarray, np.ndarray], np.ndarray | None] | None = None,
    ) -> tuple[QPResult, SparseSolution | None]:
        """Solve ``qp``; the result's x is the condensed X (``qp.nX`` first variables).

        measure(X): the worst violation of every hard row of the condensed
        problem at X. warm: the solution to shift from (``off`` cycles ago).
        polish(v, y): the condensed polish (needed with polish="condensed").
        Returns the result and, when it is ok, the solution to warm start from.
        """
        t0 = _perf_counter()
        self.solves += 1
        ob = self._load(self._object(qp), qp)
        iters = 0
        for attempt in (warm, None) if warm is not None else (None,):
            if attempt is None and warm is not None:
                self.cold_retries += 1
            self._start(ob, qp, attempt, off)
            res, sol = self._rungs(ob, qp, measure, polish)
            iters += res.iterations
            if res.ok or res.status == "infeasible":
                break
        res.iterations = iters
        res.solve_time = _perf_counter() - t0
        return res, sol

    def _rungs(self, ob: _Osqp, qp: SparseQP, measure, polish) -> tuple[QPResult, SparseSolution | None]:
        """ADMM rung by rung (chunks of iterations, or the eps ladder), each from where the last stopped,
        polished after each; the first answer that passes every check stands."""
        condensed = self.polish == "condensed"
        iters = 0
        res = None
        for i, rung in enumerate(self.chunks if condensed else self.ladder):
            if condensed and rung != ob.max_iter:
                ob.set(max_iter=rung)
                ob.max_iter = rung
            elif not condensed and rung != ob.eps:
                ob.set(eps_abs=rung, eps_rel=rung)
                ob.eps = rung
            with _silenced():
                info, x, y = ob.run()
            iters += int(info.iter)
            if info.rho_updates:
                ob.rho = math.nan  # adapted during the solve: set again at the next start
            sv = int(info.status_val)
            if sv in _INFEASIBLE:
                return _fail("infeasible", self.name, str(info.status), iterations=iters), None
            v, y = np.array(x), np.array(y)
            X, viol, failure = (
                self._condensed_polish(qp, sv, v, y, measure, polish)
                if condensed
                else self._osqp_polish(ob, qp, info, v, y, measure)
            )
            if failure is None:
                self.rungs[i] += 1
                raw = "solved (condensed polish)" if condensed else str(info.status)
                return (
                    QPResult(X, "solved", True, iters, 0.0, viol, self.name, raw),
                    SparseSolution(v, y, qp.var_codes, qp.row_codes),
                )
            res = _fail(
                failure,
                self.name,
                f"{info.status} (polish {int(info.status_polish)}); max_violation {viol:.3g}",
                X,
                iters,
                0.0,
                viol,
            )
        return res, None

    def _condensed_polish(self, qp: SparseQP, sv: int, v, y, measure, polish) -> tuple[np.ndarray, float, str | None]:
        """(X, its violation, None) when the condensed polish of the iterate passes, else the failure status."""
        X = polish(v, y)
        if X is not None:
            viol = float(measure(X))
            if viol <= self.feas_tol:
                return X, viol, None
        X = v[: qp.nX].copy()
        return X, _measured(measure, X), "inaccurate" if sv == _SOLVED else "max_iter"

    def _osqp_polish(self, ob: _Osqp, qp: SparseQP, info, v, y, measure) -> tuple[np.ndarray, float, str | None]:
        """(X, its violation, None) when OSQP's polished point passes every check, else the failure status."""
        sv = int(info.status_val)
        X = v[: qp.nX].copy()
        viol = _measured(measure, X)
        if sv == _SOLVED and int(info.status_polish) == _POLISHED:
            z = ob.A @ v
            if (
                viol <= self.feas_tol
                and float(info.dual_res) <= _DUAL_TOL * (1.0 + _inf_norm(qp.q))
                and _violation(z, qp.l, qp.u) <= self.feas_tol
                and _signs_hold(z, y, qp.l, qp.u)
            ):
                return X, viol, None
            return X, viol, "inaccurate"
        status = _OSQP_STATUS.get(sv, "numerical_error")
        return X, viol, "inaccurate" if status == "solved" else status


def _measured(measure, X: np.ndarray) -> float:
    return float(measure(X)) if np.isfinite(X).all() else math.inf


def _inf_norm(v: np.ndarray) -> float:
    return float(np.max(np.abs(v), initial=0.0))


def _violation(z: np.ndarray, l: np.ndarray, u: np.ndarray) -> float:
    """The worst violation of l ≤ z ≤ u (every row of the sparse problem: the model's equalities too)."""
    return float(max(np.max(l - z, initial=0.0), np.max(z - u, initial=0.0)))


def _signs_hold(z: np.ndarray, y: np.ndarray, l: np.ndarray, u: np.ndarray) -> bool:
    """Every multiplier has its sign: y > 0 only on an upper side it meets, y < 0 on a lower one.

    OSQP's convention: y_i > 0 pushes row i down (its upper side is
    active), y_i < 0 up. Equality rows take either sign.
    """
    tol = 1e-9 * (1.0 + _inf_norm(y))
    gap = 1e-9 * (1.0 + np.abs(z))
    bad_up = (y > tol) & (u - z > gap) & (u > l)
    bad_lo = (y < -tol) & (z - l > gap) & (u > l)
    return not (bad_up.any() or bad_lo.any())


class _silenced:
    """OSQP prints through Python's stdout even when not verbose (see wpg_gym.qp.osqp): swallow it."""

    def __enter__(self):
        self._out = sys.stdout
        sys.stdout = _SINK

    def __exit__(self, *exc):
        sys.stdout = self._out
        return False
