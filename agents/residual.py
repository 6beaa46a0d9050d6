"""Residual policies: the learned action corrects a baseline's (a prior), ``a = clip(prior(obs) + scale·a_π)``.

A lever for learning (residual RL): the policy starts as the prior (``a_π`` = 0 is the prior's step) and
learns what to change, instead of learning to walk towards a goal from scratch. The prior reads the raw
observation (the env's, before any VecNormalize); the model reads what it was trained on. A run trained
with ``prior: sidestep`` (:class:`agents.config.TrainConfig`) keeps it in its ``config.yaml``, and every
consumer of the model (``load_policy``, the periodic evaluations, ``wpg-gym bench --checkpoint``)
composes the same action, so the results report the prior and the policy together: compare them to the
prior alone (the baseline rows) to see what the policy added.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from .baselines import BASELINES, Policy

__all__ = ["PRIORS", "ResidualAction", "residual_action", "compose", "with_run_prior"]

#: the baselines that can serve as a prior: deterministic functions of the observation
PRIORS = ("forward", "goal", "sidestep", "gap")


def residual_action(prior_action: np.ndarray, action: np.ndarray, scale: float) -> np.ndarray:
    """The env's action: the prior's plus ``scale`` times the policy's, clipped to the action box."""
    a = np.asarray(prior_action, dtype=np.float64) + scale * np.asarray(action, dtype=np.float64).reshape(3)
    return np.clip(a, -1.0, 1.0).astype(np.float32)


def compose(act: Policy, prior: str, scale: float) -> Policy:
    """obs -> the residual action of a learned ``act`` on the prior."""
    base = BASELINES[prior]()

    def residual(obs: np.ndarray) -> np.ndarray:
        return residual_action(base(obs), act(obs), scale)

    return residual


def with_run_prior(act: Policy, run_config: Mapping[str, Any]) -> Policy:
    """A trained model's action as its run was trained: composed on the prior its ``config.yaml`` names, if any."""
    prior = run_config.get("prior")
    return compose(act, prior, float(run_config.get("prior_scale", 0.5))) if prior else act


class ResidualAction(gym.Wrapper):
    """The training env of a residual policy: each action is taken as a correction of the prior's."""

    def __init__(self, env: gym.Env, prior: str = "sidestep", scale: float = 0.5) -> None:
        super().__init__(env)
        self.prior: Callable[[np.ndarray], np.ndarray] = BASELINES[prior]()
        self.scale = float(scale)
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action):
        if self._obs is None:
            raise RuntimeError("ResidualAction: step() before reset()")
        obs, reward, terminated, truncated, info = self.env.step(
            residual_action(self.prior(self._obs), action, self.scale)
        )
        self._obs = obs
        return obs, reward, terminated, truncated, info
