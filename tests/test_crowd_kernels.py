"""The crowd's numba kernels (wpg_gym.compiled.crowd_kernels) against their numpy references."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401
from wpg_gym.compiled import crowd_kernels as ck
from wpg_gym.crowd.audit import ModelCheck
from wpg_gym.crowd.people import Crowd, CrowdTruth, PersonSpec
from wpg_gym.crowd.prediction import MotionModel
from wpg_gym.crowd.sensing import Sensor, SensorConfig, in_view
from wpg_gym.obstacles import Circle, ObstacleSet, Wall


def _sf_crowd(rng: np.random.Generator, robot_visible: bool, accel: float | None) -> Crowd:
    P = 12
    specs = []
    for i in range(P):
        goals = () if i % 5 == 0 else ((float(rng.uniform(-4, 4)), float(rng.uniform(-4, 4))),)
        specs.append(
            PersonSpec(
                position=(float(rng.uniform(-4, 4)), float(rng.uniform(-4, 4))),
                velocity=(float(rng.uniform(-0.4, 0.4)), float(rng.uniform(-0.4, 0.4))),  # within the cap
                radius=float(rng.uniform(0.2, 0.3)),
                speed=float(rng.uniform(0.5, 1.5)),
                behavior="SocialForce",
                goals=goals,
                sees_robot=bool(i % 3),
                max_accel=accel,
            )
        )
    statics = [Circle((1.0, -1.0), 0.4), Circle((-2.0, 2.5), 0.3)]
    walls = [Wall((0.0, -5.0), (0.0, 1.0)), Wall((5.0, 0.0), (-1.0, 0.0))]
    return Crowd(specs, statics, walls, robot_visible=robot_visible, rng=np.random.default_rng(0))


@pytest.mark.parametrize("robot_visible", [True, False])
@pytest.mark.parametrize("accel", [None, 0.5])
def test_social_force_kernel_equals_numpy(robot_visible: bool, accel: float | None) -> None:
    rng = np.random.default_rng(7)
    for _ in range(20):
        crowd = _sf_crowd(rng, robot_visible, accel)
        robot = rng.uniform(-3, 3, 2)
        ref = crowd._social_force(0.1, robot, np.zeros(2))
        got = crowd._social_force_compiled(0.1, robot, np.zeros(2))
        assert got.shape == ref.shape == (12, 2)
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)
        if accel is not None:  # the acceleration bound holds in both
            dv = np.hypot(*(got - crowd.velocities).T)
            assert (dv <= accel * 0.1 + 1e-12).all()


def test_compiled_crowd_steps_as_numpy() -> None:
    """Two crowds, one on the kernels, walk the same 60 cycles (goals reached and redrawn included)."""
    rng = np.random.default_rng(3)
    specs = [
        PersonSpec(
            position=(float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3))),
            speed=1.0,
            behavior="SocialForce",
            goals=((float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3))),),
            on_arrival="new",
            regoal_rate=0.2,
        )
        for _ in range(8)
    ]

    def sampler(r: np.random.Generator) -> tuple[float, float]:
        return float(r.uniform(-3, 3)), float(r.uniform(-3, 3))

    a = Crowd(specs, goal_sampler=sampler, rng=np.random.default_rng(1))
    b = Crowd(specs, goal_sampler=sampler, rng=np.random.default_rng(1), compiled=True)
    for k in range(60):
        robot = np.array([0.01 * k, 0.0])
        a.step(0.1, robot, np.array([0.1, 0.0]))
        b.step(0.1, robot, np.array([0.1, 0.0]))
    np.testing.assert_allclose(b.positions, a.positions, atol=1e-10)
    np.testing.assert_array_equal(np.isnan(b.goals), np.isnan(a.goals))
    assert (a._goal_index > 0).any()  # some arrived: the events were exercised


@pytest.mark.parametrize("fov", [2 * math.pi, 1.5])
def test_in_view_kernel_equals_numpy(fov: float) -> None:
    rng = np.random.default_rng(11)
    statics = (Circle((1.0, 0.5), 0.5), Circle((-1.5, -1.0), 0.3))
    for occlusion in (False, True):
        cfg = SensorConfig(range=4.0, fov=fov, occlusion=occlusion)
        for _ in range(20):
            pts = rng.uniform(-6, 6, (40, 2))
            eye, heading = rng.uniform(-1, 1, 2), float(rng.uniform(-4, 4))
            ref = in_view(pts, eye, heading, cfg, statics)
            occ_c = np.array([c.center for c in statics]) if occlusion else np.zeros((0, 2))
            occ_r = np.array([c.radius for c in statics]) if occlusion else np.zeros(0)
            got = ck.in_view(pts, eye, heading, cfg.range, cfg.fov, occ_c, occ_r)
            np.testing.assert_array_equal(got, ref)
            assert 0 < ref.sum() < 40  # in view and out of it both met


@pytest.mark.parametrize("noise", [0.0, 0.05])
def test_compiled_sensor_tracks_as_numpy(noise: float) -> None:
    """Sensors on the numpy reference and on the kernels give the same estimates and beliefs."""
    cfg = SensorConfig(range=3.0, fov=2.5, noise=noise, window=3, occlusion=True)
    statics = (Circle((0.5, 0.5), 0.4),)
    a = Sensor(cfg, np.random.default_rng(5))
    b = Sensor(cfg, np.random.default_rng(5), compiled=True)
    rng = np.random.default_rng(2)
    pos = rng.uniform(-4, 4, (15, 2))
    vel = rng.uniform(-1, 1, (15, 2))
    radii = np.full(15, 0.25)
    model = MotionModel("acceleration", 0.5)
    seen_counts = set()
    for k in range(40):
        pos = pos + 0.1 * vel
        truth = CrowdTruth(0.1 * k, pos.copy(), vel.copy(), radii)
        sa = a.sense(truth, np.zeros(2), 0.3 * k, statics)
        sb = b.sense(truth, np.zeros(2), 0.3 * k, statics)
        np.testing.assert_array_equal(sb.ids, sa.ids)
        np.testing.assert_array_equal(sb.windows, sa.windows)
        np.testing.assert_allclose(sb.positions, sa.positions, atol=1e-15)
        np.testing.assert_allclose(sb.velocities, sa.velocities, rtol=1e-12, atol=1e-12)
        assert a.beliefs(model, 0.1) == b.beliefs(model, 0.1)
        seen_counts.add(len(sa.ids))
    assert len(seen_counts) > 2  # people came and went


def test_compiled_model_check_as_numpy() -> None:
    rng = np.random.default_rng(4)
    P = 10
    a, b = ModelCheck(P, memory=1.0), ModelCheck(P, memory=1.0, compiled=True)
    sensor = Sensor(SensorConfig(range=3.0), np.random.default_rng(0))
    model = MotionModel("acceleration", 0.3)
    pos = rng.uniform(-3, 3, (P, 2))
    vel = rng.uniform(-1, 1, (P, 2))
    outside = 0
    for k in range(50):
        vel = vel + rng.uniform(-0.06, 0.06, (P, 2))  # some beyond a_max·T = 0.03
        pos = pos + 0.1 * vel
        truth = CrowdTruth(0.1 * k, pos.copy(), vel.copy(), np.full(P, 0.25))
        ia, ib = a.check(truth), b.check(truth)
        np.testing.assert_array_equal(ib, ia)
        outside += int((~ia).sum())
        sensor.sense(truth, np.zeros(2), 0.0)
        beliefs = sensor.beliefs(model, 0.1)
        a.record(beliefs, truth.time)
        b.record(beliefs, truth.time)
        np.testing.assert_array_equal(b.last_outside, a.last_outside)
    assert outside > 0


def test_crowd_level_rollout_same_on_kernels_and_numpy() -> None:
    """SafeWalk4 (30 people, every behaviour) with the crowd on its kernels or on numpy: the same episode."""
    envs = []
    for compiled in (True, False):
        env = gym.make("wpg_gym/SafeWalk4-v0", crowd={"density": 0.3})
        env.reset(seed=5)
        u = env.unwrapped
        assert u.crowd.compiled and u.sensor.compiled and u.model_check.compiled  # the default with numba
        u.crowd.compiled = u.sensor.compiled = u.model_check.compiled = compiled
        env.action_space.seed(0)
        envs.append(env)
    acts = [envs[0].action_space.sample() for _ in range(12)]
    for a in acts:
        (oa, ra, ta, _, ia), (ob, rb, tb, _, ib) = (e.step(a) for e in envs)
        np.testing.assert_allclose(oa, ob, atol=1e-9)
        np.testing.assert_allclose(envs[0].unwrapped.crowd.positions, envs[1].unwrapped.crowd.positions, atol=1e-9)
        assert ia["people_sensed"] == ib["people_sensed"] and ia["people_in_model"] == ib["people_in_model"]
        if ta or tb:
            break


def test_the_disturbance_twin_changes_nothing_and_measures_a_visible_robot() -> None:
    """measure_disturbance walks a twin crowd: the episode is the same; people who do not see the robot
    walk exactly the twin's paths; people who see it (SafeWalk4's default) walk other paths."""
    acts = np.random.default_rng(0).uniform(-1, 1, (10, 3)).astype(np.float32)

    def run(crowd: dict) -> tuple[list, dict]:
        env = gym.make("wpg_gym/SafeWalk4-v0", crowd={"density": 0.3, **crowd})
        obs = [env.reset(seed=2)[0]]
        info = {}
        for a in acts:
            o, _, term, trunc, info = env.step(a)
            obs.append(o)
            if term or trunc:
                break
        return obs, info

    plain, _ = run({})
    measured, info = run({"measure_disturbance": True})
    assert len(plain) == len(measured) and all(np.array_equal(a, b) for a, b in zip(plain, measured, strict=True))
    assert info["people_path"] > 0 and info["people_path"] != info["people_path_alone"]
    _, blind = run({"measure_disturbance": True, "robot_visible": False})
    assert blind["people_path"] == blind["people_path_alone"] > 0


def test_a_crowd_setting_on_safewalk3_keeps_the_level_s_own() -> None:
    """A user's crowd={...} is applied over the level's fields: SafeWalk3 stays CrowdNav's (invisible robot,
    5 people, people who change velocity at once) with a narrower view."""
    cfg = gym.make("wpg_gym/SafeWalk3-v0", crowd={"fov": 2.0}).unwrapped.crowd_cfg
    assert (cfg.fov, cfg.robot_visible, cfg.n_people, cfg.density, cfg.people_max_accel) == (
        2.0,
        False,
        (5, 5),
        None,
        None,
    )
    assert gym.make("wpg_gym/SafeWalk3-v0", crowd={"robot_visible": True}).unwrapped.crowd_cfg.robot_visible
    env = gym.make("wpg_gym/SafeWalk3-v0", crowd={"measure_disturbance": True})
    env.reset(seed=0)
    for _ in range(5):
        *_, info = env.step(np.zeros(3, dtype=np.float32))
    assert info["people_path"] == info["people_path_alone"] > 0  # invisible: the people walk as without it


def test_safewalk_scene_fields_are_refused_on_the_crowd_levels_and_training_takes_crowd() -> None:
    from agents.config import TrainConfig
    from wpg_gym.config import ConfigError

    with pytest.raises(ConfigError, match=r"config\.n_people: .* set crowd\.n_people"):
        gym.make("wpg_gym/SafeWalk4-v0", config={"n_people": [1, 1]})
    gym.make("wpg_gym/SafeWalk4-v0", config={"goal_radius": 0.4, "w_progress": 2.0})  # read: accepted
    cfg = TrainConfig(env_id="wpg_gym/SafeWalk3-v0", crowd={"fov": 2.0})
    assert cfg.crowd_settings().fov == 2.0 and not cfg.crowd_settings().robot_visible  # over the level's
    for bad, named in (
        ({"env_id": "wpg_gym/SafeWalk4-v0", "crowd": {"densty": 0.1}}, "train.crowd"),
        ({"env_id": "wpg_gym/SafeWalk4-v0", "crowd": {"n_obs_people": 4}}, "train.crowd.n_obs_people"),
        ({"env_id": "wpg_gym/SafeWalk1-v0", "crowd": {"density": 0.1}}, "train.crowd: only the crowd levels"),
        ({"env_id": "wpg_gym/SafeWalk4-v0", "env_config": {"n_static": [1, 2]}}, "train.env_config.n_static"),
    ):
        with pytest.raises(ConfigError, match=named):
            TrainConfig(**bad)


def test_an_obstacle_set_holds_its_objects_values_and_reads_as_they_do() -> None:
    """ObstacleSet's arrays are the objects' own floats: the sensor's people and a set built from objects
    agree, and the avoidance task's distances and the model check read the same from either."""
    from wpg_gym.avoidance import CollisionAvoidance
    from wpg_gym.obstacles import ObstacleSet, Person

    rng = np.random.default_rng(7)
    P = 9
    sensor = Sensor(SensorConfig(range=4.0, noise=0.02), np.random.default_rng(1))
    model = MotionModel("acceleration", 0.3)
    checks = [ModelCheck(P, memory=0.5) for _ in range(2)]
    pos, vel = rng.uniform(-3, 3, (P, 2)), rng.uniform(-1, 1, (P, 2))
    discs = (Circle((1.0, 2.0), 0.3), Wall((0.0, -5.0), (0.0, 1.0)), Circle((0.0, 3.0), 0.2, (0.1, 0.0)))
    statics = ObstacleSet.of(discs)
    av = CollisionAvoidance()
    for k in range(20):
        pos = pos + 0.1 * vel
        truth = CrowdTruth(0.1 * k, pos.copy(), vel.copy(), np.full(P, 0.25))
        sensor.sense(truth, np.zeros(2), 0.0)
        people = sensor.beliefs(model, 0.1)
        assert all(isinstance(p, Person) for p in people)
        every = ObstacleSet.join(statics, people)
        again = ObstacleSet.of(tuple(every))  # from the objects
        for f in ObstacleSet._FIELDS:
            np.testing.assert_array_equal(getattr(every, f), getattr(again, f))
        for got, want in zip(av.distances(every, 0.1), av.distances(tuple(every), 0.1), strict=True):
            np.testing.assert_array_equal(got, want)
        checks[0].record(people, truth.time)
        checks[1].record(tuple(people), truth.time)
        np.testing.assert_array_equal(checks[0]._rows, checks[1]._rows)
        np.testing.assert_array_equal(checks[0].last_outside, checks[1].last_outside)
        assert len(checks[0]._times) <= 6  # the last 0.5 s only


