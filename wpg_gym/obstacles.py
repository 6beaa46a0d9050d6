"""Obstacles: circles (static or moving at constant velocity) and walls (§5).

A circle of radius r at m(t) = m₀ + v·t (t absolute time) must be kept at
the *required distance* d = r + robot_radius + safety_margin from the CoM.
A wall is a half-plane {c : nᵀ(c − p) ≥ 0}: the free side is where its unit
normal n points, and the CoM must stay robot_radius + safety_margin inside.

Every function here is pure. :func:`clearance` measures the distance to
spare (negative = collision); :func:`trajectory_clearance` samples an
executed CoM trajectory inside every interval as well as at the samples.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from . import checks
from .model import intra_interval_matrices

__all__ = ["Circle", "Wall", "Obstacle", "from_spec", "clearance", "trajectory_clearance"]


@dataclass(frozen=True)
class Circle:
    """A disc of ``radius`` centred at ``center`` at t = 0, moving at ``velocity``.

    Any finite values are accepted (HuMoTo's points have radius 0, its crowd persons 0.8 m); the
    environment adds plausibility bounds for its observation (see ``SafeWalkEnv``).
    """

    center: tuple[float, float]
    radius: float = 0.0
    velocity: tuple[float, float] = (0.0, 0.0)
    kind = "circle"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", checks.pair("Circle.center", self.center))
        object.__setattr__(self, "velocity", checks.pair("Circle.velocity", self.velocity))
        object.__setattr__(self, "radius", checks.number("Circle.radius", self.radius, 0.0))

    @property
    def moving(self) -> bool:
        return self.velocity != (0.0, 0.0)

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """Centre at absolute time(s) t: shape (2,) or (len(t), 2)."""
        t = np.asarray(t, dtype=float)
        return np.asarray(self.center) + t[..., None] * np.asarray(self.velocity)

    def required(self, robot_radius: float, margin: float) -> float:
        return self.radius + robot_radius + margin


@dataclass(frozen=True)
class Wall:
    """The half-plane nᵀ(c − point) ≥ 0; ``normal`` points to the free side."""

    point: tuple[float, float]
    normal: tuple[float, float]
    kind = "wall"
    radius = 0.0
    velocity = (0.0, 0.0)
    moving = False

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

    def required(self, robot_radius: float, margin: float) -> float:
        return robot_radius + margin


Obstacle = Circle | Wall


def from_spec(spec) -> Obstacle:
    """An obstacle from a config :class:`~wpg_gym.config.ObstacleSpec`."""
    if spec.kind == "wall":
        return Wall(spec.center, spec.normal)
    return Circle(spec.center, spec.radius, spec.velocity)


def clearance(ob: Obstacle, c: np.ndarray, t: float | np.ndarray, required: float) -> np.ndarray:
    """Distance to spare between CoM position(s) c (…, 2) at time(s) t and an obstacle."""
    c = np.asarray(c, dtype=float)
    if ob.kind == "wall":
        n = np.asarray(ob.normal)
        return (c - np.asarray(ob.point)) @ n - required
    m = ob.position(t)
    return np.linalg.norm(c - m, axis=-1) - required


@functools.lru_cache(maxsize=32)
def _substep_matrices(T: float, w: float, substeps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times inside an interval and the (A(t), B(t)) stacks that map (ĉ_k, z_{k+1}) to ĉ(t)."""
    ts = np.linspace(0.0, T, substeps + 1)
    mats = [intra_interval_matrices(t, T, w) for t in ts]
    return ts, np.stack([m[0] for m in mats]), np.stack([m[1] for m in mats])


def trajectory_clearance(
    obstacles: Sequence[Obstacle],
    required: Sequence[float],
    times: np.ndarray,
    com: np.ndarray,
    cop_next: np.ndarray,
    T: float,
    w: float,
    substeps: int = 10,
) -> tuple[np.ndarray, np.ndarray]:
    """Clearance of an executed trajectory, at the samples and between them.

    times (n,), com (n, 6): the state at the start of each cycle;
    cop_next (n, 2): the CoP applied over it (at its end). Returns
    (at_samples, between), each (n, n_obstacles): the clearance of the
    state at the end of each interval, and the minimum over ``substeps``
    points inside it (both ends included).
    """
    n = len(times)
    k = len(obstacles)
    at = np.full((n, k), np.inf)
    between = np.full((n, k), np.inf)
    if n == 0 or k == 0:
        return at, between
    ts, Ai, Bi = _substep_matrices(float(T), float(w), int(substeps))
    # positions inside every interval: (n, S, 2)
    px = np.einsum("sj,nj->ns", Ai[:, 0, :], com[:, 0:3]) + Bi[None, :, 0] * cop_next[:, 0:1]
    py = np.einsum("sj,nj->ns", Ai[:, 0, :], com[:, 3:6]) + Bi[None, :, 0] * cop_next[:, 1:2]
    pos = np.stack([px, py], -1)
    tt = times[:, None] + ts[None, :]
    for i, (ob, d) in enumerate(zip(obstacles, required)):
        cl = clearance(ob, pos, tt, d)
        at[:, i] = cl[:, -1]
        between[:, i] = cl.min(axis=1)
    return at, between
