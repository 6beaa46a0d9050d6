"""The benchmark on the crowd levels: the crowd columns, the bootstrap intervals, the levels it accepts, and the
navground-behaviour baselines (orca, social_force, hl)."""

from __future__ import annotations

import csv
import math

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401  (registers the envs)
from agents.baselines import BASELINES, BEHAVIORS, velocity_to_action
from wpg_gym.benchmark import BenchConfig, PolicySpec, run_benchmark
from wpg_gym.benchmark.episodes import EpisodeTask, Layout, StepRecord, summarize_episode
from wpg_gym.benchmark.metrics import METRIC_FIELDS, RATE_FIELDS, bootstrap_interval, row_metrics
from wpg_gym.benchmark.report import CROWD_COLUMNS
from wpg_gym.cli import main
from wpg_gym.envs.safe_walk import obs_layout

_L = obs_layout()


# ---------------------------------------------------------------------- the bootstrap
def test_the_bootstrap_interval_holds_the_rate_and_is_seeded():
    flags = [1.0] * 7 + [0.0] * 3
    lo, hi = bootstrap_interval(flags)
    assert lo <= 0.7 <= hi and 0.3 < lo < 0.7 < hi <= 1.0
    assert bootstrap_interval(flags) == (lo, hi)  # the same seed, the same interval
    # a known rate: 30 of 100 episodes, the interval near the normal one, 0.3 ± 1.96·√(0.3·0.7/100) = ± 0.09
    lo, hi = bootstrap_interval([1.0] * 30 + [0.0] * 70)
    assert lo == pytest.approx(0.21, abs=0.025) and hi == pytest.approx(0.39, abs=0.025)
    assert bootstrap_interval([0.0] * 5) == (0.0, 0.0) and bootstrap_interval([1.0] * 5) == (1.0, 1.0)
    # a ratio of sums: 3 steps of 10, 0 of 10
    lo, hi = bootstrap_interval([3.0, 0.0], [10.0, 10.0])
    assert lo <= 0.15 <= hi and lo >= 0.0 and hi <= 0.3
    assert all(math.isnan(x) for x in bootstrap_interval([]))


# ---------------------------------------------------------------------- hand-made crowd episodes
def _episode(index, steps, success, straight=2.0):
    task = EpisodeTask(Layout(3, index, index, (2.0, 0.0), ()), PolicySpec("goal"), "mpc", 200)
    return summarize_episode(task, steps, success, 1.0, straight=straight)


def test_the_crowd_columns_on_hand_made_episodes():
    walk = dict(duration=0.8, path_length=0.2)
    # a success in 10 steps (8 s, 2 m of path), 2 of them uncomfortable (a person within 0.2 m), 1 standing
    won = [StepRecord(0.0, person_clearance=1.0, **walk) for _ in range(7)]
    won += [StepRecord(0.0, person_clearance=0.1, **walk), StepRecord(0.0, person_clearance=0.15, **walk)]
    won += [StepRecord(0.0, standing=True, person_clearance=0.5, **walk)]
    # a contact while moving with a person outside the model, a contact at rest, a contact moving in the model
    outside = [StepRecord(0.0, collision=True, moving=True, outside_model=True, person_clearance=-0.01, **walk)]
    rest = [StepRecord(0.0, collision=True, at_rest=True, standing=True, person_clearance=0.0, **walk)]
    inside = [StepRecord(0.0, collision=True, moving=True, moving_in_model=True, person_clearance=-0.02, **walk)]
    timeout = [StepRecord(0.0, person_clearance=2.0, **walk) for _ in range(4)]
    eps = [
        _episode(0, won, True),
        _episode(1, outside, False),
        _episode(2, rest, False),
        _episode(3, inside, False),
        _episode(4, timeout, False),
    ]
    assert eps[0].time == pytest.approx(8.0) and eps[0].path_length == pytest.approx(2.0)
    assert eps[0].discomfort_steps == 2 and eps[4].timeout and not any(e.timeout for e in eps[:4])
    assert (eps[1].collisions_moving_outside, eps[1].collisions_moving_in_model) == (1, 0)
    assert (eps[3].collisions_moving_outside, eps[3].collisions_moving_in_model) == (0, 1)
    r = row_metrics(eps)
    assert r.success_rate == pytest.approx(0.2) and r.timeout_rate == pytest.approx(0.2)
    assert r.moving_outside_rate == pytest.approx(0.2) and r.moving_in_model_rate == pytest.approx(0.2)
    assert r.at_rest_rate == pytest.approx(0.2) and r.collision_rate == pytest.approx(0.6)
    assert r.outside_model_rate == pytest.approx(0.2)
    assert r.time_to_goal_s == pytest.approx(8.0)
    assert r.time_to_goal_ratio == pytest.approx(8.0 / (2.0 / 0.25))  # straight 2 m at 0.25 m/s: 8 s
    assert r.path_length_ratio == pytest.approx(1.0)
    assert r.discomfort == pytest.approx(5 / 17)  # of 10 + 1 + 1 + 1 + 4 steps: 2 within 0.2 m, and 3 contacts
    assert r.min_person_distance == pytest.approx(-0.02)
    assert r.standing_share == pytest.approx(2 / 17)  # two standing steps of 17, all 0.8 s
    for name in RATE_FIELDS:
        lo, hi = getattr(r, f"{name}_lo"), getattr(r, f"{name}_hi")
        if name == "chattering":  # no pair of corrections: the rate's 0 by convention, its interval undefined
            assert math.isnan(lo) and math.isnan(hi)
            continue
        if name == "disturbance":  # no people's paths measured (SafeWalk3's people do not see the robot)
            assert math.isnan(r.disturbance) and math.isnan(lo) and math.isnan(hi)
            continue
        assert lo <= getattr(r, name) <= hi, name