def test_the_crowd_observation_kernel_equals_the_numpy_layout() -> None:
    """SafeWalk4's observation from the compiled kernel (statics, walls' points and sensed people as arrays)
    is the numpy layout's, bit for bit, along a seeded rollout."""
    env = gym.make("wpg_gym/SafeWalk4-v0", crowd={"density": 0.3})
    env.reset(seed=3)
    env.action_space.seed(3)
    u = env.unwrapped
    assert u._compiled
    for _ in range(15):
        obs, *_, term, trunc, _ = env.step(env.action_space.sample())
        u._compiled = False
        ref = u._obs()
        u._compiled = True
        np.testing.assert_array_equal(obs, ref)
        if term or trunc:
            env.reset()


def test_compiled_crowd_contacts_as_numpy() -> None:
    """crowd_contacts' kernel gives the numpy reference's clearances, contacts and first cycles, bit for bit."""
    from wpg_gym.crowd.audit import crowd_contacts

    rng = np.random.default_rng(11)
    n, P, T, w = 8, 12, 0.1, 3.5
    times = 0.1 * np.arange(n)
    com = np.zeros((n, 6))
    com[:, 0], com[:, 1], com[:, 3], com[:, 4] = 0.03 * np.arange(n), 0.3, 0.01 * np.arange(n), 0.1
    cop = com[:, [0, 3]] + rng.uniform(-0.05, 0.05, (n, 2))
    starts = rng.uniform(-1.0, 1.0, (n, P, 2))
    ends = starts + rng.uniform(-0.1, 0.1, (n, P, 2))
    required = np.full(P, 0.6)
    a = crowd_contacts(times, com, cop, T, w, starts, ends, required)
    b = crowd_contacts(times, com, cop, T, w, starts, ends, required, compiled=True)
    assert a.contact.any() and not a.contact.all()
    for f in ("min_clearance", "contact", "moving", "first_cycle"):
        np.testing.assert_array_equal(getattr(b, f), getattr(a, f))
    assert b.contact_speed == a.contact_speed


