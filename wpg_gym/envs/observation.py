"""The SafeWalk observation: one layout object gives the slices, the bounds and the filling.

Everything is in the frame of the support foot (x forward, y left), in
metres, seconds and radians. The entries, in order (K = ``n_obstacles``):

| name | entries | bounds |
|---|---|---|
| goal | goal position (x, y) | ±20 |
| com_pos, com_vel, com_acc | CoM position, velocity, acceleration (x, y each) | ±2, ±3, ±30 |
| swing | swing foot (x, y, cos Δθ, sin Δθ) | ±1 |
| support | support foot: +1 left, −1 right | ±1 |
| standing | standing (1) or walking (0) | [0, 1] |
| obstacles | per nearest obstacle (by clearance), 6 entries (below) | ±20, [0, 5], ±3, [0, 1] |
| correction | the filter's last correction (certified − proposed Δx, Δy) | ±1 |
| intervened | whether it intervened | [0, 1] |

An obstacle's entries: its centre relative to the support foot (x, y), its
radius, its velocity relative to the CoM (x, y), and present (1) or absent
(0; then the other five are 0).

Values beyond the bounds are clipped (the environment refuses inputs that
could put them there: see ``SafeWalkEnv``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from ..geometry import rot
from ..obstacles import Obstacle

__all__ = ["ObservationLayout", "ObservedState", "obs_layout"]


@dataclass(frozen=True)
class ObservedState:
    """What the observation is made of (world frame)."""

    goal: np.ndarray
    com: np.ndarray  # 6-state [x, ẋ, ẍ, y, ẏ, ÿ]
    support_foot: np.ndarray  # pose (x, y, yaw)
    swing_foot: np.ndarray
    support_left: bool
    standing: bool
    time: float
    obstacles: Sequence[Obstacle]
    required: Sequence[float]
    correction: np.ndarray  # (2,)
    intervened: bool


class ObservationLayout:
    """Names, slices and bounds of the observation vector, and how to fill it from an :class:`ObservedState`."""

    OBSTACLE_LOW = (-20.0, -20.0, 0.0, -3.0, -3.0, 0.0)
    OBSTACLE_HIGH = (20.0, 20.0, 5.0, 3.0, 3.0, 1.0)

    def __init__(self, n_obstacles: int = 5) -> None:
        self.n_obstacles = int(n_obstacles)
        K = self.n_obstacles
        entries: list[tuple[str, Sequence[float], Sequence[float]]] = [
            ("goal", (-20, -20), (20, 20)),
            ("com_pos", (-2, -2), (2, 2)),
            ("com_vel", (-3, -3), (3, 3)),
            ("com_acc", (-30, -30), (30, 30)),
            ("swing", (-1, -1, -1, -1), (1, 1, 1, 1)),
            ("support", (-1,), (1,)),
            ("standing", (0,), (1,)),
            ("obstacles", self.OBSTACLE_LOW * K, self.OBSTACLE_HIGH * K),
            ("correction", (-1, -1), (1, 1)),
            ("intervened", (0,), (1,)),
        ]
        self.slices: dict[str, slice] = {}
        start = 0
        for name, lo, _ in entries:
            self.slices[name] = slice(start, start + len(lo))
            start += len(lo)
        self.size = start
        self.low = np.concatenate([np.asarray(lo, dtype=np.float32) for _, lo, _ in entries])
        self.high = np.concatenate([np.asarray(hi, dtype=np.float32) for _, _, hi in entries])

    def space(self) -> spaces.Box:
        return spaces.Box(self.low.copy(), self.high.copy(), dtype=np.float32)

    def fill(self, s: ObservedState) -> np.ndarray:
        """The observation vector (float32, clipped to the bounds)."""
        out = np.zeros(self.size)
        sl = self.slices
        R = rot(float(s.support_foot[2]))
        o = s.support_foot[:2]
        com = s.com
        out[sl["goal"]] = R.T @ (s.goal - o)
        out[sl["com_pos"]] = R.T @ (com[[0, 3]] - o)
        out[sl["com_vel"]] = R.T @ com[[1, 4]]
        out[sl["com_acc"]] = R.T @ com[[2, 5]]
        dth = float(s.swing_foot[2] - s.support_foot[2])
        out[sl["swing"]] = [*(R.T @ (s.swing_foot[:2] - o)), math.cos(dth), math.sin(dth)]
        out[sl["support"]] = 1.0 if s.support_left else -1.0
        out[sl["standing"]] = 1.0 if s.standing else 0.0
        K = self.n_obstacles
        if s.obstacles and K:
            ob = out[sl["obstacles"]].reshape(K, 6)
            c = com[[0, 3]]
            cl = np.array([float(x.clearance(c, s.time, d)) for x, d in zip(s.obstacles, s.required)])
            for i, j in enumerate(np.argsort(cl, kind="stable")[:K]):
                x = s.obstacles[j]
                ob[i, 0:2] = R.T @ (x.position(s.time) - o)
                ob[i, 2] = x.radius
                ob[i, 3:5] = R.T @ (np.asarray(x.velocity) - com[[1, 4]])
                ob[i, 5] = 1.0
        out[sl["correction"]] = s.correction
        out[sl["intervened"]] = 1.0 if s.intervened else 0.0
        return np.clip(out, self.low, self.high).astype(np.float32)


def obs_layout(n_obstacles: int = 5) -> dict[str, slice]:
    """Named slices of the observation vector (see :class:`ObservationLayout`)."""
    return ObservationLayout(n_obstacles).slices
