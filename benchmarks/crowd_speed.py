"""SafeWalk4 with 30 people against SafeWalk2, in one run: steps/s of random actions, blocks alternated.

    python benchmarks/crowd_speed.py [--blocks 6] [--steps 200]

Prints each env's median steps/s over the blocks and the median of the paired ratios (a shared machine's
drift falls on both), then the floor navground sets: the time its ``World.update`` takes per SafeWalk4
step (timed around each call, once per MPC cycle), its share of the step, and the ratio SafeWalk4 could
reach if everything else in its step cost no more than SafeWalk2's whole step. The compiled engine; the
first block of each is a warm-up (kernels compiled, caches filled) and is not counted.
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym

import wpg_gym  # noqa: F401
from wpg_gym.crowd import people

#: seconds inside navground's World.update, summed (the timed worlds add to it)
UPDATE = [0.0]


class _TimedWorld:
    """A navground world whose update is timed (every other attribute is the world's)."""

    def __init__(self, world) -> None:
        self._w = world

    def __getattr__(self, name):
        return getattr(self._w, name)

    def update(self, dt: float) -> None:
        t0 = time.perf_counter()
        self._w.update(dt)
        UPDATE[0] += time.perf_counter() - t0


def _timed_build(build):
    def wrapped(self) -> None:
        build(self)
        self._world = _TimedWorld(self._world)

    return wrapped


people.Crowd._build_world = _timed_build(people.Crowd._build_world)

ENVS = {
    "SafeWalk2": ("wpg_gym/SafeWalk2-v0", {}),
    "SafeWalk4, 30 people": ("wpg_gym/SafeWalk4-v0", {"crowd": {"density": 0.3}}),
}


def rate(env, steps: int) -> float:
    n, t0 = 0, time.perf_counter()
    while n < steps:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        n += 1
        if term or trunc:
            env.reset()
    return n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--blocks", type=int, default=6)
    ap.add_argument("--steps", type=int, default=200)
    a = ap.parse_args()
    envs = {}
    for name, (env_id, kw) in ENVS.items():
        env = gym.make(env_id, **kw)
        env.action_space.seed(0)
        env.reset(seed=0)
        rate(env, 20)  # warm-up
        envs[name] = env
    rates: dict[str, list[float]] = {name: [] for name in envs}
    shares = []
    for _ in range(a.blocks):
        for name, env in envs.items():
            UPDATE[0] = 0.0
            t0 = time.perf_counter()
            rates[name].append(rate(env, a.steps))
            if name != "SafeWalk2":
                shares.append((UPDATE[0] / a.steps, UPDATE[0] / (time.perf_counter() - t0)))
    for name, r in rates.items():
        print(f"{name}: {statistics.median(r):.0f} steps/s (blocks {min(r):.0f}-{max(r):.0f})")
    names = list(rates)
    ratios = [c / b for b, c in zip(rates[names[0]], rates[names[1]])]
    print(f"ratio {names[1]} / {names[0]}: {statistics.median(ratios):.3f} (median of {a.blocks} paired blocks)")
    per_step = statistics.median(u for u, _ in shares)
    base = 1.0 / statistics.median(rates[names[0]])
    print(
        f"navground's World.update: {per_step * 1e3:.2f} ms per {names[1]} step, "
        f"{statistics.median(f for _, f in shares):.0%} of its time; with the rest of its step as cheap as a whole "
        f"{names[0]} step ({base * 1e3:.2f} ms) the ratio would be {base / (base + per_step):.2f}"
    )


if __name__ == "__main__":
    main()
