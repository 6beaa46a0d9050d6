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
serially: one message per worker per step, whatever N. With ``parent_share=True`` this process steps the
first share itself while ``workers - 1`` processes step the others: a plain loop of env steps runs faster
(1.13-1.22x with 16 robots on 2 cores), a PPO run with its policy in this process does not (0.97x and 1.00x
in two pairs of 200k-step runs: ``docs/speed.md``), so it is off by default. ``threads`` (default 1) shards
them over threads of this process instead: no process, no pickling, and the compiled cycle (about half of
a step) releases the GIL, so two threads overlap one robot's QP with another's Python; the rest of a step
is Python, which only processes run in parallel (measured, threads do not pay yet: ``docs/speed.md``). The rollouts
are the same either way (the tests). Worker processes start a fresh Python (forkserver): a script that
makes a vector env with workers runs from a file, its env-making code under ``if __name__ == "__main__":``.
:class:`~agents.vec.NativeVecEnv` (``train.vec_env: native``) gives it to stable-baselines3.

Errors are the same whatever the sharding: a bad action is refused before any robot steps, naming the
robot (``robot 3: action[1]: ...``, a ValueError); an error inside a robot's step keeps its type, names
the robot, and leaves the robots out of step until the next reset.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing as mp
import signal
import threading
import traceback
from collections.abc import Mapping, Sequence
from copy import deepcopy
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, concatenate, create_empty_array

from .. import checks
from .infos import batch_infos

__all__ = ["WalkVectorEnv", "safe_walk_vector", "crowd_walk_vector"]


class _Share:
    """Some of the robots, stepped in order, with their time limits and autoreset flags (in a worker or not)."""

    def __init__(
        self, make: Any, kwargs: dict[str, Any], n: int, max_steps: int | None, mode: AutoresetMode, offset: int = 0
    ):
        self.envs = [make(**kwargs) for _ in range(n)]
        self.offset = offset  # the index of this share's first robot in the vector env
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
            out.append(self._robot(i, self._reset_one, env, seeds[i], opt))
        return out

    @staticmethod
    def _reset_one(env: Any, seed: int | None, options: Any) -> tuple:
        return env.reset(seed=seed, options=options)

    def step_sb3(self, actions: Sequence[np.ndarray]) -> list:
        """(obs, reward, done, info, reset info or None) of each robot, as stable-baselines3's VecEnvs step:
        an ended episode's robot is reset at once, its last observation in ``terminal_observation``."""
        return [self._robot(i, self._step_sb3_one, i, a) for i, a in enumerate(actions)]

    def _step_sb3_one(self, i: int, action: np.ndarray) -> tuple:
        env = self.envs[i]
        obs, reward, term, trunc, info = self._timed_step(i, action)
        info["TimeLimit.truncated"] = bool(trunc and not term)
        reset_info = None
        if term or trunc:
            info["terminal_observation"] = obs
            obs, reset_info = env.reset()
            self.elapsed[i] = 0
        return (obs, float(reward), bool(term or trunc), info, reset_info)

    def _timed_step(self, i: int, action: np.ndarray) -> tuple:
        """Robot i's env step, truncated at the time limit (as gym.make's TimeLimit does)."""
        obs, reward, term, trunc, info = self.envs[i].step(action)
        self.elapsed[i] += 1
        if self.max_steps is not None and self.elapsed[i] >= self.max_steps:
            trunc = True
        return obs, reward, term, trunc, info

    def _robot(self, i: int, f, *args):
        """f(*args) for robot i, an error named by the robot's index in the vector env (its type kept)."""
        try:
            return f(*args)
        except Exception as exc:
            raise _named(exc, self.offset + i) from exc

    def step(self, actions: Sequence[np.ndarray]) -> list:
        """(obs, reward, terminated, truncated, info) of each robot, autoreset as SyncVectorEnv does."""
        return [self._robot(i, self._step_one, i, a) for i, a in enumerate(actions)]

    def _step_one(self, i: int, action: np.ndarray) -> tuple:
        env = self.envs[i]
        if self.mode == AutoresetMode.NEXT_STEP and self.autoreset[i]:
            obs, info = env.reset()
            self.elapsed[i] = 0
            self.autoreset[i] = False
            return (obs, 0.0, False, False, info)
        if self.mode == AutoresetMode.DISABLED and self.autoreset[i]:
            raise RuntimeError("it ended its episode: with autoreset_mode DISABLED, reset it (options reset_mask)")
        obs, reward, term, trunc, info = self._timed_step(i, action)
        done = bool(term or trunc)
        if self.mode == AutoresetMode.SAME_STEP and done:
            final = {"final_obs": obs, "final_info": info}
            obs, info = env.reset()
            self.elapsed[i] = 0
            info = {**final, **info}  # in SyncVectorEnv's order of merging: final first
            done = False
        self.autoreset[i] = done
        return (obs, float(reward), bool(term), bool(trunc), info)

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