def test_model_check_in_one_kernel_call_as_check_then_record() -> None:
    """ModelCheck.check_record on the kernels: the numpy check then record, the same rows and answers."""
    rng = np.random.default_rng(5)
    P = 10
    a, b = ModelCheck(P, memory=1.0), ModelCheck(P, memory=1.0, compiled=True)
    sensor = Sensor(SensorConfig(range=3.0), np.random.default_rng(0))
    model = MotionModel("acceleration", 0.3)
    pos, vel = rng.uniform(-3, 3, (P, 2)), rng.uniform(-1, 1, (P, 2))
    for k in range(60):  # the buffer fills and is compacted several times
        vel = vel + rng.uniform(-0.06, 0.06, (P, 2))
        pos = pos + 0.1 * vel
        truth = CrowdTruth(0.1 * k, pos.copy(), vel.copy(), np.full(P, 0.25))
        sensor.sense(truth, np.zeros(2), 0.0)
        beliefs = sensor.beliefs(model, 0.1)
        ia = a.check(truth)
        a.record(beliefs, truth.time)
        np.testing.assert_array_equal(b.check_record(truth, beliefs), ia)
        np.testing.assert_array_equal(b.last_outside, a.last_outside)
        np.testing.assert_array_equal(b._rows, a._rows)
        np.testing.assert_array_equal(b._times, a._times)


