"""Figures the README and the docstrings state, measured.

The CoM's speed: ``wpg_gym.envs.safe_walk`` bounds the observed relative velocities by the obstacles' top
speed plus the CoM's, and says the CoM moves at less than 0.6 m/s. The speed is measured along the
executed path between samples (``wpg_gym.audit.substep_path``, 10 points per interval), over seeded
random-action episodes through the filter and over the step that moves the CoM fastest of those tried
(the longest, widest step, turning as far as the box allows: 0.53 m/s). The avoidance's between-sample
margins take 0.6 m/s for the CoM; docs/safety.md states the CoM speeds they cover, computed below with the
task's own margins (an attack found a CoM at 0.62 m/s).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401  (registers the environments)
from wpg_gym.audit import substep_path
from wpg_gym.avoidance import CollisionAvoidance
from wpg_gym.config import AvoidanceConfig, RobotConfig
from wpg_gym.obstacles import Circle

#: the bound the docstring of wpg_gym.envs.safe_walk states (m/s)
COM_SPEED_BOUND = 0.6


def _step_speed(env) -> float:
    """The largest CoM speed over the last step's executed path, between samples included."""
    u = env.unwrapped
    out, mpc = u.last_outcome, u.filter.mpc
    _, _, vel = substep_path(out.times, out.com, out.cop, mpc.T, mpc.omega)
    return float(np.hypot(vel[..., 0], vel[..., 1]).max())


def _episode_speed(env, seed: int, policy, steps: int = 120) -> float:
    env.reset(seed=seed)
    env.action_space.seed(seed)
    fastest = 0.0
    for k in range(steps):
        *_, terminated, truncated, _ = env.step(policy(k))
        fastest = max(fastest, _step_speed(env))
        if terminated or truncated:
            break
    return fastest


@pytest.mark.parametrize("env_id", ["wpg_gym/SafeWalk1-v0", "wpg_gym/SafeWalk2-v0"])
def test_com_speed_stays_below_the_stated_bound(env_id):
    env = gym.make(env_id, safety_filter="mpc")
    try:
        random = [_episode_speed(env, seed, lambda k: env.action_space.sample()) for seed in range(4)]
        longest_turning = np.array([1.0, 1.0, 1.0], dtype=np.float32)
        fastest = _episode_speed(env, 0, lambda k: longest_turning, steps=40)
    finally:
        env.close()
    assert max(random) < COM_SPEED_BOUND, random
    assert fastest < COM_SPEED_BOUND, fastest
    # the measure sees real walking, near the bound: the old "< 0.5 m/s" would fail here
    assert fastest > 0.5, fastest


#: the CoM path's curvature cut, measured against static circles (wpg_gym.avoidance.margins' docstring), m
CURVATURE = 0.00066


def _covered_speed(obstacle: Circle, T: float = 0.1) -> float:
    """The fastest CoM whose chord between samples, with the curvature, stays within the obstacle's δ."""
    task = CollisionAvoidance.from_settings(AvoidanceConfig(), RobotConfig())
    d, delta = (float(a[0]) for a in task.distances((obstacle,), T))
    v = obstacle.speed
    lo, hi = 0.0, 5.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        h = 0.5 * T * (v + mid)
        lo, hi = (mid, hi) if math.sqrt(d * d + h * h) - d + CURVATURE <= delta else (lo, mid)
    return lo


@pytest.mark.parametrize(
    "obstacle, covered",
    [
        (Circle((1.0, 0.0), 0.0), 0.61),  # a static point: the base δ alone
        (Circle((1.0, 0.0), 0.0, velocity=(2.5, 0.0)), 0.66),  # the fastest, smallest obstacle allowed
        (Circle((1.0, 0.0), 0.3, velocity=(1.95, 0.0)), 0.73),  # a crowd's person at the social force's top speed
    ],
)
def test_the_between_sample_margins_cover_the_stated_com_speeds(obstacle, covered):
    assert _covered_speed(obstacle) >= covered
    # what is left at the fastest CoM found (0.62 m/s) is far inside the safety margin
    task = CollisionAvoidance.from_settings(AvoidanceConfig(), RobotConfig())
    d, delta = (float(a[0]) for a in task.distances((obstacle,), 0.1))
    h = 0.05 * (obstacle.speed + 0.62)
    assert math.sqrt(d * d + h * h) - d + CURVATURE - delta < 0.001 * RobotConfig().safety_margin
