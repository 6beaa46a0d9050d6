"""Passive safety with moving obstacles (formulation §5): contact only at rest.

Written as a user hits it: people head-on, crossing and overtaking at up to
2 m/s on pinned layouts, seeded SafeWalk2 episodes with goal-seeking and
forward-biased proposals. Every executed step is checked by the independent
audit (:mod:`wpg_gym.audit`: the CoM path rebuilt between samples, against
every obstacle at that very time), not by the constraint rows. And the
mechanisms behind it: plans that end at rest, fallbacks that reach rest,
stops kept off people's predicted paths, a between-sample margin that grows
with the relative speed, and no in-step QP failure from a bound 1 ulp off.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401
from wpg_gym.audit import REST_SPEED
from wpg_gym.avoidance import CollisionAvoidance
from wpg_gym.config import FilterConfig, MPCConfig
from wpg_gym.filter import MPCFilter
from wpg_gym.obstacles import Circle
from wpg_gym.qp import QPResult

TOL = 1e-9


def goal_seeking(obs: np.ndarray) -> np.ndarray:
    """Turn towards the goal and take the longest step: the greedy proposal."""
    gx, gy = obs[0], obs[1]
    ang = math.atan2(gy, gx)
    return np.array([max(0.0, math.cos(ang)), -1.0, float(np.clip(ang / 0.4, -1, 1))], dtype=np.float32)


def forward_biased(seed: int):
    rng = np.random.default_rng(seed)
    return lambda obs: np.clip(rng.normal([0.8, 0.0, 0.0], [0.4, 0.6, 0.4]), -1, 1).astype(np.float32)


def run_episode(env, policy, **reset):
    """Steps of one episode: (info, outcome) pairs, until it ends."""
    obs, _ = env.reset(**reset)
    out = []
    while True:
        obs, _, term, trunc, info = env.step(policy(obs))
        out.append((info, env.unwrapped.last_outcome))
        if term or trunc:
            return out


def moving_contacts(steps) -> list[float]:
    """CoM speeds of the steps whose audited path touched an obstacle while moving."""
    return [float(np.hypot(o.com[:, 1], o.com[:, 4]).max()) for info, o in steps if info["collision_moving"]]


# --------------------------------------------------------------------------- the user's cases
def test_head_on_person_from_the_issue_meets_a_robot_at_rest():
    """SafeWalk1, a person head-on at 0.5 m/s, the robot asked to walk straight at it."""
    env = gym.make("wpg_gym/SafeWalk1-v0")
    steps = run_episode(
        env,
        lambda obs: np.array([1.0, 0.0, 0.0], dtype=np.float32),
        seed=0,
        options={"obstacles": [(2.75, 0.05, 0.3, -0.5, 0.0)], "goal": (3.0, 0.0)},
    )
    assert moving_contacts(steps) == []
    info, o = steps[-1]
    if info["collision"]:  # the person walks into the robot: at rest (the audit's speed at the contact)
        assert info["collision_standing"]
        assert np.hypot(o.com[-1, 1], o.com[-1, 4]) < REST_SPEED


def pinned(kind: str, speed: float, offset: float) -> tuple[float, ...]:
    if kind == "head-on":
        return (3.0, offset, 0.3, -speed, 0.0)
    if kind == "crossing-left":
        return (1.0 + offset, 2.0, 0.3, 0.0, -speed)
    if kind == "crossing-right":
        return (1.0 + offset, -2.0, 0.3, 0.0, speed)
    return (-1.2, offset, 0.3, speed, 0.0)  # overtaking from behind


@pytest.mark.parametrize("speed", [0.25, 1.0, 2.5])
@pytest.mark.parametrize("kind", ["head-on", "crossing-left", "crossing-right", "overtaking"])
def test_pinned_people_never_touch_a_moving_robot(kind, speed):
    """People head-on, crossing and overtaking, up to the 2.5 m/s a pinned layout may hold: no contact while
    the CoM moves, between samples too.

    A crossing person's path does not pass through the start, so there is no
    contact at all; head-on and from behind the robot starts inside the path
    and may be walked into, at rest.
    """
    env = gym.make("wpg_gym/SafeWalk2-v0", max_episode_steps=40)
    for offset in (0.0, 0.4, 0.8):
        steps = run_episode(
            env, goal_seeking, seed=0, options={"obstacles": [pinned(kind, speed, offset)], "goal": (3.5, 0.0)}
        )
        assert moving_contacts(steps) == [], (kind, speed, offset)
        if kind.startswith("crossing"):
            assert not any(info["collision"] for info, _ in steps), (kind, speed, offset)
            assert min(info["min_clearance"] for info, _ in steps) >= -TOL


@pytest.mark.parametrize("policy", ["goal", "forward-biased"])
def test_safewalk2_sweep_no_contact_while_moving(policy):
    """Seeded SafeWalk2 episodes: zero contacts above 1 cm/s; at rest in at most one of them."""
    env = gym.make("wpg_gym/SafeWalk2-v0", max_episode_steps=40)
    at_rest = 0
    for seed in range(12):
        pol = goal_seeking if policy == "goal" else forward_biased(seed)
        steps = run_episode(env, pol, seed=100 + seed)
        assert moving_contacts(steps) == [], seed
        at_rest += any(info["collision_standing"] for info, _ in steps)
        assert not any(info["fell"] for info, _ in steps)
    assert at_rest <= 1


def converging(seed: int) -> list[tuple[float, ...]]:
    """2–5 people at 0.1–2.5 m/s aimed at one point near the start, reached 0.5–4 s in (a reviewer's attack)."""
    rng = np.random.default_rng(seed)
    point, t = rng.uniform([0.0, -0.5], [1.5, 0.5]), rng.uniform(0.5, 4.0)
    people = []
    for _ in range(int(rng.integers(2, 6))):
        speed, ang = rng.uniform(0.1, 2.5), rng.uniform(0.0, 2 * math.pi)
        v = -speed * np.array([math.cos(ang), math.sin(ang)])
        c = point - v * t + rng.normal(0.0, 0.1, 2)
        if np.hypot(*c) >= 0.7 and np.abs(c).max() < 19.0:  # the start must be clear of them
            people.append((float(c[0]), float(c[1]), 0.3, float(v[0]), float(v[1])))
    return people


def test_people_converging_on_the_robot_never_touch_it_while_moving():
    """People aimed at one point near the start: they often walk into the robot (13 of these 16 episodes),
    and later cycles of a step can be infeasible (54 cycles here; the robot then follows its committed plan
    to rest), but nothing touches it while it moves."""
    from agents.baselines import BASELINES

    env = gym.make("wpg_gym/SafeWalk2-v0", max_episode_steps=30)
    at_rest = 0
    for seed in range(16):
        policy = goal_seeking if seed % 2 else BASELINES["hostile"]()
        steps = run_episode(env, policy, seed=seed, options={"obstacles": converging(seed), "goal": (3.0, 0.0)})
        assert moving_contacts(steps) == [], seed
        assert not any(info["fell"] for info, _ in steps), seed
        at_rest += any(info["collision_standing"] for info, _ in steps)
    assert at_rest >= 1  # the attack is real: people do reach the robot (at rest)


# --------------------------------------------------------------------------- the mechanisms
def test_filter_horizon_covers_a_start_and_the_stop():
    c = FilterConfig()
    assert c.horizon == 22 and MPCFilter().mpc.N == 22
    with pytest.raises(ValueError, match=r"mpc.N: the filter needs a horizon of at least 22 .*got 16"):
        MPCFilter(mpc=MPCConfig(N=16))


def test_certified_plans_end_at_rest_over_the_landed_foot():
    f = MPCFilter()
    f.reset(obstacles=[Circle((1.2, 0.4), 0.2)])
    checked = 0
    for k in range(12):
        o = f.step((0.15, 0.19 if f.support == "right" else -0.19, 0.1 * (-1) ** k))
        for rec in o.records:
            if rec.plan is None:
                continue
            end = rec.plan.com[-1]
            assert np.abs(end[[1, 4]]).max() < TOL and np.abs(end[[2, 5]]).max() < TOL
            np.testing.assert_allclose(end[[0, 3]], rec.plan.cop[-1], atol=TOL, rtol=0)
            checked += 1
    assert checked > 80


def test_fallback_after_a_certified_start_reaches_rest():
    """A start from standing is certified, then every QP fails: the robot follows the plan to rest.

    With a 16-sample horizon and plans that end merely capturable, standing
    mode began one sample after the landing with the CoM at 0.26–0.30 m/s.
    """
    f = MPCFilter()
    real = f.mpc.backend.solve
    calls = [0]

    def solve(qp):
        calls[0] += 1
        if calls[0] == 1:
            return real(qp)
        return QPResult(None, "infeasible", False, 0, 0.0, math.inf, "test", "forced by the test")

    f.mpc.backend.solve = solve
    records = []
    for _ in range(4):
        records += f.step((0.2, 0.3 if f.support == "right" else -0.3, 0.0)).records
    standing = [r for r in records if r.standing]
    assert standing, "the plan must run out within four steps"
    speed = np.hypot(standing[0].com[1], standing[0].com[4])
    assert speed < 1e-6, speed
    assert max(np.hypot(r.com[1], r.com[4]) for r in standing) < 1e-6


def ray_distance(p: np.ndarray, origin: np.ndarray, v: np.ndarray) -> float:
    u = v / np.linalg.norm(v)
    s = max(0.0, float((p - origin) @ u))
    return float(np.linalg.norm(p - origin - s * u))


def test_stops_stay_off_a_crossing_persons_path():
    """Every accepted plan's stop is the full margin away from the person's future path, whenever
    the stop it replaced was (a stop already inside may not get deeper)."""
    f = MPCFilter()
    person = Circle((1.6, 1.5), 0.3, (0.0, -0.4))
    f.reset(obstacles=[person])
    av = f.mpc.avoidance
    margin = av.required(person) + float(av.margins((person,), f.mpc.T)[0]) + av.stop_margin
    committed = f.com[[0, 3]].copy()
    checked = 0
    for _ in range(14):
        o = f.step((0.2, 0.19 if f.support == "right" else -0.19, 0.0))
        for rec in o.records:
            if rec.plan is None:
                continue
            origin = np.asarray(person.position(rec.time))
            stop = rec.plan.com[-1][[0, 3]]
            before = ray_distance(committed, origin, np.asarray(person.velocity))
            assert ray_distance(stop, origin, np.asarray(person.velocity)) >= min(margin, before) - 1e-7
            committed = stop
            checked += 1
    assert checked > 50


@pytest.mark.parametrize("speed", [0.0, 0.5, 1.0, 2.4])
def test_between_sample_margin_covers_the_chord(speed):
    """Two samples at d + δ_i, V·T apart (V = person speed + robot speed): the chord stays outside d + δ."""
    av = CollisionAvoidance()
    ob = Circle((0.0, 0.0), 0.3, (speed, 0.0))
    d = av.required(ob)
    delta = float(av.margins((ob,), 0.1)[0])
    if speed == 0.0:
        assert delta == av.delta  # static obstacles keep δ
        return
    chord = 0.1 * (speed + av.robot_speed)
    mid = math.sqrt((d + delta) ** 2 - (chord / 2) ** 2)
    assert mid >= d + av.delta - 1e-12
    # about (V·T)²/(8d): 11 mm at a relative 2.4 m/s, 17 mm with the robot's 0.6 added
    assert delta - av.delta == pytest.approx(chord**2 / (8 * d), rel=0.02)


def test_random_proposals_never_fail_inside_a_step():
    """SafeWalk1, random proposals, 100 seeded episodes: no in-step QP failure, every landing in its box,
    no collision (audited between samples), no fall.

    A certified footstep 1 ulp outside the kinematic box (Δy = −0.18999999999999997) once pinned
    an empty box for the rest of its step: 7 infeasible cycles and a stop with no obstacle near.
    """
    env = gym.make("wpg_gym/SafeWalk1-v0", max_episode_steps=30)
    r = env.unwrapped.robot
    steps = 0
    for seed in range(100):
        env.reset(seed=seed)
        env.action_space.seed(seed)
        while True:
            _, _, term, trunc, info = env.step(env.action_space.sample())
            rep = env.unwrapped.last_report
            steps += 1
            assert rep.infeasible_cycles == 0, (seed, steps, rep.status)
            assert not info["collision"] and not info["fell"], (seed, steps, info["min_clearance"])
            c = rep.certified
            if not np.isnan(c).any() and not rep.swapped_foot:
                left = rep.swing_foot == "left"
                lo, hi = (r.step_y_min, r.step_y_max) if left else (-r.step_y_max, -r.step_y_min)
                assert r.step_x_min <= c[0] <= r.step_x_max and lo <= c[1] <= hi, (seed, c.tolist())
            if term or trunc:
                break
    assert steps > 2000
