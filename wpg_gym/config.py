"""Configuration as typed, validated dataclasses, loadable from YAML.

Every value has a default (HRP-2's and HuMoTo's, formulation §7), so a YAML
file only states what it changes, as in highway-env's config dictionaries:

    robot:  {com_height: 0.814}
    walk:   {com_velocity: [0.2, 0.0], num_steps: 10}
    hierarchy:
      - [FootstepBounds, CoPBounds]
      - [{task: CoMVelocity, gain: 0.7071}, CoPPosition, CoPVelocity]

Invalid values raise :class:`ConfigError`, whose message names the field
(``walk.num_steps``) and the allowed range. Unknown keys are refused too,
so a typo never silently falls back to a default.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import checks
from .caching import hash_once, state_without_hash

__all__ = [
    "ConfigError",
    "RobotConfig",
    "MPCConfig",
    "WalkConfig",
    "TaskSpec",
    "ObstacleSpec",
    "AvoidanceConfig",
    "FilterConfig",
    "WalkRunConfig",
    "humoto_hrp2",
    "load_config",
    "from_dict",
    "section",
    "CONFIG_DIR",
    "find_config",
    "shipped_configs",
]


class ConfigError(ValueError):
    """A configuration value is out of range, of the wrong type, or unknown."""


def _finite(path: str, v: Any) -> float:
    return checks.number(path, v, err=ConfigError)


def _positive(path: str, v: Any) -> float:
    return checks.number(path, v, 0.0, lo_open=True, err=ConfigError)


def _range(path: str, v: Any, lo: float, hi: float) -> float:
    return checks.number(path, v, lo, hi, err=ConfigError)


def _int(path: str, v: Any, lo: int, hi: int | None = None) -> int:
    return checks.integer(path, v, lo, hi, err=ConfigError)


def _vec2(path: str, v: Any) -> tuple[float, float]:
    return checks.pair(path, v, err=ConfigError)


def _flag(path: str, v: Any) -> bool:
    return checks.flag(path, v, err=ConfigError)


def _choice(path: str, v: Any, options: tuple[str, ...]) -> str:
    return checks.choice(path, v, options, err=ConfigError)


@dataclass(frozen=True)
class RobotConfig:
    """The robot: gravity, CoM height, feet and the reachable step box.

    The step box bounds a footstep relative to the preceding support, in its
    frame: x ∈ [step_x_min, step_x_max]; |y| ∈ [step_y_min, step_y_max] on
    the side of the landing foot.
    """

    __hash__ = hash_once  # the robot keys the horizon skeletons: hashed once
    __getstate__ = state_without_hash

    g: float = 9.8
    com_height: float = 0.814
    foot_length: float = 0.1372
    foot_width: float = 0.058
    feet_dist_default: float = 0.19
    #: the step box, relative to the preceding support: forward / backward reach (m)
    step_x_min: float = -0.2
    step_x_max: float = 0.2
    #: lateral reach, on the landing foot's side (m)
    step_y_min: float = 0.19
    step_y_max: float = 0.3
    #: yaw change per step, either way (rad)
    step_yaw_max: float = 0.4
    #: the collision model: a disc of robot_radius around the CoM, kept safety_margin further away (m)
    robot_radius: float = 0.3
    safety_margin: float = 0.05

    def __post_init__(self) -> None:
        _positive("robot.g", self.g)
        _positive("robot.com_height", self.com_height)
        _positive("robot.foot_length", self.foot_length)
        _positive("robot.foot_width", self.foot_width)
        _positive("robot.feet_dist_default", self.feet_dist_default)
        _finite("robot.step_x_min", self.step_x_min)
        _finite("robot.step_x_max", self.step_x_max)
        if self.step_x_min > self.step_x_max:
            raise ConfigError(
                f"robot.step_x_min: must be <= robot.step_x_max ({self.step_x_max}), got {self.step_x_min}"
            )
        _range("robot.step_y_min", self.step_y_min, 0.0, math.inf)
        _finite("robot.step_y_max", self.step_y_max)
        if self.step_y_min > self.step_y_max:
            raise ConfigError(
                f"robot.step_y_min: must be <= robot.step_y_max ({self.step_y_max}), got {self.step_y_min}"
            )
        _range("robot.step_yaw_max", self.step_yaw_max, 0.0, math.pi)
        _range("robot.robot_radius", self.robot_radius, 0.0, math.inf)
        _range("robot.safety_margin", self.safety_margin, 0.0, math.inf)


@dataclass(frozen=True)
class MPCConfig:
    """The preview: sampling period T (s), horizon N (intervals), QP backend, forming engine.

    ``engine``: "numpy" (the reference path: task objects), "compiled" (the
    numba kernels of :mod:`wpg_gym.compiled`; an error if numba is missing or
    the hierarchy has a task they do not know), or "auto" (compiled when it
    can, numpy otherwise). ``osqp_form``, with the OSQP solver: "sparse" (the
    non-condensed formulation of :mod:`wpg_gym.sparse`; it needs the compiled
    engine), "condensed", or "auto" (sparse when the compiled engine runs).
    ``measure_infeasible``: whether an infeasible cycle's hard rows are measured
    (its ``phase1_slack``: a QP as large again); the measure is reported, never
    acted on, so with DAQP turning it off changes no motion, only the reports
    (their ``phase1_status`` then says "not measured"). With OSQP on the
    condensed form the measure's own solves warm-start the next ones, so the
    motion moves within OSQP's tolerance (5e-6 m measured). None: the level's
    choice (on, but off on the crowd levels, whose cycles are often infeasible).
    """

    T: float = 0.1
    N: int = 16
    solver: str = "daqp"
    engine: str = "auto"
    osqp_form: str = "auto"
    measure_infeasible: bool | None = None

    def __post_init__(self) -> None:
        _range("mpc.T", self.T, 1e-4, 10.0)
        if not self.T > 0:
            raise ConfigError(f"mpc.T: must be > 0, got {self.T}")
        object.__setattr__(self, "N", _int("mpc.N", self.N, 2, 500))
        _choice("mpc.solver", self.solver, ("daqp", "osqp"))
        _choice("mpc.engine", self.engine, ("auto", "numpy", "compiled"))
        _choice("mpc.osqp_form", self.osqp_form, ("auto", "sparse", "condensed"))  # wpg_gym.sparse.FORMS
        if self.measure_infeasible is not None:
            object.__setattr__(self, "measure_infeasible", _flag("mpc.measure_infeasible", self.measure_infeasible))


@dataclass(frozen=True)
class WalkConfig:
    """The walk: the stance sequence and the reference velocity.

    DS (first_ds_duration) → TDS → SS → TDS → SS … (num_steps single
    supports, the first on ``first_support``) → TDS → DS (last_ds_duration).
    Durations are in seconds and must be whole multiples of mpc.T.
    com_velocity (m/s) is given in the support frame; theta_increment (rad)
    is added to the yaw of every new single-support foot.
    """

    com_velocity: tuple[float, float] = (0.1, 0.0)
    first_stance_velocity: tuple[float, float] | None = None
    num_steps: int = 7
    theta_increment: float = 0.0
    ss_duration: float = 0.7
    tds_duration: float = 0.1
    first_ds_duration: float = 0.3
    last_ds_duration: float = 2.9
    first_support: str = "right"

    def __post_init__(self) -> None:
        object.__setattr__(self, "com_velocity", _vec2("walk.com_velocity", self.com_velocity))
        if self.first_stance_velocity is not None:
            object.__setattr__(
                self,
                "first_stance_velocity",
                _vec2("walk.first_stance_velocity", self.first_stance_velocity),
            )
        object.__setattr__(self, "num_steps", _int("walk.num_steps", self.num_steps, 1, 100000))
        _range("walk.theta_increment", self.theta_increment, -math.pi / 2, math.pi / 2)
        _positive("walk.ss_duration", self.ss_duration)
        _positive("walk.tds_duration", self.tds_duration)
        _positive("walk.first_ds_duration", self.first_ds_duration)
        _positive("walk.last_ds_duration", self.last_ds_duration)
        _choice("walk.first_support", self.first_support, ("left", "right"))


@dataclass(frozen=True)
class TaskSpec:
    """One task on one level of the hierarchy: its name, gain and options."""

    task: str
    gain: float | None = None
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _task_class(self.task)
        if self.gain is not None:
            _positive(f"hierarchy.{self.task}.gain", self.gain)
        if not isinstance(self.options, Mapping) or not all(isinstance(k, str) for k in self.options):
            raise ConfigError(
                f"hierarchy.{self.task}.options: expected a mapping of option names, got {checks.got(self.options)}"
            )

    @property
    def hard(self) -> bool:
        return _task_class(self.task).hard

    @property
    def effective_gain(self) -> float:
        return self.gain if self.gain is not None else _task_class(self.task).default_gain


def _task_class(name: str):
    """The registered task class (wpg_gym.tasks keeps the one registry of task names)."""
    from .tasks import task_class

    try:
        return task_class(name)
    except ValueError as exc:
        raise ConfigError(f"hierarchy: {exc}") from None


@dataclass(frozen=True)
class ObstacleSpec:
    """A circle (centre, radius, velocity) or a wall (point, inward normal)."""

    kind: str = "circle"
    center: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.0
    velocity: tuple[float, float] = (0.0, 0.0)
    normal: tuple[float, float] = (1.0, 0.0)

    def __post_init__(self) -> None:
        from .obstacles import KINDS  # the one list of obstacle kinds

        _choice("obstacles.kind", self.kind, tuple(KINDS))
        object.__setattr__(self, "center", _vec2("obstacles.center", self.center))
        object.__setattr__(self, "velocity", _vec2("obstacles.velocity", self.velocity))
        object.__setattr__(self, "normal", _vec2("obstacles.normal", self.normal))
        _range("obstacles.radius", self.radius, 0.0, math.inf)
        if self.kind == "wall" and math.hypot(*self.normal) < 1e-9:
            raise ConfigError("obstacles.normal: must be a non-zero vector for a wall")


@dataclass(frozen=True)
class AvoidanceConfig:
    """Settings of the CollisionAvoidance task (formulation §5).

    ``path_rows``: keep the stop point of every plan off each moving
    obstacle's predicted path (a robot at rest in a person's path is walked
    into). ``robot_speed`` (m/s): the bound on the CoM speed in the
    between-sample margin of moving obstacles, δ_i = δ + √(d² + (V·T/2)²) − d
    with V = the obstacle's speed + robot_speed (measured, not enforced: the
    fastest CoM found is 0.62 m/s, which δ's base covers; docs/safety.md).
    ``stop_margin`` (m): the extra distance of the rows on the stop point
    and the capture point (room to start again);
    ``people_stop_margin`` the same for a sensed person (None: stop_margin).
    It is 0: a plan ends at rest, so the rows of its moving samples alone
    keep the moving robot clear, and a robot that must stop 0.1 m further
    from an approaching person gets out of its path only from further away
    (docs/crowds.md, stepping out of a path).
    """

    shift: bool = True
    first_cycle_rows: bool = True
    delta: float = 0.002
    stop_margin: float = 0.1
    terminal_normal: str = "segment"
    capture_point_row: bool = True
    path_rows: bool = True
    robot_speed: float = 0.6
    people_stop_margin: float | None = 0.0

    def __post_init__(self) -> None:
        _range("avoidance.delta", self.delta, 0.0, 1.0)
        _range("avoidance.stop_margin", self.stop_margin, 0.0, 10.0)
        if self.people_stop_margin is not None:
            _range("avoidance.people_stop_margin", self.people_stop_margin, 0.0, 10.0)
        _range("avoidance.robot_speed", self.robot_speed, 0.0, 10.0)
        _choice("avoidance.terminal_normal", self.terminal_normal, ("segment", "com"))
        for name in ("shift", "first_cycle_rows", "capture_point_row", "path_rows"):
            _flag(f"avoidance.{name}", getattr(self, name))


@dataclass(frozen=True)
class FilterConfig:
    """The safety filter (formulation §6): schedule, objective weights, standing.

    Weights are in squared-gain form (w = gain², the objective is
    Σ w/2 · ‖A x − b‖²). ``mode`` "mpc" certifies proposals with the
    collision-avoidance MPC; "none" lands the clipped proposal as it is.
    ``intervention_tolerance`` (m): a correction above it counts as an
    intervention; the default 1 cm sits above the ~1 mm by which the CoM
    tracking term moves a footstep even with no obstacle in sight.
    ``rest``: every plan ends at rest (ċ_N = 0, the RestConstraint), not
    only capturable. ``stop_cycles``: the samples a plan has after its
    landing to come to rest; the filter's horizon is start DS + TDS + SS +
    TDS + stop_cycles = 22 by default (with rest, 20 or fewer certify no
    first step: stopping takes about 6 samples). ``walking_stop_cycles``:
    the samples a plan has after its landing once the robot walks; its
    preview ends there, at rest (at most the horizon): 18 samples at a
    step's first cycle, one fewer at each later cycle, so the widened
    discs of people are taken 1.8 s ahead at most, not 2.2 s
    (formulation §5.4). None: every plan spans the whole horizon.
    """

    mode: str = "mpc"
    ss_cycles: int = 7
    tds_cycles: int = 1
    start_ds_cycles: int = 6
    #: objective weights (squared-gain form)
    proposal_weight: float = 1000.0
    com_velocity_weight: float = 0.5
    cop_velocity_weight: float = 0.05
    cop_position_weight: float = 10.0
    #: capture-point feedback gain while standing
    standing_gain: float = 1.0
    intervention_tolerance: float = 0.01
    # plans end at rest, stop_cycles after the landing
    rest: bool = True
    stop_cycles: int = 7
    # walking, plans end at rest this many samples after their landing (None: every plan spans the horizon)
    walking_stop_cycles: int | None = 9

    def __post_init__(self) -> None:
        _choice("filter.mode", self.mode, ("mpc", "none"))
        if self.walking_stop_cycles is not None:
            object.__setattr__(
                self, "walking_stop_cycles", _int("filter.walking_stop_cycles", self.walking_stop_cycles, 1, 50)
            )
        object.__setattr__(self, "ss_cycles", _int("filter.ss_cycles", self.ss_cycles, 1, 50))
        object.__setattr__(self, "tds_cycles", _int("filter.tds_cycles", self.tds_cycles, 1, 10))
        object.__setattr__(self, "start_ds_cycles", _int("filter.start_ds_cycles", self.start_ds_cycles, 1, 50))
        _positive("filter.proposal_weight", self.proposal_weight)
        _positive("filter.com_velocity_weight", self.com_velocity_weight)
        _positive("filter.cop_velocity_weight", self.cop_velocity_weight)
        if _finite("filter.cop_position_weight", self.cop_position_weight) < 10.0:
            raise ConfigError(
                "filter.cop_position_weight: must be >= 10 (below it the capture point ends on the foot's "
                f"rear edge and the robot steps in place, formulation §6), got {self.cop_position_weight}"
            )
        _range("filter.standing_gain", self.standing_gain, 0.05, 20.0)
        _range("filter.intervention_tolerance", self.intervention_tolerance, 0.0, 1.0)
        object.__setattr__(self, "stop_cycles", _int("filter.stop_cycles", self.stop_cycles, 1, 50))
        _flag("filter.rest", self.rest)

    @property
    def horizon(self) -> int:
        """The preview the filter needs: a start from standing (start DS, TDS, SS, TDS) and the stop."""
        return self.start_ds_cycles + 2 * self.tds_cycles + self.ss_cycles + self.stop_cycles


def _default_hierarchy() -> tuple[tuple[TaskSpec, ...], ...]:
    return (
        (TaskSpec("FootstepBounds"), TaskSpec("CoPBounds")),
        (TaskSpec("CoMVelocity"), TaskSpec("CoPVelocity"), TaskSpec("CoPPosition")),
    )


@dataclass(frozen=True)
class WalkRunConfig:
    """Everything one walk needs: robot, MPC, walk, hierarchy, obstacles."""

    name: str = "walk"
    robot: RobotConfig = field(default_factory=RobotConfig)
    mpc: MPCConfig = field(default_factory=MPCConfig)
    walk: WalkConfig = field(default_factory=WalkConfig)
    hierarchy: tuple[tuple[TaskSpec, ...], ...] = field(default_factory=_default_hierarchy)
    obstacles: tuple[ObstacleSpec, ...] = ()
    avoidance: AvoidanceConfig = field(default_factory=AvoidanceConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise ConfigError(f"name: expected a string, got {checks.got(self.name)}")
        if not self.hierarchy:
            raise ConfigError("hierarchy: needs at least one level")
        seen: set[str] = set()
        for i, level in enumerate(self.hierarchy):
            if not level:
                raise ConfigError(f"hierarchy[{i}]: a level needs at least one task")
            for t in level:
                if t.task in seen:
                    raise ConfigError(f"hierarchy[{i}]: task {t.task} appears twice")
                seen.add(t.task)
        # the first level must hold every hard task: hard rows live in one QP
        for i, level in enumerate(self.hierarchy[1:], start=1):
            for t in level:
                if t.hard:
                    raise ConfigError(f"hierarchy[{i}]: {t.task} is a hard constraint and must be on level 0")
        for t in self.hierarchy[0]:
            if not t.hard:
                raise ConfigError(f"hierarchy[0]: {t.task} is an objective; level 0 holds hard tasks only")
        T = self.mpc.T
        for name in ("ss_duration", "tds_duration", "first_ds_duration", "last_ds_duration"):
            d = getattr(self.walk, name)
            n = d / T
            if abs(n - round(n)) > 1e-9 * max(1.0, n):
                raise ConfigError(f"walk.{name}: must be a whole multiple of mpc.T={T}, got {d}")
        if round(self.walk.last_ds_duration / T) < self.mpc.N:
            raise ConfigError(
                f"walk.last_ds_duration: must be >= mpc.N·mpc.T = {self.mpc.N * T:g} s "
                f"so that the final DS fills the horizon, got {self.walk.last_ds_duration}"
            )
        if self.robot.feet_dist_default < self.robot.step_y_min or self.robot.feet_dist_default > self.robot.step_y_max:
            raise ConfigError(
                f"robot.feet_dist_default: must lie in [robot.step_y_min, robot.step_y_max] = "
                f"[{self.robot.step_y_min}, {self.robot.step_y_max}], got {self.robot.feet_dist_default}"
            )

    @property
    def task_names(self) -> list[str]:
        return [t.task for level in self.hierarchy for t in level]

    def with_changes(self, **sections: Any) -> WalkRunConfig:
        """A copy with whole sections or top-level fields replaced."""
        return dataclasses.replace(self, **sections)


def humoto_hrp2() -> WalkRunConfig:
    """The ``humoto_hrp2`` preset: HuMoTo's wpg04 defaults (hierarchy v0)."""
    return WalkRunConfig(name="humoto_hrp2")


