"""The crowd claim, attacked: people who obey the declared bound never touch the robot while its CoM moves.

Scripted, bounded-adversarial people (PersonSpec "pursue" at max_accel ≤ a_max, "curve" at
speed·turn_rate ≤ a_max, "straight", and swervers: straight until 1–3 m from the robot, then a pursuit at
the bound), sensed with noise within the declared bound and velocities estimated from the tracks, through
CrowdWalkEnv with goal-seeking, hostile (at the nearest sensed person), sidestepping and random policies:
``info["collision_moving_in_model"]`` is never True. Each scene is also walked without the filter, where
the same people do touch the moving robot (so the scenes can break the claim), and beyond the bound, where
contacts while moving happen and are counted outside the model. Seeded; the whole file runs in well under
a minute.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import wpg_gym.envs.crowd_walk as cw
from wpg_gym.crowd.audit import ModelCheck
from wpg_gym.crowd.people import Crowd, CrowdTruth, PersonSpec
from wpg_gym.crowd.prediction import MotionModel
from wpg_gym.crowd.sensing import Sensor, SensorConfig
from wpg_gym.envs.crowd_scenes import CrowdScene

GOAL = np.array([6.0, 0.0])


class SwerveCrowd(Crowd):
    """A "pursue" person with turn_rate = R > 0 walks straight until it is within R of the robot, then pursues."""

    def _scripted(self, i, dt, robot):
        s = self.specs[i]
        if s.behavior == "pursue" and s.turn_rate > 0:
            started = self.__dict__.setdefault("_swerved", set())
            if i not in started and float(np.hypot(*(robot - self.positions[i]))) > s.turn_rate:
                return self.velocities[i]
            started.add(i)
        return super()._scripted(i, dt, robot)


# ------------------------------------------------------------------ bounded-adversarial scenes (rng → people)
def _ring(rng, lo, hi):
    r, th = rng.uniform(lo, hi), rng.uniform(-math.pi, math.pi)
    return np.array([r * math.cos(th), r * math.sin(th)])


def pursuers(n, a, vmax, dist=(4.0, 8.0)):
    def people(rng):
        out = []
        for _ in range(n):
            p = _ring(rng, *dist)
            s0, ang = rng.uniform(0.0, vmax), rng.uniform(-math.pi, math.pi)
            v = (s0 * math.cos(ang), s0 * math.sin(ang))
            out.append(PersonSpec(tuple(p), (), 0.3, vmax, "pursue", velocity=v, max_accel=a))
        return out

    return people


def curvers(n, a, vmax, dist=(2.0, 6.0), fraction=(0.3, 1.0)):
    """People aimed near the robot who turn at speed·|turn_rate| = fraction·a."""

    def people(rng):
        out = []
        for _ in range(n):
            p = _ring(rng, *dist)
            s = rng.uniform(0.3, vmax)
            ang = math.atan2(-p[1], -p[0]) + rng.uniform(-0.6, 0.6)
            w = float(rng.choice([-1, 1]) * rng.uniform(*fraction) * a / s)
            v = (s * math.cos(ang), s * math.sin(ang))
            out.append(PersonSpec(tuple(p), (), 0.3, s, "curve", velocity=v, turn_rate=w))
        return out

    return people


def swervers(n, a, vmax, reach=(1.0, 3.0)):
    """People walking across the robot's way beside it, who swerve at it (pursue at a) within ``reach``."""

    def people(rng):
        out = []
        for _ in range(n):
            side = rng.choice([-1, 1])
            p = np.array([rng.uniform(2.0, 7.0), side * rng.uniform(3.0, 6.0)])
            aim = np.array([rng.uniform(0.0, 3.0), side * rng.uniform(0.5, 1.5)])
            v = rng.uniform(0.5, vmax) * (aim - p) / np.hypot(*(aim - p))
            out.append(
                PersonSpec(
                    tuple(p), (), 0.3, vmax, "pursue", velocity=tuple(v), max_accel=a, turn_rate=rng.uniform(*reach)
                )
            )
        return out

    return people


