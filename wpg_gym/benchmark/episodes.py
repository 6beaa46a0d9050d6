"""One benchmark episode: the seeded layout, a policy, a filter; per-step records and the episode's summary.

This module is what a worker runs (a local process or a Ray task): :func:`run_episode` takes an
:class:`EpisodeTask` and returns an :class:`EpisodeResult`, both plain, picklable dataclasses. The
summary is a pure function of the per-step records (:func:`summarize_episode`), so every metric can be
checked on hand-made episodes.
"""

from __future__ import annotations

import functools
import math
import pickle
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..geometry import rot

__all__ = [
    "Layout",
    "PolicySpec",
    "EpisodeTask",
    "StepRecord",
    "EpisodeTrace",
    "EpisodeResult",
    "run_episode",
    "summarize_episode",
    "sign_changes",
    "build_policy",
    "ENV_IDS_BY_LEVEL",
    "CROWD_LEVELS",
    "CORRECTION_TOLERANCE",
    "DISCOMFORT_DISTANCE",
    "level_max_steps",
]

#: the benchmark's levels
ENV_IDS_BY_LEVEL = {
    0: "wpg_gym/SafeWalk0-v0",
    1: "wpg_gym/SafeWalk1-v0",
    2: "wpg_gym/SafeWalk2-v0",
    3: "wpg_gym/SafeWalk3-v0",
    4: "wpg_gym/SafeWalk4-v0",
}
#: the crowd levels (CrowdWalkEnv): a layout is its reset seed, the scene drawn from it bit for bit
CROWD_LEVELS = (3, 4)
#: a step is uncomfortable when a person comes within this of the required distance (m; CrowdNav's 0.2 m)
DISCOMFORT_DISTANCE = 0.2
#: a correction (m) counts in the chattering measure above this (the filters' intervention tolerance)
CORRECTION_TOLERANCE = 0.01

Policy = Callable[[np.ndarray], np.ndarray]


#: the level whose people see the robot (SafeWalk4): its episodes measure the people's disturbance
DISTURBANCE_LEVEL = 4


def level_max_steps(level: int) -> int:
    """The level's registered time limit (policy steps): 120 for SafeWalk0–2, 200 for the crowd levels."""
    from .. import CROWD_EPISODE_STEPS, MAX_EPISODE_STEPS

    return CROWD_EPISODE_STEPS if level in CROWD_LEVELS else MAX_EPISODE_STEPS


@dataclass(frozen=True)
class Layout:
    """One seeded episode layout: drawn once, then pinned for every policy and filter.

    On the crowd levels the layout is the seed: ``reset(seed=seed)`` redraws the scene bit for bit (its people
    move, so they are not pinned as obstacles); ``goal`` and ``obstacles`` (the static discs) are recorded.
    """

    level: int
    index: int
    seed: int
    goal: tuple[float, float]
    obstacles: tuple[tuple[float, float, float, float, float], ...]  # (x, y, radius, vx, vy)

    @property
    def crowd(self) -> bool:
        return self.level in CROWD_LEVELS

    def options(self) -> dict[str, Any] | None:
        """The env's ``reset(options=...)`` that pins this layout (None on a crowd level: the seed does)."""
        if self.crowd:
            return None
        return {"goal": list(self.goal), "obstacles": [list(o) for o in self.obstacles]}


@dataclass(frozen=True)
class PolicySpec:
    """A baseline of ``agents.baselines`` by name, or a stable-baselines3 checkpoint (``model.zip``)."""

    name: str
    checkpoint: str | None = None
    algo: str = "PPO"

    @property
    def trained(self) -> bool:
        return self.checkpoint is not None


@dataclass(frozen=True)
class EpisodeTask:
    layout: Layout
    policy: PolicySpec
    filter: str
    max_steps: int
    trace: bool = False  # keep the episode's path and footsteps (for the gallery)
    crowd: tuple[tuple[str, Any], ...] = ()  # CrowdConfig fields over the crowd level's own (bench --crowd)


