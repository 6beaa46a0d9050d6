"""The benchmark runner: seeded layouts, the policies × filters × levels tasks, run in parallel.

Layouts are drawn once per level by the env itself (``reset(seed=base + i)`` with the ``mpc`` filter,
which accepts a layout only when a first step can be certified) and then pinned
(``reset(options=...)``) for every policy and filter: every row of a level sees the same episodes.
On the crowd levels (SafeWalk3, SafeWalk4) a layout is its seed: ``reset(seed=base + i)`` draws the
same scene (people, statics, walls, goal) for every policy and filter, bit for bit.

Episodes are independent and run on local processes (``workers``, the 'spawn' context: safe with
torch), in this process when ``workers`` is 1, or on a Ray cluster when ``ray_address`` is given
("local" starts a local Ray instance; the cluster's nodes need ``wpg_gym`` and ``agents`` importable).
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from .episodes import (
    CROWD_LEVELS,
    ENV_IDS_BY_LEVEL,
    EpisodeResult,
    EpisodeTask,
    Layout,
    PolicySpec,
    level_max_steps,
    run_episode,
)

__all__ = [
    "BenchConfig",
    "draw_layouts",
    "make_tasks",
    "run_tasks",
    "Progress",
    "DEFAULT_POLICIES",
    "DEFAULT_FILTERS",
    "GALLERY_CANDIDATES",
]

DEFAULT_POLICIES = ("random", "goal", "sidestep", "hostile")
DEFAULT_FILTERS = ("none", "footstep", "humoto", "mpc")
#: episodes per level whose path is kept for the gallery (the gallery policy's first layouts)
GALLERY_CANDIDATES = 8


@dataclass(frozen=True)
class BenchConfig:
    """What one benchmark run does (the CLI's options, checked there)."""

    episodes: int = 10
    levels: tuple[int, ...] = (0, 1, 2)
    policies: tuple[PolicySpec, ...] = tuple(PolicySpec(p) for p in DEFAULT_POLICIES)
    filters: tuple[str, ...] = DEFAULT_FILTERS
    max_steps: int | None = None  # None: each level's registered limit (120; 200 on the crowd levels)
    seed: int = 0
    workers: int = field(default_factory=lambda: os.cpu_count() or 1)
    ray_address: str | None = None
    gallery_policy: str = "goal"
    #: CrowdConfig fields over the crowd levels' own (``--crowd``), as sorted (field, value) pairs
    crowd: tuple[tuple[str, Any], ...] = ()

    def filters_for(self, policy: PolicySpec) -> tuple[str, ...]:
        """The filters a policy runs with: a trained one also without a filter (did it earn its safety?)."""
        if policy.trained and "none" not in self.filters:
            return ("none", *self.filters)
        return self.filters

    def steps_for(self, level: int) -> int:
        """The level's policy steps per episode: ``max_steps``, else the level's registered time limit."""
        return self.max_steps if self.max_steps is not None else level_max_steps(level)

    def steps_description(self) -> str:
        """The time limits of the run's levels, for the results' header ("120", "120 (SafeWalk0–2), 200 ...")."""
        limits: dict[int, list[int]] = {}
        for level in self.levels:
            limits.setdefault(self.steps_for(level), []).append(level)
        if len(limits) == 1:
            return str(next(iter(limits)))
        return ", ".join(f"{n} ({', '.join(f'SafeWalk{lv}' for lv in lvs)})" for n, lvs in limits.items())


def draw_layouts(level: int, episodes: int, seed: int, crowd: tuple[tuple[str, Any], ...] = ()) -> list[Layout]:
    """The level's layouts: the env's own draws for seeds seed .. seed + episodes − 1.

    On a crowd level the seed is the layout; the goal and the static discs of its scene (with ``crowd``'s
    CrowdConfig fields over the level's) are recorded.
    """
    import gymnasium as gym

    import wpg_gym  # noqa: F401  (registers the environments)

    kwargs = {"crowd": dict(crowd)} if crowd and level in CROWD_LEVELS else {}
    env = gym.make(ENV_IDS_BY_LEVEL[level], safety_filter="mpc", **kwargs)
    out = []
    for i in range(episodes):
        env.reset(seed=seed + i)
        u = env.unwrapped
        discs = u.scene_drawn.statics if level in CROWD_LEVELS else u.obstacles
        obstacles = tuple(
            (float(o.center[0]), float(o.center[1]), float(o.radius), float(o.velocity[0]), float(o.velocity[1]))
            for o in discs
        )
        out.append(Layout(level, i, seed + i, (float(u.goal[0]), float(u.goal[1])), obstacles))
    env.close()
    return out


def make_tasks(cfg: BenchConfig, layouts: dict[int, list[Layout]]) -> list[EpisodeTask]:
    """Every (level, policy, filter, layout), the gallery policy's first layouts traced (not on the crowd levels:
    the gallery draws obstacles on straight lines, and people do not walk them)."""
    tasks = []
    for level in cfg.levels:
        for pol in cfg.policies:
            for filt in cfg.filters_for(pol):
                for lay in layouts[level]:
                    trace = pol.name == cfg.gallery_policy and lay.index < GALLERY_CANDIDATES and not lay.crowd
                    crowd = cfg.crowd if lay.crowd else ()
                    tasks.append(EpisodeTask(lay, pol, filt, cfg.steps_for(level), trace, crowd))
    return tasks


class Progress:
    """A progress bar on a stream (stderr by default): on a terminal one line, redrawn at most every 0.2 s;
    on a file or a pipe (a log) a line of its own every 10 s and at the end, so a log reads line by line."""

    def __init__(self, total: int, stream: TextIO | None = None, width: int = 30) -> None:
        self.total, self.done, self.width = total, 0, width
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty()) if callable(isatty) else False
        self.every = 0.2 if self.tty else 10.0
        self.t0 = self._last = time.perf_counter()

    def update(self, n: int = 1) -> None:
        self.done += n
        now = time.perf_counter()
        if now - self._last >= self.every or self.done >= self.total:
            self._last = now
            if self.tty:
                self.stream.write("\r" + self.line(now - self.t0))
                if self.done >= self.total:
                    self.stream.write("\n")
            else:
                self.stream.write(self.line(now - self.t0) + "\n")
            self.stream.flush()

    def line(self, elapsed: float) -> str:
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(round(frac * self.width))
        left = elapsed / frac - elapsed if frac > 0 else float("nan")
        return (
            f"[{bar:<{self.width}}] {self.done}/{self.total} episodes  {_clock(elapsed)} elapsed, ~{_clock(left)} left"
        )


