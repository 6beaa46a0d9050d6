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
    "FootstepFix",
    "TerminalCoPCentre",
    "DoubleSupportHull",
    "RestConstraint",
    "landing_step",
    "hull_halfplanes",
    "convex_hull",
    "project_to_polygon",
    "feet_corners",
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
    feet: Any = None  # wpg_gym.gait.Feet, the current foot poses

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
    """Minimise gain²/2 · ‖A X − b‖².

    select: when A is a row selection of the identity (A = I[select]), its
    indices; the Hessian and gradient then add to those entries directly.
    """

    A: np.ndarray
    b: np.ndarray
    gain: float
    select: np.ndarray | None = None


class Task:
    """Base class: a named source of rows for one level."""

    name = "Task"
    hard = False
    structural = True  # A (and, for bounds, lb/ub) depend only on the horizon structure
    bounds_only = False  # a hard task that returns simple Bounds only
    #: an objective whose AᵀA is unchanged when every yaw of the horizon turns by the same angle
    #: (A rotates by a block-diagonal rotation, or selects variables): its Hessian is cached by relative yaws
    rotation_invariant = False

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


class RestConstraint(Task):
    """ċ_N = 0 per axis: the plan ends at rest, not only capturable (formulation §5).

    With the TerminalConstraint (ċ_N + c̈_N/ω = 0) it also gives c̈_N = 0, so
    c_N = z_N: the CoM stands still over the last CoP, and the standing
    feedback holds it there. A robot that a plan leaves merely capturable
    still moves for about 1/ω ≈ 0.3 s while its CoM converges; a person
    walks into it at 0.1–0.3 m/s.
    """

    name = "RestConstraint"
    hard = True
    structural = False

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        b = -ctx.s_v[-2:]
        return [Rows(ctx.cond.S_v[-2:], b, b.copy())]


class CoMVelocity(Task):
    """CoM velocity at the end of every interval tracks v_ref: S_v X = v_ref − s_v."""

    name = "CoMVelocity"
    rotation_invariant = True

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        vref = ctx.extra.get("vref")
        if vref is None:
            vref = ctx.horizon.vref.ravel()
        return [Objective(ctx.cond.S_v, vref - ctx.s_v, self.gain)]


class CoPVelocity(Task):
    """CoP velocities ż_0..ż_{N−1} small: S_ż X = −s_ż."""

    name = "CoPVelocity"
    rotation_invariant = True

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        return [Objective(ctx.cond.S_zd, -ctx.s_zd, self.gain)]


class CoPPosition(Task):
    """CoP centred in its support: Z = 0."""

    name = "CoPPosition"
    rotation_invariant = True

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
        return [Objective(A, np.zeros(N2), self.gain, self._select(N2))]

    def _select(self, N2: int) -> np.ndarray:
        return np.arange(N2)


class FootstepProposal(Task):
    """The first variable footstep P_1 pulled to a proposal (Δx, Δy), set in ctx.extra["proposal"]."""

    name = "FootstepProposal"
    rotation_invariant = True

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        prop = ctx.extra.get("proposal")
        h = ctx.horizon
        j = landing_step(h)
        if prop is None or j is None:
            return []
        A = np.zeros((2, ctx.nvar))
        A[0, 2 * h.N + 2 * j] = 1.0
        A[1, 2 * h.N + 2 * j + 1] = 1.0
        sel = np.array([2 * h.N + 2 * j, 2 * h.N + 2 * j + 1])
        return [Objective(A, np.asarray(prop, dtype=float)[:2], self.gain, sel)]


def landing_step(h: Horizon) -> int | None:
    """Index of the variable step that lands into a final stance (the proposal's step), or None."""
    for j in range(h.M):
        if h.is_final[h.step_start[j]]:
            return j
    return None


class FootstepFix(Task):
    """Hard: the landing step fixed at ctx.extra["fixed_landing"] (the certified footstep)."""

    name = "FootstepFix"
    hard = True
    structural = False
    bounds_only = True

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        fix = ctx.extra.get("fixed_landing")
        h = ctx.horizon
        j = landing_step(h)
        if fix is None or j is None:
            return []
        v = np.asarray(fix, dtype=float)[:2]
        idx = 2 * h.N + 2 * j + np.arange(2)
        return [Bounds(idx, v, v)]


