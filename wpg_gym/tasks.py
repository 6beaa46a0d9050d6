"""Tasks: small objects that add rows to one level of the hierarchy (§4).

A task reads the cycle's :class:`FormContext` (the horizon, the condensed
preview, the CoM state) and returns its rows:

- a hard task returns :class:`Bounds` (simple bounds on some variables of
  X) and/or :class:`Rows` (general rows lb ≤ A X ≤ ub);
- an objective task returns an :class:`Objective`, minimised as
  gain²/2 · ‖A X − b‖².

A new constraint is a new task class registered in :data:`TASKS`; neither
the MPC nor the solver changes. Objective matrices ``A`` that depend only
on the horizon's structure let the MPC cache the level's Hessian
(``Task.structural = True``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .condensing import Condensed
from .gait import Horizon

__all__ = [
    "FormContext",
    "Bounds",
    "Rows",
    "Objective",
    "Task",
    "CoPBounds",
    "FootstepBounds",
    "TerminalConstraint",
    "CoMVelocity",
    "CoPVelocity",
    "CoPPosition",
    "FootstepProposal",
    "TASKS",
    "make_task",
]


@dataclass
class FormContext:
    """Everything a task may read to form its rows for one MPC cycle.

    s: the condensed offsets stacked (4 × 2N): s_p, s_v, s_a, s_ż.
    """

    horizon: Horizon
    cond: Condensed
    s: np.ndarray
    c0: np.ndarray
    p0: np.ndarray
    omega: float
    time: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)
    T: float = 0.1
    cycle: int = 0
    plan: Any = None  # the last accepted plan (wpg_gym.mpc.Plan), for linearisations
    obstacles: tuple = ()

    @property
    def nvar(self) -> int:
        return self.horizon.nvar

    @property
    def s_p(self) -> np.ndarray:
        return self.s[0]

    @property
    def s_v(self) -> np.ndarray:
        return self.s[1]

    @property
    def s_a(self) -> np.ndarray:
        return self.s[2]

    @property
    def s_zd(self) -> np.ndarray:
        return self.s[3]


@dataclass
class Bounds:
    """Simple bounds lb ≤ X[index] ≤ ub."""

    index: np.ndarray
    lb: np.ndarray
    ub: np.ndarray


@dataclass
class Rows:
    """General rows lb ≤ A X ≤ ub (lb may be −inf, ub +inf).

    lazy rows are left out of the first solve and checked on its solution;
    if any is violated the block is added and the QP solved again, so the
    accepted solution satisfies every row (constraint screening).
    """

    A: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    lazy: bool = False
    label: str = ""


@dataclass
class Objective:
    """Minimise gain²/2 · ‖A X − b‖²."""

    A: np.ndarray
    b: np.ndarray
    gain: float


class Task:
    """Base class: a named source of rows for one level."""

    name = "Task"
    hard = False
    structural = True  # A (and, for bounds, lb/ub) depend only on the horizon structure
    bounds_only = False  # a hard task that returns simple Bounds only

    def __init__(self, gain: float = 1.0, **options: Any) -> None:
        if options:
            raise ValueError(f"{self.name}: unknown option(s) {sorted(options)}")
        self.gain = float(gain)

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{self.name}(gain={self.gain:g})"


class CoPBounds(Task):
    """Z_k inside the support rectangle of interval k, in its own frame."""

    name = "CoPBounds"
    hard = True
    bounds_only = True

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        half = ctx.horizon.cop_half.ravel()
        return [Bounds(np.arange(2 * ctx.horizon.N), -half, half)]


class FootstepBounds(Task):
    """P_j inside the reachable box relative to the preceding support (fixed where §2 says)."""

    name = "FootstepBounds"
    hard = True
    bounds_only = True

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        h = ctx.horizon
        if h.M == 0:
            return []
        idx = 2 * h.N + np.arange(2 * h.M)
        return [Bounds(idx, h.step_lb.ravel(), h.step_ub.ravel())]


class TerminalConstraint(Task):
    """ċ_N + c̈_N/ω = 0 per axis: the capture point stops moving at the horizon's end."""

    name = "TerminalConstraint"
    hard = True
    structural = False

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        cond, w = ctx.cond, ctx.omega
        A = cond.S_v[-2:] + cond.S_a[-2:] / w
        b = -(ctx.s_v[-2:] + ctx.s_a[-2:] / w)
        return [Rows(A, b, b.copy())]


class CoMVelocity(Task):
    """CoM velocity at the end of every interval tracks v_ref: S_v X = v_ref − s_v."""

    name = "CoMVelocity"

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        vref = ctx.extra.get("vref")
        if vref is None:
            vref = ctx.horizon.vref.ravel()
        return [Objective(ctx.cond.S_v, vref - ctx.s_v, self.gain)]


class CoPVelocity(Task):
    """CoP velocities ż_0..ż_{N−1} small: S_ż X = −s_ż."""

    name = "CoPVelocity"

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        return [Objective(ctx.cond.S_zd, -ctx.s_zd, self.gain)]


class CoPPosition(Task):
    """CoP centred in its support: Z = 0."""

    name = "CoPPosition"

    def __init__(self, gain: float = 1.0, **options: Any) -> None:
        super().__init__(gain, **options)
        self._cache: dict[int, np.ndarray] = {}

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        n, N2 = ctx.nvar, 2 * ctx.horizon.N
        A = self._cache.get(n)
        if A is None:
            A = np.zeros((N2, n))
            A[:, :N2] = np.eye(N2)
            self._cache[n] = A
        return [Objective(A, np.zeros(N2), self.gain)]


class FootstepProposal(Task):
    """The first variable footstep P_1 pulled to a proposal (Δx, Δy), set in ctx.extra["proposal"]."""

    name = "FootstepProposal"

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        prop = ctx.extra.get("proposal")
        h = ctx.horizon
        if prop is None or h.M == 0:
            return []
        A = np.zeros((2, ctx.nvar))
        A[0, 2 * h.N] = 1.0
        A[1, 2 * h.N + 1] = 1.0
        return [Objective(A, np.asarray(prop, dtype=float)[:2], self.gain)]


#: task classes by their config name; add a task here to make it configurable
TASKS: dict[str, Callable[..., Task]] = {
    cls.name: cls
    for cls in (CoPBounds, FootstepBounds, TerminalConstraint, CoMVelocity, CoPVelocity, CoPPosition, FootstepProposal)
}


def make_task(name: str, gain: float | None = None, options: dict[str, Any] | None = None) -> Task:
    """Instantiate a registered task by name."""
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; allowed: {sorted(TASKS)}")
    kwargs = dict(options or {})
    if gain is not None:
        kwargs["gain"] = gain
    return TASKS[name](**kwargs)