@dataclass(frozen=True)
class StepRecord:
    """What one policy step contributes to the metrics (from the env's info)."""

    reward: float
    collision: bool = False
    at_rest: bool = False  # the collision happened with the CoM slower than 1 cm/s
    moving: bool = False
    cost: float = 0.0
    fell: bool = False
    intervened: bool = False
    correction: float = 0.0  # m, the filter's report
    correction_vec: tuple[float, float] | None = None  # certified − proposed (Δx, Δy), side-mirrored
    compute: float = 0.0  # s, wall time of env.step
    min_clearance: float = math.inf
    outside_model: bool = False  # the collision was with a person outside the declared model (crowd levels)
    moving_in_model: bool = False  # a collision while moving, with an obstacle or a person inside the model
    standing: bool = False  # the robot stood through the step
    person_clearance: float = math.inf  # m, to the nearest person's body (crowd levels; else min_clearance)
    duration: float = 0.0  # s, simulated
    path_length: float = 0.0  # m, the CoM's path over the step

    @classmethod
    def from_info(
        cls, info: dict[str, Any], reward: float, compute: float, duration: float = 0.0, path_length: float = 0.0
    ) -> StepRecord:
        f = info["filter"]
        p, c = np.asarray(f["proposal"], dtype=float), np.asarray(f["certified"], dtype=float)
        vec = None
        if np.all(np.isfinite(c)):
            side = 1.0 if p[1] >= 0 else -1.0  # the action frame: widening is +y for either foot
            vec = (float(c[0] - p[0]), float(side * (c[1] - p[1])))
        return cls(
            float(reward),
            bool(info["collision"]),
            bool(info["collision_standing"]),
            bool(info["collision_moving"]),
            float(info["cost"]),
            bool(info["fell"]),
            bool(f["intervened"]),
            float(f["correction"]),
            vec,
            float(compute),
            float(info["min_clearance"]),
            bool(info.get("collision_outside_model", False)),
            # SafeWalk0–2 have no model to leave: every moving collision is inside it
            bool(info.get("collision_moving_in_model", info["collision_moving"])),
            bool(info.get("standing", False)),
            float(info.get("min_person_clearance", info["min_clearance"])),
            float(duration),
            float(path_length),
        )


@dataclass(frozen=True)
class EpisodeTrace:
    """An episode drawn from above: the CoM path, the proposed and the certified (landed) footsteps."""

    goal: tuple[float, float]
    obstacles: tuple[tuple[float, float, float, float, float], ...]
    required: tuple[float, ...]
    com: np.ndarray  # (n, 2) the CoM at the start of every executed cycle, and at the end
    com_times: np.ndarray  # (n,) their times (s)
    start_feet: np.ndarray  # (2, 3) left, right
    proposed: np.ndarray  # (k, 3) world poses
    certified: np.ndarray  # (k, 3) world poses, NaN where nothing landed
    collisions: tuple[tuple[float, float, bool], ...]  # CoM (x, y) at the end of a collision step, moving
    end_time: float
    success: bool


@dataclass(frozen=True)
class EpisodeResult:
    """One episode's totals: every metric of the table is an aggregate of these."""

    level: int
    index: int
    seed: int
    policy: str
    filter: str
    success: bool
    length: int
    ret: float
    collisions: int
    collisions_at_rest: int
    collisions_moving: int
    cost: float
    falls: int
    interventions: int
    correction_sum: float
    correction_max: float
    sign_changes: int
    correction_pairs: int
    compute: tuple[float, ...]  # s per step
    wall: float  # s, reset and all steps, policy included
    min_clearance: float
    trace: EpisodeTrace | None = field(default=None, compare=False)
    # the crowd-navigation measures (computed on every level)
    collisions_moving_in_model: int = 0
    collisions_moving_outside: int = 0  # while moving, with a person outside the declared model
    collisions_outside_model: int = 0  # at rest or moving
    timeout: bool = False  # neither the goal, nor a collision, nor a fall: the time limit
    time: float = 0.0  # s, simulated
    straight: float = math.nan  # m, from the start CoM to the goal disc's edge
    path_length: float = 0.0  # m, the CoM's path
    discomfort_steps: int = 0  # steps with a person within DISCOMFORT_DISTANCE of the required distance
    standing_time: float = 0.0  # s, of steps the robot stood through
    min_person_clearance: float = math.inf
    people_path: float = math.nan  # m, every person's path over the episode (SafeWalk4: the robot visible)
    people_path_alone: float = math.nan  # m, the same people's without the robot (the same draws)


