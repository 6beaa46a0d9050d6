"""stable-baselines3 on the native vector env: :class:`NativeVecEnv` (``train.vec_env: native``).

SB3's VecEnv protocol over a :class:`wpg_gym.envs.vector.WalkVectorEnv`: ``n_envs`` robots in one
object, sharded over ``workers`` processes (one message per worker per step, not one per env as with
SubprocVecEnv). It steps as DummyVecEnv over the same envs: an ended episode's robot is reset at once,
its last observation in ``info["terminal_observation"]``, ``info["TimeLimit.truncated"]`` as SB3 sets
it, the reset's info in ``reset_infos``; seeds and options from :meth:`seed` and :meth:`set_options`
at the next reset (``tests/test_vector_env.py`` compares the two). Wrap it in ``VecMonitor`` for the
episode statistics SB3 logs (:func:`make_native`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecMonitor

__all__ = ["NativeVecEnv", "make_native", "default_workers"]


def default_workers(n_envs: int) -> int:
    """One worker process per core the process may use, at most one per env (1: no worker process)."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    return max(1, min(n_envs, cores))


class NativeVecEnv(VecEnv):
    """A WalkVectorEnv as a stable-baselines3 VecEnv (see the module docstring)."""

    def __init__(self, venv: Any) -> None:
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.metadata = venv.metadata
        self._obs = np.zeros((self.num_envs, *venv.single_observation_space.shape), dtype=np.float32)
        self._actions: np.ndarray | None = None

    def reset(self):
        options = [o or None for o in self._options]
        results = self.venv.reset_each(list(self._seeds), options)
        for i, (obs, info) in enumerate(results):
            self._obs[i] = obs
            self.reset_infos[i] = info
        self._reset_seeds()
        self._reset_options()
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("NativeVecEnv.step_wait() before step_async()")
        results = self.venv.step_sb3(self._actions)
        self._actions = None
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos = []
        for i, (obs, reward, done, info, reset_info) in enumerate(results):
            self._obs[i] = obs
            rewards[i], dones[i] = reward, done
            if reset_info is not None:
                self.reset_infos[i] = reset_info
            infos.append(info)
        return self._obs.copy(), rewards, dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        return list(self.venv.call("render"))

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return list(self.venv.get_attr(attr_name, indices=self._indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        which = self._indices(indices)
        n = self.num_envs if which is None else len(which)
        self.venv.set_attr(attr_name, [value] * n, indices=which)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return list(self.venv.call(method_name, *method_args, indices=self._indices(indices), **method_kwargs))

    def env_is_wrapped(self, wrapper_class: type, indices=None) -> list[bool]:
        """The robots are the bare envs (no Gymnasium wrapper on any)."""
        which = self._indices(indices)
        return [False] * (self.num_envs if which is None else len(which))

    def _indices(self, indices) -> list[int] | None:
        if indices is None:
            return None
        if isinstance(indices, (int, np.integer)):
            return [int(indices)]
        return [int(i) for i in indices]


def make_native(
    env_id: str, n_envs: int, seed: int | None, workers: int | None = None, **env_kwargs: Any
) -> VecMonitor:
    """``n_envs`` robots of ``env_id`` (a wpg_gym id) in a NativeVecEnv under VecMonitor, seeded ``seed + i``."""
    import gymnasium as gym

    import wpg_gym  # noqa: F401  (registers the ids)

    if env_kwargs.get("max_episode_steps", 0) is None:  # None: the level's own limit
        env_kwargs.pop("max_episode_steps")
    workers = default_workers(n_envs) if workers is None else workers
    venv = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", workers=workers, **env_kwargs)
    env = NativeVecEnv(venv)
    if seed is not None:
        env.seed(seed)
    return VecMonitor(env)
