"""The crowd levels: the people's engine, the sensor, the declared model, the levels and their reproducibility."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401  (registers the envs)
from wpg_gym.config import ConfigError
from wpg_gym.crowd.audit import ModelCheck, crowd_contacts
from wpg_gym.crowd.people import Crowd, CrowdTruth, PersonSpec
from wpg_gym.crowd.prediction import MotionModel, velocity_error, widening
from wpg_gym.crowd.sensing import Sensor, SensorConfig, in_view
from wpg_gym.envs.crowd_scenes import SCENARIOS, CrowdScene
from wpg_gym.obstacles import Person, widening_at

T = 0.1


def _walk(crowd: Crowd, seconds: float, robot=(0.0, 0.0)) -> np.ndarray:
    """Step a crowd with the robot standing at ``robot``; the least robot-person distance per person."""
    r = np.asarray(robot, dtype=float)
    least = np.full(len(crowd), np.inf)
    for _ in range(int(round(seconds / T))):
        crowd.step(T, r, np.zeros(2))
        least = np.minimum(least, np.hypot(*(crowd.positions - r).T))
    return least


# ---------------------------------------------------------------------------- the people's engine
@pytest.mark.parametrize("behavior", ["ORCA", "HL", "SocialForce"])
def test_people_avoid_a_visible_robot_and_walk_through_an_invisible_one(behavior):
    head_on = [PersonSpec((4.0, 0.02), ((-4.0, 0.02),), 0.3, 1.0, behavior)]
    seen = _walk(Crowd(head_on, robot_visible=True), 10.0)
    unseen = _walk(Crowd(head_on, robot_visible=False), 10.0)
    assert seen[0] >= 0.6 - 1e-3  # never closer than the two radii
    assert unseen[0] < 0.1  # straight through where the robot stands


@pytest.mark.parametrize("behavior", ["ORCA", "SocialForce"])
def test_people_avoid_each_other(behavior):
    """Two perpendicular flows of three cross: nobody walks through anybody, everybody arrives."""
    specs = [PersonSpec((-3.5, y), ((3.5, y),), 0.3, 1.0, behavior) for y in (-1.0, 0.1, 1.2)]
    specs += [PersonSpec((x, -3.5), ((x, 3.5),), 0.3, 1.0, behavior) for x in (-1.1, 0.0, 0.9)]
    crowd = Crowd(specs, robot_visible=False)
    n = len(specs)
    least = np.inf
    for _ in range(200):
        crowd.step(T, np.array([50.0, 50.0]), np.zeros(2))
        d = np.hypot(*(crowd.positions[:, None] - crowd.positions[None]).transpose(2, 0, 1))
        d[np.diag_indices(n)] = np.inf
        least = min(least, float(d.min()))
    assert least > 0.5  # 0.6 is touching: the engines may graze, never pass through
    goals = np.array([s.goals[0] for s in specs])
    assert np.hypot(*(crowd.positions - goals).T).max() < 0.6  # and they get there


def test_acceleration_bound_is_kept_by_each_behaviour():
    a = 0.5
    specs = [
        PersonSpec((4.0, 0.05), ((-4.0, 0.0),), 0.3, 1.2, "ORCA", max_accel=a),
        PersonSpec((-4.0, -0.05), ((4.0, 0.0),), 0.3, 1.2, "SocialForce", max_accel=a),
        PersonSpec((0.0, 4.0), (), 0.3, 1.0, "pursue", max_accel=a),
        PersonSpec((0.0, -4.0), (), 0.3, 1.0, "curve", velocity=(1.0, 0.0), turn_rate=a / 1.0),
    ]
    crowd = Crowd(specs)
    v = crowd.velocities.copy()
    worst = 0.0
    for _ in range(100):
        crowd.step(T, np.zeros(2), np.zeros(2))
        worst = max(worst, float(np.hypot(*(crowd.velocities - v).T).max()) / T)
        v = crowd.velocities.copy()
    assert worst <= a * (1 + 1e-5) + 1e-6  # navground's velocities are float32


def test_people_take_new_goals_and_follow_their_group():
    rng = np.random.default_rng(3)
    specs = [
        PersonSpec((0.0, 0.0), ((2.0, 0.0),), 0.3, 1.0, "ORCA", on_arrival="new", group=0),
        PersonSpec((0.0, 0.8), ((2.0, 0.0),), 0.3, 1.0, "ORCA", on_arrival="new", group=0),
    ]
    crowd = Crowd(specs, robot_visible=False, goal_sampler=lambda g: (float(g.uniform(-3, 3)), 5.0), rng=rng)
    _walk(crowd, 6.0, robot=(50.0, 50.0))
    g0, g1 = crowd.goal_of(0), crowd.goal_of(1)
    assert g0[1] == 5.0  # a new goal, drawn by the sampler
    np.testing.assert_allclose(g1 - g0, [0.0, 0.8])  # the follower keeps its offset to the leader's goal
    with pytest.raises(ValueError, match="goal_sampler"):
        Crowd([PersonSpec((0, 0), ((1, 0),), on_arrival="new")])


def test_person_spec_names_bad_fields():
    with pytest.raises(ValueError, match="person.behavior"):
        PersonSpec((0, 0), behavior="teleport")
    with pytest.raises(ValueError, match="person.speed"):
        PersonSpec((0, 0), speed=7.0)
    with pytest.raises(ValueError, match="person.max_accel"):
        PersonSpec((0, 0), behavior="pursue")
    with pytest.raises(ValueError, match=r"person.position"):
        PersonSpec((float("nan"), 0.0))


# ---------------------------------------------------------------------------- sensing
def _truth(points, time=0.0, radius=0.3):
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    return CrowdTruth(time, p, np.zeros_like(p), np.full(len(p), radius))


def test_field_of_view_range_and_occlusion():
    from wpg_gym.obstacles import Circle

    pts = np.array([[3.0, 0.0], [-3.0, 0.0], [0.0, 3.0], [6.0, 0.0], [2.0, 2.1]])
    cfg = SensorConfig(range=5.0, fov=math.pi / 2)  # ±45° around +x
    np.testing.assert_array_equal(in_view(pts, np.zeros(2), 0.0, cfg), [True, False, False, False, False])
    np.testing.assert_array_equal(in_view(pts, np.zeros(2), math.pi / 2, cfg), [False, False, True, False, True])
    wall = (Circle((1.5, 0.0), 0.4),)
    occluded = SensorConfig(range=5.0, occlusion=True)
    assert not in_view(pts, np.zeros(2), 0.0, occluded, wall)[0]
    assert in_view(pts, np.zeros(2), 0.0, occluded, wall)[1]


def test_a_person_outside_the_view_is_in_neither_the_observation_nor_the_filter():
    env = gym.make("wpg_gym/SafeWalk4-v0", crowd={"fov": math.pi / 2, "sensor_range": 5.0}).unwrapped
    behind = PersonSpec((-2.0, 0.0), ((-6.0, 0.0),), 0.3, 0.5, "straight", velocity=(-0.5, 0.0))
    ahead = PersonSpec((3.0, 0.0), (), 0.3, 0.0, "straight")
    scene = CrowdScene(np.array([6.0, 0.0]), (), (), (behind, ahead))
    obs, _ = env.reset(seed=0, options={"scene": scene})
    idents = [o.ident for o in env.filter.obstacles if isinstance(o, Person)]
    assert idents == [1]
    slots = obs[env.layout.slices["obstacles"]].reshape(-1, 6)
    assert slots[:, 5].sum() == 1.0 and slots[0, 0] > 2.5  # the one ahead, alone


def test_velocity_estimates_converge_on_a_straight_walker_within_the_declared_error():
    noise, window = 0.02, 4
    sensor = Sensor(SensorConfig(noise=noise, window=window), np.random.default_rng(0))
    v = np.array([0.8, -0.3])
    errs = []
    for k in range(40):
        s = sensor.sense(_truth([np.array([1.0, 2.0]) + k * T * v], time=k * T), np.zeros(2), 0.0)
        errs.append(float(np.hypot(*(s.velocities[0] - v))) if s.windows[0] == window else np.nan)
    bound = velocity_error(MotionModel("acceleration", 0.0), noise, window, T)
    assert bound == pytest.approx(2 * noise / (window * T))
    assert np.nanmax(errs) <= bound
    assert np.nanmax(errs) > 0.3 * bound  # the noise is real
    exact = Sensor(SensorConfig(window=window))
    for k in range(6):
        s = exact.sense(_truth([k * T * v], time=k * T), np.zeros(2), 0.0)
    np.testing.assert_allclose(s.velocities[0], v, atol=1e-12)


def test_a_person_leaving_the_view_is_forgotten():
    sensor = Sensor(SensorConfig(range=2.0))
    for k in range(4):
        sensor.sense(_truth([[1.0 + 0.1 * k, 0.0]], time=k * T), np.zeros(2), 0.0)
    assert sensor.last.windows[0] == 3
    sensor.sense(_truth([[3.0, 0.0]], time=0.4), np.zeros(2), 0.0)
    assert len(sensor.last.ids) == 0
    s = sensor.sense(_truth([[1.0, 0.0]], time=0.5), np.zeros(2), 0.0)
    assert s.windows[0] == 0 and not s.velocities.any()  # seen once again: no velocity
    (p,) = sensor.beliefs(MotionModel("acceleration", 0.5, 2.0), T)
    assert p.widening[1] == pytest.approx(2.0 + 0.5 * 0.5 * T)  # its velocity error is the speed bound


# ---------------------------------------------------------------------------- the declared model
@pytest.mark.parametrize("window", [1, 3, 5])
@pytest.mark.parametrize("a", [0.25, 1.0])
def test_widening_bounds_every_path_of_bounded_acceleration(window, a):
    """The worst case: velocity changes of a·T every step in one direction, measured with the largest noise."""
    rng = np.random.default_rng(window)
    model = MotionModel("acceleration", a, 2.0)
    noise = 0.03
    for trial in range(50):
        n = 30 + window
        dirs = rng.normal(size=(n, 2))
        dirs /= np.hypot(*dirs.T)[:, None]
        if trial % 2:  # the adversary: one direction, full bound
            dirs[:] = dirs[0]
        v = np.cumsum(a * T * dirs, axis=0) + rng.uniform(-1, 1, 2)
        p = np.vstack([np.zeros(2), np.cumsum(T * v, axis=0)])  # p[k]: the position at k·T
        k0 = window
        e0 = rng.uniform(-1, 1, 2)
        e1 = rng.uniform(-1, 1, 2)
        e0 *= noise / np.hypot(*e0)
        e1 *= noise / np.hypot(*e1)
        meas_now, meas_then = p[k0] + e0, p[k0 - window] + e1
        vhat = (meas_now - meas_then) / (window * T)
        r0, r1, r2 = widening(model, noise, window, T, float(np.hypot(*vhat)))
        for j in range(1, n - k0):
            tau = j * T
            off = float(np.hypot(*(p[k0 + j] - (meas_now + tau * vhat))))
            assert off <= r0 + tau * (r1 + tau * r2) + 1e-12


def test_widening_of_person_rows_is_at_the_end_of_the_following_interval():
    times = 1.0 + T * np.arange(1, 5)
    rho = widening_at(np.array([1.0]), np.array([[0.01, 0.2, 0.5]]), times)
    tau = times + T - 1.0
    np.testing.assert_allclose(rho[0], 0.01 + 0.2 * tau + 0.5 * tau**2)


def test_model_check_flags_people_who_leave_their_prediction_or_the_view():
    check = ModelCheck(2, memory=1.0)
    p = Person.estimate((0.0, 0.0), (1.0, 0.0), 0.3, 0.0, (0.0, 0.0, 0.25), ident=0)
    check.record((p,), 0.0)  # person 1 unsensed
    inside = check.check(CrowdTruth(0.5, np.array([[0.5, 0.06], [9, 9]]), np.zeros((2, 2)), np.full(2, 0.3)))
    assert inside[0]  # 0.06 ≤ ½·0.5·0.5²
    inside = check.check(CrowdTruth(0.5, np.array([[0.5, 0.07], [9, 9]]), np.zeros((2, 2)), np.full(2, 0.3)))
    assert not inside[0]
    np.testing.assert_array_equal(check.outside_recently(0.6), [True, True])
    assert not check.outside_recently(2.0).any()


def test_crowd_contacts_between_samples():
    """A person crossing the CoM's standing point between two samples is a contact at rest."""
    com = np.zeros((1, 6))
    cop = np.zeros((1, 2))
    starts = np.array([[[-0.5, 0.0]]])
    ends = np.array([[[0.5, 0.0]]])
    c = crowd_contacts(np.zeros(1), com, cop, T, 3.5, starts, ends, np.array([0.6]))
    assert c.contact[0] and not c.moving[0] and c.min_clearance[0] == pytest.approx(-0.6)
    far = crowd_contacts(np.zeros(1), com, cop, T, 3.5, starts + [0, 1.0], ends + [0, 1.0], np.array([0.6]))
    assert not far.contact[0] and far.min_clearance[0] == pytest.approx(0.4)
    assert c.first_cycle[0] == 0 and far.first_cycle[0] == -1
    two = crowd_contacts(  # clear in the first cycle, through the CoM in the second: the contact's cycle is 1
        np.array([0.0, T]),
        np.zeros((2, 6)),
        np.zeros((2, 2)),
        T,
        3.5,
        np.array([[[-2.0, 0.0]], [[-0.5, 0.0]]]),
        np.array([[[-1.5, 0.0]], [[0.5, 0.0]]]),
        np.array([0.6]),
    )
    assert two.contact[0] and two.first_cycle[0] == 1


