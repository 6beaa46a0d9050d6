"""Benchmarks (run on demand, never in the test suite).

    python benchmarks/bench.py mpc        # default walk: time per MPC cycle, form and solve, per backend
    python benchmarks/bench.py obstacles  # time per cycle with 0, 5, 10, 20 obstacles, per backend
    python benchmarks/bench.py env        # env steps per second per id and filter, QP share, rates
    python benchmarks/bench.py startup    # import, first step cold / cached, a subprocess env
    python benchmarks/bench.py engines --episodes 200   # compiled vs numpy: success, collision, fallback rates
    python benchmarks/bench.py soak --steps 100000   # resident memory over one long episode and many short ones
    python benchmarks/bench.py soak --layout ring --engine numpy   # ... trapped in a ring of circles, either engine
    python benchmarks/bench.py osqp       # DAQP vs OSQP condensed vs OSQP sparse: walks, scenarios, env, safety
    python benchmarks/bench.py osqp --episodes 200   # ... with the env's 200-episode random-action safety run
    python benchmarks/bench.py quick      # one line: default walk warm, walks never seen, SafeWalk1 steps/s
    python benchmarks/bench.py quick --rounds 5   # ... five times in one process, with their median and best
    python benchmarks/bench.py policies   # SafeWalk2 goal, SafeWalk1 sidestep: steps/s when the filter falls back
    python benchmarks/bench.py all        # mpc, obstacles, env (not soak: it runs for minutes)
    python benchmarks/compare.py OLD_CHECKOUT   # two checkouts in one process: paired ratios (see there)

Medians and p90 in microseconds, measured in one run; the machines are
shared and noisy, so compare ratios within a run rather than across runs.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import gc
import os
import sys
import time
from pathlib import Path

import numpy as np

# WPG_GYM_ROOT: measure another checkout's library with these loops (``bench.py quick`` compares commits)
sys.path.insert(0, os.environ.get("WPG_GYM_ROOT") or str(Path(__file__).resolve().parents[1]))

from wpg_gym.config import from_dict, humoto_hrp2  # noqa: E402
from wpg_gym.mpc import WalkingMPC  # noqa: E402


def _stats(a) -> str:
    a = np.asarray(a) * 1e6
    return f"median {np.median(a):7.1f}  p90 {np.percentile(a, 90):7.1f}"


def _walk_times(mpc: WalkingMPC, reps: int, max_cycles: int | None = None):
    cycle, form, solve = [], [], []
    statuses: collections.Counter = collections.Counter()
    for _ in range(reps):
        mpc.reset()
        for _ in range(max_cycles or 10**9):
            t0 = time.perf_counter()
            rec = mpc.step()
            t1 = time.perf_counter()
            if rec is None:
                break
            cycle.append(t1 - t0)
            form.append(rec.form_time)
            solve.append(rec.solve_time)
            statuses[rec.status] += 1
    return cycle, form, solve, statuses


ENGINES = ("compiled", "numpy")


def new_walk(rng: np.random.Generator) -> dict:
    """A walk never seen: HuMoTo's default walk with a random com_velocity and theta_increment."""
    return {
        "com_velocity": [float(rng.uniform(0.05, 0.2)), float(rng.uniform(-0.05, 0.05))],
        "theta_increment": float(rng.uniform(-0.1, 0.1)),
    }


def _with(cfg, **mpc):
    return dataclasses.replace(cfg, mpc=dataclasses.replace(cfg.mpc, **mpc))