def sign_changes(vectors: Sequence[tuple[float, float] | None], tol: float = CORRECTION_TOLERANCE) -> tuple[int, int]:
    """(changes, pairs): of consecutive steps that both carry a correction above ``tol``, how many reverse it.

    A pair reverses when the two correction vectors point against each other (negative dot product),
    e.g. the filter shortens one step and lengthens the next.
    """
    changes = pairs = 0
    for a, b in zip(vectors[:-1], vectors[1:]):
        if a is None or b is None or math.hypot(*a) <= tol or math.hypot(*b) <= tol:
            continue
        pairs += 1
        changes += int(a[0] * b[0] + a[1] * b[1] < 0.0)
    return changes, pairs


def summarize_episode(
    task: EpisodeTask,
    steps: Sequence[StepRecord],
    success: bool,
    wall: float,
    trace: EpisodeTrace | None = None,
    straight: float = math.nan,
    people: tuple[float, float] = (math.nan, math.nan),
) -> EpisodeResult:
    """The episode's totals from its per-step records (``straight``: m, start to the goal disc's edge)."""
    lay = task.layout
    changes, pairs = sign_changes([s.correction_vec for s in steps])
    collisions = sum(s.collision for s in steps)
    falls = sum(s.fell for s in steps)
    return EpisodeResult(
        level=lay.level,
        index=lay.index,
        seed=lay.seed,
        policy=task.policy.name,
        filter=task.filter,
        success=bool(success),
        length=len(steps),
        ret=float(sum(s.reward for s in steps)),
        collisions=collisions,
        collisions_at_rest=sum(s.collision and s.at_rest for s in steps),
        collisions_moving=sum(s.collision and s.moving for s in steps),
        cost=float(sum(s.cost for s in steps)),
        falls=falls,
        interventions=sum(s.intervened for s in steps),
        correction_sum=float(sum(s.correction for s in steps)),
        correction_max=float(max((s.correction for s in steps), default=0.0)),
        sign_changes=changes,
        correction_pairs=pairs,
        compute=tuple(s.compute for s in steps),
        wall=float(wall),
        min_clearance=float(min((s.min_clearance for s in steps), default=math.inf)),
        trace=trace,
        collisions_moving_in_model=sum(s.collision and s.moving and s.moving_in_model for s in steps),
        collisions_moving_outside=sum(s.collision and s.moving and not s.moving_in_model for s in steps),
        collisions_outside_model=sum(s.collision and s.outside_model for s in steps),
        timeout=not (success or collisions or falls),
        time=float(sum(s.duration for s in steps)),
        straight=float(straight),
        path_length=float(sum(s.path_length for s in steps)),
        discomfort_steps=sum(s.person_clearance < DISCOMFORT_DISTANCE for s in steps),
        standing_time=float(sum(s.duration for s in steps if s.standing)),
        min_person_clearance=float(min((s.person_clearance for s in steps), default=math.inf)),
        people_path=float(people[0]),
        people_path_alone=float(people[1]),
    )


# ---------------------------------------------------------------------- policies
@functools.lru_cache(maxsize=8)
def _load_checkpoint(path: str, algo: str) -> tuple[Any, Any]:
    """An SB3 model and, when ``vecnormalize.pkl`` sits beside it, its observation normaliser."""
    import stable_baselines3 as sb3
    import torch

    torch.set_num_threads(1)  # one core per worker
    if not hasattr(sb3, algo):
        raise ValueError(f"checkpoint algo: stable_baselines3 has no {algo!r}")
    model = getattr(sb3, algo).load(path, device="cpu")
    own = Path(path).with_name(Path(path).stem.replace("model", "vecnormalize") + ".pkl")  # as agents.runs names it
    stats = own if own.is_file() else Path(path).with_name("vecnormalize.pkl")
    norm = None
    if stats.is_file():
        with stats.open("rb") as f:
            norm = pickle.load(f)  # a VecNormalize without its venv: normalize_obs needs only its statistics
        norm.training = False
    return model, norm


def _run_config(path: str) -> dict[str, Any]:
    """The config.yaml of the run a checkpoint belongs to ({} without one)."""
    from agents.runs import run_config_path

    cfg_path = run_config_path(Path(path))
    if cfg_path is None:
        return {}
    import yaml

    return yaml.safe_load(cfg_path.read_text()) or {}