def test_motion_model_and_crowd_config_name_bad_values():
    with pytest.raises(ValueError, match="model.kind"):
        MotionModel("jerk")
    with pytest.raises(ConfigError, match="crowd.density"):
        gym.make("wpg_gym/SafeWalk4-v0", crowd={"density": 3.0})
    with pytest.raises(ConfigError, match="crowd.density.*sparse"):
        gym.make("wpg_gym/SafeWalk4-v0", crowd={"density": "huge"})
    with pytest.raises(ConfigError, match="crowd.sensor.noise"):
        gym.make("wpg_gym/SafeWalk4-v0", crowd={"noise": -1})
    with pytest.raises(ValueError, match="unknown"):
        gym.make("wpg_gym/SafeWalk4-v0", crowd={"denisty": 0.1})
    env = gym.make("wpg_gym/SafeWalk4-v0", crowd={"density": "sparse"}).unwrapped
    assert env.crowd_cfg.density == 0.05


# ---------------------------------------------------------------------------- the levels
@pytest.mark.parametrize("env_id", ["wpg_gym/SafeWalk3-v0", "wpg_gym/SafeWalk4-v0"])
def test_levels_reset_step_and_keep_to_their_spaces(env_id):
    env = gym.make(env_id)
    obs, info = env.reset(seed=5)
    assert env.observation_space.contains(obs)
    assert info["n_people"] == (5 if env_id.endswith("3-v0") else 20)
    for _ in range(5):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and np.isfinite(r)
        for key in ("collision_outside_model", "collision_moving_in_model", "people_sensed", "people_in_model"):
            assert key in info
        if term:
            break


