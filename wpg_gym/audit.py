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

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .obstacles import Obstacle, _substep_matrices, clearance

__all__ = ["Audit", "audit_trajectory", "REST_SPEED"]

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
    ts, Ai, Bi = _substep_matrices(float(T), float(w), int(substeps))
    com = np.asarray(com, dtype=float).reshape(-1, 6)
    cop_next = np.asarray(cop_next, dtype=float).reshape(-1, 2)
    # position and velocity at every substep: (n, S) per axis
    pos = np.stack([com[:, 0:3] @ Ai[:, 0, :].T + cop_next[:, 0:1] * Bi[None, :, 0],
                    com[:, 3:6] @ Ai[:, 0, :].T + cop_next[:, 1:2] * Bi[None, :, 0]], -1)
    vx = com[:, 0:3] @ Ai[:, 1, :].T + cop_next[:, 0:1] * Bi[None, :, 1]
    vy = com[:, 3:6] @ Ai[:, 1, :].T + cop_next[:, 1:2] * Bi[None, :, 1]
    speed = np.hypot(vx, vy)
    tt = np.asarray(times, dtype=float)[:, None] + ts[None, :]
    cl = np.stack([clearance(ob, pos, tt, d) for ob, d in zip(obstacles, required)])  # (K, n, S)
    per = cl.min(axis=(1, 2))
    bad = (cl < -tol).any(axis=0)
    contact = bool(bad.any())
    vmax = float(speed[bad].max()) if contact else 0.0
    return Audit(float(per.min()), per, contact, bool(contact and vmax >= rest_speed), vmax)