class TerminalCoPCentre(Task):
    """Hard: a plan that ends in a final stance has its last CoP at the support's centre (Z_N = 0)."""

    name = "TerminalCoPCentre"
    hard = True
    bounds_only = True

    def form(self, ctx: FormContext) -> list[Bounds | Rows | Objective]:
        h = ctx.horizon
        if not h.is_final[-1]:
            return []
        idx = np.array([2 * h.N - 2, 2 * h.N - 1])
        return [Bounds(idx, np.zeros(2), np.zeros(2))]


class DoubleSupportHull(Task):
    """Hard: in a hull DS the CoP stays in the convex hull of both feet (linear: the feet are fixed)."""

    name = "DoubleSupportHull"
    hard = True
    structural = False

    def __init__(self, gain: float = 1.0, foot_length: float = 0.1372, foot_width: float = 0.058) -> None:
        super().__init__(gain)
        self.half = np.array([foot_length / 2, foot_width / 2])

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
            c, s = np.cos(h.yaw[k]), np.sin(h.yaw[k])
            R = np.array([[c, -s], [s, c]])
            A = np.zeros((len(normals), ctx.nvar))
            A[:, 2 * k : 2 * k + 2] = normals @ R
            rows_A.append(A)
            rows_ub.append(offs - normals @ ctx.p0)
        A = np.vstack(rows_A)
        ub = np.concatenate(rows_ub)
        return [Rows(A, np.full(len(ub), -np.inf), ub)]


def feet_corners(feet: Any, half: np.ndarray) -> np.ndarray:
    """The 8 corners (8, 2) of both foot rectangles."""
    pts = []
    for f in (feet.left, feet.right):
        c, s = np.cos(f[2]), np.sin(f[2])
        R = np.array([[c, -s], [s, c]])
        for sx in (-1, 1):
            for sy in (-1, 1):
                pts.append(f[:2] + R @ (half * (sx, sy)))
    return np.array(pts)


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Vertices (counter-clockwise) of the convex hull of 2-D points, by the monotone chain."""
    pts = sorted(map(tuple, np.round(np.asarray(points, dtype=float), 15)))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def hull_halfplanes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convex hull of 2-D points as half-planes aᵢᵀ z ≤ bᵢ (unit, outward aᵢ)."""
    hull = convex_hull(points)
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.stack([edges[:, 1], -edges[:, 0]], 1)  # outward for a CCW polygon
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offs = np.einsum("ij,ij->i", normals, hull)
    return normals, offs


def project_to_polygon(z: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """The point of a convex polygon (CCW vertices) nearest to z."""
    z = np.asarray(z, dtype=float)
    a = vertices
    b = np.roll(vertices, -1, axis=0)
    e = b - a
    if np.all(e[:, 0] * (z[1] - a[:, 1]) - e[:, 1] * (z[0] - a[:, 0]) >= 0):
        return z.copy()  # inside (left of every edge)
    t = np.clip(np.einsum("ij,ij->i", z - a, e) / np.maximum(np.einsum("ij,ij->i", e, e), 1e-300), 0.0, 1.0)
    q = a + t[:, None] * e
    return q[int(np.argmin(np.einsum("ij,ij->i", q - z, q - z)))]


#: task classes by their config name; add a task here to make it configurable
TASKS: dict[str, Callable[..., Task]] = {
    cls.name: cls
    for cls in (CoPBounds, FootstepBounds, TerminalConstraint, CoMVelocity, CoPVelocity, CoPPosition,
                FootstepProposal, FootstepFix, TerminalCoPCentre, DoubleSupportHull, RestConstraint)
}


def make_task(name: str, gain: float | None = None, options: dict[str, Any] | None = None) -> Task:
    """Instantiate a registered task by name."""
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; allowed: {sorted(TASKS)}")
    kwargs = dict(options or {})
    if gain is not None:
        kwargs["gain"] = gain
    return TASKS[name](**kwargs)