@pytest.mark.parametrize("density", [0.05, 0.1, 0.2, 0.3])
def test_room_density_presets_fill_the_room(density):
    env = gym.make("wpg_gym/SafeWalk4-v0", crowd={"density": density}).unwrapped
    _, info = env.reset(seed=1)
    area = env.crowd_cfg.room_size**2
    assert abs(info["n_people"] - density * area) <= max(1, 0.1 * density * area)
    assert len(env.scene_drawn.statics) >= 5 and len(env.scene_drawn.walls) == 4


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_pinned_scenarios_reset_and_step(name):
    env = gym.make("wpg_gym/SafeWalk4-v0", crowd={"scene": name}).unwrapped
    env.reset(seed=0)
    assert len(env.crowd) >= 3
    for _ in range(3):
        env.step(np.array([1.0, 0.0, 0.0]))


_HASH_SCRIPT = """
import hashlib, sys, numpy as np, gymnasium as gym, wpg_gym
h = hashlib.sha256()
for env_id, kw in [("wpg_gym/SafeWalk3-v0", {}), ("wpg_gym/SafeWalk4-v0", {"crowd": {"noise": 0.02}}),
                   ("wpg_gym/SafeWalk4-v0", {"crowd": {"scene": "corridor"}})]:
    env = gym.make(env_id, **kw)
    env.action_space.seed(7)
    obs, _ = env.reset(seed=11)
    h.update(obs.tobytes())
    for _ in range(6):
        obs, r, te, tr, info = env.step(env.action_space.sample())
        h.update(obs.tobytes()); h.update(np.float64(r).tobytes())
        h.update(env.unwrapped.crowd.positions.tobytes())
        if te or tr:
            obs, _ = env.reset(seed=12)
print(h.hexdigest())
"""


