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

import importlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import numpy as np

from .caching import memo
from .condensing import Condensed
from .gait import Feet, Horizon
from .geometry import feet_corners, hull_halfplanes, rot

if TYPE_CHECKING:  # the plan type only (wpg_gym.plan imports nothing from here)
    from .plan import Plan

__all__ = [
    "FormContext",
    "StepTargets",
    "Bounds",
    "Rows",
    "Objective",
    "Task",
    "CoPBounds",
    "FootstepBounds",
    "TerminalConstraint",
    "RestConstraint",
    "CoMVelocity",
    "CoPVelocity",
    "CoPPosition",
    "FootstepProposal",
    "FootstepFix",
    "TerminalCoPCentre",
    "DoubleSupportHull",
    "landing_step",
    "TASKS",
    "TaskEntry",
    "register_task",
    "task_class",
    "build_task",
    "make_task",
]


class TaskEntry(Protocol):
    """A hierarchy entry (:class:`~wpg_gym.config.TaskSpec`): the task's name, its gain (None: the task's
    default) and its options. :meth:`Task.from_config` takes one with the walk's whole config (a
    :class:`~wpg_gym.config.WalkRunConfig`); this module imports nothing of :mod:`wpg_gym.config`, which
    looks task names up here (:func:`task_class`)."""

    @property
    def task(self) -> str: ...
    @property
    def gain(self) -> float | None: ...
    @property
    def options(self) -> Mapping[str, Any]: ...


@dataclass(frozen=True)
class StepTargets:
    """What the safety filter asks of the landing step, in the preceding support's frame.

    proposal: (Δx, Δy) the FootstepProposal objective pulls the landing to;
    fixed_landing: (Δx, Δy) where FootstepFix pins it (the certified footstep).
    """

    proposal: np.ndarray | None = None
    fixed_landing: np.ndarray | None = None

    def copy(self) -> StepTargets:
        return StepTargets(
            *(None if v is None else np.array(v, dtype=float) for v in (self.proposal, self.fixed_landing))
        )


@dataclass
class FormContext:
    """Everything a task may read to form its rows for one MPC cycle.

    s: the condensed offsets stacked (4 × 2N): s_p, s_v, s_a, s_ż; c0: the
    CoM state; p0: the current support position; time: the absolute time of
    this cycle; plan: the last accepted plan (for linearisations);
    obstacles; feet: the current foot poses; targets: the filter's step.
    """

    horizon: Horizon
    cond: Condensed
    s: np.ndarray
    c0: np.ndarray
    p0: np.ndarray
    omega: float
    time: float = 0.0
    T: float = 0.1
    cycle: int = 0
    plan: Plan | None = None
    obstacles: tuple = ()
    feet: Feet | None = None
    targets: StepTargets = field(default_factory=StepTargets)

    @property
    def nvar(self) -> int:
        return self.horizon.nvar

    # the rows of s: CoM positions, velocities, accelerations (samples 1..N), CoP velocities (0..N−1)
    s_p = property(lambda self: self.s[0])
    s_v = property(lambda self: self.s[1])
    s_a = property(lambda self: self.s[2])
    s_zd = property(lambda self: self.s[3])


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
    """Minimise gain²/2 · ‖A X − b‖².

    select: when A is a row selection of the identity (A = I[select]), its
    indices; the Hessian and gradient then add to those entries directly.
    """

    A: np.ndarray
    b: np.ndarray
    gain: float
    select: np.ndarray | None = None


#: task classes by their config name (filled by :func:`register_task`)
TASKS: dict[str, type[Task]] = {}
#: modules whose tasks are registered when they are imported; looked up on first use
_TASK_MODULES = ("wpg_gym.avoidance",)


def register_task(cls: type[Task]) -> type[Task]:
    """Make a task class nameable in configs (``hierarchy: [[..., MyTask]]``); a class that gives
    ``name=`` in its class line is registered so already."""
    old = TASKS.get(cls.name)
    if old is not None and old is not cls and (old.__module__, old.__qualname__) != (cls.__module__, cls.__qualname__):
        raise ValueError(f"task name {cls.name!r} is already registered by {old.__module__}.{old.__qualname__}")
    TASKS[cls.name] = cls
    return cls


def task_class(name: str) -> type[Task]:
    """The registered task class of a config name; ValueError naming the allowed names."""
    for mod in _TASK_MODULES:
        importlib.import_module(mod)
    if name not in TASKS:
        raise ValueError(
            f"unknown task {name!r}; allowed: {sorted(TASKS)} (a task of your own is registered when the module "
            "that defines it is imported: import it, then load the config from Python)"
        )
    return TASKS[name]


