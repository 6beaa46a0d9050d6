"""Forming one cycle's QP: every task adds its rows, the level is assembled (§4).

:class:`Former` holds the hierarchy (the hard tasks of level 0, the soft
levels) and turns a :class:`~wpg_gym.tasks.FormContext` into a
:class:`QPProblem`: the simple bounds merged from every hard task, the
general hard rows stacked (lazy rows kept apart, see
:class:`~wpg_gym.tasks.Rows`), and the objectives of each soft level. One
soft level is one QP, whose Hessian H = Σ gain²·AᵀA and gradient
g = −Σ gain²·Aᵀb are formed here.

What depends on the horizon's structure only is reused: the bounds of
structural hard tasks (memoised on the horizon) and the Hessian when every
objective is structural (memoised on the horizon and in a process-wide
:mod:`~wpg_gym.caching` memo, keyed by the yaws relative to the first
interval when every objective is rotation-invariant, so turning walks
reuse it too).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .caching import memo
from .tasks import Bounds, FormContext, Objective, Rows, Task

__all__ = ["QPProblem", "Former"]

_HESSIANS = memo("forming.hessians")


@dataclass
class QPProblem:
    """One cycle's problem: hard rows lb ≤ A x ≤ ub, bounds lb_x ≤ x ≤ ub_x, soft levels.

    lazy: hard rows checked on the solution and added only when violated;
    H, g: the QP of the single soft level (None with a cascade of levels).
    """

    A: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    lb_x: np.ndarray
    ub_x: np.ndarray
    soft: list[list[Objective]] = field(default_factory=list)
    lazy: list[Rows] = field(default_factory=list)
    H: np.ndarray | None = None
    g: np.ndarray | None = None

    @property
    def n(self) -> int:
        return self.lb_x.shape[0]

    def add_rows(self, A: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> None:
        """Append hard rows (lazy rows found violated)."""
        self.A = np.vstack([self.A, A])
        self.lb = np.concatenate([self.lb, lb])
        self.ub = np.concatenate([self.ub, ub])


def _merge(lb_x: np.ndarray, ub_x: np.ndarray, b: Bounds) -> None:
    lb_x[b.index] = np.maximum(lb_x[b.index], b.lb)
    ub_x[b.index] = np.minimum(ub_x[b.index], b.ub)


class Former:
    """Forms the QPProblem of a cycle from the tasks of a hierarchy (level 0 hard, then soft levels)."""

    def __init__(self, levels: Sequence[Sequence[Task]], T: float, omega: float) -> None:
        levels = [list(level) for level in levels]
        for i, level in enumerate(levels[1:], start=1):
            for t in level:
                if t.hard:
                    raise ValueError(f"level {i}: hard task {t.name} must be on level 0")
        self.levels = levels
        self.hard_tasks = [t for t in levels[0] if t.hard] if levels else []
        self.soft_levels = [lvl for lvl in ([t for t in level if not t.hard] for level in levels) if lvl]
        single = self.soft_levels[0] if len(self.soft_levels) == 1 else []
        # the level's Hessian can be reused when every objective matrix is structural
        self.hessian_reusable = bool(single) and all(t.structural for t in single)
        self._rotation_invariant = self.hessian_reusable and all(t.rotation_invariant for t in single)
        self._hessian_key = (float(T), float(omega), tuple((type(t).__qualname__, t.gain) for t in single))

    def _hard_bounds(self, ctx: FormContext) -> tuple[np.ndarray, np.ndarray, list[Rows]]:
        """Simple bounds and general rows of the hard tasks.

        Bounds of structural tasks depend on the horizon only and are
        memoised on it; those of the others are applied every cycle.
        """
        h = ctx.horizon
        cached = h.cache.get("bounds")
        if cached is None:
            n = ctx.nvar
            lb_x, ub_x = np.full(n, -np.inf), np.full(n, np.inf)
            rows: list[Rows] = []
            for task in self.hard_tasks:
                if task.structural:
                    self._collect(task, ctx, lb_x, ub_x, rows)
            h.cache["bounds"] = cached = (lb_x, ub_x, rows)
        lb_x, ub_x, rows = cached[0].copy(), cached[1].copy(), list(cached[2])
        for task in self.hard_tasks:
            if not task.structural:
                self._collect(task, ctx, lb_x, ub_x, rows)
        return lb_x, ub_x, rows

    @staticmethod
    def _collect(task: Task, ctx: FormContext, lb_x: np.ndarray, ub_x: np.ndarray, rows: list[Rows]) -> None:
        for item in task.form(ctx):
            if isinstance(item, Bounds):
                _merge(lb_x, ub_x, item)
            elif isinstance(item, Rows):
                rows.append(item)
            else:
                raise TypeError(f"hard task {task.name} returned an objective")

    def form(self, ctx: FormContext) -> QPProblem:
        """The hard rows and the soft levels of this cycle, ready for the solver."""
        n = ctx.nvar
        lb_x, ub_x, rows = self._hard_bounds(ctx)
        lazy = [r for r in rows if r.lazy]
        rows = [r for r in rows if not r.lazy]
        if len(rows) > 1:
            A = np.vstack([r.A for r in rows])
            lb = np.concatenate([r.lb for r in rows])
            ub = np.concatenate([r.ub for r in rows])
        elif rows:
            A, lb, ub = rows[0].A, rows[0].lb, rows[0].ub
        else:
            A, lb, ub = np.zeros((0, n)), np.zeros(0), np.zeros(0)
        soft: list[list[Objective]] = []
        for level in self.soft_levels:
            objs: list[Objective] = []
            for task in level:
                for item in task.form(ctx):
                    if not isinstance(item, Objective):
                        raise TypeError(f"objective task {task.name} returned constraint rows")
                    objs.append(item)
            soft.append(objs)
        problem = QPProblem(A, lb, ub, lb_x, ub_x, soft, lazy)
        if len(soft) == 1:
            problem.H = self._hessian(ctx, soft[0])
            g = np.zeros(n)
            for o in soft[0]:
                if o.select is not None:
                    g[o.select] -= (o.gain * o.gain) * o.b
                else:
                    g -= (o.gain * o.gain) * (o.b @ o.A)
            problem.g = g
        return problem

    def _hessian(self, ctx: FormContext, objs: list[Objective]) -> np.ndarray:
        if not self.hessian_reusable:
            return _hessian_of(objs, ctx.nvar)
        h = ctx.horizon
        H = h.cache.get("H")
        if H is None:
            # rotation-invariant objectives: the Hessian depends on the yaws relative to the first
            # interval only, so turning walks and repeated Δθ reuse it
            sig = h.relative_signature() if self._rotation_invariant else h.signature()
            key = (self._hessian_key, sig, tuple(o.A.shape[0] for o in objs))
            H = h.cache["H"] = _HESSIANS.get(key, lambda: _hessian_of(objs, ctx.nvar))
        return H


def _hessian_of(objs: list[Objective], n: int) -> np.ndarray:
    H = np.zeros((n, n))
    diag = H.reshape(-1)[:: n + 1]  # a view of the diagonal
    for o in objs:
        if o.select is not None:
            diag[o.select] += o.gain * o.gain
        else:
            H += (o.gain * o.gain) * (o.A.T @ o.A)
    return H