def test_levels_reproduce_bit_for_bit_in_a_fresh_process():
    runs = [
        subprocess.run([sys.executable, "-c", _HASH_SCRIPT], capture_output=True, text=True, check=True).stdout
        for _ in range(2)
    ]
    assert runs[0] == runs[1] and len(runs[0].strip()) == 64


def test_seeds_give_different_scenes():
    env = gym.make("wpg_gym/SafeWalk4-v0").unwrapped
    env.reset(seed=1)
    a = env.crowd.positions.copy()
    env.reset(seed=2)
    assert a.shape != env.crowd.positions.shape or not np.allclose(a, env.crowd.positions)


def test_compiled_and_numpy_engines_agree_in_a_crowd():
    """The same certified footsteps and CoM paths on seeded crowd rollouts (people widened, path rows on)."""

    def rollout(engine):
        env = gym.make("wpg_gym/SafeWalk4-v0", crowd={"density": 0.1, "noise": 0.01}, mpc={"engine": engine})
        env.action_space.seed(3)
        env.reset(seed=4)
        out = []
        for _ in range(12):
            _, _, te, tr, info = env.step(env.action_space.sample())
            u = env.unwrapped
            out.append(np.concatenate([np.nan_to_num(u.last_report.certified, nan=9.0), u.last_outcome.com.ravel()]))
            if te or tr:
                break
        return out

    a, b = rollout("compiled"), rollout("numpy")
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, atol=1e-9)


