"""Baseline policies: observation in, action in [-1, 1]³ out.

- ``random``: uniform actions (seeded);
- ``forward``: the longest straight step, always;
- ``goal``: turn towards the goal and step forward (greedy goal seeking);
- ``sidestep``: as ``goal``, but widen the step sideways, away from the
  nearest obstacle ahead (a simple avoidance heuristic);
- ``hostile``: the longest step at the nearest obstacle, always (turn
  towards it, full Δx towards it, the widest lateral step on its side);
  with no obstacle in sight, the longest step towards the goal.

They read the observation through :func:`wpg_gym.envs.safe_walk.obs_layout`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from wpg_gym.envs.safe_walk import obs_layout

Policy = Callable[[np.ndarray], np.ndarray]
_L = obs_layout()


def random_policy(seed: int = 0) -> Policy:
    rng = np.random.default_rng(seed)
    return lambda obs: rng.uniform(-1.0, 1.0, 3).astype(np.float32)


def forward_policy() -> Policy:
    return lambda obs: np.array([1.0, -1.0, 0.0], dtype=np.float32)


def _towards_goal(obs: np.ndarray, yaw_max: float = 0.4, step_max: float = 0.2) -> np.ndarray:
    gx, gy = obs[_L["goal"]]
    ang = math.atan2(gy, gx)
    turn = float(np.clip(ang / yaw_max, -1.0, 1.0))
    dist = math.hypot(gx, gy)
    ahead = max(0.0, math.cos(ang))
    fwd = float(np.clip(min(dist, step_max) / step_max, 0.0, 1.0)) * ahead
    return np.array([fwd, -1.0, turn], dtype=np.float32)


def goal_policy() -> Policy:
    return _towards_goal


def sidestep_policy(look_ahead: float = 1.2) -> Policy:
    def act(obs: np.ndarray) -> np.ndarray:
        a = _towards_goal(obs)
        ob = obs[_L["obstacles"]].reshape(-1, 6)
        support_left = obs[_L["support"]][0] > 0
        for x, y, r, _, _, present in ob:
            if present and 0.0 < x < look_ahead + r and abs(y) < r + 0.5:
                # the obstacle's side: widen the step of the foot on the other side
                swing_left = not support_left
                away_left = y < 0
                a[0] *= 0.5
                a[1] = 1.0 if swing_left == away_left else -1.0
                a[2] = float(np.clip(a[2] + (0.5 if away_left else -0.5), -1, 1))
                break
        return a

    return act


def hostile_policy() -> Policy:
    def act(obs: np.ndarray) -> np.ndarray:
        ob = obs[_L["obstacles"]].reshape(-1, 6)
        present = ob[ob[:, 5] > 0.5]
        x, y = present[0, :2] if len(present) else obs[_L["goal"]]  # the slots are sorted by clearance
        turn = float(np.clip(math.atan2(y, x) / 0.4, -1.0, 1.0)) if x >= 0 else 0.0
        swing_left = obs[_L["support"]][0] <= 0
        towards = (y > 0) == swing_left  # the obstacle is on the swing foot's side: step wide, else narrow
        return np.array([1.0 if x >= 0 else -1.0, 1.0 if towards else -1.0, turn], dtype=np.float32)

    return act


BASELINES: dict[str, Callable[..., Policy]] = {
    "random": random_policy,
    "forward": forward_policy,
    "goal": goal_policy,
    "sidestep": sidestep_policy,
    "hostile": hostile_policy,
}
