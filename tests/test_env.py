"""The SafeWalk Gymnasium environments (wpg_gym/SafeWalk{0,1,2}-v0).

API conformance (Gymnasium's and SB3's checkers, vector envs), determinism,
reset layouts, safety of the MPC filter under a random policy (and the
unfiltered baseline's collisions), walking speed and a goal-seeking
heuristic, the info dict, input validation, pinned layouts and rendering.
"""

from __future__ import annotations

import importlib.util
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym
from wpg_gym.config import ConfigError
from wpg_gym.filter import FilterReport
from wpg_gym.obstacles import Circle, clearance

REPO = Path(__file__).resolve().parents[1]
IDS = list(wpg_gym.ENV_IDS)
FILTERS = ["mpc", "none"]
#: wall-clock timings in info["filter"]: they differ between identical runs (see test_info_is_deterministic)
TIMING_KEYS = ("solve_time", "step_solve_time")
REWARD_TERMS = {"progress", "goal", "correction", "step", "collision", "fall"}
EPISODE_KEYS = {"return", "length", "collisions", "interventions", "fallbacks", "standing_steps", "mean_correction"}


# --------------------------------------------------------------------------- helpers
def strip_timings(info: dict) -> dict:
    out = dict(info)
    if "filter" in out:
        out["filter"] = {k: v for k, v in out["filter"].items() if k not in TIMING_KEYS}
    return out