def test_crowd_info_is_json_serialisable():
    env = gym.make("wpg_gym/SafeWalk4-v0")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(3))
    json.dumps({k: v for k, v in info.items() if k != "filter"}, default=float)


def _escape(env, behind: bool) -> np.ndarray:
    """A policy that walks out of a path towards +y, away from the person (``benchmarks/escape.py``'s
    ``escape``): it turns at full stride, 0.4 rad a step, to face +y, forwards from a person behind and
    backwards (to face −y) from one head-on, each left step at its widest until it has turned π/4."""
    f = env.filter
    yaw = float(f.feet.of(f.support)[2])
    sign = 1.0 if behind else -1.0
    turn = sign * math.pi / 2 - yaw
    a = np.array([sign, -1.0, float(np.clip(turn / 0.4, -1, 1))])
    if f.support == "right" and sign * yaw < math.pi / 4:
        a[1] = 1.0
    return a


#: (motion model, speed (m/s), seconds away): the closest each model gets the robot out (docs/crowds.md)
_ESCAPES = [("none", v, 6.0) for v in (0.25, 0.5, 1.0)] + [("acceleration", v, 8.0) for v in (0.25, 0.5, 1.0)]


@pytest.mark.parametrize("behind", [False, True], ids=["head-on", "from-behind"])
@pytest.mark.parametrize("model, speed, seconds", _ESCAPES)
def test_a_standing_robot_steps_out_of_a_persons_path(model, speed, seconds, behind):
    """A person walks straight at the standing robot, ``seconds`` away: a policy that walks away along an
    arc is certified step after step and leaves the path (its CoM 0.75 m off it) before contact.

    The closest starts per model. Unfiltered, this policy takes the biped 5.3 s to get 0.75 m out: a person
    at 1 m/s 4 s away (3.4 s from contact) touches it whatever it does. At 0.25 and 0.5 m/s 4 s away it
    escapes unfiltered only by walking away as fast as the person comes, which no plan that ends at rest
    within one step can certify. With the exact model ("none") the robot gets out from 6 s away; under the
    acceleration model (a_max 0.25 m/s²) the person's disc grows by up to 0.61 m over a plan (0.41 m once
    walking, whose plans end 9 samples after their landing), and the robot gets out from 8 s away."""
    env = gym.make("wpg_gym/SafeWalk4-v0", crowd={"model": model}).unwrapped
    d = seconds * speed
    person = PersonSpec(
        (-d if behind else d, 0.0), (), 0.3, speed, "straight", velocity=(speed if behind else -speed, 0)
    )
    env.reset(seed=0, options={"scene": CrowdScene(np.array([8.0, 0.0]), (), (), (person,))})
    band = 0.3 + env.robot.robot_radius + env.robot.safety_margin
    for _ in range(20):
        _, _, term, _, info = env.step(_escape(env, behind))
        assert not info["collision"]
        if abs(env.filter.com[3]) > band + 0.1:
            break
    assert abs(env.filter.com[3]) > band + 0.1
    # out of the way before the person reached it: the person has not passed the robot's CoM yet
    ahead = (env.crowd.positions[0, 0] - env.filter.com[0]) * (-1 if behind else 1)
    assert ahead > 0.0


