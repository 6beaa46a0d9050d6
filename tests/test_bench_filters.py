"""The benchmark's baseline filters behave as documented (wpg_gym.baseline_filters), on pinned layouts."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401  (registers the environments)
from wpg_gym.avoidance import CollisionAvoidance
from wpg_gym.baseline_filters import HUMOTO_AVOIDANCE, FootstepFilter, HumotoFilter
from wpg_gym.filter import FILTER_NAMES, MPCFilter, PassThroughFilter, make_filter
from wpg_gym.obstacles import Circle

#: the swing (left) foot's longest straight step from standing on the right foot
FORWARD = (0.2, 0.19, 0.0)


def standing(filt, obstacles):
    filt.reset(obstacles=obstacles)
    return filt


def test_every_filter_is_an_env_choice():
    assert FILTER_NAMES == ("mpc", "none", "footstep", "humoto")
    kinds = {"mpc": MPCFilter, "none": PassThroughFilter, "footstep": FootstepFilter, "humoto": HumotoFilter}
    for name in FILTER_NAMES:
        assert type(make_filter(name)) is kinds[name]
    with pytest.raises(ValueError, match=r"safety_filter: must be one of \['mpc', 'none', 'footstep', 'humoto'\]"):
        gym.make("wpg_gym/SafeWalk1-v0", safety_filter="myopic")


@pytest.mark.parametrize("safety_filter", ["footstep", "humoto"])
def test_env_checker_passes(safety_filter):
    from gymnasium.utils.env_checker import check_env

    env = gym.make("wpg_gym/SafeWalk2-v0", safety_filter=safety_filter)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is different from the unwrapped version.*")
        check_env(env.unwrapped, skip_render_check=True)
    env.close()


# ---------------------------------------------------------------------- footstep
def test_footstep_lands_a_clear_proposal_as_it_is():
    f = standing(FootstepFilter(), [Circle((3.0, 2.0), 0.3)])
    out = f.step(FORWARD)
    r = out.report
    assert np.allclose(r.certified, FORWARD) and r.correction == 0.0 and not r.intervened and not r.fallback
    assert np.allclose(f.feet.left[:2], (0.2, 0.095))  # landed where proposed (the left foot starts at y = 0.095)


def test_footstep_takes_the_nearest_clear_candidate():
    # required distance 0.12 + 0.3 + 0.05 = 0.47; the proposed landing (0.2, 0.095) is 0.40 from the centre
    f = standing(FootstepFilter(), [Circle((0.6, 0.1), 0.12)])
    assert not f.is_clear(FORWARD)
    cands = f.candidates(f.clip(FORWARD, "left"), "left")
    assert np.allclose(cands[0], FORWARD)  # the proposal first, then by distance to it
    dist = np.hypot(cands[:, 0] - FORWARD[0], cands[:, 1] - FORWARD[1])
    assert np.all(np.diff(dist) >= 0)
    first_clear = next(c for c in cands if f.is_clear(c))
    assert np.allclose(first_clear, (0.1, 0.19, 0.0))  # half the step: 0.50 m from the centre
    out = f.step(FORWARD)
    assert np.allclose(out.report.certified, first_clear)
    assert out.report.correction == pytest.approx(0.1) and out.report.intervened and not out.report.fell
    assert np.allclose(f.feet.left[:2], (0.1, 0.095))


def test_footstep_stands_when_no_candidate_is_clear():
    # a person coming head-on at 1 m/s crosses every straight CoM path of the step
    f = standing(FootstepFilter(), [Circle((1.2, 0.0), 0.3, (-1.0, 0.0))])
    out = f.step(FORWARD)
    r = out.report
    assert r.fallback and r.standing and r.intervened and not r.fell and math.isnan(r.certified[0])
    assert r.status == "no clear footstep" and r.swing_foot is None
    assert np.allclose(f.feet.left[:2], (0.0, 0.095))  # nothing landed


def _episode(env_id, safety_filter, layout, policy, steps=120):
    from agents.baselines import BASELINES

    env = gym.make(env_id, safety_filter=safety_filter, max_episode_steps=steps)
    obs, _ = env.reset(seed=0, options=layout)
    act = BASELINES[policy]()
    moving = rest = 0
    worst = math.inf
    for _ in range(steps):
        obs, _, term, trunc, info = env.step(act(obs))
        moving += info["collision_moving"]
        rest += info["collision_standing"]
        worst = min(worst, info["min_clearance"])
        if term or trunc:
            break
    env.close()
    return moving, rest, worst


#: SafeWalk1's seed-2 layout (rounded): the goal-seeking robot passes the first circle closely
STATIC = {
    "goal": [3.4207, -0.8437],
    "obstacles": [
        (1.0044, 0.4004, 0.3186),
        (1.4268, -1.7794, 0.1825),
        (3.4927, 0.2491, 0.145),
        (2.5036, 0.6772, 0.2268),
    ],
}
#: SafeWalk2's seed-18 layout (rounded): three people walk up across the way to the goal
CROWD = {
    "goal": [3.0887, -1.6902],
    "obstacles": [
        (0.6231, 0.5942, 0.2008),
        (4.9204, 0.3088, 0.3004),
        (4.3822, -1.1065, 0.1719),
        (4.1376, 1.9939, 0.2501),
        (0.8081, -2.3736, 0.3, 0.0553, 0.1011),
        (1.5717, -3.2113, 0.3, 0.0723, 0.1321),
        (1.1120, -2.8213, 0.3, 0.0868, 0.1587),
    ],
}


def test_footstep_is_walked_into_by_a_person_where_mpc_is_not():
    """No reasoning beyond the step: a clear footstep now is in a person's way a second later."""
    moving, _, worst = _episode("wpg_gym/SafeWalk2-v0", "footstep", CROWD, "goal")
    assert moving == 1 and worst < -0.05  # centimetres deep: the person walked on
    assert _episode("wpg_gym/SafeWalk2-v0", "mpc", CROWD, "goal")[:2] == (0, 0)


