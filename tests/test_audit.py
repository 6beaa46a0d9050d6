"""The independent safety audit on hand-made trajectories whose answers are known."""

from __future__ import annotations

import math

import numpy as np

from wpg_gym.audit import REST_SPEED, audit_trajectory
from wpg_gym.model import omega
from wpg_gym.obstacles import Circle, Wall

W = omega(9.8, 0.814)
T = 0.1


def uniform_motion(p0, v, n: int):
    """n cycles of exact constant-velocity motion (c̈ = 0: the CoP moves with the CoM)."""
    p0, v = np.asarray(p0, float), np.asarray(v, float)
    times = T * np.arange(n)
    pos = p0 + times[:, None] * v
    com = np.zeros((n, 6))
    com[:, 0], com[:, 1], com[:, 3], com[:, 4] = pos[:, 0], v[0], pos[:, 1], v[1]
    cop = pos + T * v
    return times, com, cop


def test_no_obstacle_nothing_to_report():
    a = audit_trajectory((), (), *uniform_motion((0, 0), (0.2, 0), 5), T, W)
    assert a.min_clearance == math.inf and not a.contact and not a.moving_contact


def test_robot_at_rest_walked_into_is_a_contact_at_rest():
    person = Circle((1.0, 0.0), 0.3, (-1.0, 0.0))
    a = audit_trajectory([person], [0.65], *uniform_motion((0, 0), (0, 0), 10), T, W)
    assert a.contact and not a.moving_contact and a.contact_at_rest
    assert a.contact_speed == 0.0
    assert a.min_clearance < -0.5  # the person's centre passes through the CoM at t = 1 s (−0.65)


def test_walking_into_a_static_circle_is_a_moving_contact():
    a = audit_trajectory([Circle((1.0, 0.0), 0.1)], [0.45], *uniform_motion((0, 0), (0.3, 0), 30), T, W)
    assert a.contact and a.moving_contact
    assert abs(a.contact_speed - 0.3) < 1e-9
    assert abs(a.min_clearance - (0.1 - 0.45)) < 1e-9  # the path ends at x = 0.9, 0.1 from the centre


def test_cut_between_samples_is_seen():
    """Samples on the circle d + 1 mm, the chord between them cuts d: only the substeps see it."""
    d, L = 0.5, 0.2
    half = L / 2
    y = math.sqrt((d + 0.001) ** 2 - half**2)  # both samples 1 mm outside
    times, com, cop = uniform_motion((-half, y), (L / T, 0), 1)
    a = audit_trajectory([Circle((0.0, 0.0), 0.0)], [d], times, com, cop, T, W)
    assert a.contact and a.moving_contact
    assert a.min_clearance == a.per_obstacle[0]
    assert abs(a.min_clearance - (y - d)) < 1e-9  # the midpoint is the closest point


def test_slow_creep_below_rest_speed_counts_as_rest():
    v = 0.5 * REST_SPEED
    person = Circle((0.5, 0.0), 0.3, (-0.5, 0.0))
    a = audit_trajectory([person], [0.65], *uniform_motion((0, 0), (v, 0), 10), T, W)
    assert a.contact and a.contact_at_rest and a.contact_speed < REST_SPEED


def test_wall_half_plane():
    wall = Wall((0.0, 1.0), (0.0, -1.0))  # free side below y = 1
    a = audit_trajectory([wall], [0.6], *uniform_motion((0, 0), (0, 0.5), 10), T, W)
    assert a.contact and a.moving_contact
    assert abs(a.min_clearance - (1.0 - 0.5 - 0.6)) < 1e-9  # the path ends at y = 0.5