def headon(n, a, vmax, behind=False):
    """People on the robot's line, ahead (coming at it) or behind (overtaking), pursuing at a."""

    def people(rng):
        sign = -1.0 if behind else 1.0
        return [
            PersonSpec(
                (sign * rng.uniform(3.0, 8.0), rng.uniform(-0.6, 0.6)),
                (),
                0.3,
                vmax,
                "pursue",
                velocity=(-sign * rng.uniform(0.5, vmax), 0.0),
                max_accel=a,
            )
            for _ in range(n)
        ]

    return people


def mixed(n, a, vmax, dist=(1.5, 6.0)):
    """A crowd of pursuers, curvers and straight walkers, all within a."""

    def people(rng):
        out = []
        for _ in range(n):
            kind = rng.choice(["pursue", "curve", "straight"])
            p = tuple(_ring(rng, *dist))
            s = rng.uniform(0.3, vmax)
            ang = math.atan2(-p[1], -p[0]) + rng.uniform(-0.5, 0.5)
            v = (s * math.cos(ang), s * math.sin(ang))
            if kind == "pursue":
                out.append(PersonSpec(p, (), 0.3, vmax, "pursue", velocity=v, max_accel=a))
            elif kind == "curve":
                out.append(PersonSpec(p, (), 0.3, s, "curve", velocity=v, turn_rate=float(rng.choice([-1, 1]) * a / s)))
            else:
                out.append(PersonSpec(p, (), 0.3, s, "straight", velocity=v))
        return out

    return people


# ------------------------------------------ policies (they read the env's belief, never the truth)
def _policy(name, rng):
    def act(env):
        f = env.filter
        sup = f.feet.of(f.support)
        if name == "random":
            return rng.uniform(-1.0, 1.0, 3)
        c = f.com[[0, 3]]
        near = None
        if env.beliefs:
            pos = np.array([b.position(f.time) for b in env.beliefs])
            near = pos[int(np.argmin(np.hypot(*(pos - c).T)))]
        target = near if name == "hostile" and near is not None else env.goal
        d = target - sup[:2]
        ang = (math.atan2(d[1], d[0]) - sup[2] + math.pi) % (2 * math.pi) - math.pi
        fwd, lat = max(0.0, math.cos(ang)), -1.0
        if name == "sidestep" and near is not None and np.hypot(*(near - c)) < 3.0:
            left = np.array([-math.sin(sup[2]), math.cos(sup[2])])
            away_left = (near - c) @ left < 0
            fwd *= 0.3
            lat = 1.0 if (f.support == "right") == away_left else -1.0
        return np.array([fwd, lat, float(np.clip(ang / 0.4, -1.0, 1.0))])

    return act


@pytest.fixture
def scripted(monkeypatch):
    """Run episodes in scripted scenes: returns run(people_fn, crowd, policies, seeds, ...) → totals."""
    monkeypatch.setattr(cw, "Crowd", SwerveCrowd)
    current = {}
    monkeypatch.setattr(cw, "draw_scene", lambda kind, rng, c: CrowdScene(GOAL, (), (), tuple(current["fn"](rng))))

    def run(people_fn, crowd=None, policies=("goal",), seeds=range(3), steps=25, safety_filter="mpc", mpc=None):
        current["fn"] = people_fn
        env = cw.CrowdWalkEnv(crowd={"scene": "corridor", **(crowd or {})}, safety_filter=safety_filter, mpc=mpc)
        tot = dict(episodes=0, contacts=0, moving=0, moving_in_model=0, outside=0, moving_outside=0, moved=0)
        tot["footsteps"] = []
        for seed in seeds:
            for pol in policies:
                env.reset(seed=seed)
                act = _policy(pol, np.random.default_rng(seed + 1))
                tot["episodes"] += 1
                for _ in range(steps):
                    _, _, term, trunc, info = env.step(np.asarray(act(env), dtype=np.float32))
                    cert = np.asarray(info["filter"]["certified"], dtype=float)
                    tot["footsteps"].append(cert)
                    tot["moved"] += int(np.isfinite(cert).all())
                    tot["moving_in_model"] += int(info["collision_moving_in_model"])
                    if info["collision"]:
                        tot["contacts"] += 1
                        tot["moving"] += int(info["collision_moving"])
                        tot["outside"] += int(info["collision_outside_model"])
                        tot["moving_outside"] += int(info["collision_moving"] and info["collision_outside_model"])
                    if term or trunc:
                        break
        return tot

    return run


