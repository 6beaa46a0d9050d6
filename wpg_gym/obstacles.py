"""Obstacles: one class per kind, each knowing its distance, its avoidance rows and its drawing (§5).

An obstacle kind is a frozen dataclass that supplies

- ``required(robot_radius, margin)``: the CoM distance to keep from it;
- ``clearance(c, t, required)``: the distance to spare of CoM point(s) at
  time(s) t (negative: a collision), used by the audit and the env;
- ``half_planes(group, ...)`` (a classmethod, vectorised over all the
  obstacles of that kind): the linearised avoidance rows n_kᵀ(c_k − m_k)
  ≥ d + δ at the samples, and any extra rows on the stop point (see
  :class:`HalfPlanes`); :class:`~wpg_gym.avoidance.CollisionAvoidance`
  stacks them;
- ``shape(t, required, centre, reach)``: what to draw at time t (a
  :class:`Shape`, read by the renderer and the walk plot);
- ``speed`` (m/s) and ``moving``.

Kinds here:

- :class:`Circle`: a disc of radius r at m(t) = m₀ + v·t (t absolute
  time), static or moving at constant velocity; d = r + robot_radius +
  safety_margin. Its rows take the tangent half-plane at the reference
  CoM, and a moving circle adds one row keeping the stop point off its
  predicted path.
- :class:`Person`: a sensed person, as the robot believes it: a circle
  predicted at constant velocity from an estimate made at ``stamp``, its
  required distance widened at time t by the declared uncertainty
  ρ(τ) = ρ₀ + ρ₁·τ + ρ₂·τ², τ = t − stamp (``wpg_gym.crowd.prediction``).
  Always treated as moving (a person standing still may start walking).
- :class:`Wall`: the half-plane {c : nᵀ(c − p) ≥ 0}; the free side is
  where its unit normal points, d = robot_radius + safety_margin. Already
  linear: its rows are its own boundary, shifted.

Register a new kind in :data:`KINDS` (by its ``kind`` name) so configs can
name it.

:class:`ObstacleSet` is a tuple of these obstacles that also holds their
fields as arrays, for the readers that work on arrays (the compiled
engine, the avoidance task's distances, a crowd's model check and
observation): a crowd's sensor builds its people so, in bulk, every cycle.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from . import checks
from .geometry import required_distance

__all__ = [
    "Circle",
    "Person",
    "Wall",
    "Obstacle",
    "Shape",
    "widening_at",
    "HalfPlanes",
    "KINDS",
    "from_spec",
    "clearance",
    "DEGENERATE_NORMAL",
    "ObstacleSet",
    "PendingObstacles",
]

_new, _set = object.__new__, object.__setattr__

#: normal used where the reference CoM coincides with a circle's centre (pointing backwards along x)
DEGENERATE_NORMAL = np.array([-1.0, 0.0])
#: points of a unit circle, for drawing
_UNIT = np.stack([np.cos(np.linspace(0, 2 * math.pi, 65)), np.sin(np.linspace(0, 2 * math.pi, 65))], 1)


@dataclass
class Shape:
    """What to draw of one obstacle at one time, in world coordinates.

    body: filled polygons (a disc; a wall's half-plane, as far as ``reach``);
    lines: its boundary lines; required: the outline at the required
    distance; point: a marker for an obstacle with no extent; position and
    velocity: where it is and how it moves (an arrow, when moving).
    extent: the points a view fitted to the obstacle must hold; None (the
    default) means every point it draws (body, lines, required, point and
    position), which suits a bounded obstacle; an unbounded one (a wall,
    drawn as far as ``reach``) names its own.
    """

    body: list[np.ndarray] = field(default_factory=list)
    lines: list[np.ndarray] = field(default_factory=list)
    required: list[np.ndarray] = field(default_factory=list)
    point: np.ndarray | None = None
    position: np.ndarray = field(default_factory=lambda: np.zeros(2))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))
    extent: np.ndarray | None = None
    #: a person, drawn as one even while standing still
    person: bool = False

    @property
    def moving(self) -> bool:
        """Drawn as a person: one, or an obstacle with a velocity."""
        return self.person or bool(np.any(np.asarray(self.velocity) != 0.0))

    def extent_points(self) -> np.ndarray:
        """The points (k, 2) that a view showing this obstacle must hold (see ``extent``)."""
        if self.extent is not None:
            return np.asarray(self.extent, dtype=float).reshape(-1, 2)
        parts = [*self.body, *self.lines, *self.required, np.asarray(self.position, dtype=float)]
        if self.point is not None:
            parts.append(np.asarray(self.point, dtype=float))
        return np.vstack([np.asarray(q, dtype=float).reshape(-1, 2) for q in parts])


@dataclass
class HalfPlanes:
    """The avoidance rows of a group of K obstacles over N samples, in position space.

    Row k of obstacle i: n[i, k]ᵀ (c_k − m[i, k]) ≥ d_i + δ_i (+ the stop
    margin at k = N, where n[i, N−1] is also the capture-point row's
    normal). clear (K, N): the reference path's clearance, for screening.
    stop_rows: extra rows on the stop point c_N, as (normals (R, 2), points
    (R, 2), right-hand sides (R,)), meaning nᵀ(c_N − q) ≥ b.
    """

    n: np.ndarray
    m: np.ndarray
    clear: np.ndarray
    stop_rows: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    #: the rays of the stop rows: where each starts (R, 2) and its unit direction (R, 2)
    path_origin: np.ndarray | None = None
    path_direction: np.ndarray | None = None


def path_side(origin: np.ndarray, direction: np.ndarray, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(normals (R, 2), nearest points (R, 2)): each ray's point q nearest a point, and the unit normal from q
    towards it (the ray's left perpendicular when the point lies on the ray)."""
    along = np.maximum(np.einsum("kc,kc->k", point[None] - origin, direction), 0.0)
    q = origin + along[:, None] * direction
    return _unit(point[None] - q, np.stack([-direction[:, 1], direction[:, 0]], 1)), q


def path_distance(origin: np.ndarray, direction: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Distance (R,) from a point (2,) to each ray {origin + s·direction, s ≥ 0} (unit directions)."""
    along = np.maximum(np.einsum("kc,kc->k", point[None] - origin, direction), 0.0)
    d = point[None] - (origin + along[:, None] * direction)
    return np.hypot(d[:, 0], d[:, 1])


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """v / ‖v‖ along the last axis; ``fallback`` (broadcast) where ‖v‖ vanishes."""
    norm = np.sqrt(np.einsum("...c,...c->...", v, v))
    if norm.min(initial=np.inf) > 1e-12:
        return v / norm[..., None]
    return np.where((norm > 1e-12)[..., None], v / np.maximum(norm, 1e-300)[..., None], fallback)


@dataclass(frozen=True)
class Circle:
    """A disc of ``radius`` centred at ``center`` at t = 0, moving at ``velocity``.

    Any finite values are accepted (HuMoTo's points have radius 0, its crowd persons 0.8 m); the
    environment adds plausibility bounds for its observation (see ``SafeWalkEnv``).
    """

    center: tuple[float, float]
    radius: float = 0.0
    velocity: tuple[float, float] = (0.0, 0.0)
    kind: ClassVar[str] = "circle"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", checks.pair("Circle.center", self.center))
        object.__setattr__(self, "velocity", checks.pair("Circle.velocity", self.velocity))
        object.__setattr__(self, "radius", checks.number("Circle.radius", self.radius, 0.0))

    @property
    def moving(self) -> bool:
        return self.velocity != (0.0, 0.0)

    @property
    def speed(self) -> float:
        return math.hypot(*self.velocity)

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """Centre at absolute time(s) t: shape (2,) or (len(t), 2)."""
        t = np.asarray(t, dtype=float)
        return np.asarray(self.center) + t[..., None] * np.asarray(self.velocity)

    @classmethod
    def from_spec(cls, spec) -> Circle:
        return cls(spec.center, spec.radius, spec.velocity)

    def required(self, robot_radius: float, margin: float) -> float:
        return required_distance(self.radius, robot_radius, margin)

    def clearance(self, c: np.ndarray, t: float | np.ndarray, required: float) -> np.ndarray:
        return np.linalg.norm(np.asarray(c, dtype=float) - self.position(t), axis=-1) - required

    @classmethod
    def half_planes(
        cls,
        group: Sequence[Circle],
        ref: np.ndarray,
        xi_ref: np.ndarray,
        times: np.ndarray,
        now: float,
        required: np.ndarray,
        segment: bool,
    ) -> HalfPlanes:
        """Tangent half-planes at the reference CoM ref (N, 2), the obstacles at the sample times.

        The terminal normal (sample N and the capture-point row) is taken at
        the point of the reference segment [c_N, ξ_N] nearest the obstacle
        when ``segment``, at c_N otherwise. Moving circles add a row keeping
        the stop point off their predicted path, with ``required`` (d + δ +
        stop margin) as its right-hand side (see :meth:`path_rows`).
        """
        centers = np.array([ob.center for ob in group], dtype=float)
        vels = np.array([ob.velocity for ob in group], dtype=float)
        # the path row needs a direction: a circle (or a person) whose velocity is not 0
        moving = np.array([ob.velocity != (0.0, 0.0) for ob in group])
        if moving.any():
            m = centers[:, None, :] + times[None, :, None] * vels[:, None, :]
        else:
            m = np.repeat(centers[:, None, :], len(times), axis=1)
        diff = ref[None] - m
        n = _unit(diff, DEGENERATE_NORMAL)
        clear = np.sqrt(np.einsum("knc,knc->kn", diff, diff))
        if segment:
            mN, cN = m[:, -1, :], ref[-1]
            seg = xi_ref - cN
            L = float(seg @ seg)
            if L > 1e-24:
                tt = np.minimum(np.maximum((mN - cN) @ seg * (1.0 / L), 0.0), 1.0)
                q = cN + tt[:, None] * seg - mN
            else:
                q = cN - mN
            n[:, -1, :] = _unit(q, DEGENERATE_NORMAL)
        stop = origin = direction = None
        if moving.any():
            origin, v = centers[moving] + now * vels[moving], vels[moving]
            stop = cls.path_rows(origin, v, ref[-1], required[moving])
            direction = v / np.hypot(v[:, 0], v[:, 1])[:, None]
        return HalfPlanes(n, m, clear, stop, origin, direction)

    @staticmethod
    def path_rows(now: np.ndarray, vels: np.ndarray, stop: np.ndarray, required: np.ndarray):
        """Rows keeping the stop point c_N off each moving circle's predicted path (formulation §5).

        The path is the ray {m(t) + s·v̂, s ≥ 0} from where the obstacle is
        now (``now`` (R, 2)): everywhere it will ever be at constant
        velocity. Linearised at the committed plan's stop point ŝ:
        n·(c_N − q) ≥ D with q the ray's point nearest ŝ and
        n = (ŝ − q)/‖ŝ − q‖. As time goes on the ray only shrinks, so a stop
        that was clear stays clear and the committed plan stays feasible. A
        committed stop already inside (‖ŝ − q‖ < D: the robot stands in
        someone's path) relaxes its row to ‖ŝ − q‖: the new stop may not get
        deeper, and the QP stays feasible. On the ray itself the normal is
        the ray's left perpendicular.
        """
        vhat = vels / np.hypot(vels[:, 0], vels[:, 1])[:, None]
        along = np.maximum(np.einsum("kc,kc->k", stop[None] - now, vhat), 0.0)
        q = now + along[:, None] * vhat
        diff = stop[None] - q
        dist = np.hypot(diff[:, 0], diff[:, 1])
        n = _unit(diff, np.stack([-vhat[:, 1], vhat[:, 0]], 1))
        return n, q, np.minimum(required, dist)

    def shape(self, t: float, required: float | None, centre: np.ndarray, reach: float) -> Shape:
        m = self.position(t)
        s = Shape(position=m, velocity=np.asarray(self.velocity, dtype=float))
        if self.radius > 0.0:
            s.body.append(m + self.radius * _UNIT)
        else:  # a point obstacle: still show where it is
            s.point = m
        if required is not None and required > 0.0:
            s.required.append(m + required * _UNIT)
        return s


def widening_at(stamps: np.ndarray, coef: np.ndarray, times: np.ndarray) -> np.ndarray:
    """ρ_k (K, N) of K people at the sample times t_k (N,): ρ(τ) at τ = max(t_k + T − stamp, 0).

    coef (K, 3) = (ρ₀, ρ₁, ρ₂) per person; T is the samples' spacing. Each
    row is widened by the uncertainty at the *end* of the interval that
    follows its sample: the disc a person may occupy only grows, so the
    CoM, outside the disc of t_k + T at both ends of [t_k, t_k + T] (the
    row of sample k + 1 is wider still), is outside every smaller disc in
    between, and the between-sample margin δ covers the chord as for a
    circle of that radius.
    """
    T = float(times[1] - times[0]) if len(times) > 1 else 0.0
    tau = np.maximum(times[None, :] + T - stamps[:, None], 0.0)
    return coef[:, :1] + tau * (coef[:, 1:2] + tau * coef[:, 2:3])


@dataclass(frozen=True)
class Person(Circle):
    """A sensed person: a :class:`Circle` whose prediction carries a declared error.

    ``center`` and ``velocity`` follow Circle's convention (the centre at
    t = 0, so that m(t) = center + v·t); build one from an estimate made at
    ``stamp`` with :meth:`estimate`. ``widening`` = (ρ₀, ρ₁, ρ₂): at time t
    the avoidance rows keep ρ(τ) = ρ₀ + ρ₁·τ + ρ₂·τ² more than the required
    distance, τ = max(t − stamp, 0). ``ident`` names the person across
    estimates (−1: unknown). A person is always ``moving``, whatever its
    estimated velocity: it gets the between-sample margin and, when its
    estimated speed is not 0, the path row.
    """

    stamp: float = 0.0
    widening: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ident: int = -1
    kind: ClassVar[str] = "person"

    def __post_init__(self) -> None:
        super().__post_init__()
        w = checks.real_vector("Person.widening", self.widening, 3, "(rho0, rho1, rho2), each finite and >= 0")
        if (w < 0).any():
            raise ValueError(f"Person.widening: each of (rho0, rho1, rho2) must be >= 0, got {w.tolist()}")
        object.__setattr__(self, "widening", tuple(float(v) for v in w))
        object.__setattr__(self, "stamp", checks.number("Person.stamp", self.stamp))

    @classmethod
    def estimate(
        cls,
        position: Sequence[float],
        velocity: Sequence[float],
        radius: float,
        stamp: float,
        widening: Sequence[float] = (0.0, 0.0, 0.0),
        ident: int = -1,
    ) -> Person:
        """A person estimated at ``position`` with ``velocity`` at time ``stamp``."""
        p = np.asarray(position, dtype=float)
        v = np.asarray(velocity, dtype=float)
        c = p - stamp * v
        return cls((float(c[0]), float(c[1])), radius, (float(v[0]), float(v[1])), stamp, tuple(widening), ident)

    @classmethod
    def trusted(
        cls,
        center: tuple[float, float],
        radius: float,
        velocity: tuple[float, float],
        stamp: float,
        widening: tuple[float, float, float],
        ident: int,
    ) -> Person:
        """A person from values already checked (the sensor's: finite floats, ρ ≥ 0): no checks, for speed."""
        p = _new(cls)
        # a frozen dataclass refuses setattr, not object's: its __dict__ given at once holds every field
        _set(
            p,
            "__dict__",
            {
                "center": center,
                "radius": radius,
                "velocity": velocity,
                "stamp": stamp,
                "widening": widening,
                "ident": ident,
            },
        )
        return p

    @property
    def moving(self) -> bool:  # type: ignore[override]
        return True

    def uncertainty(self, t: float | np.ndarray) -> np.ndarray:
        """ρ at absolute time(s) t: the distance beyond the prediction the person may be (m)."""
        tau = np.maximum(np.asarray(t, dtype=float) - self.stamp, 0.0)
        r0, r1, r2 = self.widening
        return r0 + tau * (r1 + tau * r2)

    @classmethod
    def half_planes(
        cls,
        group: Sequence[Person],
        ref: np.ndarray,
        xi_ref: np.ndarray,
        times: np.ndarray,
        now: float,
        required: np.ndarray,
        segment: bool,
    ) -> HalfPlanes:
        """Circle's rows, each kept ρ_k further out: nᵀ(c_k − m_k) ≥ d + δ + ρ_k (see :func:`widening_at`).

        Written as Circle's row against the point m_k + ρ_k·n_k (‖n_k‖ = 1),
        so the rows keep their form; the clearance used for screening drops
        by ρ_k. The path row (estimated speed not 0) is Circle's.
        """
        hp = Circle.half_planes(group, ref, xi_ref, times, now, required, segment)
        rho = widening_at(
            np.array([p.stamp for p in group], dtype=float),
            np.array([p.widening for p in group], dtype=float),
            times,
        )
        return dataclasses.replace(hp, m=hp.m + rho[:, :, None] * hp.n, clear=hp.clear - rho)

    def shape(self, t: float, required: float | None, centre: np.ndarray, reach: float) -> Shape:
        """Circle's drawing, its required outline widened by ρ(t); a person even while standing still."""
        wide = None if required is None else required + float(self.uncertainty(t))
        return dataclasses.replace(super().shape(t, wide, centre, reach), person=True)


@dataclass(frozen=True)
class Wall:
    """The half-plane nᵀ(c − point) ≥ 0; ``normal`` points to the free side."""

    point: tuple[float, float]
    normal: tuple[float, float]
    kind: ClassVar[str] = "wall"
    radius: ClassVar[float] = 0.0
    velocity: ClassVar[tuple[float, float]] = (0.0, 0.0)
    moving: ClassVar[bool] = False
    speed: ClassVar[float] = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", checks.pair("Wall.point", self.point))
        n = checks.real_vector("Wall.normal", self.normal, 2, "a non-zero pair [nx, ny]")
        norm = float(np.hypot(*n))
        if norm < 1e-12:
            raise ValueError(f"Wall.normal: must be a non-zero pair [nx, ny], got {list(self.normal)}")
        object.__setattr__(self, "normal", (float(n[0] / norm), float(n[1] / norm)))

    @property
    def center(self) -> tuple[float, float]:
        return self.point

    def position(self, t: float | np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.broadcast_to(np.asarray(self.point), t.shape + (2,)).copy()

    @classmethod
    def from_spec(cls, spec) -> Wall:
        return cls(spec.center, spec.normal)

    def required(self, robot_radius: float, margin: float) -> float:
        return required_distance(0.0, robot_radius, margin)

    def clearance(self, c: np.ndarray, t: float | np.ndarray, required: float) -> np.ndarray:
        return (np.asarray(c, dtype=float) - np.asarray(self.point)) @ np.asarray(self.normal) - required

    @classmethod
    def half_planes(
        cls,
        group: Sequence[Wall],
        ref: np.ndarray,
        xi_ref: np.ndarray,
        times: np.ndarray,
        now: float,
        required: np.ndarray,
        segment: bool,
    ) -> HalfPlanes:
        """A wall is its own half-plane: the same normal at every sample (clear: the reference's offset)."""
        p = np.array([w.point for w in group], dtype=float)
        normals = np.array([w.normal for w in group], dtype=float)
        N = len(times)
        n = np.repeat(normals[:, None, :], N, axis=1)
        m = np.repeat(p[:, None, :], N, axis=1)
        clear = np.einsum("knc,kc->kn", ref[None] - m, normals)
        return HalfPlanes(n, m, clear)

    def shape(self, t: float, required: float | None, centre: np.ndarray, reach: float) -> Shape:
        p = np.asarray(self.point, dtype=float)
        n = np.asarray(self.normal, dtype=float)
        tng = np.array([-n[1], n[0]])
        off = reach + float(np.hypot(*(p - np.asarray(centre, dtype=float))))  # covers the view wherever p is
        s = Shape(position=p, extent=np.array([p, p + (required or 0.0) * n]))
        s.body.append(np.array([p + off * tng, p - off * tng, p - off * (tng + n), p + off * (tng - n)]))
        s.lines.append(np.array([p - off * tng, p + off * tng]))
        if required is not None:
            q = p + required * n
            s.required.append(np.array([q - off * tng, q + off * tng]))
        return s


Obstacle = Circle | Wall

#: obstacle kinds by the name configs use
KINDS: dict[str, type] = {"circle": Circle, "person": Person, "wall": Wall}


def from_spec(spec) -> Obstacle:
    """An obstacle from a config :class:`~wpg_gym.config.ObstacleSpec` (its kind's ``from_spec``)."""
    return KINDS[spec.kind].from_spec(spec)


def clearance(ob: Obstacle, c: np.ndarray, t: float | np.ndarray, required: float) -> np.ndarray:
    """Distance to spare between CoM position(s) c (…, 2) at time(s) t and an obstacle."""
    return ob.clearance(c, t, required)


class ObstacleSet(tuple):
    """A tuple of obstacles that also holds their fields as arrays, one row per obstacle, in its order.

    ``kind`` (K,) int64: 0 a circle or a person, 1 a wall; ``center`` (K, 2) (a wall's point); ``velocity``
    (K, 2); ``normal`` (K, 2) (a wall's, 0 otherwise); ``radius`` (K,); ``speed`` (K,) (each obstacle's
    ``speed``); ``widen`` (K, 4): a person's stamp and widening (ρ₀, ρ₁, ρ₂), 0 otherwise; ``ident`` (K,)
    int64: a person's, −1 otherwise; ``person`` (K,) bool: its ``kind`` is "person". Every array holds
    exactly the values the objects hold (the same floats), so a reader gets the same answer from either.
    ``plain``: every obstacle is a Circle, a Person or a Wall (the kinds the arrays describe). Build one with
    :meth:`of` (from the objects), :meth:`people` (persons and their fields, made together) or :meth:`join`;
    the arrays are never changed.
    """

    _FIELDS = ("kind", "center", "velocity", "normal", "radius", "speed", "widen", "ident", "person")

    @classmethod
    def _make(cls, items: tuple, plain: bool, arrays: Sequence[np.ndarray]) -> ObstacleSet:
        out = cls(items)
        out.__dict__.update(zip(cls._FIELDS, arrays))
        out.plain = plain
        return out

    @classmethod
    def of(cls, obstacles: Sequence) -> ObstacleSet:
        """The set of these obstacle objects (an ObstacleSet is returned as it is)."""
        if isinstance(obstacles, ObstacleSet):
            return obstacles
        items = tuple(obstacles)
        K = len(items)
        rows = []
        for o in items:
            c, v = o.center, o.velocity
            p = 1.0 if getattr(o, "kind", None) == "person" else 0.0
            if isinstance(o, Wall):
                nx, ny = o.normal
                rows.append((1.0, c[0], c[1], v[0], v[1], nx, ny, 0.0, 0.0, 0.0, 0.0, 0.0, o.speed, -1.0, p))
            elif isinstance(o, Person):
                w0, w1, w2 = o.widening
                rows.append((0.0, c[0], c[1], v[0], v[1], 0.0, 0.0, o.stamp, w0, w1, w2, o.radius, o.speed, o.ident, p))
            else:
                rows.append((0.0, c[0], c[1], v[0], v[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, o.radius, o.speed, -1.0, p))
        a = np.array(rows, dtype=float).reshape(K, 15)
        plain = all(type(o) in (Circle, Person, Wall) for o in items)
        arrays = (
            a[:, 0].astype(np.int64),
            np.ascontiguousarray(a[:, 1:3]),
            np.ascontiguousarray(a[:, 3:5]),
            np.ascontiguousarray(a[:, 5:7]),
            np.ascontiguousarray(a[:, 11]),
            np.ascontiguousarray(a[:, 12]),
            np.ascontiguousarray(a[:, 7:11]),
            a[:, 13].astype(np.int64),
            a[:, 14] != 0.0,
        )
        return cls._make(items, plain, arrays)

    @classmethod
    def people(
        cls,
        persons: tuple[Person, ...] | Callable[[], tuple[Person, ...]],
        center: np.ndarray,
        velocity: np.ndarray,
        radius: np.ndarray,
        speed: np.ndarray,
        widen: np.ndarray,
        ident: np.ndarray,
    ) -> ObstacleSet | PendingObstacles:
        """Persons made together with their fields' arrays (which must hold the persons' own values:
        ``speed`` is each one's ``math.hypot`` of its velocity, ``widen`` (K, 4) its stamp and widening).
        persons: the objects, or what makes them (a :class:`PendingObstacles` is returned, its objects made
        when asked for)."""
        K = len(center)
        arrays = (
            np.zeros(K, dtype=np.int64),
            center,
            velocity,
            np.zeros((K, 2)),
            radius,
            speed,
            widen,
            np.asarray(ident, dtype=np.int64),
            np.ones(K, dtype=bool),
        )
        if callable(persons):
            return PendingObstacles(arrays, True, lambda: cls._make(tuple(persons()), True, arrays))
        return cls._make(tuple(persons), True, arrays)

    @classmethod
    def join(cls, *sets: ObstacleSet | PendingObstacles) -> ObstacleSet | PendingObstacles:
        """The sets one after the other (pending while one of them is: its objects made when asked for)."""
        if len(sets) == 1:
            return sets[0]
        arrays = [np.concatenate([s.__dict__[f] for s in sets]) for f in cls._FIELDS]
        plain = all(s.plain for s in sets)
        if any(isinstance(s, PendingObstacles) for s in sets):
            return PendingObstacles(arrays, plain, lambda: cls._make(_items(sets), plain, arrays))
        return cls._make(_items(sets), plain, arrays)


def _items(sets: Sequence) -> tuple:
    """The objects of the sets, one after the other (a pending set's made)."""
    return tuple(itertools.chain.from_iterable(s.objects() if isinstance(s, PendingObstacles) else s for s in sets))


def _made(objects: ObstacleSet) -> ObstacleSet:
    """A pending set unpickles as the ObstacleSet it makes."""
    return objects


class PendingObstacles:
    """An :class:`ObstacleSet`'s arrays before its objects: :meth:`objects` makes the set (once, when first
    asked). A crowd's sensed people are given to the filter so, every cycle: the readers of arrays (the
    compiled engine, the avoidance task's distances, the model check, the observation kernel) never make
    them; :attr:`wpg_gym.mpc.WalkingMPC.obstacles` and the env's ``beliefs`` do, when read. It has the set's
    array fields and ``plain``, and its length; it pickles as the ObstacleSet it makes."""

    def __init__(self, arrays: Sequence[np.ndarray], plain: bool, make: Callable[[], ObstacleSet]) -> None:
        self.__dict__.update(zip(ObstacleSet._FIELDS, arrays))
        self.plain = plain
        self._make = make
        self._objects: ObstacleSet | None = None

    def __len__(self) -> int:
        return len(self.kind)

    def objects(self) -> ObstacleSet:
        """The ObstacleSet (made on the first call)."""
        if self._objects is None:
            self._objects = self._make()
        return self._objects

    def __reduce__(self):
        return (_made, (self.objects(),))
