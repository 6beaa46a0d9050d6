"""Evaluate a policy on the SafeWalk environments.

    python -m agents.evaluate --policy goal --env wpg_gym/SafeWalk1-v0 --filter mpc --episodes 50
    python -m agents.evaluate --model runs/ppo_safewalk1.zip --env wpg_gym/SafeWalk1-v0

Prints (and optionally writes as JSON) the success rate, collision rate
(episodes with a collision, checked between samples), collisions at rest
and while moving (CoM faster than 1 cm/s), falls, in-step QP failures, mean return,
mean episode length, interventions, fallbacks and standing per step, and the
mean correction. Episodes are seeded 0..episodes−1, so runs are comparable.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import wpg_gym  # noqa: F401  (registers the environments)
import wpg_gym.filter

from .baselines import BASELINES


def evaluate(
    policy: Callable[[np.ndarray], np.ndarray],
    env_id: str,
    safety_filter: str = "mpc",
    episodes: int = 20,
    max_steps: int | None = None,
    seed0: int = 0,
    crowd: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    batched: bool = False,
    measure_infeasible: bool | None = False,
) -> dict[str, Any]:
    """The figures above over seeded episodes; ``env_kwargs``: more of ``gym.make``'s keywords (e.g.
    ``{"filter_config": {"walking_stop_cycles": None}}``).

    ``batched``: ``policy`` maps a stack of observations (k, n) to a stack of actions, and the episodes
    run side by side, one policy call per step for all that are still running (an SB3 model's
    ``predict`` costs about what a robot's step does, so this takes about a third less time). The
    figures are the same sums; a network's batched product rounds differently from its one-row product
    (about 1e-7 in the action), so an episode can end differently from the one-at-a-time run.

    ``measure_infeasible``: the envs' ``mpc.measure_infeasible`` (None: the level's). Off by default: none of
    these figures reads the phase-1 measure of an infeasible cycle, which is never acted on, so the episodes
    are the same with DAQP, in less time (with OSQP on the condensed form the measure's solves warm-start the
    next ones: the motion moves within OSQP's tolerance)."""
    kwargs: dict[str, Any] = {**(env_kwargs or {}), "safety_filter": safety_filter}
    if measure_infeasible is not None:
        mpc = kwargs.get("mpc")
        if mpc is None or isinstance(mpc, dict):
            kwargs["mpc"] = {**(mpc or {}), "measure_infeasible": measure_infeasible}
        else:  # an MPCConfig
            kwargs["mpc"] = dataclasses.replace(mpc, measure_infeasible=measure_infeasible)
    if crowd:  # a crowd level's CrowdConfig fields, over the level's
        kwargs["crowd"] = dict(crowd)
    if max_steps is not None:
        kwargs["max_episode_steps"] = max_steps
    tally = _Tally()
    if batched:
        envs = [gym.make(env_id, **kwargs) for _ in range(episodes)]
        try:
            obs = [env.reset(seed=seed0 + ep)[0] for ep, env in enumerate(envs)]
            live = list(range(episodes))
            collided = [False] * episodes
            while live:
                actions = np.asarray(policy(np.stack([obs[i] for i in live])))
                if actions.ndim != 2 or actions.shape[0] != len(live):
                    raise ValueError(
                        f"evaluate(batched=True): the policy must return one action per row, shape "
                        f"({len(live)}, n), for a stack of {len(live)} observations; got shape {actions.shape}"
                    )
                still = []
                for i, action in zip(live, actions, strict=True):
                    obs[i], r, term, trunc, info = envs[i].step(action)
                    collided[i] |= tally.step(r, info)
                    if term or trunc:
                        tally.episode(info, collided[i])
                    else:
                        still.append(i)
                live = still
        finally:
            for env in envs:
                env.close()
    else:
        env = gym.make(env_id, **kwargs)
        try:
            for ep in range(episodes):
                obs1, _ = env.reset(seed=seed0 + ep)
                done = collided1 = False
                while not done:
                    obs1, r, term, trunc, info = env.step(policy(obs1))
                    done = term or trunc
                    collided1 |= tally.step(r, info)
                tally.episode(info, collided1)
        finally:
            env.close()
    return tally.figures(env_id, safety_filter, episodes)


class _Tally:
    """The sums of evaluate(): one call per step and one per finished episode."""

    def __init__(self) -> None:
        self.out: dict[str, float] = dict.fromkeys(
            (
                "success",
                "collision_episodes",
                "collisions_at_rest",
                "collisions_moving",
                "collisions_moving_in_model",
                "falls",
                "interventions",
                "fallbacks",
                "standing",
                "in_step_failures",
            ),
            0,
        )
        self.out["return"] = 0.0
        self.out["correction"] = 0.0
        self.steps = 0

    def step(self, r: float, info: dict[str, Any]) -> bool:
        """Add one step; True if it collided."""
        out = self.out
        self.steps += 1
        out["return"] += r
        f = info["filter"]
        out["interventions"] += f["intervened"]
        out["fallbacks"] += f["fallback"]
        out["standing"] += f["standing"]
        out["correction"] += f["correction"]
        out["in_step_failures"] += f["infeasible_cycles"]
        collided = info["cost"] > 0
        if collided:
            out["collisions_moving"] += bool(info["collision_moving"])
            # the crowd levels tell a person inside the declared model from one outside it
            out["collisions_moving_in_model"] += bool(info.get("collision_moving_in_model", info["collision_moving"]))
            out["collisions_at_rest"] += bool(info["collision_standing"])
        out["falls"] += bool(info["fell"])
        return collided

    def episode(self, info: dict[str, Any], collided: bool) -> None:
        """Add a finished episode (``info``: its last step's)."""
        self.out["success"] += bool(info["is_success"])
        self.out["collision_episodes"] += collided

    def figures(self, env_id: str, safety_filter: str, episodes: int) -> dict[str, Any]:
        out, steps = self.out, self.steps
        n = max(1, episodes)
        return {
            "env": env_id,
            "filter": safety_filter,
            "episodes": episodes,
            "success_rate": out["success"] / n,
            "collision_rate": out["collision_episodes"] / n,
            "collisions_at_rest": out["collisions_at_rest"],
            "collisions_moving": out["collisions_moving"],
            "collisions_moving_in_model": out["collisions_moving_in_model"],
            "falls": out["falls"],
            "in_step_failures": out["in_step_failures"],
            "mean_return": out["return"] / n,
            "mean_length": steps / n,
            "interventions_per_step": out["interventions"] / max(1, steps),
            "fallbacks_per_step": out["fallbacks"] / max(1, steps),
            "standing_per_step": out["standing"] / max(1, steps),
            "mean_correction": out["correction"] / max(1, steps),
        }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", choices=sorted(BASELINES), default="goal")
    ap.add_argument("--model", help="a stable-baselines3 model (.zip) to evaluate instead of a baseline")
    ap.add_argument("--algo", default=None, help="the model's SB3 algorithm class (default: its run's, else PPO)")
    ap.add_argument("--env", default="wpg_gym/SafeWalk1-v0", choices=[*wpg_gym.ENV_IDS, *wpg_gym.CROWD_ENV_IDS])
    ap.add_argument("--filter", default="mpc", choices=list(wpg_gym.filter.FILTER_NAMES))
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--max-steps", type=int, default=None)
    ap.add_argument("--json", help="write the results here")
    a = ap.parse_args(argv)
    if a.episodes < 1:
        print("error: --episodes must be >= 1", file=sys.stderr)
        return 2
    if a.model:  # with its VecNormalize statistics when it was trained with them
        from .runs import load_policy

        policy = load_policy(a.model, algo=a.algo).act
    else:
        policy = BASELINES[a.policy]()
    res = evaluate(policy, a.env, a.filter, a.episodes, a.max_steps)
    for k, v in res.items():
        print(f"{k:24s} {v:.4g}" if isinstance(v, float) else f"{k:24s} {v}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
