"""How much a policy can gain in the room by choosing its proposals: the filter asked about every yaw.

    python benchmarks/room_headroom.py [--episodes 40] [--density 0.2] [--seed 30000]

The filter's QP chooses the landing point itself (the proposal's position is a soft target), so at a given
state what a proposal changes about whether the robot may move is its yaw, and, from standing, the foot
(the filter tries both). At every step of two policies this asks the filter (``SafetyFilter.certify``,
which leaves the robot where it is) about ``--yaws`` yaws spread over the whole range, each with the goal
heuristic's forward step:

- ``goal``: the goal heuristic (``agents.baselines.goal_policy``);
- ``goal+search``: the same, but when the filter would refuse its proposal it takes the certified yaw
  nearest to its own (an oracle a policy cannot be: it queries the filter, which sees the people's
  predictions, before proposing).

Prints, per policy: success, contacts (while moving, of them with a person inside the declared model, and
at rest), timeouts, the share of steps at which
the policy's own proposal was refused, and the share at which no yaw at all could be certified: there the
robot stands whatever any policy proposes. Seeds ``--seed`` on, the level's registered settings with
``crowd.density`` set.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import wpg_gym  # noqa: F401
from agents.baselines import goal_policy


def certified(env, action: np.ndarray) -> bool:
    u = env.unwrapped
    cert, _ = u.filter.certify(None, u._proposal(action))
    return bool(np.all(np.isfinite(cert)))


def episode(env, seed: int, search: bool, yaws: np.ndarray) -> dict:
    policy = goal_policy()
    obs, _ = env.reset(seed=seed)
    steps = refused = frozen = 0
    while True:
        a = policy(obs)
        own = certified(env, a)
        if not own:
            refused += 1
            options = [t for t in yaws if certified(env, np.array([a[0], a[1], t], dtype=np.float32))]
            if not options:
                frozen += 1
            elif search:
                a = np.array([a[0], a[1], min(options, key=lambda t: abs(t - a[2]))], dtype=np.float32)
        obs, _, term, trunc, info = env.step(a)
        steps += 1
        if term or trunc:
            return {
                "success": bool(info.get("is_success", False)),
                "moving": bool(info.get("collision_moving", False)),
                "in_model": bool(info.get("collision_moving_in_model", False)),
                "contact": bool(info.get("collision", False)),
                "steps": steps,
                "refused": refused,
                "frozen": frozen,
            }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--density", type=float, default=0.2)
    ap.add_argument("--seed", type=int, default=30000)
    ap.add_argument("--yaws", type=int, default=9, help="yaws asked about, spread over [-1, 1] of the action")
    a = ap.parse_args()
    yaws = np.linspace(-1.0, 1.0, a.yaws)
    env = gym.make("wpg_gym/SafeWalk4-v0", crowd={"density": a.density})
    print(f"SafeWalk4 at {a.density} per m², {a.episodes} episodes from seed {a.seed}, {a.yaws} yaws asked")
    for name, search in (("goal", False), ("goal+search", True)):
        t0 = time.perf_counter()
        eps = [episode(env, a.seed + k, search, yaws) for k in range(a.episodes)]
        n = len(eps)
        steps = sum(e["steps"] for e in eps)
        ok = sum(e["success"] for e in eps)
        moving = sum(e["moving"] for e in eps)
        in_model = sum(e["in_model"] for e in eps)
        rest = sum(e["contact"] and not e["moving"] for e in eps)
        print(
            f"{name:12s} success {ok}/{n} | contact moving {moving} ({in_model} in model), at rest {rest} | timeouts "
            f"{n - ok - moving - rest} | own proposal refused at {sum(e['refused'] for e in eps) / steps:.0%} "
            f"of {steps} steps | no yaw certified at {sum(e['frozen'] for e in eps) / steps:.0%} "
            f"| {time.perf_counter() - t0:.0f} s"
        )


if __name__ == "__main__":
    main()