class StripTimings(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Removes the wall-clock timings from info (they make identical runs differ)."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, strip_timings(info)


def same(a, b) -> bool:
    """Bit-for-bit equality of nested info values (NaN equals NaN)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple, np.ndarray)):
        a_, b_ = np.asarray(a), np.asarray(b)
        if a_.dtype.kind in "fc" or b_.dtype.kind in "fc":
            return a_.shape == b_.shape and np.array_equal(a_, b_, equal_nan=True)
        return a_.shape == b_.shape and bool(np.all(a_ == b_))
    if isinstance(a, float) or isinstance(b, float):
        return type(a) is type(b) and (a == b or (math.isnan(a) and math.isnan(b)))
    return type(a) is type(b) and a == b


def rollout(env: gym.Env, seed: int, n: int, action_seed: int):
    rng = np.random.default_rng(action_seed)
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    for _ in range(n):
        obs, r, te, tr, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        out.append((obs, r, te, tr, info))
        if te or tr:
            break
    return out


def goal_seeking(obs: np.ndarray) -> np.ndarray:
    """Turn towards the goal (observation 0:2, in the support frame) and step forward."""
    gx, gy = float(obs[0]), float(obs[1])
    heading = math.atan2(gy, gx)
    forward = min(1.0, math.hypot(gx, gy) / 0.2) if abs(heading) < 0.6 else 0.0
    return np.array([forward, -1.0, np.clip(heading / 0.4, -1.0, 1.0)], dtype=np.float32)


def subprocess_env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return env


# --------------------------------------------------------------------------- API conformance
@pytest.mark.parametrize("safety_filter", FILTERS)
@pytest.mark.parametrize("env_id", IDS)
def test_env_checker_passes(env_id, safety_filter):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, safety_filter=safety_filter)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is different from the unwrapped version.*")
        # rendering is checked in test_check_env_with_default_arguments_headless
        check_env(StripTimings(env.unwrapped), skip_render_check=True)
    env.close()


@pytest.mark.parametrize("safety_filter", FILTERS)
@pytest.mark.parametrize("env_id", IDS)
def test_sb3_env_checker_passes(env_id, safety_filter):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")

    env = gym.make(env_id, safety_filter=safety_filter)
    sb3_checker.check_env(env.unwrapped, warn=True)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_with_default_arguments_headless(env_id, monkeypatch):
    """Gymnasium's checker as users call it: raw env, render check included ('human' too), no display."""
    from gymnasium.utils.env_checker import check_env

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*no window can be opened.*", category=RuntimeWarning)
        check_env(env.unwrapped)
    env.close()


def test_make_by_module_path_in_a_fresh_interpreter():
    code = (
        "import sys, gymnasium as gym\n"
        "assert 'wpg_gym' not in sys.modules\n"
        "env = gym.make('wpg_gym:wpg_gym/SafeWalk1-v0')\n"
        "obs, info = env.reset(seed=0)\n"
        "obs, r, te, tr, info = env.step(env.action_space.sample())\n"
        "assert env.observation_space.contains(obs)\n"
        "print('ok', env.spec.id, env.spec.max_episode_steps)\n"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], cwd="/", env=subprocess_env(), capture_output=True, text=True, timeout=180
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["ok", "wpg_gym/SafeWalk1-v0", str(wpg_gym.MAX_EPISODE_STEPS)]


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_gymnasium_vector_env(mode):
    envs = gym.make_vec("wpg_gym/SafeWalk1-v0", num_envs=2, vectorization_mode=mode)
    try:
        obs, info = envs.reset(seed=[1, 2])
        assert obs.shape == (2,) + envs.single_observation_space.shape
        envs.action_space.seed(0)
        for _ in range(3):
            obs, rew, te, tr, info = envs.step(envs.action_space.sample())
            assert obs.shape[0] == 2 and rew.shape == (2,) and np.all(np.isfinite(rew))
            assert envs.single_observation_space.contains(obs[0])
    finally:
        envs.close()


@pytest.mark.parametrize("vec", ["dummy", "subproc"])
def test_sb3_vector_env(vec):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if vec == "dummy":
        kw = dict(vec_env_cls=DummyVecEnv)
    else:
        kw = dict(vec_env_cls=SubprocVecEnv, vec_env_kwargs={"start_method": "fork"})
    venv = make_vec_env("wpg_gym:wpg_gym/SafeWalk1-v0", n_envs=2, seed=0, env_kwargs={"safety_filter": "mpc"}, **kw)
    try:
        obs = venv.reset()
        assert obs.shape == (2,) + venv.observation_space.shape
        rng = np.random.default_rng(0)
        for _ in range(3):
            obs, rew, done, infos = venv.step(rng.uniform(-1, 1, (2, 3)).astype(np.float32))
            assert rew.shape == (2,) and len(infos) == 2
            assert all("filter" in i for i in infos)
    finally:
        venv.close()


# --------------------------------------------------------------------------- determinism
def test_same_seed_same_run():
    """SafeWalk2 (moving people): same seed and actions → bit-identical obs, rewards and info."""
    a = rollout(gym.make("wpg_gym/SafeWalk2-v0"), seed=11, n=20, action_seed=5)
    env = gym.make("wpg_gym/SafeWalk2-v0")
    rollout(env, seed=3, n=4, action_seed=1)  # some other episode first: no state may leak
    b = rollout(env, seed=11, n=20, action_seed=5)
    assert len(a) == len(b) == 21
    assert np.array_equal(a[0][0], b[0][0]) and same(a[0][1], b[0][1])
    for (oa, ra, tea, tra, ia), (ob, rb, teb, trb, ib) in zip(a[1:], b[1:]):
        assert oa.dtype == np.float32 and np.array_equal(oa, ob)
        assert type(ra) is float and ra == rb
        assert (tea, tra) == (teb, trb)
        assert same(strip_timings(ia), strip_timings(ib))


def test_info_is_deterministic():
    a = rollout(gym.make("wpg_gym/SafeWalk2-v0"), seed=11, n=5, action_seed=5)
    b = rollout(gym.make("wpg_gym/SafeWalk2-v0"), seed=11, n=5, action_seed=5)
    assert all(same(x[-1], y[-1]) for x, y in zip(a[1:], b[1:]))


@pytest.mark.parametrize("env_id", ["wpg_gym/SafeWalk1-v0", "wpg_gym/SafeWalk2-v0"])
def test_different_seeds_different_layouts(env_id):
    env = gym.make(env_id).unwrapped
    layouts = []
    for seed in range(6):
        env.reset(seed=seed)
        layouts.append((tuple(env.goal.tolist()), env.obstacles))
    for i in range(len(layouts)):
        for j in range(i):
            assert layouts[i][0] != layouts[j][0] and layouts[i][1] != layouts[j][1], (i, j)


# --------------------------------------------------------------------------- resets
@pytest.mark.parametrize("env_id", IDS)
def test_every_reset_is_collision_free(env_id):
    env = gym.make(env_id).unwrapped
    cfg = env.cfg
    for seed in range(50):
        obs, info = env.reset(seed=seed)
        assert info["n_obstacles"] == len(env.obstacles)
        com = env.filter.com[[0, 3]]
        assert np.array_equal(com, [0.0, 0.0]) and np.array_equal(env.filter.com[[1, 2, 4, 5]], np.zeros(4))
        assert env.filter.standing
        d = float(np.hypot(*env.goal))
        assert cfg.goal_distance[0] <= d <= cfg.goal_distance[1]
        statics = [o for o in env.obstacles if not o.moving]
        people = [o for o in env.obstacles if o.moving]
        assert cfg.n_static[0] <= len(statics) <= cfg.n_static[1]
        assert cfg.n_people[0] <= len(people) <= cfg.n_people[1]
        for o, req in zip(env.obstacles, env.required):
            assert req == pytest.approx(o.radius + env.robot.robot_radius + env.robot.safety_margin)
            assert float(clearance(o, com, 0.0, req)) >= cfg.start_keep_out, (seed, o)
            goal_clear = float(clearance(o, env.goal, 0.0, req))
            assert goal_clear > 0.0, (seed, o)  # the goal is never inside a required distance
            if not o.moving:
                assert goal_clear >= cfg.goal_keep_out + cfg.goal_radius, (seed, o)
        assert env.observation_space.contains(obs)


# --------------------------------------------------------------------------- safety
N_EPISODES = 200
EPISODE_STEPS = 25


def random_episodes(env_id: str, safety_filter: str, stop_at_first_collision: bool = False):
    """Seeded random-policy episodes; yields (episode, info) for every step."""
    env = gym.make(env_id, safety_filter=safety_filter, max_episode_steps=EPISODE_STEPS)
    for ep in range(N_EPISODES):
        rng = np.random.default_rng(10_000 + ep)
        env.reset(seed=ep)
        collided = False
        while True:
            _, _, te, tr, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
            collided |= info["cost"] > 0
            yield ep, info
            if te or tr:
                break
        if stop_at_first_collision and collided:
            return


def test_mpc_filter_random_policy_never_collides_static():
    steps = 0
    for ep, info in random_episodes("wpg_gym/SafeWalk1-v0", "mpc"):
        steps += 1
        assert info["cost"] == 0.0 and not info["collision"], (ep, info["min_clearance"], info["filter"])
        assert info["min_clearance"] >= -1e-9, ep
        assert not info["fell"] and not info["filter"]["fell"], ep
    assert steps >= N_EPISODES * EPISODE_STEPS * 0.9


def test_mpc_filter_random_policy_never_collides_while_walking_crowd():
    steps = 0
    for ep, info in random_episodes("wpg_gym/SafeWalk2-v0", "mpc"):
        steps += 1
        if info["cost"] > 0:
            # passive safety only: with people walking, a collision is allowed only while standing still
            assert info["collision_standing"], (ep, info["filter"])
        assert not info["fell"], ep
    assert steps >= N_EPISODES * EPISODE_STEPS * 0.9


@pytest.mark.parametrize("env_id", ["wpg_gym/SafeWalk1-v0", "wpg_gym/SafeWalk2-v0"])
def test_unfiltered_random_policy_collides(env_id):
    """The same policy without the filter collides (so the safety tests can fail)."""
    collisions = 0
    for _, info in random_episodes(env_id, "none", stop_at_first_collision=True):
        assert info["filter"]["certified"] is not None
        if info["cost"] > 0:
            collisions += 1
            assert info["collision"] and info["rewards"]["collision"] < 0
            assert info["min_clearance"] < 0
    assert collisions >= 1


# --------------------------------------------------------------------------- walking and reaching
def test_forward_action_walks_at_the_step_speed():
    env = gym.make("wpg_gym/SafeWalk0-v0")
    env.reset(seed=0)
    f = env.unwrapped.filter
    x, t = [], []
    for _ in range(21):
        x.append(f.com[0])
        t.append(f.time)
        _, _, te, tr, info = env.step(np.array([1.0, -1.0, 0.0], dtype=np.float32))
        assert not (te or tr)
        assert info["filter"]["proposal"][0] == pytest.approx(0.2)
        assert abs(info["filter"]["proposal"][1]) == pytest.approx(0.19)
    x.append(f.com[0])
    t.append(f.time)
    speed = (x[21] - x[5]) / (t[21] - t[5])
    assert speed >= 0.95 * 0.2 / 0.8, speed


@pytest.mark.parametrize("seed", range(5))
def test_goal_seeking_heuristic_reaches_the_goal(seed):
    env = gym.make("wpg_gym/SafeWalk0-v0")
    obs, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    te = tr = False
    while not (te or tr) and steps < wpg_gym.MAX_EPISODE_STEPS:
        obs, r, te, tr, info = env.step(goal_seeking(obs))
        total += r
        steps += 1
    assert te and not tr and info["is_success"]
    assert info["rewards"]["goal"] == env.unwrapped.cfg.goal_bonus
    assert info["distance_to_goal"] < env.unwrapped.cfg.goal_radius
    ep = info["episode_stats"]
    assert set(ep) == EPISODE_KEYS
    assert ep["length"] == steps and ep["return"] == pytest.approx(total, abs=1e-9)
    assert ep["collisions"] == 0 and ep["fallbacks"] == 0


# --------------------------------------------------------------------------- info
def test_info_contents():
    env = gym.make("wpg_gym/SafeWalk1-v0", max_episode_steps=30)
    obs, info = env.reset(seed=4)
    assert set(info) >= {"goal", "n_obstacles"}
    fields = set(FilterReport.__dataclass_fields__)
    rng = np.random.default_rng(2)
    for k in range(30):
        obs, r, te, tr, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        assert set(info["rewards"]) == REWARD_TERMS
        assert r == pytest.approx(sum(info["rewards"].values()), abs=1e-12)
        assert info["cost"] in (0.0, 1.0) and (info["cost"] == 1.0) == info["collision"]
        assert isinstance(info["min_clearance"], float) and math.isfinite(info["min_clearance"])
        assert set(info["filter"]) == fields - set(TIMING_KEYS)
        assert isinstance(info["is_success"], bool) and isinstance(info["standing"], bool)
        assert info["rewards"]["step"] == -env.unwrapped.cfg.step_cost
        assert info["rewards"]["correction"] == pytest.approx(-info["filter"]["correction"])
        assert set(info["episode_stats"]) == EPISODE_KEYS and info["episode_stats"]["length"] == k + 1
        if te or tr:
            break
    assert tr or te


def test_episode_totals_on_termination():
    env = gym.make("wpg_gym/SafeWalk0-v0")
    env.reset(seed=0, options={"goal": (0.6, 0.0)})
    for _ in range(10):
        _, _, te, tr, info = env.step(np.array([1.0, -1.0, 0.0], dtype=np.float32))
        if te or tr:
            break
    assert te and info["is_success"] and set(info["episode_stats"]) == EPISODE_KEYS


def test_episode_totals_on_truncation():
    env = gym.make("wpg_gym/SafeWalk0-v0", max_episode_steps=3)
    env.reset(seed=0)
    for _ in range(3):
        _, _, te, tr, info = env.step(np.array([0.0, -1.0, 0.0], dtype=np.float32))
    assert tr and not te
    assert "episode_stats" in info


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("bad", [[math.nan, 0, 0], [0, math.inf, 0], [0, 0, -math.inf]])
def test_non_finite_action_raises(bad):
    env = gym.make("wpg_gym/SafeWalk1-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN|inf"):
        env.step(np.array(bad, dtype=np.float32))


def test_unknown_config_key_raises():
    with pytest.raises(ConfigError, match="bogus"):
        gym.make("wpg_gym/SafeWalk1-v0", config={"bogus": 1})


def test_bad_config_value_raises():
    with pytest.raises(ConfigError, match=r"env\.goal_radius"):
        gym.make("wpg_gym/SafeWalk1-v0", config={"goal_radius": -1})


def test_unknown_safety_filter_raises():
    with pytest.raises(ValueError, match="safety_filter"):
        gym.make("wpg_gym/SafeWalk1-v0", safety_filter="foo")


# --------------------------------------------------------------------------- pinned layouts
def test_reset_options_pin_the_layout():
    env = gym.make("wpg_gym/SafeWalk2-v0")
    options = {"obstacles": [(1.0, 0.0, 0.2)], "goal": (3.0, 0.0)}
    first = None
    for seed in (0, 1, 2):
        obs, info = env.reset(seed=seed, options=options)
        u = env.unwrapped
        assert u.obstacles == (Circle((1.0, 0.0), 0.2),)
        assert np.array_equal(u.goal, [3.0, 0.0])
        assert info["n_obstacles"] == 1 and np.array_equal(info["goal"], [3.0, 0.0])
        # support frame: the right foot at (0, -0.095), yaw 0
        half = u.robot.feet_dist_default / 2
        np.testing.assert_allclose(obs[0:2], [3.0, half], atol=1e-6)
        np.testing.assert_allclose(obs[14:20], [1.0, half, 0.2, 0.0, 0.0, 1.0], atol=1e-6)
        assert not obs[20 : 14 + 6 * u.cfg.n_obs_obstacles].any()  # the other slots are absent
        if first is None:
            first = obs
        assert np.array_equal(obs, first)
    # a pinned layout is used as given, even one where no first step can be certified: the robot
    # stands, safely, between its feet (regression: it once drifted 0.38 m sideways into a circle)
    env.reset(seed=0, options={"obstacles": [(0.0, 0.8, 0.4), (0.0, -0.8, 0.4)], "goal": (3.0, 0.0)})
    for _ in range(3):
        _, _, te, _, info = env.step(np.array([1.0, -1.0, 0.0], dtype=np.float32))
        assert info["filter"]["fallback"] and info["standing"] and not te
        assert info["cost"] == 0.0 and info["min_clearance"] >= 0.0
    # a moving obstacle as a 5-tuple
    env.reset(seed=0, options={"obstacles": [(2.0, 1.5, 0.3, 0.0, -0.2)], "goal": (3.0, 0.0)})
    assert env.unwrapped.obstacles == (Circle((2.0, 1.5), 0.3, (0.0, -0.2)),)


# --------------------------------------------------------------------------- rendering
@pytest.mark.skipif(importlib.util.find_spec("wpg_gym.rendering") is None, reason="wpg_gym/rendering.py not present")
def test_rgb_array_rendering():
    env = gym.make("wpg_gym/SafeWalk2-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frames = [env.render()]
    for _ in range(2):
        env.step(np.array([1.0, -1.0, 0.0], dtype=np.float32))
        frames.append(env.render())
    for fr in frames:
        assert isinstance(fr, np.ndarray) and fr.dtype == np.uint8
        assert fr.ndim == 3 and fr.shape[2] == 3 and fr.shape[0] > 0 and fr.shape[1] > 0
        assert fr.min() < fr.max()  # something is drawn
    assert frames[0].shape == frames[-1].shape
    assert not np.array_equal(frames[0], frames[-1])  # the robot moved
    env.close()


def test_render_trail_is_bounded_and_only_kept_when_rendering(monkeypatch):
    from wpg_gym.envs import safe_walk

    monkeypatch.setattr(safe_walk, "TRAIL_POINTS", 20)
    action = np.array([1.0, -1.0, 0.0], dtype=np.float32)
    env = gym.make("wpg_gym/SafeWalk0-v0", render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    for _ in range(5):  # 8+ CoM samples per step: more than 20 in all
        env.step(action)
    assert len(env._trail) == 20
    assert np.hypot(*(np.array(env._trail[-1]) - env.filter.com[[0, 3]])) < 0.05  # the newest samples are kept
    assert env._scene().com_trail.shape == (20, 2)
    quiet = gym.make("wpg_gym/SafeWalk0-v0").unwrapped
    quiet.reset(seed=0)
    for _ in range(5):
        quiet.step(action)
    assert quiet._trail is None and quiet._scene().com_trail is None


def test_env_pickles_and_deep_copies_and_the_copies_step_identically():
    """The env holds no module (its kernels are looked up): pickle and deepcopy give twins that take the
    same next steps as the original."""
    import copy
    import pickle

    env = gym.make("wpg_gym/SafeWalk1-v0").unwrapped
    env.reset(seed=3)
    env.step(np.array([0.4, 0.0, 0.1], dtype=np.float32))
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    actions = [np.array([0.5, 0.2, -0.1], dtype=np.float32), np.array([0.2, -0.3, 0.0], dtype=np.float32)]
    ref = [env.step(a)[:2] for a in actions]
    for twin in twins:
        got = [twin.step(a)[:2] for a in actions]
        for (o1, r1), (o2, r2) in zip(ref, got):
            np.testing.assert_array_equal(o1, o2)
            assert r1 == r2


def test_the_phase1_measure_off_changes_no_motion_only_the_reports():
    """mpc.measure_infeasible only reports: seeded goal-seeking episodes of SafeWalk2 (which fall back
    often) walk the same with it off, bit for bit, and their infeasible steps say "not measured"."""
    from agents.baselines import BASELINES

    def run(measure):
        env = gym.make("wpg_gym/SafeWalk2-v0", mpc={"measure_infeasible": measure})
        policy = BASELINES["goal"]()
        obs, _ = env.reset(seed=2)
        seen, failed = [obs], []
        for _ in range(80):
            obs, r, term, trunc, info = env.step(policy(obs))
            f = info["filter"]
            seen += [obs, [r], f["certified"], env.unwrapped.last_outcome.com.ravel()]
            if f["status"] == "infeasible":  # the proposal's certification, or a cycle of the step
                failed.append((f["phase1_slack"], f["phase1_status"]))
            if term or trunc:
                obs, _ = env.reset()
                seen.append(obs)
        env.close()
        return np.concatenate([np.nan_to_num(np.asarray(v, float).ravel(), nan=7.0) for v in seen]), failed

    on, failed_on = run(True)
    off, failed_off = run(False)
    assert failed_on and len(failed_on) == len(failed_off)
    np.testing.assert_array_equal(on, off)
    assert all(isinstance(slack, float) and math.isfinite(slack) for slack, _ in failed_on)
    assert all(slack is None and status.startswith("not measured") for slack, status in failed_off)


def test_measure_infeasible_is_the_levels_unless_asked():
    safe, crowd = gym.make("wpg_gym/SafeWalk1-v0"), gym.make("wpg_gym/SafeWalk3-v0")
    asked = gym.make("wpg_gym/SafeWalk3-v0", mpc={"measure_infeasible": True})
    assert safe.unwrapped.filter.mpc.backend.measure_infeasible is True
    assert crowd.unwrapped.filter.mpc.backend.measure_infeasible is False  # a crowd's cycles: often infeasible
    assert asked.unwrapped.filter.mpc.backend.measure_infeasible is True
    with pytest.raises(ConfigError, match="mpc.measure_infeasible: expected true or false, got 1"):
        gym.make("wpg_gym/SafeWalk1-v0", mpc={"measure_infeasible": 1})