def bench_mpc(reps: int) -> None:
    from wpg_gym import caching

    print(f"== default walk (HuMoTo wpg04 v0, 74 cycles) x {reps}, time per MPC cycle (us)")
    for solver in ("daqp", "osqp"):
        for engine in ENGINES:
            mpc = WalkingMPC(_with(humoto_hrp2(), solver=solver, engine=engine))
            mpc.run()  # warm the caches (and OSQP's problem objects)
            cycle, form, solve, st = _walk_times(mpc, reps)
            print(
                f"{solver:5s} {engine:8s} warm  cycle {_stats(cycle)} | form {_stats(form)} | "
                f"solve {_stats(solve)} | {dict(st)}"
            )
    print("== walks never seen before: HuMoTo's default walk with a new v_ref and yaw increment each time, a new MPC")
    rng = np.random.default_rng(0)
    for engine in ENGINES:
        cycles = []
        for _ in range(max(5, reps // 5)):
            mpc = WalkingMPC(_with(from_dict({"walk": new_walk(rng)}), engine=engine))
            cycles += _walk_times(mpc, 1)[0]
        print(f"daqp  {engine:8s} new walk  cycle {_stats(cycles)}")
    print("== the default walk with every memo emptied first (horizon skeletons too)")
    for engine in ENGINES:
        cycles = []
        for _ in range(max(5, reps // 5)):
            caching.clear_all()
            cycles += _walk_times(WalkingMPC(_with(humoto_hrp2(), engine=engine)), 1)[0]
        print(f"daqp  {engine:8s} all cold  cycle {_stats(cycles)}")


def _obstacle_config(n: int, solver: str):
    rng = np.random.default_rng(n)
    obs = []
    while len(obs) < n:
        c = rng.uniform([0.8, -2.0], [6.0, 2.0])
        if abs(c[1]) > 0.6 or c[0] > 3.0:  # keep the corridor ahead passable
            obs.append({"center": [float(c[0]), float(c[1])], "radius": float(rng.uniform(0.05, 0.2))})
    return from_dict(
        {
            "mpc": {"solver": solver},
            "walk": {"com_velocity": [0.15, 0.0], "num_steps": 20},
            "hierarchy": [
                ["FootstepBounds", "CoPBounds", "TerminalConstraint", "CollisionAvoidance"],
                ["CoMVelocity", "CoPVelocity", "CoPPosition"],
            ],
            "obstacles": obs,
        }
    )


def bench_obstacles(reps: int) -> None:
    from wpg_gym.config import load_config

    root = Path(__file__).resolve().parents[1]
    print("== HuMoTo's obstacle test (configs/obstacles_humoto.yaml, 2 circles, 498 cycles)")
    for solver in ("daqp", "osqp"):
        for engine in ENGINES:
            cfg = _with(load_config(root / "configs" / "obstacles_humoto.yaml"), solver=solver, engine=engine)
            mpc = WalkingMPC(cfg)
            # OSQP needs thousands of iterations per cycle here (seconds while the robot waits): its first 150
            n, cap = (reps, None) if solver == "daqp" else (1, 150)
            cycle, form, solve, st = _walk_times(mpc, n, cap)
            label = f"{solver} {engine} x{n}" + ("" if cap is None else f", first {cap}")
            print(f"{label:26s} cycle {_stats(cycle)} | form {_stats(form)} | solve {_stats(solve)} | {dict(st)}")
    print(f"== 20-step walk with obstacles x {reps}, time per MPC cycle (us)")
    for solver in ("daqp", "osqp"):
        for engine in ENGINES:
            for n in (0, 5, 10, 20):
                mpc = WalkingMPC(_with(_obstacle_config(n, solver), engine=engine))
                mpc.run()
                cycle, form, solve, st = _walk_times(mpc, reps)
                print(
                    f"{solver:5s} {engine:8s} {n:2d} obstacles  cycle {_stats(cycle)} | form {_stats(form)} | "
                    f"solve {_stats(solve)} | {dict(st)}"
                )


def _random_steps(env, steps: int):
    """``steps`` seeded random actions, the env reset at every episode's end; yields each step's info."""
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(steps):
        _, _, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        yield info
        if term or trunc:
            env.reset()


def bench_env(steps: int) -> None:
    import gymnasium as gym

    import wpg_gym

    print(f"== env steps per second (one env, random actions, no learning), {steps} steps each")
    for env_id in wpg_gym.ENV_IDS:
        for filt in ("mpc", "none"):
            for engine in ENGINES:
                env = gym.make(env_id, safety_filter=filt, mpc={"engine": engine})
                env.reset(seed=0)
                env.step(env.action_space.sample())  # compiled kernels loaded
                n = interventions = fallbacks = standing = collisions = 0
                qp = 0.0
                t0 = time.perf_counter()
                for info in _random_steps(env, steps):
                    n += 1
                    f = info["filter"]
                    qp += env.unwrapped.last_report.step_solve_time
                    interventions += f["intervened"]
                    fallbacks += f["fallback"]
                    standing += f["standing"]
                    collisions += info["cost"] > 0
                el = time.perf_counter() - t0
                print(
                    f"{env_id:22s} {filt:4s} {engine:8s} {n / el:6.0f} steps/s  QP share {qp / el:5.1%}  "
                    f"interventions {interventions / n:5.1%}  fallbacks {fallbacks / n:5.1%}  "
                    f"standing {standing / n:5.1%}  collisions {collisions / n:5.1%}"
                )
                env.close()


_STARTUP = """
import time
t0 = time.perf_counter()
import gymnasium as gym, wpg_gym
t1 = time.perf_counter()
env = gym.make("wpg_gym/SafeWalk1-v0")
env.reset(seed=0)
env.step(env.action_space.sample())
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def bench_startup() -> None:
    """Import time, the first env step of a fresh process (cold: an empty numba cache; warm: cached), and
    the cost of one more subprocess env."""
    import os
    import subprocess
    import tempfile

    print("== start-up: a fresh process imports wpg_gym, makes SafeWalk1, resets and steps once (s)")
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("cold (empty numba cache)", "warm (on-disk cache)", "warm again"):
            t0 = time.perf_counter()
            out = subprocess.run([sys.executable, "-c", _STARTUP], env=env, capture_output=True, text=True, check=True)
            wall = time.perf_counter() - t0
            imp, first = (float(v) for v in out.stdout.split())
            print(f"{label:26s} import {imp:5.2f}  make+reset+first step {first:6.2f}  whole process {wall:6.2f}")
    from stable_baselines3.common.env_util import make_vec_env

    import wpg_gym  # noqa: F401

    for n in (1, 2):
        t0 = time.perf_counter()
        venv = make_vec_env(
            "wpg_gym/SafeWalk1-v0",
            n_envs=n,
            vec_env_cls=__import__("stable_baselines3.common.vec_env", fromlist=["SubprocVecEnv"]).SubprocVecEnv,
        )
        venv.reset()
        venv.step(np.zeros((n, 3), dtype=np.float32))
        print(f"SubprocVecEnv with {n} env(s): started, reset and stepped in {time.perf_counter() - t0:5.2f} s")
        venv.close()


def bench_engines(episodes: int) -> None:
    """The compiled and numpy engines over the same seeded episodes: their rates (not bit for bit)."""
    import gymnasium as gym

    import wpg_gym

    print(f"== compiled vs numpy engine, {episodes} seeded episodes per env, random proposals")
    for env_id in wpg_gym.ENV_IDS:
        row = {}
        for engine in ENGINES:
            env = gym.make(env_id, mpc={"engine": engine})
            tot = collections.Counter()
            for seed in range(episodes):
                env.reset(seed=seed)
                env.action_space.seed(seed)
                while True:
                    _, _, term, trunc, info = env.step(env.action_space.sample())
                    tot["steps"] += 1
                    tot["fallbacks"] += info["filter"]["fallback"]
                    tot["collisions"] += info["collision"]
                    if term or trunc:
                        tot["success"] += info["is_success"]
                        break
            row[engine] = tot
        for engine, tot in row.items():
            print(
                f"{env_id:22s} {engine:8s} success {tot['success']:4d}/{episodes}  "
                f"collisions {tot['collisions']:3d}  fallbacks/step {tot['fallbacks'] / tot['steps']:.4f}  "
                f"steps {tot['steps']}"
            )


_SCENARIOS = ("obstacles_humoto", "obstacles_ours", "dead_ahead", "crossing_person", "corridor")
#: the OSQP variants: (label, mpc.solver, mpc.osqp_form)
_OSQP_VARIANTS = (("daqp", "daqp", "auto"), ("osqp-condensed", "osqp", "condensed"), ("osqp-sparse", "osqp", "sparse"))


def _variant_mpc(cfg, solver: str, form: str) -> WalkingMPC:
    return WalkingMPC(dataclasses.replace(cfg, mpc=dataclasses.replace(cfg.mpc, solver=solver, osqp_form=form)))


def _osqp_walks(title: str, cfg, reps: int, caps: dict[str, int | None]) -> None:
    """Interleaved walks of one config, one MPC per variant: cycle / form / solve medians, statuses, iterations."""
    mpcs = {label: _variant_mpc(cfg, solver, form) for label, solver, form in _OSQP_VARIANTS if label in caps}
    runs: dict[str, tuple] = {label: ([], [], [], collections.Counter(), []) for label in mpcs}
    for _ in range(reps):
        for label, mpc in mpcs.items():
            mpc.reset()
            cycle, form, solve, st, its = runs[label]
            for _ in range(caps[label] or 10**9):
                t0 = time.perf_counter()
                rec = mpc.step()
                if rec is None:
                    break
                cycle.append(time.perf_counter() - t0)
                form.append(rec.form_time)
                solve.append(rec.solve_time)
                its.append(rec.iterations)
                st[rec.status] += 1
    print(f"== {title}, x{reps} (us; interleaved)")
    base = np.median(runs["daqp"][0]) if "daqp" in runs else None
    for label, (cycle, form, solve, st, its) in runs.items():
        eng = mpcs[label].engine
        fallbacks = f", {eng.failures} to the condensed path" if hasattr(eng, "failures") else ""
        ratio = f"  x{np.median(cycle) / base:4.1f}" if base else ""
        cap = "" if caps[label] is None else f" (first {caps[label]} cycles)"
        bad = sum(v for k, v in st.items() if k != "solved")
        print(
            f"{label:15s} cycle {_stats(cycle)}{ratio} | form {_stats(form)} | solve {_stats(solve)} | "
            f"iters median {np.median(its):5.0f} max {max(its):5d} | {len(cycle)} cycles{cap}, "
            f"{bad} not solved {dict(st)}{fallbacks}"
        )


def _env_rates(env_id: str, solver: str, steps: int) -> str:
    import gymnasium as gym

    env = gym.make(env_id, safety_filter="mpc", mpc={"solver": solver})
    collisions = 0
    statuses: collections.Counter = collections.Counter()
    qp = 0.0
    t0 = time.perf_counter()
    for info in _random_steps(env, steps):
        qp += env.unwrapped.last_report.step_solve_time
        statuses[info["filter"]["status"]] += 1
        collisions += info["cost"] > 0
    el = time.perf_counter() - t0
    env.close()
    return (
        f"{steps / el:6.0f} steps/s  QP share {qp / el:5.1%}  collisions {collisions}  "
        f"statuses of the policy steps {dict(statuses)}"
    )


def _safety_run(env_id: str, solver: str, episodes: int, steps: int = 25) -> str:
    """The env test's protocol (tests/test_env.py): seeded resets, random actions from seed 10000 + episode."""
    import gymnasium as gym

    env = gym.make(env_id, safety_filter="mpc", mpc={"solver": solver}, max_episode_steps=steps)
    n = moving = standing = fell = 0
    worst = np.inf
    t0 = time.perf_counter()
    for ep in range(episodes):
        rng = np.random.default_rng(10_000 + ep)
        env.reset(seed=ep)
        while True:
            _, _, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
            n += 1
            worst = min(worst, info["min_clearance"])
            if info["cost"] > 0:
                standing += bool(info["collision_standing"])
                moving += not info["collision_standing"]
            fell += bool(info["fell"])
            if term or trunc:
                break
    el = time.perf_counter() - t0
    eng = env.unwrapped.filter.mpc.engine
    env.close()
    fallbacks = f", {eng.failures} sparse solves to the condensed path" if hasattr(eng, "failures") else ""
    return (
        f"{episodes} episodes, {n} steps ({n / el:.0f}/s): collisions moving {moving}, at rest {standing}, "
        f"falls {fell}, min clearance {worst * 1e3:+.1f} mm{fallbacks}"
    )


def bench_osqp(reps: int, steps: int, episodes: int) -> None:
    """DAQP vs OSQP on the condensed QP vs OSQP on the sparse QP (wpg_gym.sparse)."""
    import wpg_gym
    from wpg_gym.config import load_config

    root = Path(__file__).resolve().parents[1]
    every = {label: None for label, _, _ in _OSQP_VARIANTS}
    _osqp_walks("HuMoTo's default walk (74 cycles)", humoto_hrp2(), reps, every)
    for name in _SCENARIOS:
        cfg = load_config(root / "configs" / f"{name}.yaml")
        # the condensed OSQP path needs up to thousands of iterations a cycle while the robot waits: 150 cycles
        caps = {**every, "osqp-condensed": 150} if name == "obstacles_humoto" else {"daqp": None, "osqp-sparse": None}
        _osqp_walks(f"configs/{name}.yaml", cfg, max(1, reps // 10), caps)
    print(f"== env, one env, random actions, {steps} steps per id and solver (filter mpc)")
    for env_id in wpg_gym.ENV_IDS[1:]:
        for solver in ("daqp", "osqp"):
            print(f"{env_id:22s} {solver:5s} {_env_rates(env_id, solver, steps)}")
    if episodes:
        print(f"== safety: {episodes} seeded random-action episodes of 25 steps (tests/test_env.py's protocol)")
        for env_id in wpg_gym.ENV_IDS[1:]:
            print(f"{env_id:22s} osqp  {_safety_run(env_id, 'osqp', episodes)}")


def _rss_mb() -> float:
    """Resident set size of this process (MB), from /proc/self/status (Linux) or the peak from resource."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # peak, kB on Linux


#: the soak's trapped layout (``--layout ring``): 8 circles of radius 0.3 m, centres 1.2 m from the start
RING = [{"center": (1.2 * np.cos(2 * np.pi * k / 8), 1.2 * np.sin(2 * np.pi * k / 8)), "radius": 0.3} for k in range(8)]


def _soak_policy(layout: str):
    """The soak's proposals: random (``drawn``); in the ring, 200 steps each of hostile (at the nearest
    circle), random and stop-and-go (5 steps forward, 5 in place), in turn."""
    rng = np.random.default_rng(0)
    if layout != "ring":
        return lambda n, obs: rng.uniform(-1, 1, 3).astype(np.float32)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # agents, from this checkout
    from agents.baselines import hostile_policy

    hostile = hostile_policy()

    def act(n: int, obs: np.ndarray) -> np.ndarray:
        mode = (n // 200) % 3
        if mode == 0:
            return hostile(obs)
        if mode == 1:
            return rng.uniform(-1, 1, 3).astype(np.float32)
        return np.array([1.0 if (n // 5) % 2 else 0.0, 0.0, 0.0], dtype=np.float32)

    return act


def _soak_run(env, steps: int, every: int, one_episode: bool, layout: str) -> tuple[float, float]:
    """``steps`` env steps of the soak's proposals; prints RSS every ``every`` steps; returns (first, last) RSS."""
    act = _soak_policy(layout)
    options = {"obstacles": RING, "goal": (3.0, 0.0)} if layout == "ring" else None
    obs, _ = env.reset(seed=0, options=options)
    episodes = ended = 0
    first = last = _rss_mb()
    t0 = time.perf_counter()
    for n in range(1, steps + 1):
        obs, _, term, trunc, _ = env.step(act(n, obs))
        if term or trunc:
            ended += 1
            if not one_episode:  # one episode: step on past a goal or a (standing) collision
                episodes += 1
                obs, _ = env.reset(options=options)
        if n % every == 0:
            last = _rss_mb()
            if n == every:
                first = last  # after warm-up: caches and allocator pools are filled by then
            print(
                f"  {n:7d} steps  RSS {last:7.1f} MB  {n / (time.perf_counter() - t0):5.0f} steps/s  "
                f"sim time {env.unwrapped.filter.time:9.1f} s  gc objects {len(gc.get_objects()):7d}  "
                f"{'terminal steps' if one_episode else 'episodes'} {ended if one_episode else episodes}",
                flush=True,
            )
    return first, last


def bench_soak(env_id: str, steps: int, every: int, engine: str = "auto", layout: str = "drawn") -> None:
    import gymnasium as gym

    import wpg_gym  # noqa: F401  (registers the ids)

    every = max(1, min(every, steps))
    kwargs = {} if engine == "auto" else {"mpc": {"engine": engine}}
    for one_episode in (True, False):
        # one episode: no time limit (max_episode_steps=-1 drops the registered TimeLimit)
        env = gym.make(env_id, max_episode_steps=-1, **kwargs) if one_episode else gym.make(env_id, **kwargs)
        label = "one episode, no time limit" if one_episode else f"episodes of up to {wpg_gym.MAX_EPISODE_STEPS} steps"
        ring = "hostile, random and stop-and-go proposals in a ring of 8 circles"
        proposals = ring if layout == "ring" else "random actions"
        eng = "compiled" if env.unwrapped.filter.mpc.engine is not None else "numpy"
        print(f"== soak {env_id} ({eng} engine): {steps} steps, {label}, {proposals}; RSS every {every} steps")
        first, last = _soak_run(env, steps, every, one_episode, layout)
        growth = (last - first) / max(1, steps - every) * 10_000
        print(
            f"  RSS {first:.1f} MB after {every} steps -> {last:.1f} MB after {steps}: "
            f"{last - first:+.1f} MB, {growth:+.2f} MB per 10,000 steps"
        )
        env.close()


def bench_quick(reps: int, steps: int, rounds: int = 1) -> None:
    """One line: the default walk warm, walks never seen, SafeWalk1 with random actions (the default engine).

    ``rounds`` > 1 measures the three figures that many times in this process and prints each round and
    their median and best (the fastest round: on a shared machine, the one least disturbed by neighbours).
    For comparing two checkouts in one run, alternated a few times:
    ``for i in 1 2 3 4; do for c in OLD NEW; do WPG_GYM_ROOT=$c python benchmarks/bench.py quick; done; done``
    """
    import gymnasium as gym

    import wpg_gym

    root = Path(wpg_gym.__file__).resolve().parents[1]
    mpc = WalkingMPC(humoto_hrp2())
    mpc.run()
    env = gym.make("wpg_gym/SafeWalk1-v0")
    for _ in _random_steps(env, 100):  # kernels loaded, caches as in a run
        pass
    figures = []
    for r in range(rounds):
        warm = np.median(_walk_times(mpc, reps)[0]) * 1e6
        rng = np.random.default_rng(r)
        cold: list[float] = []
        for _ in range(8):
            cold += _walk_times(WalkingMPC(from_dict({"walk": new_walk(rng)})), 1)[0]
        rates = []
        for _ in range(3):
            t0 = time.perf_counter()
            for _ in _random_steps(env, steps):
                pass
            rates.append(steps / (time.perf_counter() - t0))
        figures.append((warm, np.median(cold) * 1e6, np.median(rates)))
        print(
            f"{root}: default walk warm {warm:6.1f} us | walks never seen {figures[-1][1]:6.1f} us | "
            f"SafeWalk1 mpc, random actions {figures[-1][2]:5.0f} steps/s"
        )
    if rounds > 1:
        f = np.array(figures)
        med, best = np.median(f, axis=0), (f[:, 0].min(), f[:, 1].min(), f[:, 2].max())
        for name, v in (("median", med), ("best", best)):
            print(
                f"{name:>6} of {rounds}: default walk warm {v[0]:6.1f} us | walks never seen {v[1]:6.1f} us | "
                f"SafeWalk1 mpc, random actions {v[2]:5.0f} steps/s"
            )


def bench_policies(episodes: int) -> None:
    """Env steps per second under a baseline policy, seeded test layouts (20000 on): fallback-heavy runs.

    SafeWalk2 with ``goal`` (greedy: the filter falls back on about 14% of its steps) and SafeWalk1 with
    ``sidestep``; the step counts show whether two checkouts walked the same episodes.
    """
    import gymnasium as gym

    import wpg_gym

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # agents, from this checkout
    from agents.baselines import BASELINES

    root = Path(wpg_gym.__file__).resolve().parents[1]
    for env_id, name in (("wpg_gym/SafeWalk2-v0", "goal"), ("wpg_gym/SafeWalk1-v0", "sidestep")):
        env, act = gym.make(env_id), BASELINES[name]()
        for _ in _random_steps(env, 20):  # kernels loaded
            pass
        steps, t0 = 0, time.perf_counter()
        for ep in range(episodes):
            obs, _ = env.reset(seed=20000 + ep)
            while True:
                obs, _, term, trunc, _ = env.step(act(obs))
                steps += 1
                if term or trunc:
                    break
        rate = steps / (time.perf_counter() - t0)
        print(f"{root}: {env_id} {name}: {episodes} episodes, {steps} steps, {rate:.0f} steps/s")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "what", choices=["mpc", "obstacles", "env", "startup", "engines", "osqp", "soak", "quick", "policies", "all"]
    )
    ap.add_argument("--reps", type=int, default=100, help="walk repetitions (mpc, obstacles)")
    ap.add_argument(
        "--steps",
        type=int,
        default=None,
        help="env steps per id and filter (env, default 1000); steps per soak run (soak, default 100000)",
    )
    ap.add_argument("--rounds", type=int, default=1, help="quick: measure this many times, print median and best")
    ap.add_argument("--every", type=int, default=5000, help="soak: print the RSS every this many steps")
    ap.add_argument("--env", default="wpg_gym/SafeWalk2-v0", help="soak: the env id")
    ap.add_argument("--engine", default="auto", choices=["auto", "compiled", "numpy"], help="soak: the MPC engine")
    ap.add_argument(
        "--layout",
        default="drawn",
        choices=["drawn", "ring"],
        help="soak: the env's drawn layouts and random actions, or a ring of 8 circles around the start "
        "with hostile, random and stop-and-go proposals",
    )
    ap.add_argument(
        "--episodes",
        type=int,
        default=None,
        help="engines: seeded episodes per env (200); osqp: also this many seeded safety episodes (0); "
        "policies: episodes per env (40)",
    )
    a = ap.parse_args()
    if a.what in ("mpc", "all"):
        bench_mpc(a.reps)
    if a.what in ("obstacles", "all"):
        bench_obstacles(max(1, a.reps // 10))
    if a.what in ("env", "all"):
        bench_env(a.steps or 1000)
    if a.what in ("startup", "all"):
        bench_startup()
    if a.what == "engines":
        bench_engines(200 if a.episodes is None else a.episodes)
    if a.what == "osqp":
        bench_osqp(max(1, a.reps // 10), a.steps or 600, a.episodes or 0)
    if a.what == "soak":
        bench_soak(a.env, a.steps or 100_000, a.every, a.engine, a.layout)
    if a.what == "policies":
        bench_policies(a.episodes or 40)
    if a.what == "quick":
        bench_quick(min(a.reps, 30), a.steps or 300, a.rounds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