def _named(exc: Exception, robot: int) -> Exception:
    """exc with "robot i: " before its message, of the same type when that type takes a message."""
    msg = f"robot {robot}: {exc}"
    try:
        named = type(exc)(msg)
    except Exception:
        named = RuntimeError(msg)
    return named


def _error(exc: Exception) -> tuple:
    """What a worker sends of an error: the exception when it pickles, else its type name and message."""
    import pickle

    try:
        pickle.loads(pickle.dumps(exc))
        return (exc, traceback.format_exc())
    except Exception:
        return (RuntimeError(f"{type(exc).__name__}: {exc}"), traceback.format_exc())


def _worker(
    conn, make: Any, kwargs: dict[str, Any], n: int, max_steps: int | None, mode: AutoresetMode, offset: int
) -> None:
    """A worker process: builds its share, then answers (command, payload) messages until "close"."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle: it closes the workers
    share = None
    seq = 0  # every reply carries the number of the command it answers (see _Remote.receive)
    try:
        share = _Share(make, kwargs, n, max_steps, mode, offset)
        conn.send((seq, "ok", None))
        while True:
            seq, cmd, payload = conn.recv()
            if cmd == "close":
                share.close()
                conn.send((seq, "ok", None))
                return
            try:
                result = getattr(share, cmd)(*payload)
                conn.send((seq, "ok", result))
            except Exception as exc:  # raised again in the parent, where the call was made
                conn.send((seq, "error", _error(exc)))
    except (EOFError, KeyboardInterrupt):
        return
    except Exception as exc:
        conn.send((seq, "error", _error(exc)))
    finally:
        conn.close()


@contextlib.contextmanager
def _whole_messages():
    """Ctrl-C held back while a message is written to or read from a worker's pipe, and handled as it would
    have been once the block ends, so that an interrupt never leaves half a message in the pipe (waiting for a
    reply stays interruptible). Python runs signal handlers in the main thread only: elsewhere nothing to do."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[tuple] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append((signum, frame)))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught:
            if callable(previous):  # Python's default (KeyboardInterrupt) or the program's own handler
                previous(*caught[0])
            elif previous != signal.SIG_IGN:  # the system's default action (previous is SIG_DFL or None)
                signal.raise_signal(signal.SIGINT)