def test_py_hypot_is_python_s_math_hypot_bit_for_bit() -> None:
    """The kernels' py_hypot is CPython's math.hypot, not libm's hypot (which differs in the last bit now and
    then): random pairs over many scales, and the edge cases."""
    rng = np.random.default_rng(11)
    xs = np.concatenate([rng.normal(size=(20000, 2)) * s for s in (1e-300, 1e-8, 1e-3, 1.0, 7.0, 1e5, 1e300)])
    xs[::9, 1] = 0.0
    got = np.array([ck.py_hypot(x, y) for x, y in xs])
    ref = np.array([math.hypot(x, y) for x, y in xs.tolist()])
    np.testing.assert_array_equal(got, ref)
    assert (np.hypot(xs[:, 0], xs[:, 1]) != ref).any()  # libm's hypot is not it
    sub = 5e-324
    for x, y in [(0.0, 0.0), (-0.0, 3.0), (3.0, 4.0), (sub, sub), (sub, 0.0), (1e-310, 3e-310), (math.inf, math.nan)]:
        assert ck.py_hypot(x, y) == math.hypot(x, y)
    assert math.isnan(ck.py_hypot(1.0, math.nan)) and ck.py_hypot(-math.inf, 1.0) == math.inf


@pytest.mark.parametrize("noise", [0.0, 0.05])
@pytest.mark.parametrize("kind", ["acceleration", "speed"])
def test_sense_beliefs_as_sense_belief_arrays_and_join(noise: float, kind: str) -> None:
    """Sensor.sense_beliefs (one kernel call, without noise, for a model without speed in its widening)
    gives the sets that sense, belief_arrays and ObstacleSet.join give on numpy: the same arrays, the same
    objects, the same tracks."""
    cfg = SensorConfig(range=3.0, fov=2.5, noise=noise, window=3, occlusion=True)
    statics = (Circle((0.5, 0.5), 0.4),)
    prefix = ObstacleSet.of((*statics, Circle((-2.0, 1.0), 0.3), Wall((0.0, -5.0), (0.0, 1.0))))
    a = Sensor(cfg, np.random.default_rng(5))
    b = Sensor(cfg, np.random.default_rng(5), compiled=True)
    rng = np.random.default_rng(2)
    pos = rng.uniform(-4, 4, (15, 2))
    vel = rng.uniform(-1, 1, (15, 2))
    radii = rng.uniform(0.2, 0.3, 15)
    model = MotionModel(kind, 0.5)
    seen_counts = set()
    for k in range(40):
        pos = pos + 0.1 * vel
        truth = CrowdTruth(0.1 * k - 0.3, pos.copy(), vel.copy(), radii)
        a.sense(truth, np.zeros(2), 0.3 * k, statics)
        ref = a.belief_arrays(model, 0.1)
        ref_joined = ObstacleSet.join(prefix, ref)
        got, joined = b.sense_beliefs(truth, np.zeros(2), 0.3 * k, statics, model, 0.1, prefix)
        for f in ObstacleSet._FIELDS:
            assert getattr(got, f).dtype == getattr(ref, f).dtype
            np.testing.assert_array_equal(getattr(got, f), getattr(ref, f))
            np.testing.assert_array_equal(getattr(joined, f), getattr(ref_joined, f))
        assert got.objects() == ref.objects() and len(got) == len(ref)
        assert joined.objects() == ref_joined.objects() and joined.plain == ref_joined.plain
        np.testing.assert_array_equal(b.last.ids, a.last.ids)
        np.testing.assert_array_equal(b.last.velocities, a.last.velocities)
        seen_counts.add(len(a.last.ids))
    assert len(seen_counts) > 2  # people came and went