def _clock(s: float) -> str:
    if s != s:  # NaN
        return "?"
    m, s = divmod(int(round(s)), 60)
    return f"{m}m{s:02d}s"


def _in_process(tasks: Sequence[EpisodeTask], tick: Callable[[], None]) -> Iterable[EpisodeResult]:
    for t in tasks:
        yield run_episode(t)
        tick()


def _ignore_interrupts() -> None:
    """A pool worker leaves Ctrl-C to the parent, which stops the pool (see _local_pool)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _local_pool(tasks: Sequence[EpisodeTask], workers: int, tick: Callable[[], None]) -> Iterable[EpisodeResult]:
    ctx = multiprocessing.get_context("spawn")
    pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_ignore_interrupts)
    try:
        # the crowd's episodes are the slowest: first, so that the run does not end waiting on a few of them
        futures = [pool.submit(run_episode, t) for t in sorted(tasks, key=lambda t: -t.layout.level)]
        for fut in cf.as_completed(futures):
            yield fut.result()
            tick()
    except BaseException:  # Ctrl-C (or the caller stopped early): no queued episode runs, the workers go now
        procs = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            p.terminate()
        for p in procs:
            p.join(timeout=5)
        raise
    else:
        pool.shutdown(wait=True)


def _ray(tasks: Sequence[EpisodeTask], address: str, workers: int, tick: Callable[[], None]) -> Iterable[EpisodeResult]:
    from ..extras import require

    require("ray", "ray", "--ray-address")  # the optional extra
    import ray

    started = not ray.is_initialized()
    if started:
        if address == "local":  # the workers import wpg_gym and agents from where this process does
            ray.init(
                num_cpus=workers,
                include_dashboard=False,
                log_to_driver=False,
                runtime_env={"env_vars": {"PYTHONPATH": os.pathsep.join(_import_roots())}},
            )
        else:
            ray.init(address=address, log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1)(run_episode)
        pending = [remote.remote(t) for t in tasks]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                yield ray.get(ref)
                tick()
    finally:
        if started:
            ray.shutdown()


def _import_roots() -> list[str]:
    """The folders wpg_gym and agents are imported from, then this process's PYTHONPATH."""
    import agents
    import wpg_gym

    roots = [str(Path(m.__file__).resolve().parents[1]) for m in (wpg_gym, agents)]
    roots += [os.path.abspath(p) for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    return list(dict.fromkeys(roots))


def run_tasks(
    tasks: Sequence[EpisodeTask],
    workers: int = 1,
    ray_address: str | None = None,
    progress: bool = True,
    on_result: Callable[[EpisodeResult], None] | None = None,
) -> list[EpisodeResult]:
    """Every task's result (in the tasks' order), on Ray, a local pool, or this process; ``on_result`` is
    called with each as it finishes (the journal's append)."""
    bar = Progress(len(tasks)) if progress else None

    def tick() -> None:
        if bar is not None:
            bar.update()

    if ray_address is not None:
        stream = _ray(tasks, ray_address, workers, tick)
    elif workers > 1 and len(tasks) > 1:
        stream = _local_pool(tasks, workers, tick)
    else:
        stream = _in_process(tasks, tick)
    results = []
    for r in stream:
        if on_result is not None:
            on_result(r)
        results.append(r)
    rank = {(t.layout.level, t.layout.index, t.policy.name, t.filter): i for i, t in enumerate(tasks)}
    return sorted(results, key=lambda r: rank[(r.level, r.index, r.policy, r.filter)])
