"""A native vector env: N walking robots in one :class:`gymnasium.vector.VectorEnv`, sharded over processes.

    envs = gym.make_vec("wpg_gym/SafeWalk1-v0", num_envs=16, vectorization_mode="vector_entry_point", workers=2)

Every level registers this class as its ``vector_entry_point``, so ``gym.make_vec(id, N)`` returns it
(``vectorization_mode="sync"`` or ``"async"`` still give Gymnasium's own). It behaves as
:class:`~gymnasium.vector.SyncVectorEnv` over N ``gym.make(id)`` envs, step for step: seeds
``seed, seed + 1, ...``, the time limit (``max_episode_steps``, the level's by default), Gymnasium 1.x
autoreset (``autoreset_mode``: next-step by default, same-step with ``final_obs`` and ``final_info``, or
disabled), ``info`` as a dict of arrays with ``_key`` masks; ``tests/test_vector_env.py`` proves the
rollouts equal. Env keyword arguments (``safety_filter``, ``config``, ``crowd``, ...) go to every robot.

``workers`` (default 1) shards the robots over that many worker processes, each stepping its share
serially: one message per worker per step, whatever N. ``threads`` (default 1) shards them over threads
of this process instead: no process, no pickling, and the compiled cycle (about half of a step) releases
the GIL, so two threads overlap one robot's QP with another's Python; the rest of a step is Python,
which only processes run in parallel. The rollouts are the same either way (the tests).
:class:`~agents.vec.NativeVecEnv` (``train.vec_env: native``) gives it to stable-baselines3.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import traceback
from collections.abc import Mapping, Sequence
from copy import deepcopy
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, concatenate, create_empty_array

from .. import checks

__all__ = ["WalkVectorEnv", "safe_walk_vector", "crowd_walk_vector"]


class _Share:
    """Some of the robots, stepped in order, with their time limits and autoreset flags (in a worker or not)."""

    def __init__(self, make: Any, kwargs: dict[str, Any], n: int, max_steps: int | None, mode: AutoresetMode):
        self.envs = [make(**kwargs) for _ in range(n)]
        self.max_steps = max_steps
        self.mode = mode
        self.elapsed = [0] * n
        self.autoreset = [False] * n

    def reset(self, seeds: Sequence[int | None], options: Any, mask: Sequence[bool] | None) -> list:
        """(obs, info) of each robot reset (None where mask is False); options: one for all, or a list."""
        out = []
        for i, env in enumerate(self.envs):
            if mask is not None and not mask[i]:
                out.append(None)
                continue
            self.elapsed[i] = 0
            self.autoreset[i] = False
            opt = options[i] if isinstance(options, list) else options
            out.append(env.reset(seed=seeds[i], options=opt))
        return out

    def step_sb3(self, actions: Sequence[np.ndarray]) -> list:
        """(obs, reward, done, info, reset info or None) of each robot, as stable-baselines3's VecEnvs step:
        an ended episode's robot is reset at once, its last observation in ``terminal_observation``."""
        out = []
        for i, (env, action) in enumerate(zip(self.envs, actions, strict=True)):
            obs, reward, term, trunc, info = env.step(action)
            self.elapsed[i] += 1
            if self.max_steps is not None and self.elapsed[i] >= self.max_steps:
                trunc = True
            info["TimeLimit.truncated"] = bool(trunc and not term)
            reset_info = None
            if term or trunc:
                info["terminal_observation"] = obs
                obs, reset_info = env.reset()
                self.elapsed[i] = 0
            out.append((obs, float(reward), bool(term or trunc), info, reset_info))
        return out

    def step(self, actions: Sequence[np.ndarray]) -> list:
        """(obs, reward, terminated, truncated, info) of each robot, autoreset as SyncVectorEnv does."""
        out = []
        for i, (env, action) in enumerate(zip(self.envs, actions, strict=True)):
            if self.mode == AutoresetMode.NEXT_STEP and self.autoreset[i]:
                obs, info = env.reset()
                self.elapsed[i] = 0
                self.autoreset[i] = False
                out.append((obs, 0.0, False, False, info))
                continue
            if self.mode == AutoresetMode.DISABLED and self.autoreset[i]:
                raise RuntimeError(
                    f"robot {i} ended its episode: with autoreset_mode DISABLED, reset it (options reset_mask)"
                )
            obs, reward, term, trunc, info = env.step(action)
            self.elapsed[i] += 1
            if self.max_steps is not None and self.elapsed[i] >= self.max_steps:
                trunc = True
            done = bool(term or trunc)
            if self.mode == AutoresetMode.SAME_STEP and done:
                final = {"final_obs": obs, "final_info": info}
                obs, info = env.reset()
                self.elapsed[i] = 0
                info = {**final, **info}  # in SyncVectorEnv's order of merging: final first
                done = False
            self.autoreset[i] = done
            out.append((obs, float(reward), bool(term), bool(trunc), info))
        return out

    def call(self, name: str, args: tuple, kwargs: dict, which: Sequence[int] | None = None) -> list:
        """name(*args, **kwargs) on each robot (or its attribute), or on the robots ``which`` only."""
        out = []
        for i in range(len(self.envs)) if which is None else which:
            f = self.envs[i].get_wrapper_attr(name)
            out.append(f(*args, **kwargs) if callable(f) else f)
        return out

    def get(self, name: str, which: Sequence[int] | None = None) -> list:
        """The attribute name of each robot (or of the robots ``which``), never called."""
        return [self.envs[i].get_wrapper_attr(name) for i in (range(len(self.envs)) if which is None else which)]

    def set_attr(self, name: str, values: Sequence[Any], which: Sequence[int] | None = None) -> None:
        for i, v in zip(range(len(self.envs)) if which is None else which, values, strict=True):
            self.envs[i].set_wrapper_attr(name, v)

    def close(self) -> None:
        for env in self.envs:
            env.close()