# ---------------------------------------------------------------------- humoto
def test_humoto_uses_humotos_obstacle_module_settings():
    f = HumotoFilter()
    assert f.avoidance_config == HUMOTO_AVOIDANCE and f.mpc_config.N == 16
    assert not f.config.rest and f.config.horizon == 16
    (task,) = [t for t in f.mpc.hard_tasks if isinstance(t, CollisionAvoidance)]
    assert (task.shift, task.first_cycle_rows, task.capture_point_row, task.path_rows) == (False,) * 4
    assert (task.delta, task.stop_margin, task.robot_speed) == (0.0, 0.0, 0.0)
    env = gym.make("wpg_gym/SafeWalk1-v0", safety_filter="humoto")
    assert isinstance(env.unwrapped.filter, HumotoFilter) and env.unwrapped.filter.mpc_config.N == 16


def test_humoto_has_no_rows_on_the_first_cycle():
    # the first step's landing would stop the CoM 0.40 m from a circle that needs 0.47
    obstacles = [Circle((0.6, 0.1), 0.12)]
    _, hum = standing(HumotoFilter(), obstacles).certify(None, FORWARD)
    _, ours = standing(MPCFilter(), obstacles).certify(None, FORWARD)
    assert hum.correction < 0.01 and not hum.intervened  # nothing to keep it out: landed as proposed
    assert ours.correction > 0.05 and ours.intervened


def test_humoto_cuts_between_samples_where_mpc_does_not():
    """No margin between samples (δ = 0): the CoM path dips a fraction of a millimetre into the circle."""
    moving, _, worst = _episode("wpg_gym/SafeWalk1-v0", "humoto", STATIC, "goal")
    assert moving == 1 and -1e-3 < worst < 0
    moving, rest, worst = _episode("wpg_gym/SafeWalk1-v0", "mpc", STATIC, "goal")
    assert (moving, rest) == (0, 0) and worst > 0


def test_the_filters_register_where_they_are_defined():
    """filter.py holds the registry and imports no baseline; the env package brings the baselines in."""
    import wpg_gym.envs  # noqa: F401  (the env's choices)
    from wpg_gym.filter import FILTERS

    assert set(FILTER_NAMES) <= set(FILTERS)
    assert {name: cls.name for name, cls in FILTERS.items()} == {name: name for name in FILTERS}
    with pytest.raises(ValueError, match="'mpc' is already registered by wpg_gym.filter.MPCFilter"):

        class Other(MPCFilter, name="mpc"):
            pass

    assert FILTERS["mpc"] is MPCFilter
    with pytest.raises(ValueError, match="must be one of .*'humoto'.*got 'nope'"):
        make_filter("nope")
