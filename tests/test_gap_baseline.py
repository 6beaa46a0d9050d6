"""The gap baseline: ray casting against inflated obstacles (free_length) and the heading it picks."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from agents.baselines import BASELINES, free_length, gap_policy
from wpg_gym.envs.safe_walk import obs_layout

_L = obs_layout()
RAYS = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [math.sqrt(0.5), math.sqrt(0.5)]])


def _row(x, y, r, vx=0.0, vy=0.0):
    return [x, y, r, vx, vy, 1.0]


def test_a_ray_stops_where_it_enters_the_inflated_disc():
    ob = np.array([_row(3.0, 0.0, 0.4)])
    free = free_length(RAYS, np.zeros(2), ob, np.zeros(2), np.array([0.0]), inflate=0.6)
    assert free[0] == pytest.approx(2.0)  # 3 − (0.4 + 0.6)
    assert np.isinf(free[1]) and np.isinf(free[2])  # sideways and backwards: clear
    # the diagonal ray passes at 3·sin45° = 2.12 > 1.0 from the centre: clear
    assert np.isinf(free[3])


def test_from_inside_only_the_rays_towards_the_centre_are_blocked():
    ob = np.array([_row(0.5, 0.0, 0.2)])  # inflated radius 0.8: the origin is inside
    free = free_length(RAYS, np.zeros(2), ob, np.zeros(2), np.array([0.0]), inflate=0.6)
    assert free[0] == 0.0 and free[3] == 0.0
    assert np.isinf(free[2])
    assert np.isinf(free[1])  # perpendicular: along = 0, not towards the centre


def test_a_moving_obstacle_also_blocks_where_it_will_be():
    # 3 m to the left, walking right (relative to a CoM at rest) at 2 m/s: in 1.5 s it is on the forward ray
    ob = np.array([_row(3.0, 3.0, 0.2, 0.0, -2.0)])
    now = free_length(RAYS[:1], np.zeros(2), ob, np.zeros(2), np.array([0.0]), inflate=0.3)
    later = free_length(RAYS[:1], np.zeros(2), ob, np.zeros(2), np.array([0.0, 1.5]), inflate=0.3)
    assert np.isinf(now[0]) and later[0] == pytest.approx(2.5)
    # the same obstacle seen from a CoM that walks with it: it does not move, nothing is predicted
    still = free_length(RAYS[:1], np.zeros(2), ob, np.array([0.0, -2.0]), np.array([0.0, 1.5]), inflate=0.3)
    assert np.isinf(still[0])


def _obs(goal, obstacles=(), standing=False):
    o = np.zeros(obs_layout().get("intervened").stop, dtype=np.float32)
    o[_L["goal"]] = goal
    o[_L["support"]] = 1.0
    o[_L["standing"]] = 1.0 if standing else 0.0
    ob = o[_L["obstacles"]].reshape(-1, 6)
    for i, row in enumerate(obstacles):
        ob[i] = row
    o[_L["obstacles"]] = ob.ravel()
    return o


def test_with_nothing_in_the_way_it_walks_at_the_goal():
    a = gap_policy()(_obs([3.0, 0.0]))
    np.testing.assert_allclose(a, [1.0, -1.0, 0.0])
    a = gap_policy()(_obs([0.0, 3.0]))  # the goal to the left: a full left turn, no forward step
    assert a[2] == 1.0 and a[0] == pytest.approx(0.0, abs=1e-6)


def test_an_obstacle_dead_ahead_turns_it_to_a_clear_heading():
    obstacle = _row(1.0, 0.05, 0.3)  # slightly left of the line to the goal: pass it on the right
    a = gap_policy()(_obs([4.0, 0.0], [obstacle]))
    assert a[2] < 0.0 and a[0] > 0.0
    heading = a[2] * 0.4
    free = free_length(
        np.array([[math.cos(heading), math.sin(heading)]]),
        np.zeros(2),
        np.array([obstacle]),
        np.zeros(2),
        np.array([0.0]),
        inflate=0.6,
    )
    assert free[0] >= 1.5 or abs(heading) == pytest.approx(0.4)  # clear, or turning as fast as it can


def test_standing_it_steps_in_place():
    a = gap_policy()(_obs([3.0, 0.0], standing=True))
    assert a[0] == 0.0 and a[2] == 0.0


def test_through_the_filter_it_reaches_the_goal_on_seeded_safewalk1_layouts():
    env = gym.make("wpg_gym/SafeWalk1-v0")
    act = BASELINES["gap"]()
    reached, collided = 0, 0
    for seed in range(40000, 40012):
        obs, _ = env.reset(seed=seed)
        while True:
            obs, _, term, trunc, info = env.step(act(obs))
            collided += bool(info["collision"])
            if term or trunc:
                break
        reached += bool(info["is_success"])
    assert collided == 0
    assert reached >= 11  # 297 of 300 fresh layouts (seeds 30000+) reach the goal; sidestep 251
