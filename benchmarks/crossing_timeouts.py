"""Where the crossing's timeouts stand: the goal heuristic through the filter on SafeWalk3, seeded episodes.

    python benchmarks/crossing_timeouts.py [--episodes 60] [--crowd '{"a_max": 0.25}']

For each episode that runs out of time, prints where the robot stood at the end and the centre distance to
the nearest person (who, on the crossing, has stopped at their goal). A summary line gives the timeouts
and how many ended within a distance of a person (compare with benchmarks/freeze_radius.py).
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym
import numpy as np

import wpg_gym  # noqa: F401  (registers the envs)
from agents.baselines import goal_policy


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=60)
    ap.add_argument("--crowd", type=json.loads, default={})
    ap.add_argument("--within", type=float, default=1.7, help="the summary's distance (m, centres)")
    a = ap.parse_args()
    env = gym.make("wpg_gym/SafeWalk3-v0", crowd=a.crowd)
    u = env.unwrapped
    near = []
    for seed in range(a.episodes):
        policy = goal_policy()
        obs, info = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            done = terminated or truncated
        if info["is_success"] or info["collision"]:
            continue
        robot = u.filter.com[[0, 3]]
        d = float(np.min(np.hypot(*(u.crowd.positions - robot).T)))
        near.append(d)
        print(f"seed {seed}: timeout, robot at {np.round(robot, 2).tolist()}, nearest person {d:.2f} m", flush=True)
    inside = sum(d <= a.within for d in near)
    print(f"{len(near)} timeouts in {a.episodes} episodes; {inside} ended within {a.within} m of a person")


if __name__ == "__main__":
    main()