class _Remote:
    """A share of the robots in a worker process (the parent's end of its pipe)."""

    def __init__(
        self, ctx, make: Any, kwargs: dict[str, Any], n: int, max_steps: int | None, mode: AutoresetMode, offset: int
    ):
        self.conn, child = ctx.Pipe()
        args = (child, make, kwargs, n, max_steps, mode, offset)
        self.proc = ctx.Process(target=_worker, args=args, daemon=True)
        self.proc.start()
        child.close()
        self.closed = False
        #: the number of the last command sent (0: the worker's first reply, its share built). Each reply
        #: carries its command's number, and receive() skips any other: a Ctrl-C in the parent between a
        #: send and its reply (or inside either) leaves a reply behind, which the next receive passes over
        self.seq = 0

    def send(self, cmd: str, *payload: Any) -> None:
        self.seq += 1
        with _whole_messages():
            self.conn.send((self.seq, cmd, payload))

    def receive(self) -> tuple[bool, Any]:
        """(True, the result) or (False, the exception the worker raised, its traceback in __notes__): the
        reply to the last command sent (replies to earlier, interrupted ones are skipped)."""
        try:
            while True:
                self.conn.poll(None)  # the wait: a Ctrl-C here leaves the pipe whole
                with _whole_messages():
                    seq, status, result = self.conn.recv()
                if seq == self.seq:
                    break
        except EOFError:
            return False, RuntimeError(
                "a WalkVectorEnv worker process died (see its output above). Workers start a fresh Python: "
                "run the script from a file, its env-making code under `if __name__ == '__main__':`"
            )
        if status == "error":
            exc, tb = result
            exc.add_note(f"in a WalkVectorEnv worker:\n{tb}")
            return False, exc
        return True, result

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        try:
            self.send("close")
            self.receive()
        except (OSError, BrokenPipeError):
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
        parent_share: bool = False,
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
        self.parent_share = checks.flag("parent_share", parent_share)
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
        offsets = [int(x) for x in np.cumsum([0, *sizes[:-1]])]
        probe.close()
        self._pool: cf.ThreadPoolExecutor | None = None
        if workers == 1:  # in this process: one share, or one per thread
            self._locals = [
                _Share(make, kwargs, n, self.max_episode_steps, self.autoreset_mode, off)
                for n, off in zip(sizes, offsets, strict=True)
            ]
            self._remotes: list[_Remote] = []
            if threads > 1:
                self._pool = cf.ThreadPoolExecutor(threads, thread_name_prefix="wpg_gym-vector")
        else:  # with parent_share, the first share in this process, stepped while the workers step theirs
            method = start_method or ("forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn")
            ctx = mp.get_context(method)
            here = 1 if self.parent_share else 0
            self._locals = [
                _Share(make, kwargs, n, self.max_episode_steps, self.autoreset_mode, off)
                for n, off in zip(sizes[:here], offsets[:here], strict=True)
            ]
            self._remotes = [
                _Remote(ctx, make, kwargs, n, self.max_episode_steps, self.autoreset_mode, off)
                for n, off in zip(sizes[here:], offsets[here:], strict=True)
            ]
            built = [r.receive() for r in self._remotes]
            for ok, exc in built:
                if not ok:
                    for r in self._remotes:
                        r.close()
                    for sh in self._locals:
                        sh.close()
                    raise exc
        self._observations = create_empty_array(self.single_observation_space, self.num_envs)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._closed = False
        self._reset_done = False  # step() before a reset is refused, whatever the sharding
        #: why the robots may be out of step (a robot's step failed while others stepped): a reset clears it
        self._broken: str | None = None

    # ------------------------------------------------------------------ the shares
    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("WalkVectorEnv: it is closed; make a new one")

    def _run(self, cmd: str, per_share: list[tuple], pooled: bool = True) -> list[Any]:
        """cmd on every share with its own arguments: each share's result, in order. Every share answers
        before an error is raised (the first one's, of its own type), so no reply is left behind. pooled:
        this process's shares on its threads (when it has them); else in this thread, share by share."""
        self._check_open()

        def one(share: _Share, args: tuple) -> tuple[bool, Any]:
            try:
                return True, getattr(share, cmd)(*args)
            except Exception as exc:
                return False, exc

        here = len(self._locals)  # the local shares come first, in robot order
        for r, args in zip(self._remotes, per_share[here:], strict=True):
            r.send(cmd, *args)  # the workers step their shares while this process steps its own
        if self._pool is None or not pooled:
            got = [one(sh, args) for sh, args in zip(self._locals, per_share[:here], strict=True)]
        else:  # each thread steps its share; the compiled cycle releases the GIL for the others
            got = list(self._pool.map(lambda sa: one(*sa), zip(self._locals, per_share)))
        got += [r.receive() for r in self._remotes]
        for ok, exc in got:
            if not ok:
                raise exc
        return [res for _, res in got]

    def _all(self, cmd: str, per_share: list[tuple]) -> list:
        """Run cmd on every share with its own arguments; their results, concatenated in robot order."""
        return [x for res in self._run(cmd, per_share) if res is not None for x in res]

    def _stepping(self, cmd: str, actions: Any) -> list:
        """A step of every robot (cmd: step or step_sb3), its actions checked first, all of them."""
        from .safe_walk import _checked_action

        self._check_open()
        if not self._reset_done:
            import gymnasium as gym

            raise gym.error.ResetNeeded("step() called before reset(): call reset() first")
        if self._broken is not None:
            raise RuntimeError(f"WalkVectorEnv: its robots are out of step ({self._broken}); reset() them")
        acts = list(np.asarray(actions))
        for i, a in enumerate(acts):  # refused before any robot steps, so that none steps alone
            try:
                _checked_action(a)
            except ValueError as exc:
                raise ValueError(f"robot {i}: {exc}") from None
        try:
            return self._all(cmd, [(a,) for a in self._split(acts)])
        except BaseException as exc:  # an error, or a Ctrl-C: some robots may have stepped, others not
            self._broken = f"robot step failed: {type(exc).__name__}: {exc}".splitlines()[0]
            raise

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
        results = self._resetting([(s, options, m) for s, m in zip(self._split(seeds), masks, strict=True)])
        self._reset_done = True
        if mask is None:
            self._broken = None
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
        results = self._stepping("step", actions)
        obs, robot_infos = [], []
        rewards = np.zeros(self.num_envs)
        terms = np.zeros(self.num_envs, dtype=bool)
        truncs = np.zeros(self.num_envs, dtype=bool)
        for i, (o, r, te, tr, info) in enumerate(results):
            obs.append(o)
            rewards[i], terms[i], truncs[i] = r, te, tr
            robot_infos.append(info)
        infos = batch_infos(robot_infos, self._add_info)  # what _add_info makes robot by robot, in one pass
        self._observations = concatenate(self.single_observation_space, obs, self._observations)
        self._autoreset = terms | truncs
        out = deepcopy(self._observations) if self.copy else self._observations
        return out, rewards, terms, truncs, infos

    def step_sb3(self, actions) -> list[tuple]:
        """One step of every robot as stable-baselines3 steps a VecEnv (see :meth:`_Share.step_sb3`)."""
        return self._stepping("step_sb3", actions)

    def reset_each(self, seeds: Sequence[int | None], options: list[dict[str, Any] | None]) -> list[tuple]:
        """Reset every robot with its seed and options, unbatched: (obs, info) per robot."""
        out = self._resetting([(s, o, None) for s, o in zip(self._split(seeds), self._split(options), strict=True)])
        self._reset_done, self._broken = True, None
        return out

    def _resetting(self, per_share: list[tuple]) -> list:
        """The shares' resets; an error or a Ctrl-C in the middle leaves the robots out of step (some reset,
        others not) until a reset of all of them succeeds."""
        try:
            return self._all("reset", per_share)
        except BaseException as exc:
            self._broken = f"reset failed: {type(exc).__name__}: {exc}".splitlines()[0]
            raise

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
        self._check_open()
        parts = self._which(indices)
        results = [None] * sum(len(p[1]) for p in parts)
        # attribute calls run in this thread
        got = self._run(cmd, [make_args(local, pos) for local, pos in parts], pooled=False)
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
    names = ("max_episode_steps", "autoreset_mode", "workers", "threads", "start_method", "copy", "parent_share")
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
