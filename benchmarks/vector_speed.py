"""The native vector env's throughput: N robots on 1 worker against N on one worker process per core.

    python benchmarks/vector_speed.py [--envs 16] [--blocks 8] [--steps 20] [--id wpg_gym/SafeWalk1-v0]

Blocks of the same work alternate between the settings (ABBA), in one run: each block is ``steps``
vector steps of seeded random actions, so ``envs x steps`` env steps. Prints each setting's median env
steps/s and the median of the paired ratios. Settings: ``workers=1`` (the robots stepped in this
process), ``workers=K`` (K = the cores this process may use), the same with ``parent_share=True`` (this
process steps one share, K - 1 worker processes the others), ``threads=K``, and, when
stable-baselines3 is installed,
its VecEnv protocol on the native env with K workers (``train.vec_env: native``) and SB3's SubprocVecEnv
with one process per env (``train.vec_env: subproc``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import wpg_gym  # noqa: E402, F401


def _timed(env, n: int):
    """block(steps): env steps/s of ``steps`` vector steps of seeded random actions on env's n robots."""
    rng = np.random.default_rng(0)

    def block(steps: int) -> float:
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(rng.uniform(-1, 1, (n, 3)).astype(np.float32))
        return n * steps / (time.perf_counter() - t0)

    return block


def _native(env_id: str, n: int, workers: int, threads: int = 1, parent_share: bool = False):
    env = gym.make_vec(env_id, n, workers=workers, threads=threads, parent_share=parent_share)
    env.reset(seed=0)
    return env, _timed(env, n)


def _native_sb3(env_id: str, n: int, workers: int):
    from agents.vec import make_native

    env = make_native(env_id, n, 0, workers=workers)
    env.reset()
    return env, _timed(env, n)


def _subproc(env_id: str, n: int):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    env = make_vec_env("wpg_gym:" + env_id, n_envs=n, seed=0, vec_env_cls=SubprocVecEnv)
    env.reset()
    return env, _timed(env, n)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=16)
    ap.add_argument("--blocks", type=int, default=8)
    ap.add_argument("--steps", type=int, default=20, help="vector steps per block")
    ap.add_argument("--id", default="wpg_gym/SafeWalk1-v0")
    ap.add_argument("--no-subproc", action="store_true", help="leave SB3's SubprocVecEnv out")
    a = ap.parse_args()
    cores = len(os.sched_getaffinity(0))
    settings = {"native, workers=1": _native(a.id, a.envs, 1)}
    if cores > 1:
        settings[f"native, workers={cores}"] = _native(a.id, a.envs, cores)
        settings[f"native, workers={cores}, parent_share=True"] = _native(a.id, a.envs, cores, parent_share=True)
        settings[f"native, threads={cores}"] = _native(a.id, a.envs, 1, cores)
    try:
        settings[f"SB3 NativeVecEnv, workers={cores}"] = _native_sb3(a.id, a.envs, cores)
    except ImportError:
        pass
    if not a.no_subproc:
        try:
            settings[f"SB3 SubprocVecEnv, {a.envs} processes"] = _subproc(a.id, a.envs)
        except ImportError:
            pass
    names = list(settings)
    rates: dict[str, list[float]] = {k: [] for k in names}
    for _, block in settings.values():
        block(max(10, a.steps))  # warm-up: kernels loaded in every worker, caches filled
    for b in range(a.blocks):
        for k in names if b % 2 == 0 else names[::-1]:
            rates[k].append(settings[k][1](a.steps))
    print(f"{a.id}, {a.envs} envs, {cores} cores, {a.blocks} blocks of {a.steps} vector steps each")
    base = rates[names[0]]
    for k in names:
        ratio = statistics.median(r / b for r, b in zip(rates[k], base, strict=True))
        print(f"  {k:44s} {statistics.median(rates[k]):7.0f} env steps/s   x{ratio:.2f} of workers=1 (paired)")
    for env, _ in settings.values():
        env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
