"""The environment's per-step arithmetic in numba: the audit between samples and the observation.

References: :func:`wpg_gym.audit.audit_trajectory` and
:meth:`wpg_gym.envs.observation.ObservationLayout.fill`; the tests compare
them on identical inputs. Obstacles are given as arrays: kind (0 circle, 1
wall), centre (a wall's point), velocity, radius, wall normal.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["audit_path", "observe", "obstacle_arrays"]


def obstacle_arrays(obstacles) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(kind, centre, velocity, radius, normal) arrays of circles and walls."""
    K = len(obstacles)
    kind = np.array([1 if o.kind == "wall" else 0 for o in obstacles], dtype=np.int64)
    center = np.array([o.center for o in obstacles], dtype=float).reshape(K, 2)
    vel = np.array([o.velocity for o in obstacles], dtype=float).reshape(K, 2)
    radius = np.array([o.radius for o in obstacles], dtype=float)
    normal = np.array([o.normal if o.kind == "wall" else (0.0, 0.0) for o in obstacles], dtype=float).reshape(K, 2)
    return kind, center, vel, radius, normal


@njit(cache=True)
def _clearance(
    i: int,
    kind: np.ndarray,
    center: np.ndarray,
    vel: np.ndarray,
    normal: np.ndarray,
    required: np.ndarray,
    px: float,
    py: float,
    t: float,
) -> float:
    """Obstacle i's clearance of the point (px, py) at time t."""
    if kind[i] == 1:
        return (px - center[i, 0]) * normal[i, 0] + (py - center[i, 1]) * normal[i, 1] - required[i]
    dx, dy = px - (center[i, 0] + t * vel[i, 0]), py - (center[i, 1] + t * vel[i, 1])
    return math.sqrt(dx * dx + dy * dy) - required[i]


@njit(cache=True)
def audit_path(
    times: np.ndarray,
    com: np.ndarray,
    cop: np.ndarray,
    ts: np.ndarray,
    Ai: np.ndarray,
    Bi: np.ndarray,
    kind: np.ndarray,
    center: np.ndarray,
    vel: np.ndarray,
    normal: np.ndarray,
    required: np.ndarray,
    rest_speed: float,
    tol: float,
) -> tuple:
    """(min clearance, per obstacle (K,), contact, moving contact, largest speed at a contact)."""
    K = kind.shape[0]
    per = np.full(K, np.inf)
    contact = False
    vmax = 0.0
    for c in range(times.shape[0]):
        for q in range(ts.shape[0]):
            px = Ai[q, 0, 0] * com[c, 0] + Ai[q, 0, 1] * com[c, 1] + Ai[q, 0, 2] * com[c, 2] + Bi[q, 0] * cop[c, 0]
            py = Ai[q, 0, 0] * com[c, 3] + Ai[q, 0, 1] * com[c, 4] + Ai[q, 0, 2] * com[c, 5] + Bi[q, 0] * cop[c, 1]
            t = times[c] + ts[q]
            bad = False
            for i in range(K):
                cl = _clearance(i, kind, center, vel, normal, required, px, py, t)
                per[i] = min(per[i], cl)
                if cl < -tol:
                    bad = True
            if bad:
                contact = True
                vx = Ai[q, 1, 0] * com[c, 0] + Ai[q, 1, 1] * com[c, 1] + Ai[q, 1, 2] * com[c, 2] + Bi[q, 1] * cop[c, 0]
                vy = Ai[q, 1, 0] * com[c, 3] + Ai[q, 1, 1] * com[c, 4] + Ai[q, 1, 2] * com[c, 5] + Bi[q, 1] * cop[c, 1]
                vmax = max(vmax, math.sqrt(vx * vx + vy * vy))
    mn = np.inf
    for i in range(K):
        mn = min(mn, per[i])
    return mn, per, contact, contact and vmax >= rest_speed, vmax


@njit(cache=True)
def observe(
    goal: np.ndarray,
    com: np.ndarray,
    sup: np.ndarray,
    swing: np.ndarray,
    support_left: bool,
    standing: bool,
    time: float,
    kind: np.ndarray,
    center: np.ndarray,
    vel: np.ndarray,
    radius: np.ndarray,
    normal: np.ndarray,
    required: np.ndarray,
    correction: np.ndarray,
    intervened: bool,
    n_obs: int,
    low: np.ndarray,
    high: np.ndarray,
) -> np.ndarray:
    """The observation vector (see wpg_gym.envs.observation for its layout)."""
    size = low.shape[0]
    out = np.zeros(size)
    c, s = math.cos(sup[2]), math.sin(sup[2])
    ox, oy = sup[0], sup[1]

    def local(x: float, y: float) -> tuple:  # Rᵀ (x, y)
        return c * x + s * y, -s * x + c * y

    out[0], out[1] = local(goal[0] - ox, goal[1] - oy)
    out[2], out[3] = local(com[0] - ox, com[3] - oy)
    out[4], out[5] = local(com[1], com[4])
    out[6], out[7] = local(com[2], com[5])
    out[8], out[9] = local(swing[0] - ox, swing[1] - oy)
    dth = swing[2] - sup[2]
    out[10], out[11] = math.cos(dth), math.sin(dth)
    out[12] = 1.0 if support_left else -1.0
    out[13] = 1.0 if standing else 0.0
    K = kind.shape[0]
    if K > 0 and n_obs > 0:
        cl = np.empty(K)
        for i in range(K):
            cl[i] = _clearance(i, kind, center, vel, normal, required, com[0], com[3], time)
        order = np.argsort(cl, kind="mergesort")
        for r in range(min(n_obs, K)):
            j = order[r]
            b = 14 + 6 * r
            mx, my = center[j, 0] + time * vel[j, 0], center[j, 1] + time * vel[j, 1]
            if kind[j] == 1:
                mx, my = center[j, 0], center[j, 1]
            out[b], out[b + 1] = local(mx - ox, my - oy)
            out[b + 2] = radius[j]
            out[b + 3], out[b + 4] = local(vel[j, 0] - com[1], vel[j, 1] - com[4])
            out[b + 5] = 1.0
    k = 14 + 6 * n_obs
    out[k], out[k + 1] = correction[0], correction[1]
    out[k + 2] = 1.0 if intervened else 0.0
    res = np.empty(size, dtype=np.float32)
    for i in range(size):
        res[i] = np.float32(min(max(out[i], low[i]), high[i]))
    return res
