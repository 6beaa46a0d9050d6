"""Configuration: validation (ConfigError naming the field), the preset, YAML."""

from __future__ import annotations

import dataclasses
import math
import re

import pytest
import yaml

from wpg_gym.config import (
    AvoidanceConfig,
    ConfigError,
    MPCConfig,
    RobotConfig,
    TaskSpec,
    WalkConfig,
    WalkRunConfig,
    from_dict,
    humoto_hrp2,
    load_config,
)

V0 = [["FootstepBounds", "CoPBounds"], ["CoMVelocity", "CoPVelocity", "CoPPosition"]]


def raises_naming(field: str):
    """pytest.raises(ConfigError) whose message names ``field``."""
    return pytest.raises(ConfigError, match=re.escape(field))


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)


# --------------------------------------------------------------------------- invalid values


@pytest.mark.parametrize("T", [0.0, -0.1, math.nan, math.inf])
def test_bad_period(T):
    with raises_naming("mpc.T"):
        from_dict({"mpc": {"T": T}})
    with raises_naming("mpc.T"):
        MPCConfig(T=T)


@pytest.mark.parametrize("N", [1, 0, -3])
def test_bad_horizon(N):
    with raises_naming("mpc.N"):
        from_dict({"mpc": {"N": N}})


@pytest.mark.parametrize("N", [2.5, "16", True])
def test_horizon_must_be_an_integer(N):
    with raises_naming("mpc.N"):
        MPCConfig(N=N)


@pytest.mark.parametrize("section,key,value", [("mpc", "N", 16.0), ("walk", "num_steps", 7.0)])
def test_integral_floats_are_stored_as_int(section, key, value):
    cfg = from_dict({section: {key: value}})
    stored = getattr(getattr(cfg, section), key)
    assert isinstance(stored, int) and stored == int(value)


@pytest.mark.parametrize("h", [0.0, -0.8, math.nan, math.inf])
def test_bad_com_height(h):
    with raises_naming("robot.com_height"):
        from_dict({"robot": {"com_height": h}})


@pytest.mark.parametrize("field", ["foot_length", "foot_width", "feet_dist_default", "g"])
@pytest.mark.parametrize("value", [0.0, -0.05])
def test_nonpositive_sizes(field, value):
    with raises_naming(f"robot.{field}"):
        from_dict({"robot": {field: value}})


@pytest.mark.parametrize(
    "lo,hi,field",
    [
        ({"step_x_min": 0.3}, {"step_x_max": 0.2}, "robot.step_x_min"),
        ({"step_y_min": 0.35}, {"step_y_max": 0.3}, "robot.step_y_min"),
    ],
)
def test_step_bounds_min_above_max(lo, hi, field):
    with raises_naming(field):
        from_dict({"robot": {**lo, **hi}})


@pytest.mark.parametrize(
    "section,key,value,field",
    [
        ("robot", "g", math.nan, "robot.g"),
        ("robot", "foot_length", math.inf, "robot.foot_length"),
        ("robot", "step_x_max", math.nan, "robot.step_x_max"),
        ("robot", "step_y_max", -math.inf, "robot.step_y_max"),
        ("robot", "robot_radius", math.nan, "robot.robot_radius"),
        ("mpc", "T", math.nan, "mpc.T"),
        ("walk", "com_velocity", [math.nan, 0.0], "walk.com_velocity[0]"),
        ("walk", "com_velocity", [0.1, math.inf], "walk.com_velocity[1]"),
        ("walk", "theta_increment", math.nan, "walk.theta_increment"),
        ("walk", "ss_duration", math.inf, "walk.ss_duration"),
        ("avoidance", "delta", math.nan, "avoidance.delta"),
    ],
)
def test_nonfinite_numbers(section, key, value, field):
    with raises_naming(field):
        from_dict({section: {key: value}})


def test_nonfinite_gain():
    with raises_naming("hierarchy.CoMVelocity.gain"):
        from_dict({"hierarchy": [V0[0], [{"task": "CoMVelocity", "gain": math.nan}, "CoPPosition"]]})
    with raises_naming("hierarchy.CoPPosition.gain"):
        TaskSpec("CoPPosition", gain=0.0)


@pytest.mark.parametrize(
    "section,key,value,field",
    [
        ("robot", "com_height", "0.8", "robot.com_height"),
        ("robot", "foot_width", True, "robot.foot_width"),
        ("walk", "com_velocity", [0.1], "walk.com_velocity"),
        ("walk", "com_velocity", 0.1, "walk.com_velocity"),
        ("walk", "num_steps", 0, "walk.num_steps"),
        ("walk", "first_support", "middle", "walk.first_support"),
        ("mpc", "solver", "quadprog", "mpc.solver"),
        ("walk", "theta_increment", 2.0, "walk.theta_increment"),
    ],
)
def test_wrong_types_and_ranges(section, key, value, field):
    with raises_naming(field):
        from_dict({section: {key: value}})