# --------------------------------------------------------------------------- YAML


def _build(cls: type, path: str, data: Any) -> Any:
    if data is None:
        return cls()
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path}: expected a mapping of {cls.__name__} fields, got {checks.got(data)}")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {unknown}; allowed: {sorted(names)}")
    try:
        return cls(**dict(data))
    except TypeError as exc:  # pragma: no cover - guarded by the key check
        raise ConfigError(f"{path}: {exc}") from exc


def section(cls: type, path: str, value: Any) -> Any:
    """A config section given as an instance of ``cls``, a mapping of its fields (checked as in YAML, errors
    naming ``path``) or None (returned as None: the caller's defaults)."""
    if value is None or isinstance(value, cls):
        return value
    if isinstance(value, Mapping):
        return _build(cls, path, value)
    raise ConfigError(f"{path}: expected a {cls.__name__}, a mapping of its fields or None, got {checks.got(value)}")


def _task(path: str, item: Any) -> TaskSpec:
    if isinstance(item, str):
        return TaskSpec(item)
    if isinstance(item, Mapping):
        allowed = {"task", "gain", "options"}
        unknown = sorted(set(item) - allowed)
        if unknown:
            raise ConfigError(f"{path}: unknown key(s) {unknown}; allowed: {sorted(allowed)}")
        if "task" not in item:
            raise ConfigError(f"{path}: a task needs a 'task' name")
        return TaskSpec(item["task"], item.get("gain"), item.get("options") or {})
    raise ConfigError(f"{path}: expected a task name or mapping, got {item!r}")