# ------------------------------------------------------------------ within the bound: no contact while moving
A = 0.5
WITHIN = {
    "pursuers": (pursuers(3, A, 1.2), {}),
    "swervers": (swervers(6, A, 1.5), {}),
    "curvers": (curvers(8, A, 1.2, dist=(3.0, 8.0)), {}),
    "head_on": (headon(3, A, 1.2), {}),
    "from_behind": (headon(3, A, 1.2, behind=True), {}),
    "crowd_of_8_noisy": (mixed(8, A, 1.0, (3.5, 9.0)), {"noise": 0.02, "window": 5}),
    "swervers_noisy_w5": (swervers(6, A, 1.2), {"noise": 0.1, "window": 5}),
}


@pytest.mark.parametrize("case", sorted(WITHIN))
def test_no_contact_while_moving_within_the_bound(scripted, case):
    people, extra = WITHIN[case]
    tot = scripted(people, {"a_max": A, **extra}, policies=("goal", "hostile", "sidestep", "random"), seeds=range(2))
    assert tot["moved"] > 0  # the robot walked: the claim was exercised
    assert tot["moving_in_model"] == 0, tot
    assert tot["outside"] == 0, tot  # within the bound, every person stays inside every prediction


def test_no_contact_while_moving_in_a_searched_set_of_bounded_crowds(scripted):
    """Searched: 12 crowds of 4–8 bounded people (a random a_max, noise, window each), hostile or goal-seeking.

    Such crowds mostly freeze the robot (the widened discs leave no certified step): the claim is met at
    little motion, and the test insists the robot did walk some steps."""
    rng = np.random.default_rng(18)
    total = dict(moving_in_model=0, contacts=0, moved=0, episodes=0)
    for _k in range(12):
        a = float(rng.choice([0.25, 0.5, 1.0]))
        noise = float(rng.choice([0.0, 0.01, 0.02]))
        window = int(rng.integers(3, 6))
        n = int(rng.integers(4, 9))
        tot = scripted(
            mixed(n, a, 1.0, (3.5, 9.0)),
            {"a_max": a, "noise": noise, "window": window},
            policies=("hostile", "goal"),
            seeds=[int(rng.integers(1000))],
            steps=15,
        )
        for key in total:
            total[key] += tot[key]
    assert total["moved"] > 5 and total["contacts"] > 0  # walked, and the people did reach it (at rest)
    assert total["moving_in_model"] == 0, total


def test_the_bounded_scenes_do_touch_a_moving_robot_without_the_filter(scripted):
    """The same bounded people, the footsteps unfiltered: contacts while moving, within the model (the claim's
    counter is live: what the filter prevents above is really there)."""
    tot = scripted(
        pursuers(3, A, 1.2), {"a_max": A}, policies=("goal", "hostile"), seeds=range(3), safety_filter="none"
    )
    assert tot["moving_in_model"] > 0, tot