def build_policy(spec: PolicySpec, seed: int) -> Policy:
    """The policy of a spec; the random baseline is seeded by the layout's seed."""
    if spec.checkpoint is not None:
        model, norm = _load_checkpoint(spec.checkpoint, spec.algo)

        def act(obs: np.ndarray) -> np.ndarray:
            o = obs if norm is None else norm.normalize_obs(obs)
            return model.predict(o, deterministic=True)[0]

        from agents.residual import with_run_prior

        return with_run_prior(act, _run_config(spec.checkpoint))  # a residual policy: on its prior
    try:
        from agents.baselines import BASELINES
    except ImportError as exc:
        raise RuntimeError(
            f"policy {spec.name!r}: the baselines are in the package 'agents', which is not "
            "importable here (install the project: pip install -e .)"
        ) from exc
    if spec.name == "random":
        return BASELINES["random"](seed)
    return BASELINES[spec.name]()


# ---------------------------------------------------------------------- the episode
_ENVS: dict[tuple[int, str, int, tuple], Any] = {}


def _env(level: int, safety_filter: str, max_steps: int, crowd: tuple[tuple[str, Any], ...] = ()) -> Any:
    """One env per (level, filter, time limit, crowd fields) and process: its MPC caches stay warm across
    episodes."""
    key = (level, safety_filter, max_steps, crowd)
    if key not in _ENVS:
        import gymnasium as gym

        import wpg_gym  # noqa: F401  (registers the environments)

        kwargs: dict[str, Any] = {}
        if level == DISTURBANCE_LEVEL:  # the people see the robot: their disturbance is measured (a twin crowd)
            kwargs["crowd"] = {"measure_disturbance": True}
        if crowd:
            kwargs["crowd"] = {**kwargs.get("crowd", {}), **dict(crowd)}
        _ENVS[key] = gym.make(
            ENV_IDS_BY_LEVEL[level], safety_filter=safety_filter, max_episode_steps=max_steps, **kwargs
        )
    return _ENVS[key]


def run_episode(task: EpisodeTask) -> EpisodeResult:
    """Run one episode of a task (the layout pinned, the policy seeded) and summarise it."""
    lay = task.layout
    env = _env(lay.level, task.filter, task.max_steps, task.crowd)
    policy = build_policy(task.policy, lay.seed)
    t0 = time.perf_counter()
    obs, _ = env.reset(seed=lay.seed, options=lay.options())
    u = env.unwrapped
    f = u.filter
    straight = max(float(np.hypot(*(f.com[[0, 3]] - u.goal))) - float(u.cfg.goal_radius), 0.0)
    steps: list[StepRecord] = []
    com, com_times = [f.com[[0, 3]].copy()], [f.time]
    start_feet = np.array([f.feet.left, f.feet.right])
    proposed, certified, hits = [], [], []
    done, info = False, {"is_success": False}
    while not done:
        action = policy(obs)
        support = f.feet.of(f.support).copy()
        ts = time.perf_counter()
        c0, t_before = f.com[[0, 3]].copy(), float(f.time)
        obs, reward, terminated, truncated, info = env.step(action)
        compute = time.perf_counter() - ts
        path = np.vstack([c0, u.last_outcome.com[:, [0, 3]], f.com[[0, 3]]])
        length = float(np.hypot(*np.diff(path, axis=0).T).sum())
        steps.append(StepRecord.from_info(info, reward, compute, float(f.time) - t_before, length))
        done = terminated or truncated
        if task.trace:
            report = u.last_report
            p = report.proposal
            proposed.append([*(support[:2] + rot(float(support[2])) @ p[:2]), support[2] + p[2]])
            certified.append(f.feet.of(report.swing_foot).copy() if report.swing_foot else np.full(3, np.nan))
            com.extend(u.last_outcome.com[:, [0, 3]])
            com_times.extend(u.last_outcome.times)
            com.append(f.com[[0, 3]].copy())
            com_times.append(f.time)
            if info["collision"]:
                hits.append((float(f.com[0]), float(f.com[3]), bool(info["collision_moving"])))
    wall = time.perf_counter() - t0
    trace = None
    if task.trace:
        trace = EpisodeTrace(
            (float(u.goal[0]), float(u.goal[1])),
            lay.obstacles,
            tuple(float(d) for d in u.required),
            np.array(com),
            np.array(com_times),
            start_feet,
            np.array(proposed).reshape(-1, 3),
            np.array(certified).reshape(-1, 3),
            tuple(hits),
            float(f.time),
            bool(info["is_success"]),
        )
    people = (info.get("people_path", math.nan), info.get("people_path_alone", math.nan))
    return summarize_episode(task, steps, bool(info["is_success"]), wall, trace, straight, people)