def build_task(spec: TaskEntry, config: Any) -> Task:
    """The task a config's hierarchy entry names, built by its class."""
    return task_class(spec.task).from_config(spec, config)


def make_task(name: str, gain: float | None = None, options: dict[str, Any] | None = None) -> Task:
    """Instantiate a registered task by name (its default gain unless given)."""
    cls = task_class(name)
    kwargs = dict(options or {})
    kwargs["gain"] = cls.default_gain if gain is None else gain
    return cls(**kwargs)


class Task:
    """Base class: a named source of rows for one level.

    A task class says what it is once, in its class line:
    ``class MyTask(Task, name="MyTask", hard=True, structural=False)``:
    ``name`` (as configs spell it; giving one registers the class, so YAML
    hierarchies can name it), ``hard`` (constraint rows on level 0, or an
    objective), ``structural`` (its A, and for bounds lb/ub, depend on the
    horizon's structure only, so the MPC may reuse them), ``default_gain``,
    and ``rotation_invariant`` (an objective whose AᵀA is unchanged when
    every yaw of the horizon turns by the same angle: its Hessian is reused
    by relative yaws). :meth:`from_config` builds it from a hierarchy entry.
    """

    name: ClassVar[str] = "Task"
    hard: ClassVar[bool] = False
    structural: ClassVar[bool] = True
    default_gain: ClassVar[float] = 1.0
    rotation_invariant: ClassVar[bool] = False

    def __init_subclass__(
        cls,
        name: str | None = None,
        hard: bool | None = None,
        structural: bool | None = None,
        default_gain: float | None = None,
        rotation_invariant: bool | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init_subclass__(**kwargs)
        for attr, value in (
            ("hard", hard),
            ("structural", structural),
            ("default_gain", default_gain),
            ("rotation_invariant", rotation_invariant),
        ):
            if value is not None:
                setattr(cls, attr, value)
        if name is not None:
            cls.name = name
            register_task(cls)

    def __init__(self, gain: float = 1.0, **options: Any) -> None:
        if options:
            raise ValueError(f"{self.name}: unknown option(s) {sorted(options)}")
        self.gain = float(gain)

    @classmethod
    def from_config(cls, spec: TaskEntry, config: Any) -> Task:
        """The task of a hierarchy entry: its gain (or the default) and its options."""
        gain = cls.default_gain if spec.gain is None else spec.gain
        return cls(gain=gain, **dict(spec.options))

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{self.name}(gain={self.gain:g})"


class CoPBounds(Task, name="CoPBounds", hard=True):
    """Z_k inside the support rectangle of interval k, in its own frame."""

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        half = ctx.horizon.cop_half.ravel()
        return [Bounds(np.arange(2 * ctx.horizon.N), -half, half)]


class FootstepBounds(Task, name="FootstepBounds", hard=True):
    """P_j inside the reachable box relative to the preceding support (fixed where §2 says)."""

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        h = ctx.horizon
        if h.M == 0:
            return []
        idx = 2 * h.N + np.arange(2 * h.M)
        return [Bounds(idx, h.step_lb.ravel(), h.step_ub.ravel())]


class TerminalConstraint(Task, name="TerminalConstraint", hard=True, structural=False):
    """ċ_N + c̈_N/ω = 0 per axis: the capture point stops moving at the horizon's end."""

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        cond, w = ctx.cond, ctx.omega
        A = cond.S_v[-2:] + cond.S_a[-2:] / w
        b = -(ctx.s_v[-2:] + ctx.s_a[-2:] / w)
        return [Rows(A, b, b.copy())]


class RestConstraint(Task, name="RestConstraint", hard=True, structural=False):
    """ċ_N = 0 per axis: the plan ends at rest, not only capturable (formulation §5).

    With the TerminalConstraint (ċ_N + c̈_N/ω = 0) it also gives c̈_N = 0, so
    c_N = z_N: the CoM stands still over the last CoP, and the standing
    feedback holds it there. A robot that a plan leaves merely capturable
    still moves for about 1/ω ≈ 0.3 s while its CoM converges; a person
    walks into it at 0.1–0.3 m/s.
    """

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        b = -ctx.s_v[-2:]
        return [Rows(ctx.cond.S_v[-2:], b, b.copy())]


class CoMVelocity(Task, name="CoMVelocity", default_gain=math.sqrt(0.5), rotation_invariant=True):
    """CoM velocity at the end of every interval tracks v_ref: S_v X = v_ref − s_v."""

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        return [Objective(ctx.cond.S_v, ctx.horizon.vref.ravel() - ctx.s_v, self.gain)]


class CoPVelocity(Task, name="CoPVelocity", default_gain=math.sqrt(0.05), rotation_invariant=True):
    """CoP velocities ż_0..ż_{N−1} small: S_ż X = −s_ż."""

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        return [Objective(ctx.cond.S_zd, -ctx.s_zd, self.gain)]


class CoPPosition(Task, name="CoPPosition", default_gain=math.sqrt(150.0), rotation_invariant=True):
    """CoP centred in its support: Z = 0."""

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        n, N2 = ctx.nvar, 2 * ctx.horizon.N
        A, sel = _SELECTIONS.get((N2, n), lambda: _selection(N2, n))
        return [Objective(A, np.zeros(N2), self.gain, sel)]


_SELECTIONS = memo("tasks.selections", 64)


def _selection(N2: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The rows of the identity selecting the first N2 of n variables, and their indices."""
    A = np.zeros((N2, n))
    A[:, :N2] = np.eye(N2)
    return A, np.arange(N2)


class FootstepProposal(Task, name="FootstepProposal", default_gain=math.sqrt(2000.0), rotation_invariant=True):
    """The landing footstep pulled to the filter's proposal (Δx, Δy), ``ctx.targets.proposal``."""

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        sel = _landing_variables(ctx, ctx.targets.proposal)
        if sel is None:
            return []
        A = np.zeros((2, ctx.nvar))
        A[0, sel[0]] = A[1, sel[1]] = 1.0
        return [Objective(A, np.asarray(ctx.targets.proposal, dtype=float)[:2], self.gain, sel)]


def landing_step(h: Horizon) -> int | None:
    """Index of the variable step that lands into a final stance (the proposal's step), or None."""
    return None if h.landing < 0 else h.landing


def _landing_variables(ctx: FormContext, target: np.ndarray | None) -> np.ndarray | None:
    """The indices in X of the landing step's (Δx, Δy), when there is a target for it and a landing."""
    j = landing_step(ctx.horizon)
    if target is None or j is None:
        return None
    return 2 * ctx.horizon.N + 2 * j + np.arange(2)


class FootstepFix(Task, name="FootstepFix", hard=True, structural=False):
    """Hard: the landing step pinned at ``ctx.targets.fixed_landing`` (the certified footstep)."""

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        idx = _landing_variables(ctx, ctx.targets.fixed_landing)
        if idx is None:
            return []
        v = np.asarray(ctx.targets.fixed_landing, dtype=float)[:2]
        return [Bounds(idx, v, v)]


class TerminalCoPCentre(Task, name="TerminalCoPCentre", hard=True):
    """Hard: a plan that ends in a final stance has its last CoP at the support's centre (Z_N = 0)."""

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        h = ctx.horizon
        if not h.is_final[-1]:
            return []
        idx = np.array([2 * h.N - 2, 2 * h.N - 1])
        return [Bounds(idx, np.zeros(2), np.zeros(2))]


class DoubleSupportHull(Task, name="DoubleSupportHull", hard=True, structural=False):
    """Hard: in a hull DS the CoP stays in the convex hull of both feet (linear: the feet are fixed)."""

    def __init__(self, gain: float = 1.0, foot_length: float = 0.1372, foot_width: float = 0.058) -> None:
        super().__init__(gain)
        self.half = np.array([foot_length / 2, foot_width / 2])

    @classmethod
    def from_config(cls, spec: TaskEntry, config: Any) -> Task:
        r = config.robot
        opts = {"foot_length": r.foot_length, "foot_width": r.foot_width, **spec.options}
        return cls(gain=cls.default_gain if spec.gain is None else spec.gain, **opts)

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        h = ctx.horizon
        ks = np.flatnonzero(h.is_hull)
        if len(ks) == 0 or ctx.feet is None:
            return []
        normals, offs = hull_halfplanes(feet_corners(ctx.feet, self.half))
        rows_A, rows_ub = [], []
        for k in ks:
            # z_k = p0 + R(θ_k) Z_k (a hull DS is the current support: no variable step before it)
            if h.step_of[k] != 0:
                raise ValueError("DoubleSupportHull: a hull DS must be the current support")
            R = rot(float(h.yaw[k]))
            A = np.zeros((len(normals), ctx.nvar))
            A[:, 2 * k : 2 * k + 2] = normals @ R
            rows_A.append(A)
            rows_ub.append(offs - normals @ ctx.p0)
        A = np.vstack(rows_A)
        ub = np.concatenate(rows_ub)
        return [Rows(A, np.full(len(ub), -np.inf), ub)]