def _worker(conn, make: Any, kwargs: dict[str, Any], n: int, max_steps: int | None, mode: AutoresetMode) -> None:
    """A worker process: builds its share, then answers (command, payload) messages until "close"."""
    share = None
    try:
        share = _Share(make, kwargs, n, max_steps, mode)
        conn.send(("ok", None))
        while True:
            cmd, payload = conn.recv()
            if cmd == "close":
                share.close()
                conn.send(("ok", None))
                return
            try:
                result = getattr(share, cmd)(*payload)
                conn.send(("ok", result))
            except Exception as exc:  # reported in the parent, where the call was made
                conn.send(("error", (type(exc).__name__, str(exc), traceback.format_exc())))
    except (EOFError, KeyboardInterrupt):
        return
    except Exception as exc:
        conn.send(("error", (type(exc).__name__, str(exc), traceback.format_exc())))
    finally:
        conn.close()


class _Remote:
    """A share of the robots in a worker process (the parent's end of its pipe)."""

    def __init__(self, ctx, make: Any, kwargs: dict[str, Any], n: int, max_steps: int | None, mode: AutoresetMode):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker, args=(child, make, kwargs, n, max_steps, mode), daemon=True)
        self.proc.start()
        child.close()
        self.closed = False

    def send(self, cmd: str, *payload: Any) -> None:
        self.conn.send((cmd, payload))

    def receive(self) -> Any:
        try:
            status, result = self.conn.recv()
        except EOFError:
            raise RuntimeError("a WalkVectorEnv worker process died (see its output above)") from None
        if status == "error":
            name, msg, tb = result
            raise RuntimeError(f"in a WalkVectorEnv worker: {name}: {msg}\n{tb}")
        return result

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        try:
            self.send("close")
            self.receive()
        except (OSError, RuntimeError, BrokenPipeError):
            pass
        self.proc.join(timeout=10)
        if self.proc.is_alive():
            self.proc.terminate()


def _autoreset_mode(v: Any) -> AutoresetMode:
    """An AutoresetMode from itself, its value ("NextStep") or its name in any case ("next_step")."""
    if isinstance(v, AutoresetMode):
        return v
    for m in AutoresetMode:
        if isinstance(v, str) and v.lower() in (m.value.lower(), m.name.lower()):
            return m
    modes = [m.name.lower() for m in AutoresetMode]
    raise ValueError(f"autoreset_mode: one of {modes} (or an AutoresetMode), got {v!r}")


