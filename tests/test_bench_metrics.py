"""The benchmark's metrics on hand-made episodes: collisions at rest and moving, chattering, every rate."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wpg_gym.benchmark.episodes import EpisodeTask, Layout, PolicySpec, StepRecord, sign_changes, summarize_episode
from wpg_gym.benchmark.metrics import METRIC_FIELDS, aggregate, row_metrics

LAYOUT = Layout(level=2, index=0, seed=7, goal=(3.0, 0.0), obstacles=((1.0, 0.5, 0.2, 0.0, 0.0),))
TASK = EpisodeTask(LAYOUT, PolicySpec("goal"), "footstep", max_steps=120)


def step(reward: float = 0.0, **kw) -> StepRecord:
    return StepRecord(reward, **kw)


def episode(steps, success=False, wall=1.0, index=0):
    task = EpisodeTask(Layout(2, index, 7 + index, (3.0, 0.0), ()), PolicySpec("goal"), "footstep", 120)
    return summarize_episode(task, steps, success, wall)


def test_a_collision_at_rest_is_counted_at_rest():
    steps = [
        step(0.1, compute=0.002, min_clearance=0.4),
        step(-10.0, collision=True, at_rest=True, cost=1.0, compute=0.004, min_clearance=-0.01),
    ]
    ep = summarize_episode(TASK, steps, success=False, wall=0.5)
    assert (ep.collisions, ep.collisions_at_rest, ep.collisions_moving) == (1, 1, 0)
    assert ep.cost == 1.0 and ep.length == 2 and ep.ret == pytest.approx(-9.9)
    assert ep.min_clearance == -0.01 and ep.compute == (0.002, 0.004)
    assert (ep.level, ep.index, ep.seed, ep.policy, ep.filter) == (2, 0, 7, "goal", "footstep")


def test_a_collision_while_moving_is_counted_moving():
    steps = [step(0.1), step(0.1), step(-10.0, collision=True, moving=True, cost=1.0)]
    ep = summarize_episode(TASK, steps, success=False, wall=0.5)
    assert (ep.collisions, ep.collisions_at_rest, ep.collisions_moving) == (1, 0, 1)


def test_sign_changes_count_reversing_consecutive_corrections():
    vecs = [
        (0.05, 0.0),
        (-0.05, 0.0),  # reversed: a change
        (0.04, 0.02),  # reversed again
        None,  # nothing landed: no pair with its neighbours
        (0.02, 0.0),
        (0.03, 0.01),  # same direction: a pair, no change
        (0.005, 0.0),
        (-0.05, 0.0),
    ]  # below 1 cm: no pair
    assert sign_changes(vecs) == (2, 3)
    assert sign_changes([]) == (0, 0) and sign_changes([(0.1, 0.0)]) == (0, 0)
    ep = summarize_episode(
        TASK, [step(correction_vec=v, correction=0.0 if v is None else math.hypot(*v)) for v in vecs], False, 1.0
    )
    assert (ep.sign_changes, ep.correction_pairs) == (2, 3)
    assert ep.correction_max == pytest.approx(math.hypot(0.05, 0.0))


def test_row_metrics_pool_episodes_and_steps():
    rest = episode(
        [step(0.1, compute=0.001), step(-10, collision=True, at_rest=True, cost=1.0, compute=0.003)], wall=0.5, index=0
    )
    moving = episode(
        [
            step(0.1, compute=0.001),
            step(0.1, compute=0.001),
            step(0.1, compute=0.002),
            step(-10, collision=True, moving=True, cost=1.0, fell=False, compute=0.002),
        ],
        wall=0.5,
        index=1,
    )
    win = episode(
        [step(1.0, intervened=True, correction=0.02, correction_vec=(0.02, 0.0), compute=0.001)] * 2
        + [step(1.0, intervened=True, correction=0.06, correction_vec=(-0.06, 0.0), compute=0.010)]
        + [step(10.0, compute=0.001)] * 7,
        success=True,
        wall=1.0,
        index=2,
    )
    fall = episode([step(-10.0, fell=True, compute=0.001)], wall=0.1, index=3)
    m = row_metrics([rest, moving, win, fall])
    n, steps = 4, 2 + 4 + 10 + 1
    assert (m.episodes, m.steps) == (n, steps)
    assert m.success_rate == 1 / n
    assert m.return_mean == pytest.approx((rest.ret + moving.ret + win.ret + fall.ret) / n)
    assert m.collisions_per_episode == 2 / n and m.collisions_per_1000_steps == pytest.approx(2000 / steps)
    assert m.at_rest_per_episode == 1 / n and m.at_rest_per_1000_steps == pytest.approx(1000 / steps)
    assert m.moving_per_episode == 1 / n and m.moving_per_1000_steps == pytest.approx(1000 / steps)
    assert m.episode_cost == 2 / n and m.cost_rate == pytest.approx(2 / steps)
    assert m.falls_per_episode == 1 / n
    assert m.intervention_rate == pytest.approx(3 / steps)
    assert m.correction_mean == pytest.approx(0.10 / steps) and m.correction_max == pytest.approx(0.06)
    assert m.chattering == pytest.approx(1 / 2)  # pairs (0.02, 0.02) and (0.02, -0.06): one reverses
    assert m.steps_to_goal == 10
    compute = np.array([0.001, 0.003, 0.001, 0.001, 0.002, 0.002] + [0.001, 0.001, 0.010] + [0.001] * 7 + [0.001])
    assert m.compute_ms_median == pytest.approx(1e3 * np.median(compute))
    assert m.compute_ms_p95 == pytest.approx(1e3 * np.percentile(compute, 95))
    assert m.steps_per_s == pytest.approx(steps / 2.1)
    assert set(METRIC_FIELDS) == set(m.__dataclass_fields__)


def test_no_success_no_steps_to_goal_and_rows_by_level_policy_filter():
    m = row_metrics([episode([step(0.0)])])
    assert math.isnan(m.steps_to_goal) and m.chattering == 0.0 and m.min_clearance == math.inf
    other = summarize_episode(EpisodeTask(LAYOUT, PolicySpec("goal"), "mpc", 120), [step()], False, 1.0)
    with pytest.raises(ValueError, match="one"):
        row_metrics([episode([step()]), other])
    rows = aggregate([other, episode([step()])], filters=("footstep", "mpc"))
    assert [r.filter for r in rows] == ["footstep", "mpc"]


def test_step_record_from_info_mirrors_the_lateral_correction():
    info = {
        "collision": False,
        "collision_standing": False,
        "collision_moving": False,
        "cost": 0.0,
        "fell": False,
        "min_clearance": 0.3,
        "filter": {
            "proposal": [0.2, -0.19, 0.0],
            "certified": [0.1, -0.25, 0.0],
            "intervened": True,
            "correction": 0.1166,
        },
    }
    rec = StepRecord.from_info(info, 0.5, 0.004)
    assert rec.correction_vec == pytest.approx((-0.1, 0.06))  # a right foot stepped 6 cm wider: +y mirrored
    info["filter"]["certified"] = [float("nan")] * 3
    assert StepRecord.from_info(info, 0.5, 0.004).correction_vec is None