def _square_goal(r: np.random.Generator) -> tuple[float, float]:
    return float(r.uniform(-3, 3)), float(r.uniform(-3, 3))


@pytest.mark.parametrize("accel", [None, 0.8])
def test_compiled_engine_crowd_steps_as_numpy_bit_for_bit(accel: float | None) -> None:
    """ORCA people among scripted ones (navground's puppets, moved the same on both paths) and a visible
    robot: the compiled step (rows_f32, engine_advance) gives navground the same float32 rows and takes the
    same velocities as the numpy one, so both crowds walk the same, exactly, through a pickling mid-walk;
    with an acceleration bound some of navground's changes are clamped. (Social-force people differ by
    ~1e-16 between the kernel and numpy, test_social_force_kernel_equals_numpy.)"""
    import pickle

    rng = np.random.default_rng(8)
    specs = [
        PersonSpec(
            position=(float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3))),
            speed=float(rng.uniform(0.6, 1.4)),
            behavior="curve" if i % 3 == 0 else "ORCA",
            velocity=(float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-0.5, 0.5))),
            turn_rate=0.4,
            goals=((float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3))),),
            on_arrival="new",
            regoal_rate=0.3,
            max_accel=accel,
        )
        for i in range(12)
    ]
    statics = [Circle((1.0, -1.0), 0.4)]
    walls = [Wall((0.0, -4.0), (0.0, 1.0))]
    a, b = (
        Crowd(specs, statics, walls, goal_sampler=_square_goal, rng=np.random.default_rng(1), compiled=c)
        for c in (False, True)
    )
    clamped = 0
    for k in range(80):
        if k == 40:
            a, b = pickle.loads(pickle.dumps(a)), pickle.loads(pickle.dumps(b))
        robot, robot_v = np.array([0.02 * k - 0.8, 0.3]), np.array([0.2, 0.0])
        before = b.velocities.copy()
        a.step(0.1, robot, robot_v)
        b.step(0.1, robot, robot_v)
        np.testing.assert_array_equal(b.positions, a.positions)
        np.testing.assert_array_equal(b.velocities, a.velocities)
        for ga, gb in zip(a._agent_list, b._agent_list):
            np.testing.assert_array_equal(gb.position, ga.position)
            np.testing.assert_array_equal(gb.velocity, ga.velocity)
        if accel is not None:
            dv = np.hypot(*(b.velocities - before).T)
            assert (dv <= accel * 0.1 + 1e-12).all()
            clamped += int((dv > accel * 0.1 - 1e-9).sum())
    assert (a._goal_index > 0).any()
    assert accel is None or clamped > 0