def test_the_people_s_disturbance_on_hand_made_episodes():
    """Σ(path − alone) / Σ alone over the measured episodes: detours count up, being slowed counts down."""
    task = EpisodeTask(Layout(4, 0, 0, (2.0, 0.0), ()), PolicySpec("goal"), "mpc", 200)
    steps = [StepRecord(0.0, duration=0.8)]
    eps = [summarize_episode(task, steps, False, 1.0, people=p) for p in ((11.0, 10.0), (9.0, 10.0), (13.0, 10.0))]
    eps.append(summarize_episode(task, steps, False, 1.0))  # not measured: left out
    r = row_metrics(eps)
    assert r.disturbance == pytest.approx(3.0 / 30.0)
    assert r.disturbance_lo <= r.disturbance <= r.disturbance_hi
    assert r.disturbance_lo == pytest.approx(-0.1, abs=1e-9) and r.disturbance_hi == pytest.approx(0.3, abs=1e-9)


def test_discomfort_is_strictly_within_0_2_m():
    # a step counts when its clearance is below 0.2 m; this episode, neither goal nor contact, timed out
    ep = _episode(0, [StepRecord(0.0, person_clearance=0.19), StepRecord(0.0, person_clearance=0.2)], False)
    assert ep.discomfort_steps == 1 and ep.timeout


# ---------------------------------------------------------------------- a tiny run
@pytest.fixture(scope="module")
def crowd_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("crowd_bench")
    cfg = BenchConfig(
        episodes=2,
        levels=(3, 4),
        policies=(PolicySpec("goal"), PolicySpec("orca")),
        filters=("none", "mpc"),
        max_steps=4,
        workers=1,
    )
    return out, run_benchmark(cfg, out, command="wpg-gym bench --levels 3 4 (test)", progress=False, plots=False)


def test_a_tiny_crowd_run_has_the_crowd_columns(crowd_run):
    out, res = crowd_run
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == METRIC_FIELDS and len(rows) == 2 * 2 * 2
    for r in rows:
        assert all(v != "" for v in r.values())
        for name in RATE_FIELDS:
            if r[f"{name}_lo"] != "nan":
                assert float(r[f"{name}_lo"]) <= float(r[name]) <= float(r[f"{name}_hi"]), name
    md = (out / "results.md").read_text()
    assert "## SafeWalk3" in md and "## SafeWalk4" in md and md.count("| " + " | ".join(CROWD_COLUMNS) + " |") == 2
    assert "at most 4 policy steps each" in md and "bootstrap" in md
    # the same seed: the same scene for every policy and filter, and the metrics are the episodes'
    for r in res.rows:
        mine = [e for e in res.results if (e.level, e.policy, e.filter) == (r.level, r.policy, r.filter)]
        assert r.episodes == 2 and {e.seed for e in mine} == {0, 1}
        assert r.timeout_rate == pytest.approx(np.mean([e.timeout for e in mine]))
        assert r.discomfort == pytest.approx(sum(e.discomfort_steps for e in mine) / sum(e.length for e in mine))
        assert all(e.time > 0 and e.path_length >= 0 and e.straight > 0 for e in mine)
        # the people's disturbance where they see the robot (SafeWalk4), and only there
        assert all(math.isfinite(e.people_path) == (r.level == 4) for e in mine)
        assert math.isfinite(r.disturbance) == (r.level == 4)
    goals = {(e.level, e.index): set() for e in res.results}
    for e in res.results:
        goals[(e.level, e.index)].add(e.straight)
    assert all(len(s) == 1 for s in goals.values())  # every row started the same scene (same straight line)


def test_bench_refuses_unknown_levels_naming_the_allowed(capsys):
    assert main(["bench", "--levels", "3", "7"]) == 2
    err = capsys.readouterr().err
    assert "--levels" in err and "'7'" in err and "0, 1, 2, 3, 4" in err


