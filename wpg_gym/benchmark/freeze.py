"""The freeze radius: how near a standing person a standing robot can still be certified a step.

A robot stands at the origin of an empty SafeWalk4 scene with one person standing d away, at a bearing
from its heading. Right after the reset (which tracked the person over the sensor's window: its velocity
estimated, zero), the filter is asked to certify each of :data:`ACTIONS` (75 proposals: Δx, Δy in 5 values
of the action box, Δθ in 3; either foot may swing). The freeze radius is the largest d at which none is
certified: inside it the robot stands for as long as the person does, whatever a policy proposes, because a
plan from standing lasts 2.2 s and the declared model lets the person cover ½·a_max·t² of it
(``benchmarks/freeze_radius.py`` prints the table in ``docs/crowds.md``).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

__all__ = ["ACTIONS", "BEARINGS", "can_step", "crowd_fields", "freeze_radius"]

ACTIONS = [np.array(a) for a in itertools.product([-1, -0.5, 0, 0.5, 1], [-1, -0.5, 0, 0.5, 1], [-1, 0, 1])]
BEARINGS = {"ahead": 0.0, "beside": math.pi / 2, "behind": math.pi}


def crowd_fields(model: str) -> dict:
    """A declared model by name: ``none``, or an acceleration bound a_max in m/s² ("0.25")."""
    return {"model": "none"} if model == "none" else {"model": "acceleration", "a_max": float(model)}


def can_step(crowd: dict, d: float, bearing: float) -> bool:
    """Whether a standing robot, a person standing d away at the bearing, is certified any of ACTIONS."""
    import gymnasium as gym

    import wpg_gym  # noqa: F401  (registers the envs)
    from wpg_gym.crowd.people import PersonSpec
    from wpg_gym.envs.crowd_scenes import CrowdScene

    env = gym.make("wpg_gym/SafeWalk4-v0", crowd=crowd).unwrapped
    person = PersonSpec((d * math.cos(bearing), d * math.sin(bearing)), (), 0.3, 1.0, "ORCA")
    env.reset(seed=0, options={"scene": CrowdScene(np.array([8.0, 0.0]), (), (), (person,))})
    # the reset tracked the person over the sensor's window before t = 0 (its velocity estimated: zero); the
    # robot stands: each proposal is a start from standing, whose plan lasts 2.2 s
    assert env.filter.standing and len(env.filter.obstacles) == 1
    for a in ACTIONS:
        cert, _ = env.filter.certify(None, env._proposal(a))
        if np.all(np.isfinite(cert)):
            return True
    return False


def freeze_radius(crowd: dict, bearing: float, lo: float = 0.65, hi: float = 4.0, tol: float = 0.02) -> float:
    """The freeze radius (m) by bisection to ``tol`` in [lo, hi] (lo when a step is certified there, inf when none
    is at hi)."""
    if can_step(crowd, lo, bearing):
        return lo
    if not can_step(crowd, hi, bearing):
        return math.inf
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if can_step(crowd, mid, bearing) else (mid, hi)
    return hi
