"""Stepping out of a person's path: when does a standing robot in it get out, with and without the filter?

    python benchmarks/escape.py [--speeds 0.25 0.5 1] [--times 4 6 8 12 16] [--filters none exact accel]
                                [--policies walk_out ...] [--sensor-range 5] [--a-max 0.25]

A person walks straight at the robot standing at the origin (facing +x), head-on (from +x) or from behind
(from -x), at ``speed``, starting ``speed × time`` away; its time to contact if the robot stayed is
(d − 0.6)/speed (0.6 m: the two bodies touching). A policy walks the robot out towards +y. Filters:
``none`` (no filter: the biped's own limit with that policy), ``exact`` (the MPC filter, motion model
"none": the person's straight walk is known exactly) and ``accel`` (the level's default model,
"acceleration", a_max 0.25 m/s²). Each cell says when the CoM first clears the band |y| > 0.75 m
(the filter's band 0.65 plus 0.1), in s from the start, and how the run ends: ``out`` (no contact),
``rest`` (walked into at rest) or ``MOVING`` (a contact while the CoM moves), with the fallback steps
("fb") of the filter. The SafeWalk4 level, a pinned scene with this person only.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import gymnasium as gym
import numpy as np

import wpg_gym  # noqa: F401  (registers the envs)
from wpg_gym.crowd.people import PersonSpec
from wpg_gym.envs.crowd_scenes import CrowdScene

FILTERS = {
    "none": ("none", {}),
    "exact": ("mpc", {"model": "none"}),
    "accel": ("mpc", {}),
}
CLEAR = 0.75  # |y| of the CoM out of the band (0.3 + 0.3 + 0.05) with 0.1 to spare
TOUCH = 0.6  # the bodies touch (person radius 0.3 + robot radius 0.3)


def _turning(env, target: float, forward: float, turn_forward: float, turn_tol: float = 0.3) -> np.ndarray:
    f = env.filter
    yaw = float(f.feet.of(f.support)[2])
    turn = target - yaw
    dx = forward if abs(turn) < turn_tol else turn_forward
    return np.array([dx, -1.0, float(np.clip(turn / 0.4, -1, 1))])


def walk_out(env, behind: bool) -> np.ndarray:
    """tests/test_crowd.py's policy: turn towards +y (slowly forward while turning), then walk."""
    return _turning(env, math.pi / 2, 1.0, 0.3)


def arc(env, behind: bool) -> np.ndarray:
    """Turn towards +y at full stride (an arc), then walk."""
    return _turning(env, math.pi / 2, 1.0, 1.0)


def away(env, behind: bool) -> np.ndarray:
    """Turn at full stride to a heading diagonally away from the person: 3π/4 head-on, π/4 from behind."""
    return _turning(env, math.pi / 4 if behind else 3 * math.pi / 4, 1.0, 1.0)


def sidestep(env, behind: bool) -> np.ndarray:
    """No turn: the widest step to +y with the left foot, the narrowest with the right."""
    f = env.filter
    return np.array([0.0, 1.0 if f.support == "right" else -1.0, 0.0])


def wide_arc(env, behind: bool) -> np.ndarray:
    """The arc, each left step also at its widest while the robot still faces less than π/4 from +x."""
    a = arc(env, behind)
    f = env.filter
    if f.support == "right" and float(f.feet.of(f.support)[2]) < math.pi / 4:
        a[1] = 1.0
    return a


def back_arc(env, behind: bool) -> np.ndarray:
    """The wide arc walked backwards: turn to face −y at full backward stride (the CoM arcs to −x and +y)."""
    f = env.filter
    a = _turning(env, -math.pi / 2, -1.0, -1.0)
    if f.support == "right" and float(f.feet.of(f.support)[2]) > -math.pi / 4:
        a[1] = 1.0
    return a


def escape(env, behind: bool) -> np.ndarray:
    """The fastest measured: away from the person along an arc, forwards from behind, backwards head-on."""
    return wide_arc(env, behind) if behind else back_arc(env, behind)


POLICIES = {
    "escape": escape,
    "back_arc": back_arc,
    "walk_out": walk_out,
    "arc": arc,
    "wide_arc": wide_arc,
    "away": away,
    "sidestep": sidestep,
}


def run(speed: float, secs: float, behind: bool, filt: str, policy, sensor_range: float, avoidance=None, max_steps=60):
    name, crowd = FILTERS[filt]
    kw = {"avoidance": avoidance} if avoidance else {}
    env = gym.make(
        "wpg_gym/SafeWalk4-v0", safety_filter=name, crowd={**crowd, "sensor_range": sensor_range}, **kw
    ).unwrapped
    d = secs * speed
    person = PersonSpec(
        (-d if behind else d, 0.0), (), 0.3, speed, "straight", velocity=(speed if behind else -speed, 0.0)
    )
    env.reset(seed=0, options={"scene": CrowdScene(np.array([8.0, 0.0]), (), (), (person,))})
    t_out = None
    end, fb, infeasible = "open", 0, 0
    for _ in range(max_steps):
        _, _, term, _, info = env.step(policy(env, behind))
        out = env.last_outcome
        rep = env.last_report
        fb += int(rep.fallback)
        infeasible += rep.infeasible_cycles
        if t_out is None:
            ys = np.abs(out.com[:, 3])
            k = np.flatnonzero(ys > CLEAR)
            if len(k):
                t_out = float(out.times[k[0]])
        if info["collision"]:
            end = "MOVING" if info["collision_moving"] else "rest"
            break
        if term:
            end = "goal"
            break
        # the person is past the robot's CoM by more than the contact distance: nothing can touch any more
        rel = (env.crowd.positions[0, 0] - env.filter.com[0]) * (1 if behind else -1)
        if rel > TOUCH + 0.5:
            break
    if end == "open" and t_out is not None:
        end = "out"  # no contact: past the person, or still walking away, out of the band
    return t_out, end, fb, infeasible


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.25, 0.5, 1.0])
    ap.add_argument("--times", type=float, nargs="+", default=[4, 6, 8, 12, 16])
    ap.add_argument("--filters", nargs="+", default=list(FILTERS), choices=list(FILTERS))
    ap.add_argument("--policies", nargs="+", default=["walk_out"], choices=list(POLICIES))
    ap.add_argument("--sides", nargs="+", default=["head-on", "behind"], choices=["head-on", "behind"])
    ap.add_argument("--sensor-range", type=float, default=5.0)
    ap.add_argument("--avoidance", type=json.loads, default=None, help="AvoidanceConfig fields (JSON), to diagnose")
    ap.add_argument("--a-max", type=float, default=None, help="the accel filter's declared a_max (default 0.25)")
    a = ap.parse_args()
    if a.a_max is not None:
        FILTERS["accel"] = ("mpc", {"a_max": a.a_max})
    t0 = time.perf_counter()
    print("| policy | person | speed (m/s) | d (m) | contact in (s) | " + " | ".join(a.filters) + " |")
    print("|---|---|---|---|---|" + "---|" * len(a.filters))
    for pol in a.policies:
        for side in a.sides:
            for v in a.speeds:
                for s in a.times:
                    cells = []
                    for f in a.filters:
                        t_out, end, fb, inf = run(v, s, side == "behind", f, POLICIES[pol], a.sensor_range, a.avoidance)
                        t = "never" if t_out is None else f"{t_out:.1f} s"
                        extra = f", fb {fb}" if f != "none" and fb else ""
                        cells.append(f"{t}, {end}{extra}")
                    d = v * s
                    print(f"| {pol} | {side} | {v:g} | {d:g} | {(d - TOUCH) / v:.1f} | " + " | ".join(cells) + " |")
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
