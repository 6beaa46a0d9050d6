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
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .episodes import EpisodeResult

__all__ = ["RowMetrics", "row_metrics", "aggregate", "METRIC_FIELDS"]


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


#: every column, in order (the CSV's header)
METRIC_FIELDS = tuple(f.name for f in dataclasses.fields(RowMetrics))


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
    wall = sum(r.wall for r in results)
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