def test_unknown_top_level_key():
    with raises_naming("robott"):
        from_dict({"robott": {"com_height": 0.8}})


@pytest.mark.parametrize("section", ["robot", "mpc", "walk", "avoidance"])
def test_unknown_nested_key(section):
    with pytest.raises(ConfigError, match=rf"{section}: unknown key.*'typo_key'"):
        from_dict({section: {"typo_key": 1.0}})


def test_unknown_keys_in_tasks_and_obstacles():
    with raises_naming("'gian'"):
        from_dict({"hierarchy": [V0[0], [{"task": "CoMVelocity", "gian": 1.0}]]})
    with raises_naming("hierarchy[1][0]"):
        from_dict({"hierarchy": [V0[0], [{"task": "CoMVelocity", "gian": 1.0}]]})
    with raises_naming("obstacles[0]"):
        from_dict({"obstacles": [{"kind": "circle", "centre": [1.0, 0.0]}]})


def test_unknown_task():
    with raises_naming("CoMVelocityy"):
        from_dict({"hierarchy": [V0[0], ["CoMVelocityy"]]})


@pytest.mark.parametrize("hard", ["TerminalConstraint", "CoPBounds", "FootstepBounds"])
def test_hard_task_on_level_1(hard):
    level0 = [t for t in ["FootstepBounds", "CoPBounds"] if t != hard] or ["CoPBounds"]
    with pytest.raises(ConfigError, match=rf"hierarchy\[1\].*{hard}"):
        from_dict({"hierarchy": [level0, [hard, "CoMVelocity"]]})


def test_objective_on_level_0():
    with pytest.raises(ConfigError, match=r"hierarchy\[0\].*CoMVelocity"):
        from_dict({"hierarchy": [["CoPBounds", "CoMVelocity"], ["CoPPosition"]]})


def test_task_twice():
    with raises_naming("CoPPosition"):
        from_dict({"hierarchy": [V0[0], ["CoPPosition", "CoPPosition"]]})


@pytest.mark.parametrize(
    "key,value",
    [
        ("ss_duration", 0.75),
        ("tds_duration", 0.05),
        ("first_ds_duration", 0.33),
        ("last_ds_duration", 2.95),
    ],
)
def test_duration_not_a_multiple_of_T(key, value):
    with raises_naming(f"walk.{key}"):
        from_dict({"walk": {key: value}})


def test_durations_follow_T():
    # with T = 0.05 the same durations are whole multiples again, and 0.75 is fine
    cfg = from_dict({"mpc": {"T": 0.05, "N": 32}, "walk": {"ss_duration": 0.75}})
    assert cfg.walk.ss_duration == 0.75
    with raises_naming("walk.tds_duration"):
        from_dict({"mpc": {"T": 0.3, "N": 5}, "walk": {"ss_duration": 0.6, "first_ds_duration": 0.3}})


def test_final_ds_must_fill_the_horizon():
    with raises_naming("walk.last_ds_duration"):
        from_dict({"walk": {"last_ds_duration": 1.5}})


def test_feet_dist_inside_step_box():
    with raises_naming("robot.feet_dist_default"):
        from_dict({"robot": {"feet_dist_default": 0.15}})


def test_bad_preset_and_sections():
    with raises_naming("preset"):
        from_dict({"preset": "nao"})
    with raises_naming("robot"):
        from_dict({"robot": [0.8]})
    with raises_naming("hierarchy"):
        from_dict({"hierarchy": "CoPBounds"})


# --------------------------------------------------------------------------- the preset


def test_preset_is_section7():
    cfg = humoto_hrp2()
    r, m, w, a = cfg.robot, cfg.mpc, cfg.walk, cfg.avoidance
    assert (r.g, r.com_height) == (9.8, 0.814)
    assert (m.T, m.N) == (0.1, 16)
    assert (w.ss_duration, w.tds_duration, w.first_ds_duration, w.last_ds_duration) == (0.7, 0.1, 0.3, 2.9)
    assert (r.foot_length, r.foot_width) == (0.1372, 0.058)
    assert r.feet_dist_default == 0.19
    assert (r.step_y_min, r.step_y_max) == (0.19, 0.3)  # min / max feet distance
    assert (r.step_x_min, r.step_x_max) == (-0.2, 0.2)  # max step length 0.2
    assert (r.robot_radius, r.safety_margin) == (0.3, 0.05)
    assert (a.delta, a.stop_margin) == (0.002, 0.1)
    # HuMoTo's reference walk (reference README)
    assert w.com_velocity == (0.1, 0.0)
    assert w.first_stance_velocity is None  # = com_velocity
    assert (w.num_steps, w.first_support, w.theta_increment) == (7, "right", 0.0)
    assert m.solver == "daqp"
    # hierarchy v0 with HuMoTo's gains
    assert [[t.task for t in level] for level in cfg.hierarchy] == V0
    gains = {t.task: t.effective_gain for level in cfg.hierarchy for t in level}
    assert gains["CoMVelocity"] == pytest.approx(math.sqrt(0.5), rel=1e-15)
    assert gains["CoPVelocity"] == pytest.approx(math.sqrt(0.05), rel=1e-15)
    assert gains["CoPPosition"] == pytest.approx(math.sqrt(150.0), rel=1e-15)
    assert all(t.hard for t in cfg.hierarchy[0]) and not any(t.hard for t in cfg.hierarchy[1])
    assert cfg.obstacles == ()