def from_dict(data: Mapping[str, Any] | None) -> WalkRunConfig:
    """Build a :class:`WalkRunConfig` from a plain dictionary (e.g. parsed YAML)."""
    if data is not None and not isinstance(data, Mapping):
        raise ConfigError(f"config: expected a mapping of sections (robot, mpc, walk, ...), got {checks.got(data)}")
    data = dict(data or {})
    allowed = {f.name for f in dataclasses.fields(WalkRunConfig)} | {"preset"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ConfigError(f"config: unknown key(s) {unknown}; allowed: {sorted(allowed)}")
    preset = data.pop("preset", "humoto_hrp2")
    if preset != "humoto_hrp2":
        raise ConfigError(f"preset: must be one of ['humoto_hrp2'], got {preset!r}")
    kwargs: dict[str, Any] = {}
    if "name" in data:
        kwargs["name"] = str(data["name"])
    for key, cls in (("robot", RobotConfig), ("mpc", MPCConfig), ("walk", WalkConfig), ("avoidance", AvoidanceConfig)):
        if key in data:
            kwargs[key] = _build(cls, key, data[key])
    if "hierarchy" in data:
        levels = data["hierarchy"]
        if not isinstance(levels, (list, tuple)):
            raise ConfigError("hierarchy: expected a list of levels")
        kwargs["hierarchy"] = tuple(
            tuple(_task(f"hierarchy[{i}][{j}]", t) for j, t in enumerate(level))
            if isinstance(level, (list, tuple))
            else (_task(f"hierarchy[{i}]", level),)
            for i, level in enumerate(levels)
        )
    if "obstacles" in data:
        obs = data["obstacles"] or []
        if not isinstance(obs, (list, tuple)):
            raise ConfigError("obstacles: expected a list")
        kwargs["obstacles"] = tuple(_build(ObstacleSpec, f"obstacles[{i}]", o) for i, o in enumerate(obs))
    return WalkRunConfig(**kwargs)


def load_config(path: str | Path) -> WalkRunConfig:
    """Load a YAML config file; missing sections take the ``humoto_hrp2`` defaults."""
    import yaml

    text = Path(path).read_text()
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    if data is not None and not isinstance(data, Mapping):
        raise ConfigError(f"{path}: the top level must be a mapping")
    cfg = from_dict(data)
    if "name" not in (data or {}):
        cfg = dataclasses.replace(cfg, name=Path(path).stem)
    return cfg


# --------------------------------------------------------------------------- shipped configs


def _config_dir() -> Path:
    """The shipped configs: the checkout's top-level ``configs/`` folder, installed as the package ``wpg_gym.configs``
    (pyproject's ``package-dir``; in the wheel, and mapped to the folder by an editable install). The package
    imported from a checkout reads that checkout's folder, so that a second checkout (a git worktree) on
    ``sys.path`` does not read the configs of the one installed in editable mode."""
    root = Path(__file__).resolve().parents[1]
    if _is_checkout(root):
        return root / "configs"
    try:
        return Path(str(importlib.resources.files("wpg_gym.configs")))
    except ModuleNotFoundError:
        return root / "configs"


def _is_checkout(root: Path) -> bool:
    """root is a wpg-gym checkout: its pyproject.toml names the project, its configs/ has the training configs."""
    try:
        meta = (root / "pyproject.toml").read_text(encoding="utf-8")
    except OSError:
        return False
    return 'name = "wpg-gym"' in meta and (root / "configs" / "train" / "ppo_safewalk1.yaml").is_file()


#: the configs shipped in the package: walks and scenarios here, ``train/`` for agents, ``zoo/`` for rl-zoo3
CONFIG_DIR = _config_dir()
_SUFFIXES = (".yaml", ".yml")


def shipped_configs(folder: str = "") -> list[str]:
    """The shipped configs in ``folder`` ("" for walks, "train", "zoo"), named as :func:`find_config` takes them."""
    base = CONFIG_DIR / folder
    return sorted(str(p.relative_to(CONFIG_DIR).with_suffix("")) for p in base.glob("*") if p.suffix in _SUFFIXES)


def find_config(spec: str | Path, folder: str = "") -> Path:
    """A config file: ``spec`` itself if it is a file, else the shipped config of that name.

    A name is looked up in ``CONFIG_DIR/folder``, then in ``CONFIG_DIR``, with or without its ``.yaml``
    (``.yml``) suffix: ``humoto_default``, ``train/ppo_safewalk1``, ``ppo_safewalk1`` with
    ``folder="train"``. A leading ``configs/`` (the checkout's folder) is ignored, so
    ``configs/humoto_default.yaml`` names the shipped file from any folder. Raises :class:`ConfigError` naming
    ``spec`` and the shipped names.
    """
    path = Path(spec)
    if path.is_file():
        return path
    if path.exists():
        raise ConfigError(f"{spec}: not a file")
    parts = path.parts[1:] if path.parts[:1] == ("configs",) else path.parts
    rel = Path(*parts) if parts else path
    stems = [rel] if rel.suffix in _SUFFIXES else [rel.with_name(rel.name + s) for s in _SUFFIXES]
    for base in dict.fromkeys((CONFIG_DIR / folder, CONFIG_DIR)):
        for stem in stems:
            if (base / stem).is_file():
                return base / stem
    names = shipped_configs(folder) + (shipped_configs() if folder else [])
    raise ConfigError(f"{spec}: no such file, and not a shipped config (shipped: {', '.join(names)})")