def test_a_person_at_1_m_s_4_s_away_touches_even_an_unfiltered_escape():
    """The physical limit under the stepping-out test: 4 s away at 1 m/s (3.4 s from contact), the biped,
    which needs 5.3 s to get its CoM 0.75 m out, is touched while it walks, with no filter in the way."""
    env = gym.make("wpg_gym/SafeWalk4-v0", safety_filter="none").unwrapped
    person = PersonSpec((4.0, 0.0), (), 0.3, 1.0, "straight", velocity=(-1.0, 0))
    env.reset(seed=0, options={"scene": CrowdScene(np.array([8.0, 0.0]), (), (), (person,))})
    for _ in range(10):
        _, _, term, _, info = env.step(_escape(env, False))
        if term:
            break
    assert info["collision_moving"]


def test_render_shows_the_truth_and_what_was_sensed():
    env = gym.make("wpg_gym/SafeWalk4-v0", render_mode="rgb_array", crowd={"fov": 2.0}).unwrapped
    env.reset(seed=2)
    frame = env.render()
    assert frame.shape == (640, 640, 3)
    assert {"people", "sensed", "static"} <= env._renderer.shown
    scene = env._scene()
    assert len(scene.sensed) == len(env.beliefs) < len(env.crowd)  # a narrow view: some people unknown
    assert len(scene.obstacles) == len(env.static_obstacles) + len(env.crowd)  # every true person drawn


@pytest.mark.parametrize("env_id", ["wpg_gym/SafeWalk3-v0", "wpg_gym/SafeWalk4-v0"])
def test_crowd_levels_pass_gymnasiums_and_sb3s_checks(env_id):
    from gymnasium.utils.env_checker import check_env

    check_env(gym.make(env_id).unwrapped, skip_render_check=True)
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3.check_env(gym.make(env_id).unwrapped)


def test_the_crowd_env_pickles_and_its_twins_step_as_the_original():
    """navground's world does not pickle: the crowd rebuilds it, with each engine person's heading and velocity."""
    import copy
    import pickle

    env = gym.make("wpg_gym/SafeWalk4-v0", crowd={"regoal_rate": 0.5}).unwrapped
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.array([1.0, 0.0, 0.0]))
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    for _ in range(6):
        a = np.array([0.5, 0.2, 0.1])
        obs = env.step(a)[0]
        for t in twins:
            np.testing.assert_array_equal(t.step(a)[0], obs)
            np.testing.assert_array_equal(t.crowd.positions, env.crowd.positions)


def test_the_freeze_radius_of_a_standing_person_grows_with_the_declared_acceleration():
    """A standing robot 1.1 m from a standing person is certified no step at a_max 0.25 (any of 75 proposals,
    either foot: a plan from standing lasts 2.2 s, over which the person may close ½·a·t² ≈ 0.61 m), and is at
    1.3 m, ahead or beside, or at 1.1 m when the declared bound is 0.1 (docs/crowds.md's freeze-radius table:
    1.20 and 0.75 m ahead, the stop rows keeping no stop margin from a person)."""
    from wpg_gym.benchmark.freeze import can_step, crowd_fields

    assert not can_step(crowd_fields("0.25"), 1.1, 0.0)
    assert can_step(crowd_fields("0.25"), 1.3, 0.0)
    assert not can_step(crowd_fields("0.25"), 1.1, math.pi / 2)
    assert can_step(crowd_fields("0.25"), 1.3, math.pi / 2)
    assert can_step(crowd_fields("0.1"), 1.1, 0.0)
