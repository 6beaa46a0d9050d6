"""An independent safety audit of an executed trajectory: clearance and speed between samples.

The filter's guarantees are stated on its constraint rows; this module
checks what the robot actually did, without them. From the state at the
start of every executed cycle and the CoP applied over it, the exact CoM
path is rebuilt at ``substeps`` points inside every interval (the model's
closed form, :func:`wpg_gym.model.intra_interval_matrices`), and each
point is measured against every obstacle at that very time. A point
closer than the required distance is a *contact*; it is *at rest* when the
CoM speed there is below ``rest_speed`` (1 cm/s, formulation §5: passive
safety allows contact with a moving obstacle only at rest), *moving*
otherwise.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .caching import memo
from .model import intra_interval_matrices
from .obstacles import Obstacle, clearance

__all__ = ["Audit", "audit_trajectory", "trajectory_clearance", "substep_path", "substep_matrices", "REST_SPEED"]

#: CoM speed (m/s) below which the robot counts as at rest
REST_SPEED = 0.01


@dataclass(frozen=True)
class Audit:
    """What an executed trajectory did near the obstacles.

    min_clearance: the smallest clearance over the path (m; inf without
    obstacles); per_obstacle: the same per obstacle (K,); contact: some
    point was closer than a required distance; moving_contact: such a point
    had a CoM speed of at least ``rest_speed``; contact_speed: the largest
    CoM speed at a contact point (0 without contact).
    """

    min_clearance: float
    per_obstacle: np.ndarray
    contact: bool
    moving_contact: bool
    contact_speed: float

    @property
    def contact_at_rest(self) -> bool:
        return self.contact and not self.moving_contact


_SUBSTEPS = memo("audit.substeps", 32)


def substep_matrices(T: float, w: float, substeps: int = 10) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times inside an interval and the (A(t), B(t)) stacks that map (ĉ_k, z_{k+1}) to ĉ(t)."""

    def build() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ts = np.linspace(0.0, T, substeps + 1)
        mats = [intra_interval_matrices(t, T, w) for t in ts]
        return ts, np.stack([m[0] for m in mats]), np.stack([m[1] for m in mats])

    return _SUBSTEPS.get((T, w, substeps), build)


def substep_path(
    times: np.ndarray, com: np.ndarray, cop_next: np.ndarray, T: float, w: float, substeps: int = 10
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The executed CoM path inside every interval: (times (n, S), positions (n, S, 2), velocities (n, S, 2)).

    times (n,), com (n, 6): the state at the start of each cycle; cop_next
    (n, 2): the CoP applied over it (at its end); S = substeps + 1 points
    per interval, both ends included.
    """
    ts, Ai, Bi = substep_matrices(float(T), float(w), int(substeps))
    com = np.asarray(com, dtype=float).reshape(-1, 6)
    cop_next = np.asarray(cop_next, dtype=float).reshape(-1, 2)
    axis = [(com[:, 0:3], cop_next[:, 0:1]), (com[:, 3:6], cop_next[:, 1:2])]
    pos = np.stack([c @ Ai[:, 0, :].T + z * Bi[None, :, 0] for c, z in axis], -1)
    vel = np.stack([c @ Ai[:, 1, :].T + z * Bi[None, :, 1] for c, z in axis], -1)
    return np.asarray(times, dtype=float)[:, None] + ts[None, :], pos, vel


def _clearances(
    obstacles: Sequence[Obstacle], required: Sequence[float], tt: np.ndarray, pos: np.ndarray
) -> np.ndarray:
    """(K, n, S): every obstacle against every point of the path."""
    return np.stack([clearance(ob, pos, tt, d) for ob, d in zip(obstacles, required)])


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

    Returns (at_samples, between), each (n, n_obstacles): the clearance of
    the state at the end of each interval, and the minimum over the points
    inside it (both ends included).
    """
    n, k = len(times), len(obstacles)
    if n == 0 or k == 0:
        return np.full((n, k), np.inf), np.full((n, k), np.inf)
    tt, pos, _ = substep_path(times, com, cop_next, T, w, substeps)
    cl = _clearances(obstacles, required, tt, pos)
    return cl[:, :, -1].T.copy(), cl.min(axis=2).T.copy()


def audit_trajectory(
    obstacles: Sequence[Obstacle],
    required: Sequence[float],
    times: np.ndarray,
    com: np.ndarray,
    cop_next: np.ndarray,
    T: float,
    w: float,
    substeps: int = 10,
    rest_speed: float = REST_SPEED,
    tol: float = 1e-9,
) -> Audit:
    """Audit cycles given by times (n,), the state at their start com (n, 6) and the CoP applied (n, 2)."""
    k = len(obstacles)
    if k == 0 or len(times) == 0:
        return Audit(np.inf, np.full(k, np.inf), False, False, 0.0)
    tt, pos, vel = substep_path(times, com, cop_next, T, w, substeps)
    speed = np.hypot(vel[..., 0], vel[..., 1])
    cl = _clearances(obstacles, required, tt, pos)
    per = cl.min(axis=(1, 2))
    bad = (cl < -tol).any(axis=0)
    contact = bool(bad.any())
    vmax = float(speed[bad].max()) if contact else 0.0
    return Audit(float(per.min()), per, contact, bool(contact and vmax >= rest_speed), vmax)