def test_empty_dict_is_the_preset():
    assert dataclasses.replace(from_dict({}), name="x") == dataclasses.replace(humoto_hrp2(), name="x")
    assert dataclasses.replace(from_dict(None), name="x") == dataclasses.replace(humoto_hrp2(), name="x")


def test_dataclasses_replace_validates():
    cfg = humoto_hrp2()
    with raises_naming("walk.num_steps"):
        dataclasses.replace(cfg, walk=dataclasses.replace(cfg.walk, num_steps=0))
    with raises_naming("walk.ss_duration"):
        dataclasses.replace(cfg, walk=WalkConfig(ss_duration=0.65), mpc=MPCConfig(T=0.1))
    ok = dataclasses.replace(cfg, walk=dataclasses.replace(cfg.walk, com_velocity=(0.2, 0.0)))
    assert ok.walk.com_velocity == (0.2, 0.0) and ok.robot == cfg.robot


# --------------------------------------------------------------------------- YAML


def _plain(obj):
    """A config as plain lists/dicts/floats (what YAML can hold)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    return obj


def test_yaml_partial_file(tmp_path):
    path = tmp_path / "my_walk.yaml"
    path.write_text(
        "robot: {com_height: 0.8}\n"
        "walk:\n  com_velocity: [0.2, 0.0]\n  num_steps: 10\n"
        "hierarchy:\n"
        "  - [FootstepBounds, CoPBounds, TerminalConstraint]\n"
        "  - [{task: CoMVelocity, gain: 0.7071}, CoPPosition, CoPVelocity]\n"
    )
    cfg = load_config(path)
    assert cfg.name == "my_walk"  # from the file name
    assert cfg.robot.com_height == 0.8 and cfg.robot.foot_length == 0.1372
    assert cfg.walk.com_velocity == (0.2, 0.0) and cfg.walk.num_steps == 10
    assert cfg.walk.ss_duration == 0.7
    assert [t.task for t in cfg.hierarchy[0]] == ["FootstepBounds", "CoPBounds", "TerminalConstraint"]
    assert cfg.hierarchy[1][0].gain == 0.7071
    assert cfg.hierarchy[1][1].gain is None


def test_yaml_round_trip(tmp_path):
    cfg = WalkRunConfig(
        name="round_trip",
        robot=RobotConfig(com_height=0.75, foot_length=0.2, step_y_max=0.35),
        mpc=MPCConfig(T=0.05, N=20, solver="osqp"),
        walk=WalkConfig(
            com_velocity=(0.15, -0.02),
            first_stance_velocity=(0.05, 0.0),
            num_steps=4,
            theta_increment=-0.05,
            ss_duration=0.6,
            tds_duration=0.1,
            first_ds_duration=0.2,
            last_ds_duration=2.0,
            first_support="left",
        ),
        hierarchy=(
            (TaskSpec("FootstepBounds"), TaskSpec("CoPBounds"), TaskSpec("TerminalConstraint")),
            (TaskSpec("CoMVelocity", 2.0), TaskSpec("CoPPosition", 0.5, {})),
            (TaskSpec("CoPVelocity"),),
        ),
        avoidance=AvoidanceConfig(delta=0.003, stop_margin=0.2, terminal_normal="com"),
    )
    path = tmp_path / "rt.yaml"
    path.write_text(yaml.safe_dump(_plain(cfg), sort_keys=False))
    back = load_config(path)
    assert back == cfg
    # and once more through the file
    path.write_text(yaml.safe_dump(_plain(back)))
    assert load_config(path) == cfg


def test_yaml_round_trip_of_the_preset(tmp_path):
    path = tmp_path / "preset.yaml"
    path.write_text(yaml.safe_dump(_plain(humoto_hrp2())))
    assert load_config(path) == humoto_hrp2()


def test_yaml_errors(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("walk: {num_steps: [1, 2}\n")
    with pytest.raises(ConfigError):
        load_config(bad)
    top = tmp_path / "top.yaml"
    top.write_text("- robot\n- walk\n")
    with pytest.raises(ConfigError, match="top level"):
        load_config(top)
    typo = tmp_path / "typo.yaml"
    typo.write_text("walk: {num_stepz: 3}\n")
    with raises_naming("num_stepz"):
        load_config(typo)
    empty = tmp_path / "empty.yaml"
    empty.write_text("# nothing\n")
    assert dataclasses.replace(load_config(empty), name="x") == dataclasses.replace(humoto_hrp2(), name="x")