class WalkVectorEnv(VectorEnv):
    """N robots of one level, stepped as SyncVectorEnv steps N envs; sharded over ``workers`` processes.

    make: the env class (or any callable) building one robot from ``env_kwargs``; see the module docstring.
    """

    def __init__(
        self,
        num_envs: int,
        make: Any,
        env_kwargs: Mapping[str, Any] | None = None,
        *,
        max_episode_steps: int | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        workers: int = 1,
        threads: int = 1,
        start_method: str | None = None,
        copy: bool = True,
    ) -> None:
        self.num_envs = checks.integer("num_envs", num_envs, 1, 4096)
        workers = checks.integer("workers", workers, 1, 256)
        threads = checks.integer("threads", threads, 1, 256)
        for name, v in (("workers", workers), ("threads", threads)):
            if v > self.num_envs:
                raise ValueError(f"{name}: at most num_envs={self.num_envs} (each steps some robots), got {v}")
        if workers > 1 and threads > 1:
            raise ValueError(f"threads: with workers={workers} processes, threads must be 1, got {threads}")
        if max_episode_steps is not None and max_episode_steps != -1:
            max_episode_steps = checks.integer("max_episode_steps", max_episode_steps, 1, 10**9)
        self.max_episode_steps = None if max_episode_steps in (None, -1) else max_episode_steps
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.copy = bool(copy)
        self.workers, self.threads = workers, threads
        kwargs = dict(env_kwargs or {})
        probe = make(**kwargs)  # the spaces and metadata, and bad settings refused here, before any worker starts
        self.single_observation_space = probe.observation_space
        self.single_action_space = probe.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.metadata = {**probe.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = probe.render_mode
        sizes = [len(c) for c in np.array_split(np.arange(self.num_envs), max(workers, threads))]
        self._sizes = sizes
        probe.close()
        self._pool: cf.ThreadPoolExecutor | None = None
        if workers == 1:  # in this process: one share, or one per thread
            self._locals = [_Share(make, kwargs, n, self.max_episode_steps, self.autoreset_mode) for n in sizes]
            self._remotes: list[_Remote] = []
            if threads > 1:
                self._pool = cf.ThreadPoolExecutor(threads, thread_name_prefix="wpg_gym-vector")
        else:
            method = start_method or ("forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn")
            ctx = mp.get_context(method)
            self._locals = []
            self._remotes = [_Remote(ctx, make, kwargs, n, self.max_episode_steps, self.autoreset_mode) for n in sizes]
            for r in self._remotes:
                r.receive()  # built
        self._observations = create_empty_array(self.single_observation_space, self.num_envs)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._closed = False

    # ------------------------------------------------------------------ the shares
    def _all(self, cmd: str, per_share: list[tuple]) -> list:
        """Run cmd on every share with its own arguments; their results, concatenated in robot order."""
        if self._locals:
            if self._pool is None:
                got = [getattr(sh, cmd)(*args) for sh, args in zip(self._locals, per_share, strict=True)]
            else:  # each thread steps its share; the compiled cycle releases the GIL for the others
                got = list(self._pool.map(lambda sa: getattr(sa[0], cmd)(*sa[1]), zip(self._locals, per_share)))
            return [x for res in got if res is not None for x in res]
        for r, args in zip(self._remotes, per_share, strict=True):
            r.send(cmd, *args)
        out: list = []
        for r in self._remotes:
            res = r.receive()
            if res is not None:
                out.extend(res)
        return out

    def _split(self, items: Sequence[Any]) -> list[list[Any]]:
        out, k = [], 0
        for n in self._sizes:
            out.append(list(items[k : k + n]))
            k += n
        return out

    # ------------------------------------------------------------------ VectorEnv
    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None):
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: a list of num_envs={self.num_envs} seeds, got {len(seeds)}")
        options = dict(options) if options is not None else None
        mask = None
        if options is not None and "reset_mask" in options:
            mask = np.asarray(options.pop("reset_mask"))
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(
                    f"options['reset_mask']: a bool array of shape ({self.num_envs},) with a True, got {mask!r}"
                )
        masks = self._split(mask.tolist()) if mask is not None else [None] * len(self._sizes)
        results = self._all("reset", [(s, options, m) for s, m in zip(self._split(seeds), masks, strict=True)])
        infos: dict[str, Any] = {}
        obs = list(self._unbatched())
        for i, res in enumerate(results):
            if res is None:
                continue
            obs[i], info = res
            infos = self._add_info(infos, info, i)
            self._autoreset[i] = False
        self._observations = concatenate(self.single_observation_space, obs, self._observations)
        return (deepcopy(self._observations) if self.copy else self._observations), infos

    def _unbatched(self):
        return (self._observations[i] for i in range(self.num_envs))

    def step(self, actions):
        actions = np.asarray(actions)
        want = self.action_space.shape
        if actions.shape != want:
            raise ValueError(f"actions: expected shape {want} (num_envs, 3), got {actions.shape}")
        results = self._all("step", [(a,) for a in self._split(list(actions))])
        obs, infos = [], {}
        rewards = np.zeros(self.num_envs)
        terms = np.zeros(self.num_envs, dtype=bool)
        truncs = np.zeros(self.num_envs, dtype=bool)
        for i, (o, r, te, tr, info) in enumerate(results):
            obs.append(o)
            rewards[i], terms[i], truncs[i] = r, te, tr
            infos = self._add_info(infos, info, i)
        self._observations = concatenate(self.single_observation_space, obs, self._observations)
        self._autoreset = terms | truncs
        out = deepcopy(self._observations) if self.copy else self._observations
        return out, rewards, terms, truncs, infos

    def step_sb3(self, actions) -> list[tuple]:
        """One step of every robot as stable-baselines3 steps a VecEnv (see :meth:`_Share.step_sb3`)."""
        return self._all("step_sb3", [(a,) for a in self._split(list(np.asarray(actions)))])

    def reset_each(self, seeds: Sequence[int | None], options: list[dict[str, Any] | None]) -> list[tuple]:
        """Reset every robot with its seed and options, unbatched: (obs, info) per robot."""
        return self._all("reset", [(s, o, None) for s, o in zip(self._split(seeds), self._split(options), strict=True)])

    def _which(self, indices: Sequence[int] | None) -> list[tuple[list[int], list[int]]]:
        """Per share: (its local indices, the positions of those robots in ``indices``)."""
        order = list(range(self.num_envs)) if indices is None else [int(i) for i in indices]
        for i in order:
            if not 0 <= i < self.num_envs:
                raise IndexError(f"indices: robot {i} of num_envs={self.num_envs}")
        out, start = [], 0
        for n in self._sizes:
            local = [(i - start, k) for k, i in enumerate(order) if start <= i < start + n]
            out.append(([a for a, _ in local], [k for _, k in local]))
            start += n
        return out

    def _per_share(self, cmd: str, indices: Sequence[int] | None, make_args) -> list[Any]:
        """cmd on the robots ``indices`` (all: None), their results in the order of ``indices``."""
        parts = self._which(indices)
        results = [None] * sum(len(p[1]) for p in parts)
        if self._locals:  # attribute calls run in this thread, share by share
            got = [
                getattr(sh, cmd)(*make_args(local, pos)) for sh, (local, pos) in zip(self._locals, parts, strict=True)
            ]
        else:
            for r, (local, pos) in zip(self._remotes, parts, strict=True):
                r.send(cmd, *make_args(local, pos))
            got = [r.receive() for r in self._remotes]
        for (_, pos), res in zip(parts, got, strict=True):
            for k, v in zip(pos, res or [None] * len(pos), strict=True):
                results[k] = v
        return results

    def render(self):
        return tuple(self.call("render"))

    def call(self, name: str, *args: Any, indices: Sequence[int] | None = None, **kwargs: Any) -> tuple[Any, ...]:
        """name(*args, **kwargs) on every robot (or the robots ``indices``); an attribute is read."""
        return tuple(self._per_share("call", indices, lambda local, pos: (name, args, kwargs, local)))

    def get_attr(self, name: str, indices: Sequence[int] | None = None) -> tuple[Any, ...]:
        return tuple(self._per_share("get", indices, lambda local, pos: (name, local)))

    def set_attr(self, name: str, values: Any, indices: Sequence[int] | None = None) -> None:
        n = self.num_envs if indices is None else len(indices)
        if not isinstance(values, (list, tuple)):
            values = [values] * n
        if len(values) != n:
            raise ValueError(f"set_attr: {len(values)} values for {n} robots")
        self._per_share("set_attr", indices, lambda local, pos: (name, [values[k] for k in pos], local))

    def close_extras(self, **kwargs: Any) -> None:
        if self._closed:
            return
        self._closed = True
        for sh in self._locals:
            sh.close()
        if self._pool is not None:
            self._pool.shutdown(wait=True)
        for r in self._remotes:
            r.close()

    def __del__(self) -> None:
        try:
            self.close_extras()
        except Exception:
            pass


def _vector(make: Any, num_envs: int, kwargs: dict[str, Any]) -> WalkVectorEnv:
    names = ("max_episode_steps", "autoreset_mode", "workers", "threads", "start_method", "copy")
    opts = {k: kwargs.pop(k) for k in names if k in kwargs}
    return WalkVectorEnv(num_envs, make, kwargs, **opts)


def safe_walk_vector(num_envs: int = 1, **kwargs: Any) -> WalkVectorEnv:
    """The vector entry point of SafeWalk0–2 (``gym.make_vec``): N :class:`~.safe_walk.SafeWalkEnv`."""
    from .safe_walk import SafeWalkEnv

    return _vector(SafeWalkEnv, num_envs, kwargs)


def crowd_walk_vector(num_envs: int = 1, **kwargs: Any) -> WalkVectorEnv:
    """The vector entry point of the crowd levels (``gym.make_vec``): N :class:`~.crowd_walk.CrowdWalkEnv`."""
    from .crowd_walk import CrowdWalkEnv

    return _vector(CrowdWalkEnv, num_envs, kwargs)