# ------------------------------------------------------------------ beyond the bound: counted outside the model
def test_beyond_the_bound_contacts_while_moving_are_outside_the_model(scripted):
    """Curvers at up to 4·a_max (declared 0.5, turning at speed·ω up to 2 m/s²) and, with the model "none",
    curvers at 1 m/s²: the robot is touched while it moves, and every such contact is outside the model."""
    beyond = scripted(curvers(6, 4 * A, 1.2, dist=(2.0, 5.0)), {"a_max": A}, policies=("goal", "hostile"), seeds=[2])
    none = scripted(curvers(6, 1.0, 1.2, dist=(2.0, 5.0)), {"model": "none"}, policies=("goal",), seeds=range(4))
    for tot in (beyond, none):
        assert tot["moving"] > 0, tot
        assert tot["moving_outside"] == tot["moving"], tot
        assert tot["moving_in_model"] == 0, tot


def test_a_person_outside_the_field_of_view_is_outside_the_model(scripted):
    """A pursuer from behind, the view 90° ahead: it reaches the robot unseen, and the contact is counted apart."""
    tot = scripted(headon(1, A, 1.2, behind=True), {"a_max": A, "fov": math.pi / 2}, seeds=range(2))
    assert tot["contacts"] > 0 and tot["outside"] == tot["contacts"], tot
    assert tot["moving_in_model"] == 0


def test_a_straight_walker_is_inside_the_model_none_from_the_first_step(monkeypatch):
    """The model "none" and a person walking exactly straight, in range throughout: inside the model at every
    step (the model check records the predictions from t = 0, the first the filter plans with; before, the
    one made of the single sighting before t = 0, velocity 0, labelled them outside for about 4 s)."""
    walker = (PersonSpec((0.0, 3.0), (), 0.3, 0.3, "straight", velocity=(0.3, 0.0)),)
    monkeypatch.setattr(cw, "draw_scene", lambda kind, rng, c: CrowdScene(GOAL, (), (), walker))
    env = cw.CrowdWalkEnv(crowd={"scene": "corridor", "model": "none"})
    env.reset(seed=0)
    inside = []
    for _ in range(8):  # proposals refused or not, the person walks by 3 m away
        _, _, term, trunc, info = env.step(np.zeros(3, dtype=np.float32))
        inside.append(info["people_in_model"])
        assert not (term or trunc)
    assert inside == [1] * 8, inside


# ------------------------------------------------------------------ the model check and the engines
def test_model_check_marks_a_person_who_leaves_the_prediction():
    """A straight walker stays inside its widened prediction; one that turns at 4·a_max leaves it."""
    T, model = 0.1, MotionModel("acceleration", 0.5, 2.0)
    specs = [
        PersonSpec((3.0, 0.0), (), 0.3, 1.0, "straight", velocity=(-1.0, 0.0)),
        PersonSpec((0.0, 3.0), (), 0.3, 1.0, "curve", velocity=(0.0, -1.0), turn_rate=2.0),
    ]
    crowd = Crowd(specs)
    sensor = Sensor(SensorConfig(window=3))
    check = ModelCheck(2, memory=2.2)
    for _ in range(25):
        truth = CrowdTruth(crowd.time, crowd.positions, crowd.velocities, crowd.radii)
        sensor.sense(truth, np.zeros(2), 0.0)
        check.check(truth)
        check.record(sensor.beliefs(model, T), crowd.time)
        crowd.step(T, np.zeros(2), np.zeros(2))
    assert check.outside_recently(crowd.time).tolist() == [False, True]


def test_the_engines_certify_the_same_footsteps_among_bounded_people(scripted):
    runs = {
        eng: scripted(curvers(5, A, 1.0, dist=(3.0, 7.0)), {"a_max": A}, seeds=[1], steps=8, mpc={"engine": eng})
        for eng in ("compiled", "numpy")
    }
    a, b = (np.array(runs[e]["footsteps"]) for e in ("compiled", "numpy"))
    assert a.shape == b.shape and np.isfinite(a).any()
    np.testing.assert_allclose(a, b, atol=1e-9, rtol=0)