def test_the_levels_parse_space_or_comma_separated():
    import argparse

    from wpg_gym.benchmark.cli import add_bench_command, config_from_args

    p = argparse.ArgumentParser()
    add_bench_command(p.add_subparsers())
    assert config_from_args(p.parse_args(["bench", "--levels", "3", "4"])).levels == (3, 4)
    assert config_from_args(p.parse_args(["bench", "--levels", "3,4", "3"])).levels == (3, 4)
    cfg = config_from_args(p.parse_args(["bench"]))
    assert cfg.levels == (0, 1, 2) and [cfg.steps_for(lv) for lv in (0, 3)] == [120, 200]
    assert cfg.steps_description() == "120"


# ---------------------------------------------------------------------- the behaviour baselines
@pytest.mark.parametrize("name", sorted(BEHAVIORS))
def test_a_behaviour_baseline_returns_valid_actions_on_crowd_observations(name):
    env = gym.make("wpg_gym/SafeWalk4-v0")
    obs, _ = env.reset(seed=0)
    policy = BASELINES[name]()
    for _ in range(3):
        a = policy(obs)
        assert a.shape == (3,) and a.dtype == np.float32 and np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1.0)
        obs, *_ = env.step(a)
    env.close()


@pytest.mark.parametrize("name", sorted(BEHAVIORS))
def test_a_behaviour_baseline_walks_to_the_goal_in_an_empty_scene(name):
    env = gym.make("wpg_gym/SafeWalk0-v0")
    obs, _ = env.reset(seed=2)
    policy = BASELINES[name]()
    start = float(np.hypot(*(obs[_L["goal"]] - obs[_L["com_pos"]])))
    for _ in range(60):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break
    assert info["is_success"] and not info["collision"], (name, start)
    env.close()


def test_a_velocity_becomes_a_footstep():
    obs = np.zeros(_L["intervened"].stop, dtype=np.float32)
    obs[_L["goal"]] = (3.0, 0.0)
    obs[_L["support"]] = 1.0  # left support: the right foot swings
    a = velocity_to_action(obs, np.array([0.25, 0.0]))
    assert a[0] == pytest.approx(1.0) and a[1] == pytest.approx(-1.0) and a[2] == pytest.approx(0.0)
    a = velocity_to_action(obs, np.array([0.1, -0.1]))  # to the right, the swing foot's side: widened, turned
    assert 0 < a[0] < 1 and a[1] > -1.0 and a[2] < 0.0
    assert velocity_to_action(obs, np.array([-0.25, 0.0]))[0] == pytest.approx(-1.0)  # backing off
    obs[_L["standing"]] = 1.0
    assert velocity_to_action(obs, np.array([0.25, 0.0]))[0] == 0.0  # standing: a step in place


# ---------------------------------------------------------------------- --crowd: CrowdConfig fields over the levels'
def test_bench_crowd_fields_reach_the_crowd_levels_envs_and_the_run_identity():
    import argparse

    from wpg_gym.benchmark.cli import add_bench_command, command_line, config_from_args
    from wpg_gym.benchmark.episodes import _env
    from wpg_gym.benchmark.journal import run_identity
    from wpg_gym.benchmark.runner import draw_layouts, make_tasks

    p = argparse.ArgumentParser()
    add_bench_command(p.add_subparsers())
    a = p.parse_args(["bench", "--levels", "1", "3", "--crowd", '{"a_max": 0.1, "person_speed": [0.5, 1.0]}'])
    cfg = config_from_args(a)
    assert cfg.crowd == (("a_max", 0.1), ("person_speed", (0.5, 1.0)))
    assert "--crowd" in command_line(a) and '"a_max": 0.1' in command_line(a)
    assert run_identity(cfg) != run_identity(config_from_args(p.parse_args(["bench", "--levels", "1", "3"])))
    layouts = {1: draw_layouts(1, 1, 0, cfg.crowd), 3: draw_layouts(3, 1, 0, cfg.crowd)}
    tasks = make_tasks(cfg, layouts)
    assert {t.crowd for t in tasks if t.layout.level == 1} == {()}  # SafeWalk1 has no crowd
    crowd_task = next(t for t in tasks if t.layout.level == 3)
    env = _env(3, "mpc", 200, crowd_task.crowd).unwrapped
    assert env.model.a_max == 0.1 and env.crowd_cfg.person_speed == (0.5, 1.0)
    assert env.crowd_cfg.robot_visible is False and env.crowd_cfg.n_people == (5, 5)  # still the level's crossing
    assert _env(3, "mpc", 200).unwrapped.model.a_max == 0.25  # the level's own declared model


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["--levels", "1", "--crowd", '{"a_max": 0.1}'], "only the crowd levels"),
        (["--levels", "3", "--crowd", '{"a_mx": 0.1}'], "a_mx"),
        (["--levels", "3", "--crowd", '{"a_max": -1}'], "a_max"),
        (["--levels", "3", "--crowd", "[1]"], "JSON mapping"),
    ],
)
def test_bench_refuses_bad_crowd_fields_naming_them(argv, says, capsys):
    assert main(["bench", *argv]) == 2
    err = capsys.readouterr().err
    assert "--crowd" in err and says in err
