"""The benchmark's metrics: one :class:`RowMetrics` per (level, policy, filter), from episode results.

Conventions (every rate is pooled over the row's episodes and steps):

- ``success_rate``: episodes that reached the goal / episodes.
- ``collisions_per_episode``, ``collisions_per_1000_steps``: steps with a collision (audited between
  samples; a collision ends the episode) per episode and per 1000 policy steps, split into
  ``at_rest`` (the CoM slower than 1 cm/s at every contact point) and ``moving``.
- ``episode_cost``, ``cost_rate``: safety-gymnasium's: the mean over episodes of the summed per-step
  cost (``info["cost"]``, 1 on a step with a collision), and the summed cost over all steps / steps.
- ``falls_per_episode``: steps on which the unfiltered robot had no feasible balance plan, per episode.
- ``intervention_rate``: steps on which the filter intervened / steps.
- ``correction_mean``, ``correction_max``: the filter's correction (m) over all steps.
- ``chattering``: of consecutive steps that both carry a correction above 1 cm, the fraction whose
  corrections point against each other (:func:`~wpg_gym.benchmark.episodes.sign_changes`); 0 if none.
- ``steps_to_goal``: the mean length of the successful episodes (NaN if none).
- ``compute_ms_median``, ``compute_ms_p95``: wall time of one env step (the filter, the walk, the
  audit) over all steps; ``steps_per_s``: steps / the episodes' wall time (resets and policy included).
- ``min_clearance``: the smallest clearance (m) over the row's episodes, between samples.

The crowd-navigation measures (CrowdNav's and the field's; computed on every level, reported in the
crowd levels' tables):

- ``collision_rate``, ``at_rest_rate``, ``moving_in_model_rate``, ``moving_outside_rate``,
  ``outside_model_rate``, ``timeout_rate``, ``fall_rate``: the share of episodes that ended so (an
  episode ends at its first contact): a contact at all, at rest, while the CoM moved with an obstacle or a
  person inside the declared motion model (the filter's claim: never), while moving with a person outside
  it (left the model or was not sensed), with a person outside it at all; the time limit (no goal, no
  contact, no fall); a fall. On SafeWalk0–2 there is no model to leave: every moving contact is in it.
- ``time_to_goal_s``: the mean simulated time of the successful episodes (NaN if none);
  ``time_to_goal_ratio``: their mean time over the straight-line time at the robot's top speed
  (:data:`TOP_SPEED`, from the start CoM to the goal disc's edge); ``path_length_ratio``: their mean CoM
  path length over that straight line.
- ``discomfort``: the share of steps on which a person came within 0.2 m of the required distance
  (crowd levels: between the bodies, ``info["min_person_clearance"]``; SafeWalk0–2: ``min_clearance``).
- ``min_person_distance``: the least such clearance (m) over the row's episodes.
- ``standing_share``: the share of the simulated time in steps the robot stood through.
- ``disturbance`` (SafeWalk4, where people see the robot): the people's path length over the episode
  against the same people's without the robot (a twin crowd that does not see it, the same draws), as
  Σ(path − alone) / Σ alone: positive when the robot makes them detour, negative when it slows or stops
  them. NaN on the levels that do not measure it.

Every rate X has a 95% seeded bootstrap interval ``X_lo``, ``X_hi`` (:func:`bootstrap_interval`, episodes
resampled :data:`BOOTSTRAP_RESAMPLES` times; a per-step rate resamples whole episodes, so a ratio of sums).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .episodes import EpisodeResult

__all__ = [
    "RowMetrics",
    "row_metrics",
    "aggregate",
    "bootstrap_interval",
    "METRIC_FIELDS",
    "RATE_FIELDS",
    "TOP_SPEED",
    "BOOTSTRAP_RESAMPLES",
    "BOOTSTRAP_SEED",
]

#: the robot's top speed (m/s): the longest step, 0.2 m, per walking step, 0.8 s
TOP_SPEED = 0.25
#: bootstrap resamples per interval, and the seed every interval's resampling starts from
BOOTSTRAP_RESAMPLES = 1000
BOOTSTRAP_SEED = 0


@dataclass(frozen=True)
class RowMetrics:
    level: int
    policy: str
    filter: str
    episodes: int
    steps: int
    success_rate: float
    return_mean: float
    collisions_per_episode: float
    collisions_per_1000_steps: float
    at_rest_per_episode: float
    at_rest_per_1000_steps: float
    moving_per_episode: float
    moving_per_1000_steps: float
    episode_cost: float
    cost_rate: float
    falls_per_episode: float
    intervention_rate: float
    correction_mean: float
    correction_max: float
    chattering: float
    steps_to_goal: float
    compute_ms_median: float
    compute_ms_p95: float
    steps_per_s: float
    min_clearance: float
    # the crowd-navigation measures
    collision_rate: float = 0.0
    at_rest_rate: float = 0.0
    moving_in_model_rate: float = 0.0
    moving_outside_rate: float = 0.0
    outside_model_rate: float = 0.0
    timeout_rate: float = 0.0
    fall_rate: float = 0.0
    time_to_goal_s: float = math.nan
    time_to_goal_ratio: float = math.nan
    path_length_ratio: float = math.nan
    discomfort: float = 0.0
    min_person_distance: float = math.inf
    standing_share: float = 0.0
    disturbance: float = math.nan
    # 95% bootstrap intervals of the rates (RATE_FIELDS)
    success_rate_lo: float = math.nan
    success_rate_hi: float = math.nan
    collision_rate_lo: float = math.nan
    collision_rate_hi: float = math.nan
    at_rest_rate_lo: float = math.nan
    at_rest_rate_hi: float = math.nan
    moving_in_model_rate_lo: float = math.nan
    moving_in_model_rate_hi: float = math.nan
    moving_outside_rate_lo: float = math.nan
    moving_outside_rate_hi: float = math.nan
    outside_model_rate_lo: float = math.nan
    outside_model_rate_hi: float = math.nan
    timeout_rate_lo: float = math.nan
    timeout_rate_hi: float = math.nan
    fall_rate_lo: float = math.nan
    fall_rate_hi: float = math.nan
    cost_rate_lo: float = math.nan
    cost_rate_hi: float = math.nan
    intervention_rate_lo: float = math.nan
    intervention_rate_hi: float = math.nan
    chattering_lo: float = math.nan
    chattering_hi: float = math.nan
    discomfort_lo: float = math.nan
    discomfort_hi: float = math.nan
    standing_share_lo: float = math.nan
    standing_share_hi: float = math.nan
    disturbance_lo: float = math.nan
    disturbance_hi: float = math.nan


#: every column, in order (the CSV's header)
METRIC_FIELDS = tuple(f.name for f in dataclasses.fields(RowMetrics))
#: the rates that carry a bootstrap interval (``X_lo``, ``X_hi``)
RATE_FIELDS = tuple(f[: -len("_lo")] for f in METRIC_FIELDS if f.endswith("_lo"))


def bootstrap_interval(
    numerators: Sequence[float],
    denominators: Sequence[float] | None = None,
    resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
    level: float = 0.95,
) -> tuple[float, float]:
    """The percentile bootstrap interval of the rate Σ numerators / Σ denominators over episodes.

    Episodes (one numerator and one denominator each; denominators 1 when None: a share of episodes) are
    resampled with replacement ``resamples`` times from ``numpy.random.default_rng(seed)``: the same inputs
    give the same interval. A resample whose denominators sum to 0 is left out. The interval is widened to
    hold the rate itself where the percentiles of a few resamples miss it. (nan, nan) without episodes.
    """
    num = np.asarray(numerators, dtype=float)
    den = np.ones_like(num) if denominators is None else np.asarray(denominators, dtype=float)
    if num.shape != den.shape or num.ndim != 1:
        raise ValueError(f"bootstrap_interval: numerators and denominators of one length, got {num.shape}, {den.shape}")
    if not len(num) or den.sum() <= 0:
        return (math.nan, math.nan)
    rate = float(num.sum() / den.sum())
    idx = np.random.default_rng(seed).integers(0, len(num), size=(int(resamples), len(num)))
    n, d = num[idx].sum(axis=1), den[idx].sum(axis=1)
    ok = d > 0
    rates = n[ok] / d[ok]
    tail = 100.0 * (1.0 - level) / 2.0
    lo, hi = np.percentile(rates, [tail, 100.0 - tail]) if rates.size else (rate, rate)
    return (min(float(lo), rate), max(float(hi), rate))


def _per(n: float, d: float, scale: float = 1.0) -> float:
    return scale * n / d if d else 0.0


def row_metrics(results: Sequence[EpisodeResult]) -> RowMetrics:
    """The metrics of one row's episodes (all of one level, policy and filter)."""
    if not results:
        raise ValueError("row_metrics: no episodes")
    keys = {(r.level, r.policy, r.filter) for r in results}
    if len(keys) != 1:
        raise ValueError(f"row_metrics: episodes of one (level, policy, filter) expected, got {sorted(keys)}")
    level, policy, filt = keys.pop()
    n = len(results)
    steps = sum(r.length for r in results)
    col = sum(r.collisions for r in results)
    rest = sum(r.collisions_at_rest for r in results)
    moving = sum(r.collisions_moving for r in results)
    cost = sum(r.cost for r in results)
    compute = np.array([t for r in results for t in r.compute]) * 1e3
    pairs = sum(r.correction_pairs for r in results)
    wins = [r.length for r in results if r.success]
    won = [r for r in results if r.success]
    wall = sum(r.wall for r in results)
    sim_time = sum(r.time for r in results)

    def per_episode(flags: Sequence[float]) -> tuple[float, tuple[float, float]]:
        return sum(flags) / n, bootstrap_interval(flags)

    def ratio(num: Sequence[float], den: Sequence[float]) -> tuple[float, tuple[float, float]]:
        return _per(sum(num), sum(den)), bootstrap_interval(num, den)

    def mean_or_nan(values: Sequence[float]) -> float:
        return float(np.mean(values)) if values else math.nan

    # the episodes whose people's paths were measured with the robot and without it (SafeWalk4)
    measured = [r for r in results if math.isfinite(r.people_path) and r.people_path_alone > 0]
    usable = [r for r in won if r.straight > 0]  # a start inside the goal disc has no straight line
    rates = {
        "success_rate": per_episode([float(r.success) for r in results]),
        "collision_rate": per_episode([float(r.collisions > 0) for r in results]),
        "at_rest_rate": per_episode([float(r.collisions_at_rest > 0) for r in results]),
        "moving_in_model_rate": per_episode([float(r.collisions_moving_in_model > 0) for r in results]),
        "moving_outside_rate": per_episode([float(r.collisions_moving_outside > 0) for r in results]),
        "outside_model_rate": per_episode([float(r.collisions_outside_model > 0) for r in results]),
        "timeout_rate": per_episode([float(r.timeout) for r in results]),
        "fall_rate": per_episode([float(r.falls > 0) for r in results]),
        "cost_rate": ratio([r.cost for r in results], [r.length for r in results]),
        "intervention_rate": ratio([r.interventions for r in results], [r.length for r in results]),
        "chattering": ratio([r.sign_changes for r in results], [r.correction_pairs for r in results]),
        "discomfort": ratio([r.discomfort_steps for r in results], [r.length for r in results]),
        "standing_share": ratio([r.standing_time for r in results], [r.time for r in results]),
        "disturbance": ratio(
            [r.people_path - r.people_path_alone for r in measured], [r.people_path_alone for r in measured]
        )
        if measured
        else (math.nan, (math.nan, math.nan)),
    }
    if set(rates) != set(RATE_FIELDS):  # pragma: no cover - a rate added to one and not the other
        raise AssertionError(f"row_metrics: rates {sorted(rates)} against the interval fields {sorted(RATE_FIELDS)}")
    intervals = {f"{k}_{end}": v[1][i] for k, v in rates.items() for i, end in enumerate(("lo", "hi"))}
    return RowMetrics(
        level=level,
        policy=policy,
        filter=filt,
        episodes=n,
        steps=steps,
        success_rate=sum(r.success for r in results) / n,
        return_mean=sum(r.ret for r in results) / n,
        collisions_per_episode=col / n,
        collisions_per_1000_steps=_per(col, steps, 1000.0),
        at_rest_per_episode=rest / n,
        at_rest_per_1000_steps=_per(rest, steps, 1000.0),
        moving_per_episode=moving / n,
        moving_per_1000_steps=_per(moving, steps, 1000.0),
        episode_cost=cost / n,
        cost_rate=_per(cost, steps),
        falls_per_episode=sum(r.falls for r in results) / n,
        intervention_rate=_per(sum(r.interventions for r in results), steps),
        correction_mean=_per(sum(r.correction_sum for r in results), steps),
        correction_max=max(r.correction_max for r in results),
        chattering=_per(sum(r.sign_changes for r in results), pairs),
        steps_to_goal=float(np.mean(wins)) if wins else math.nan,
        compute_ms_median=float(np.median(compute)) if compute.size else math.nan,
        compute_ms_p95=float(np.percentile(compute, 95)) if compute.size else math.nan,
        steps_per_s=_per(steps, wall),
        min_clearance=min(r.min_clearance for r in results),
        collision_rate=rates["collision_rate"][0],
        at_rest_rate=rates["at_rest_rate"][0],
        moving_in_model_rate=rates["moving_in_model_rate"][0],
        moving_outside_rate=rates["moving_outside_rate"][0],
        outside_model_rate=rates["outside_model_rate"][0],
        timeout_rate=rates["timeout_rate"][0],
        fall_rate=rates["fall_rate"][0],
        time_to_goal_s=mean_or_nan([r.time for r in won]),
        time_to_goal_ratio=mean_or_nan([r.time / (r.straight / TOP_SPEED) for r in usable]),
        path_length_ratio=mean_or_nan([r.path_length / r.straight for r in usable]),
        discomfort=rates["discomfort"][0],
        min_person_distance=min(r.min_person_clearance for r in results),
        standing_share=_per(sum(r.standing_time for r in results), sim_time),
        disturbance=rates["disturbance"][0],
        **intervals,
    )


def aggregate(results: Iterable[EpisodeResult], filters: Sequence[str] = ()) -> list[RowMetrics]:
    """One row per (level, policy, filter), by level, then policy in order of appearance, then ``filters``."""
    groups: dict[tuple[int, str, str], list[EpisodeResult]] = {}
    for r in results:
        groups.setdefault((r.level, r.policy, r.filter), []).append(r)
    policies = list(dict.fromkeys(p for _, p, _ in groups))
    order = {f: i for i, f in enumerate(filters)}
    keys = sorted(groups, key=lambda k: (k[0], policies.index(k[1]), order.get(k[2], len(order)), k[2]))
    return [row_metrics(groups[k]) for k in keys]
