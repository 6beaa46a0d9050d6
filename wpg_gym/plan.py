"""An accepted plan: what one solved MPC cycle intends to do, in the world frame.

:func:`plan_from` turns a QP solution X = [Z; P] into the CoPs it applies,
the CoM states it predicts and the footsteps it lands (formulation §3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .condensing import Condensed
from .gait import Horizon

__all__ = ["TAIL_STATUS", "Plan", "plan_from"]


#: the raw status of a cycle whose solution is the last cycle's tail (CompiledEngine._tail_of): not solved
TAIL_STATUS = "the last solution's tail (its optimum, not solved)"


@dataclass
class Plan:
    """An accepted plan.

    cycle: the cycle it was made at; cop (N, 2): the CoP at the end of each
    interval; com (N, 6): the predicted CoM states at samples 1..N; steps
    (M, 2): the planned footsteps; horizon: its structure; x: the solution.
    """

    cycle: int
    cop: np.ndarray
    com: np.ndarray
    steps: np.ndarray
    horizon: Horizon
    x: np.ndarray


def plan_from(h: Horizon, cond: Condensed, s: np.ndarray, p0: np.ndarray, cycle: int, x: np.ndarray) -> Plan:
    """The plan of solution x (condensed offsets s (4 × 2N), support position p0)."""
    N, M = h.N, h.M
    pva = (cond.S_com @ x + s[:3].ravel()).reshape(3, N, 2)
    com = np.empty((N, 6))
    com[:, 0:3] = pva[:, :, 0].T
    com[:, 3:6] = pva[:, :, 1].T
    # footsteps p_j = p_{j-1} + R(θ_{j-1}) P_j, and the CoPs z_k = p_{step(k)} + R(θ_k) Z_k
    base = np.empty((M + 1, 2))
    base[0] = p0
    px, py = float(p0[0]), float(p0[1])
    for j in range(M):
        th = float(h.step_frame_yaw[j])
        c, sn = math.cos(th), math.sin(th)
        rx, ry = float(x[2 * N + 2 * j]), float(x[2 * N + 2 * j + 1])
        px, py = px + c * rx - sn * ry, py + sn * rx + c * ry
        base[j + 1, 0], base[j + 1, 1] = px, py
    Z = x[: 2 * N].reshape(N, 2)
    c, sn = h.cos_yaw, h.sin_yaw
    z = base[h.step_of]
    z[:, 0] += c * Z[:, 0] - sn * Z[:, 1]
    z[:, 1] += sn * Z[:, 0] + c * Z[:, 1]
    return Plan(cycle, z, com, base[1:], h, x)
