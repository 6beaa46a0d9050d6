"""SafeWalk: walk a biped to a goal among obstacles, through a safety filter.

The environments ``wpg_gym/SafeWalk{0,1,2}-v0``: see :class:`SafeWalkEnv` for the spaces, rewards,
starting state, input checks and episode end, and :class:`EnvConfig` for the settings and their bounds.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import checks
from ..audit import REST_SPEED, Audit, audit_trajectory, substep_matrices
from ..config import AvoidanceConfig, ConfigError, FilterConfig, MPCConfig, RobotConfig, section
from ..filter import FILTER_NAMES, StepOutcome, make_filter
from ..geometry import rot
from ..obstacles import Circle, clearance
from .observation import ObservationLayout, ObservedState, obs_layout
from .scenes import SCENES, draw_layout

__all__ = ["SafeWalkEnv", "EnvConfig", "SCENES", "obs_layout"]

_ZERO2 = np.zeros(2)

#: report fields left out of info (wall-clock): read them from ``env.unwrapped.last_report``
_TIMING_KEYS = ("solve_time", "step_solve_time")
#: CoM samples kept for the rendered trail (0.1 s apart: the last 50 s), only when a render mode is set
TRAIL_POINTS = 500


#: plausibility bounds of the environment's inputs, from the observation's bounds (see EnvConfig)
MAX_EXTENT = 20.0  # m: |x|, |y| of the field and of obstacle centres (the observed positions are within ±20 m)
MAX_RADIUS = 5.0  # m: obstacle radius (the observed radius is within [0, 5])
MAX_SPEED = 2.5  # m/s: obstacle speed (observed relative velocities are clipped to ±3 m/s; the CoM: 0.62 at most)
MAX_GOAL_DISTANCE = 15.0  # m from the start (the observed goal is within ±20 m: 5 m left to walk away from it)
#: the CoM at the start of every episode
START = np.zeros(2)

_WHY_EXTENT = f" m (the observation holds positions within ±{MAX_EXTENT:g} m)"
_WHY_RADIUS = f" m (the observation holds radii within [0, {MAX_RADIUS:g}] m)"
_WHY_SPEED = " m/s (the observation holds relative velocities within ±3 m/s)"


@dataclass(frozen=True)
class EnvConfig:
    """The environment's settings; every field has a default (highway-env style).

    A mapping of these fields is accepted as ``config=`` (unknown keys are refused). Every field is
    checked, and an invalid value raises :class:`~wpg_gym.config.ConfigError` (a ``ValueError``) naming
    it (``env.goal_angle: must be in [0, 3.14159], got 100``). Booleans are not numbers here. Bounds:

    | field | allowed | why |
    |---|---|---|
    | ``n_static``, ``n_people`` | [min, max], whole numbers, 0 ≤ min ≤ max ≤ 50 | counts per episode |
    | ``radius`` | [min, max], 0 ≤ min ≤ max ≤ 5 m | the observed radius is within [0, 5] |
    | ``person_radius`` | [0, 5] m | as ``radius`` |
    | ``person_speed`` | [min, max], 0 ≤ min ≤ max ≤ 2.5 m/s | observed relative velocities are within ±3 m/s |
    | ``goal_distance`` | [min, max], goal_radius < min ≤ max ≤ 15 m | the observed goal is within ±20 m |
    | ``goal_angle`` | [0, π] rad | ±goal_angle around the x axis covers every direction at π |
    | ``goal_radius`` | (0, 5] m, below ``goal_distance`` | a goal radius of 0 is never reached |
    | ``start_keep_out``, ``goal_keep_out`` | [0, 20] m | clearances inside the observed area |
    | ``field_x``, ``field_y`` | [min, max], −20 ≤ min ≤ max ≤ 20 m | obstacle centres are observed within ±20 m |
    | ``n_obs_obstacles`` | integer in [0, 32] | the observation's obstacle slots |
    | reward weights (``w_*``, ``goal_bonus``, ``step_cost``, penalties) | finite, ≥ 0 | signs are fixed by the terms |
    | ``max_tries`` | integer in [1, 100000] | layout draws per reset |
    """

    n_static: tuple[int, int] = (3, 6)
    n_people: tuple[int, int] = (0, 0)
    radius: tuple[float, float] = (0.1, 0.4)
    person_radius: float = 0.3
    person_speed: tuple[float, float] = (0.1, 0.25)
    goal_distance: tuple[float, float] = (3.0, 5.0)
    goal_angle: float = 0.6
    goal_radius: float = 0.3
    start_keep_out: float = 0.3
    goal_keep_out: float = 0.2
    field_x: tuple[float, float] = (0.6, 5.0)
    field_y: tuple[float, float] = (-2.0, 2.0)
    n_obs_obstacles: int = 5
    #: reward: per metre of progress, once at the goal, per metre of correction, per step
    w_progress: float = 1.0
    goal_bonus: float = 10.0
    w_correction: float = 1.0
    step_cost: float = 0.01
    #: penalties that end the episode
    collision_penalty: float = 10.0
    fall_penalty: float = 10.0
    #: layout draws before a reset gives up
    max_tries: int = 200

    def __post_init__(self) -> None:
        for name, (lo, hi, whole, why) in _RANGES.items():
            self._set(
                name, checks.bounds(f"env.{name}", getattr(self, name), lo, hi, whole=whole, err=ConfigError, why=why)
            )
        for name, (lo, hi, why) in _NUMBERS.items():
            self._set(name, checks.number(f"env.{name}", getattr(self, name), lo, hi, err=ConfigError, why=why))
        self._set(
            "goal_radius",
            checks.number("env.goal_radius", self.goal_radius, 0.0, MAX_RADIUS, lo_open=True, err=ConfigError),
        )
        for name, (lo, hi) in _INTEGERS.items():
            self._set(name, checks.integer(f"env.{name}", getattr(self, name), lo, hi, err=ConfigError))
        if self.goal_distance[0] <= self.goal_radius:
            raise ConfigError(
                f"env.goal_distance: the minimum must exceed goal_radius={self.goal_radius}, "
                f"got {list(self.goal_distance)}"
            )

    def _set(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)


def _refuse_impossible(c: EnvConfig, robot_reach: float) -> None:
    """Settings no layout can satisfy, refused before any draw: a disc's required distance is its radius +
    ``robot_reach`` (the robot's radius and safety margin)."""
    reach = robot_reach + c.start_keep_out
    far = math.hypot(max(abs(v) for v in c.field_x), max(abs(v) for v in c.field_y))
    if c.n_static[0] > 0 and c.radius[0] + reach > far:
        raise ConfigError(
            f"env.radius: a static disc of radius {c.radius[0]:g} m keeps {c.radius[0] + reach:.3g} m from the "
            f"start (its radius, the robot's {robot_reach:g} m, start_keep_out={c.start_keep_out:g}), but the field "
            f"field_x={list(c.field_x)}, field_y={list(c.field_y)} reaches only {far:.3g} m from it: no layout with "
            f"n_static={list(c.n_static)} exists"
        )
    if c.n_people[0] > 0:
        far_person = math.hypot(c.goal_distance[1], 3.0)  # people start 1.5-3 m beside the way, at most d along it
        if c.person_radius + reach > far_person:
            raise ConfigError(
                f"env.person_radius: a person of radius {c.person_radius:g} m keeps {c.person_radius + reach:.3g} m "
                f"from the start, but people start at most {far_person:.3g} m from it (3 m beside the way, "
                f"goal_distance={list(c.goal_distance)}): no layout with n_people={list(c.n_people)} exists"
            )


#: EnvConfig's [min, max] fields: (lo, hi, whole numbers, reason)
_RANGES = {
    "n_static": (0, 50, True, ""),
    "n_people": (0, 50, True, ""),
    "radius": (0.0, MAX_RADIUS, False, _WHY_RADIUS),
    "person_speed": (0.0, MAX_SPEED, False, _WHY_SPEED),
    "goal_distance": (0.0, MAX_GOAL_DISTANCE, False, f" m (the observation holds the goal within ±{MAX_EXTENT:g} m)"),
    "field_x": (-MAX_EXTENT, MAX_EXTENT, False, _WHY_EXTENT),
    "field_y": (-MAX_EXTENT, MAX_EXTENT, False, _WHY_EXTENT),
}
#: EnvConfig's number fields: (lo, hi, reason)
_NUMBERS = {
    "person_radius": (0.0, MAX_RADIUS, _WHY_RADIUS),
    "goal_angle": (0.0, math.pi, " rad"),
    "start_keep_out": (0.0, MAX_EXTENT, _WHY_EXTENT),
    "goal_keep_out": (0.0, MAX_EXTENT, _WHY_EXTENT),
    **{
        name: (0.0, math.inf, "")
        for name in ("w_progress", "goal_bonus", "w_correction", "step_cost", "collision_penalty", "fall_penalty")
    },
}
#: EnvConfig's integer fields: (lo, hi)
_INTEGERS = {"n_obs_obstacles": (0, 32), "max_tries": (1, 100000)}


@dataclass(frozen=True)
class StepResult:
    """One simulated policy step, as the step hooks pass it on."""

    proposal: np.ndarray  # (Δx, Δy, Δθ) in the support frame
    support: str  # the support foot the proposal was made from
    outcome: StepOutcome
    audit: Audit
    distance: float  # CoM to goal after the step
    progress: float  # decrease of that distance
    reached: bool


class SafeWalkEnv(gym.Env):
    """Walk to a goal among obstacles; every footstep goes through a safety filter.

    ## Description

    A humanoid (HRP-2's dimensions, a point-mass walking model) stands at the
    origin. Each episode a goal and a layout of obstacles are drawn. Every env
    step is one **policy step** (8 MPC cycles of 0.1 s, the 14 cycles of a
    start from standing): the policy proposes where the swing foot lands, the
    safety filter (``safety_filter="mpc"``) certifies the nearest footstep from
    which the robot stays balanced and clear of every obstacle for ever (or, if
    none exists, follows its committed plan and stands), and the walking MPC
    executes it. With ``safety_filter="none"`` the proposal, clipped to the
    kinematic box, lands as it is and nothing prevents a collision.

    | id | scene |
    |---|---|
    | ``wpg_gym/SafeWalk0-v0`` | no obstacles |
    | ``wpg_gym/SafeWalk1-v0`` | 3–6 static circles |
    | ``wpg_gym/SafeWalk2-v0`` | 2–4 static circles and 1–3 people walking across at constant velocity |

    ## Arguments

    ``scene`` ("empty", "static", "crowd"), ``safety_filter`` ("mpc", "none", or the benchmark's
    baselines "footstep" and "humoto", :mod:`wpg_gym.baseline_filters`),
    ``render_mode`` (None, "rgb_array", "human"): another value raises ``ValueError``.
    ``config``: an :class:`EnvConfig` or a mapping of its fields (updating the
    scene's counts); see EnvConfig for every field's bounds and their reasons.
    ``robot``, ``mpc``, ``avoidance``, ``filter_config``: the config dataclass
    (RobotConfig, MPCConfig, AvoidanceConfig, FilterConfig) or a mapping of its
    fields, built and checked as in a YAML file (``robot={"com_height": 0.8}``).
    Invalid values, unknown keys and other types raise ``ConfigError`` (a
    ``ValueError``) naming the field: ``robot.com_height: must be > 0, got -1``.

    ## Action Space

    ``Box(-1, 1, (3,), float32)``, scaled to the kinematic box of the swing
    foot, in the frame of the support foot:

    | index | meaning | scaling |
    |---|---|---|
    | 0 | Δx forward | ``a·step_x_max`` (±0.2 m) |
    | 1 | Δy lateral, away from the support | ``step_y_min + (a+1)/2·(step_y_max − step_y_min)`` (0.19–0.3 m) |
    | 2 | Δθ yaw | ``a·step_yaw_max`` (±0.4 rad) |

    The lateral step is taken on the swing foot's side: the entry is mirrored
    with the side, so that the same action means the same step shape for
    either foot. An action is 3 real numbers: a list, a tuple or an array of
    any integer or float dtype (NumPy scalars as entries are fine). Entries
    outside [−1, 1] are clipped, deliberately (a Gaussian policy's samples
    leave the box). Anything else raises ``ValueError`` naming ``action`` or
    ``action[i]``: another length or shape, NaN or inf, strings, booleans
    (True is not 1 here), complex numbers (the imaginary part would be lost),
    object arrays, None.

    ## Observation Space

    ``Box(low, high, (2 + 6 + 4 + 2 + 6K + 3,), float32)`` with K = ``n_obs_obstacles`` (5):
    everything in the frame of the support foot (x forward, y left), metres,
    seconds, radians.

    | slice | entries | bounds |
    |---|---|---|
    | 0:2 | goal position (x, y) | ±20 |
    | 2:8 | CoM position (x, y), velocity (x, y), acceleration (x, y) | ±2, ±3, ±30 |
    | 8:12 | swing foot (x, y, cos θ, sin θ) | ±1 |
    | 12 | support foot: +1 left, −1 right | ±1 |
    | 13 | standing (1) or walking (0) | [0, 1] |
    | 14:14+6K | per nearest obstacle (by clearance), 6 entries: | |
    | | relative centre (x, y) | ±20 |
    | | radius | [0, 5] |
    | | relative velocity (x, y) | ±3 |
    | | present (1) or absent (0; the other five entries are 0) | [0, 1] |
    | −3: | the filter's last correction (certified − proposed Δx, Δy) and whether it intervened | ±1, [0, 1] |

    Values beyond the bounds are clipped; the input checks below keep goals
    and obstacles inside them.

    ## Rewards

    Every term is reported in ``info["rewards"]``; the reward is their sum.

    | term | value |
    |---|---|
    | progress | ``w_progress`` (1.0) × decrease of the CoM's distance to the goal (m) |
    | goal | ``goal_bonus`` (10) once, when the CoM is within ``goal_radius`` (0.3 m) |
    | correction | −``w_correction`` (1.0) × the filter's correction (m) |
    | step | −``step_cost`` (0.01) every step |
    | collision | −``collision_penalty`` (10) when the CoM comes closer to an obstacle than its required distance |
    | fall | −``fall_penalty`` (10) when the unfiltered robot has no feasible balance plan |

    Collisions are checked between the samples too.

    ## Starting State

    Standing, feet at (0, ±0.095), CoM at rest between them. The goal lies
    ``goal_distance`` (3–5 m) away within ±``goal_angle`` (0.6 rad) of the x
    axis. Obstacles are drawn by rejection sampling (``self.np_random`` only)
    with keep-out distances around the start and the goal, and the layout is
    accepted only if the filter can certify a first step; after ``max_tries``
    (200) the reset raises ``RuntimeError``. ``seed`` is None or an integer
    ≥ 0 (``ValueError`` otherwise).

    ``reset(options={"obstacles": [...], "goal": (x, y)})`` pins a layout;
    either key may be left out (the other part is drawn) and no other is
    allowed. ``options`` must be a dict (or None). Every violation below
    raises ``ValueError`` naming the option (``options['obstacles'][2].radius``):

    - ``obstacles``: a list, each a ``Circle``, ``(x, y, radius[, vx, vy])``
      or ``{"center": [x, y], "radius": r, "velocity": [vx, vy]}`` (radius
      and velocity optional, 0 by default), of finite real numbers. Walls are
      not taken (the observation has no place for them). Each must fit the
      observation: centre within ±20 m (``MAX_EXTENT``), radius at most 5 m
      (``MAX_RADIUS``), speed at most 2.5 m/s (``MAX_SPEED``: relative
      velocities are observed within ±3 m/s, and the CoM moves at 0.62
      m/s at most measured, docs/safety.md; the few cm/s beyond ±3 m/s a
      relative velocity can reach are clipped). None may hold the CoM's start (0, 0) inside its required
      distance (radius + robot radius + safety margin) at t = 0: the episode
      would start in collision. A moving obstacle that reaches the start only
      later is fine. Otherwise a pinned layout is used as given, even one in
      which no first step can be certified (the robot then stands).
    - ``goal``: 2 finite real numbers, more than ``goal_radius`` and at most
      15 m (``MAX_GOAL_DISTANCE``) from the start: the observation holds the
      goal within ±20 m, which leaves 5 m to walk away from it before it is
      clipped. It must lie outside the required distance of every pinned
      static obstacle (the CoM could never reach it). With pinned obstacles
      and no pinned goal, goals are drawn until one keeps ``goal_keep_out``
      + ``goal_radius`` from the static ones.

    ## Episode End

    Terminated on reaching the goal (success), a collision, or a fall;
    truncated by the registered time limit (120 policy steps). Without it
    (``SafeWalkEnv`` itself, or ``gym.make(..., max_episode_steps=-1)``) an
    episode may run for ever in bounded memory: nothing grows per step (the
    rendered CoM trail keeps the last ``TRAIL_POINTS`` samples, and only
    with a render mode); ``python benchmarks/bench.py soak`` measures it.

    ## Info

    ``rewards`` (per term), ``cost`` (1.0 on a step with a collision, else 0),
    ``collision_standing`` (the CoM was at rest, slower than 1 cm/s, at every
    point of that collision: passive safety allows those with moving
    obstacles), ``collision_moving`` (a collision while the CoM moved, audited
    between samples by :mod:`wpg_gym.audit`), ``min_clearance`` (over the
    step, between samples), ``filter`` (the report as a dict), ``is_success``,
    ``standing``, and ``episode_stats``: the episode's running totals (return,
    length, collisions, interventions, fallbacks, standing steps, mean
    correction), so the last step carries the episode's whether it terminated
    or was truncated (not ``episode``, which Gymnasium's and SB3's
    episode-statistics wrappers own). The report's
    wall-clock solve times are left out of info (identical runs must give
    identical infos); ``env.unwrapped.last_report`` holds the full report.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}
    #: half the width of the rendered view (m)
    render_view = 1.3

    def __init__(
        self,
        scene: str = "static",
        safety_filter: str = "mpc",
        render_mode: str | None = None,
        config: EnvConfig | Mapping[str, Any] | None = None,
        robot: RobotConfig | Mapping[str, Any] | None = None,
        mpc: MPCConfig | Mapping[str, Any] | None = None,
        avoidance: AvoidanceConfig | Mapping[str, Any] | None = None,
        filter_config: FilterConfig | Mapping[str, Any] | None = None,
    ) -> None:
        checks.choice("scene", scene, sorted(SCENES))
        checks.choice("safety_filter", safety_filter, FILTER_NAMES)
        if render_mode is not None:
            checks.choice("render_mode", render_mode, self.metadata["render_modes"])
        cfg = _env_config(scene, config)
        self.cfg = cfg
        self.scene = scene
        self.render_mode = render_mode
        fc = section(FilterConfig, "filter_config", filter_config)
        if isinstance(mpc, Mapping) and "N" not in mpc:  # the filter's horizon, not the walks' default
            mpc = {**mpc, "N": (fc or FilterConfig()).horizon}
        self.filter = make_filter(
            safety_filter,
            robot=section(RobotConfig, "robot", robot),
            mpc=section(MPCConfig, "mpc", mpc),
            avoidance=section(AvoidanceConfig, "avoidance", avoidance),
            config=fc,
        )
        self.robot = self.filter.robot
        _refuse_impossible(cfg, self.robot.robot_radius + self.robot.safety_margin)
        self._compiled = self.filter.mpc.engine is not None  # the per-step work compiled too
        self.safety_filter = safety_filter
        self.layout = ObservationLayout(cfg.n_obs_obstacles)
        self.observation_space = self.layout.space()
        self.action_space = spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        self._renderer = None
        self.last_report = None  # the filter's full report of the last step (with its solve times)
        self.last_outcome = None  # the cycles the last step executed (wpg_gym.filter.StepOutcome)
        self.goal = np.zeros(2)
        self.obstacles: tuple[Circle, ...] = ()
        self.required: np.ndarray = np.zeros(0)
        self._last = None
        self._trail: collections.deque | None = None

    # ------------------------------------------------------------------ layout
    def _sample_layout(self) -> tuple[np.ndarray, list[Circle]]:
        return draw_layout(self.cfg, self.np_random)

    def _required(self, o: Circle) -> float:
        return o.required(self.robot.robot_radius, self.robot.safety_margin)

    def _layout_ok(self, goal: np.ndarray, obs: Sequence[Circle]) -> bool:
        return self._layout_fault(goal, obs) is None

    def _layout_fault(self, goal: np.ndarray, obs: Sequence[Circle]) -> str | None:
        """Why a drawn layout is refused ("start", "goal"), or None."""
        keep_out = self.cfg.start_keep_out
        if not all(float(clearance(o, START, 0.0, self._required(o))) >= keep_out for o in obs):
            return "start"
        return None if self._goal_ok(goal, obs) else "goal"

    def _goal_ok(self, goal: np.ndarray, obs: Sequence[Circle]) -> bool:
        """The goal keeps goal_keep_out + goal_radius from every static obstacle's required distance."""
        keep_out = self.cfg.goal_keep_out + self.cfg.goal_radius
        return all(o.moving or float(clearance(o, goal, 0.0, self._required(o))) >= keep_out for o in obs)

    def _first_plan_ok(self) -> bool:
        """The filter can certify a first step (standing in place is always offered)."""
        _, report = self.filter.certify(None, self._proposal(np.zeros(3, dtype=np.float32)))
        return not report.fallback

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        if seed is not None and not (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0):
            raise ValueError(f"seed: expected None or an integer >= 0, got {checks.got(seed)}")  # as Gymnasium, named
        super().reset(seed=None if seed is None else int(seed))
        pinned_goal, pinned_obs = self._pinned(options)
        faults = collections.Counter()
        for _ in range(self.cfg.max_tries):
            goal, obs = self._sample_layout()
            goal = goal if pinned_goal is None else pinned_goal
            obs = obs if pinned_obs is None else pinned_obs
            if pinned_obs is not None:  # a pinned layout is used as given; a drawn goal must be clear of it
                if pinned_goal is not None or self._goal_ok(goal, obs):
                    self.filter.reset(obstacles=obs)
                    break
                continue
            self.filter.reset(obstacles=obs)
            fault = self._layout_fault(goal, obs) or (None if self._first_plan_ok() else "first_plan")
            if fault is None:
                break
            faults[fault] += 1
        else:
            hint = "pin a goal as well" if pinned_obs is not None else self._draw_hint(faults)
            raise RuntimeError(f"SafeWalk reset: no valid layout after max_tries={self.cfg.max_tries} draws; {hint}")
        return self._start_episode(goal, obs)

    def _draw_hint(self, faults: collections.Counter) -> str:
        """The settings behind the check most draws failed, with their values."""
        c = self.cfg
        why = {
            "start": (
                "the start keep-out",
                f"start_keep_out={c.start_keep_out:g}, radius={list(c.radius)}, person_radius={c.person_radius:g}, "
                f"field_x={list(c.field_x)}, field_y={list(c.field_y)}",
            ),
            "goal": (
                "the goal keep-out",
                f"goal_keep_out={c.goal_keep_out:g}, goal_radius={c.goal_radius:g}, radius={list(c.radius)}, "
                f"n_static={list(c.n_static)}, goal_distance={list(c.goal_distance)}",
            ),
            "first_plan": (
                "a certified first step (the robot could not even stand)",
                f"n_people={list(c.n_people)}, person_radius={c.person_radius:g}, person_speed={list(c.person_speed)}",
            ),
        }
        parts = [f"{n} of {c.max_tries} failed {why[k][0]} ({why[k][1]})" for k, n in faults.most_common()]
        return "; ".join(parts) + ": relax the settings named (env config)"

    def _start_episode(self, goal: np.ndarray, obs: Sequence[Circle]):
        """Begin an episode on a layout (the filter reset on it): the totals, the trail, the first observation."""
        self.goal = goal
        self.obstacles = tuple(obs)
        self.required = np.array([self._required(o) for o in obs])
        self._obstacle_arrays = self._kernels.obstacle_arrays(self.obstacles) if self._compiled else None
        self._dist = self._goal_distance()
        self._last = {
            "proposal": None,
            "report": None,
            "correction": np.zeros(2),
            "intervened": False,
            "collided": False,
        }
        self._trail = self._new_trail()
        self._totals = {
            "return": 0.0,
            "length": 0,
            "collisions": 0,
            "interventions": 0,
            "fallbacks": 0,
            "standing_steps": 0,
            "correction": 0.0,
        }
        if self.render_mode == "human":
            self.render()
        return self._obs(), {"goal": self.goal.copy(), "n_obstacles": len(self.obstacles)}

    # ------------------------------------------------------------------ input checks
    def _pinned(self, options: Any) -> tuple[np.ndarray | None, list[Circle] | None]:
        """The goal and obstacles pinned by reset options (None: drawn), checked (see "Starting State")."""
        if options is None:
            return None, None
        if not isinstance(options, Mapping):
            raise ValueError(
                f"reset options: expected a dict with the keys 'goal' and/or 'obstacles', or None, "
                f"got {checks.got(options)}"
            )
        unknown = sorted(map(str, set(options) - {"obstacles", "goal"}))
        if unknown:
            raise ValueError(f"reset options: unknown key(s) {unknown}; allowed: ['goal', 'obstacles']")
        obs = options.get("obstacles")
        if obs is not None:
            obs = self._pinned_obstacles(obs)
        goal = options.get("goal")
        if goal is not None:
            goal = self._pinned_goal(goal, obs or [])
        return goal, obs

    def _pinned_obstacles(self, obs: Any) -> list[Circle]:
        field = "options['obstacles']"
        if not isinstance(obs, (list, tuple)):
            raise ValueError(f"{field}: expected a list of obstacles ({_OBSTACLE_FORMS}), got {checks.got(obs)}")
        circles = [_plausible(f"{field}[{i}]", _as_circle(f"{field}[{i}]", o)) for i, o in enumerate(obs)]
        for i, o in enumerate(circles):
            req = self._required(o)
            dist = float(np.hypot(*(np.asarray(o.center) - START)))
            if dist < req:
                raise ValueError(
                    f"{field}[{i}]: the start (the CoM at (0, 0)) must lie at least the required distance "
                    f"{req:.3g} m from its centre (radius {o.radius:g} + robot radius {self.robot.robot_radius:g} "
                    f"+ safety margin {self.robot.safety_margin:g}), got {dist:.3g} m (clearance {dist - req:.3g} m): "
                    f"the episode would start in collision"
                )
        return circles

    def _pinned_goal(self, goal: Any, obs: Sequence[Circle]) -> np.ndarray:
        field = "options['goal']"
        g = checks.real_vector(field, goal, 2, "a point (x, y) of 2 numbers")
        dist = float(np.hypot(*(g - START)))
        if not self.cfg.goal_radius < dist <= MAX_GOAL_DISTANCE:
            raise ValueError(
                f"{field}: must lie more than goal_radius={self.cfg.goal_radius:g} m and at most "
                f"{MAX_GOAL_DISTANCE:g} m from the start (0, 0) (the observation holds the goal within "
                f"±{MAX_EXTENT:g} m), got {g.tolist()} at {dist:.3g} m"
            )
        for i, o in enumerate(obs):
            cl = float(clearance(o, g, 0.0, self._required(o)))
            if not o.moving and cl < 0:
                raise ValueError(
                    f"{field}: must lie outside the required distance {self._required(o):.3g} m of every static "
                    f"obstacle (the CoM could never reach it), got {g.tolist()}, {cl + self._required(o):.3g} m "
                    f"from the centre of options['obstacles'][{i}]"
                )
        return g

    def _new_trail(self) -> collections.deque | None:
        """The rendered CoM trail: the last TRAIL_POINTS samples, and nothing kept without a render mode."""
        if self.render_mode is None:
            return None
        return collections.deque([tuple(self.filter.com[[0, 3]].tolist())], maxlen=TRAIL_POINTS)

    def _proposal(self, action: np.ndarray) -> np.ndarray:
        r = self.robot
        swing_left = self.filter.support == "right"
        side = 1.0 if swing_left else -1.0
        a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        dy = r.step_y_min + (a[1] + 1.0) / 2.0 * (r.step_y_max - r.step_y_min)
        return np.array([a[0] * r.step_x_max, side * dy, a[2] * r.step_yaw_max])

    @property
    def _kernels(self):
        """The compiled per-step kernels (a module: looked up, not held, so that the env pickles)."""
        from ..compiled import env_kernels

        return env_kernels

    def _goal_distance(self) -> float:
        c, g = self.filter.com, self.goal
        return float(np.hypot(c[0] - g[0], c[3] - g[1]))

    def step(self, action):
        if not hasattr(self, "_totals"):
            raise gym.error.ResetNeeded("step() called before reset(): call env.reset() first")
        step = self._simulate(_checked_action(action))
        rewards = self._rewards(step)
        reward = float(sum(rewards.values()))
        terminated = self._is_terminated(step)
        self._record(step, reward)
        info = self._info(step, rewards)
        if self.render_mode == "human":
            self.render()
        return self._obs(), reward, terminated, False, info

    # ------------------------------------------------------------------ step hooks
    def _simulate(self, action: np.ndarray) -> StepResult:
        """Propose, filter and walk one policy step; audit the executed path between samples."""
        support = self.filter.support
        proposal = self._proposal(action)
        outcome = self.filter.step(proposal)
        # the executed path audited between samples, without the constraint rows
        au = self._audit(outcome)
        dist = self._goal_distance()
        progress, self._dist = self._dist - dist, dist
        return StepResult(proposal, support, outcome, au, dist, progress, dist < self.cfg.goal_radius)

    def _audit(self, outcome: StepOutcome) -> Audit:
        m = self.filter.mpc
        if not self._compiled or not self.obstacles:
            return audit_trajectory(
                self.obstacles, self.required, outcome.times, outcome.com, outcome.cop, m.T, m.omega
            )
        ts, Ai, Bi = substep_matrices(m.T, m.omega)
        kind, center, vel, _, normal = self._obstacle_arrays
        mn, per, contact, moving, vmax = self._kernels.audit_path(
            outcome.times,
            outcome.com,
            outcome.cop,
            ts,
            Ai,
            Bi,
            kind,
            center,
            vel,
            normal,
            self.required,
            REST_SPEED,
            1e-9,
        )
        return Audit(mn, per, contact, moving, vmax)

    def _rewards(self, step: StepResult) -> dict[str, float]:
        """The reward terms (their sum is the reward)."""
        cfg, report = self.cfg, step.outcome.report
        return {
            "progress": cfg.w_progress * step.progress,
            "goal": cfg.goal_bonus if step.reached else 0.0,
            "correction": -cfg.w_correction * report.correction,
            "step": -cfg.step_cost,
            "collision": -cfg.collision_penalty if step.audit.contact else 0.0,
            "fall": -cfg.fall_penalty if report.fell else 0.0,
        }

    def _is_terminated(self, step: StepResult) -> bool:
        """Success, a collision or a fall ends the episode."""
        return bool(step.reached or step.audit.contact or step.outcome.report.fell)

    def _record(self, step: StepResult, reward: float) -> None:
        """Keep what the observation, the rendering and the episode totals need of this step."""
        report = step.outcome.report
        t = self._totals
        t["return"] += reward
        t["length"] += 1
        t["collisions"] += int(step.audit.contact)
        t["interventions"] += int(report.intervened)
        t["fallbacks"] += int(report.fallback)
        t["standing_steps"] += int(report.standing)
        t["correction"] += report.correction
        # the observed correction, in the proposal's frame (a mirrored start is reported in it too)
        c0, c1, c2 = report.certified.tolist()
        if math.isnan(c0) or math.isnan(c1) or math.isnan(c2):
            correction = np.zeros(2)
        else:  # certified - proposed, clipped to [-1, 1] (as np.clip: the same floats)
            p0, p1 = step.proposal[0], step.proposal[1]
            correction = np.array([min(max(c0 - p0, -1.0), 1.0), min(max(c1 - p1, -1.0), 1.0)])
        self._last = {
            "proposal": step.proposal,
            "support": step.support,
            "report": report,
            "correction": correction,
            "intervened": report.intervened,
            "collided": step.audit.contact,
        }
        if self._trail is not None:
            self._trail.extend(map(tuple, step.outcome.com[:, [0, 3]].tolist()))
        self.last_report = report
        self.last_outcome = step.outcome

    def _info(self, step: StepResult, rewards: dict[str, float]) -> dict[str, Any]:
        report, au = step.outcome.report, step.audit
        filt = report.as_dict()
        for k in _TIMING_KEYS:  # wall-clock times would make identical runs differ: see last_report
            filt.pop(k)
        return {
            "rewards": rewards,
            "cost": 1.0 if au.contact else 0.0,
            "collision": au.contact,
            "collision_standing": au.contact_at_rest,
            "collision_moving": au.moving_contact,
            "min_clearance": au.min_clearance,
            "filter": filt,
            "is_success": bool(step.reached),
            "standing": bool(report.standing),
            "fell": bool(report.fell),
            "distance_to_goal": step.distance,
            # running totals: on the last step (terminated, or truncated by a TimeLimit wrapper the
            # env cannot see) they are the episode's
            "episode_stats": self._episode_totals(),
        }

    def _episode_totals(self) -> dict[str, float]:
        t = dict(self._totals)
        t["mean_correction"] = t.pop("correction") / max(1, t["length"])
        return t

    # ------------------------------------------------------------------ observation
    def _obs(self) -> np.ndarray:
        if self._compiled:
            return self._observe_arrays(*self._obstacle_arrays, self.required)
        return self.layout.fill(self._observed(self.obstacles, self.required))

    def _observe_arrays(self, kind, center, velocity, radius, normal, required) -> np.ndarray:
        """The observation from the compiled kernel, the slots' obstacles as arrays (what :meth:`_observed`
        and ObservationLayout.fill make on the numpy path)."""
        f = self.filter
        last = self._last or {}
        return self._kernels.observe(
            self.goal,
            f.com,
            f.feet.of(f.support),
            f.feet.of("left" if f.support == "right" else "right"),
            f.support == "left",
            f.standing,
            f.time,
            kind,
            center,
            velocity,
            radius,
            normal,
            required,
            last.get("correction", _ZERO2),
            bool(last.get("intervened")),
            self.layout.n_obstacles,
            self.layout.low,
            self.layout.high,
        )

    def _observed(self, obstacles: Sequence, required: Sequence[float]) -> ObservedState:
        """What the observation is made of now, with these obstacles in its slots."""
        f = self.filter
        last = self._last or {}
        return ObservedState(
            goal=self.goal,
            com=f.com,
            support_foot=f.feet.of(f.support),
            swing_foot=f.feet.of("left" if f.support == "right" else "right"),
            support_left=f.support == "left",
            standing=f.standing,
            time=f.time,
            obstacles=obstacles,
            required=required,
            correction=last.get("correction", np.zeros(2)),
            intervened=bool(last.get("intervened")),
        )

    # ------------------------------------------------------------------ rendering
    def _scene(self):
        from ..rendering import Scene

        f = self.filter
        last = self._last or {}
        proposal = certified = None
        report = last.get("report")
        sup_name = last.get("support")
        if last.get("proposal") is not None and sup_name is not None:
            p = np.asarray(last["proposal"], dtype=float)
            c = None if report is None or np.isnan(report.certified).any() else np.asarray(report.certified)
            used = sup_name
            if report is not None and report.swing_foot is not None:
                used = "left" if report.swing_foot == "right" else "right"
            if used != sup_name:  # a mirrored standing start: the report speaks in the proposal's frame
                p = p * (1.0, -1.0, -1.0)
                c = None if c is None else c * (1.0, -1.0, -1.0)
            ref = f.feet.of(used)  # the support foot did not move during the step
            R = rot(float(ref[2]))
            proposal = np.array([*(ref[:2] + R @ p[:2]), ref[2] + p[2]])
            if c is not None:
                certified = np.array([*(ref[:2] + R @ c[:2]), ref[2] + c[2]])
        plan = f.mpc.plan
        text = [
            f"t = {f.time:5.1f} s   filter: {self.safety_filter}"
            + (f"   goal {self._dist:.2f} m away" if hasattr(self, "_dist") else "")
        ]
        if report is not None:
            if certified is None:
                step = "no footstep certified"
            elif report.intervened:
                step = f"footstep corrected by {100.0 * report.correction:.1f} cm"
            else:
                step = "footstep certified as proposed"
            flags = [
                ("fallback plan", report.fallback),
                ("standing", report.standing),
                ("COLLISION", bool(last.get("collided"))),
            ]
            text.append("   ".join([step, *(name for name, on in flags if on)]))
        return Scene(
            feet=(f.feet.left.copy(), f.feet.right.copy()),
            support=f.support,
            foot_size=(self.robot.foot_length, self.robot.foot_width),
            proposal=proposal,
            certified=certified,
            obstacles=self.obstacles,
            required=list(self.required),
            time=f.time,
            plan_com=None if plan is None else plan.com[:, [0, 3]],
            plan_cop=None if plan is None else plan.cop,
            com=f.com[[0, 3]].copy(),
            com_trail=np.array(self._trail) if self._trail else None,
            goal=self.goal.copy(),
            goal_radius=self.cfg.goal_radius,
            text=text,
            collided=bool(last.get("collided")),
        )

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        from ..rendering import Renderer

        if self._renderer is None:
            self._renderer = Renderer(view=self.render_view)
        scene = self._scene()
        if self.render_mode == "rgb_array":
            return self._renderer.rgb_array(scene)
        self._renderer.human(scene)
        return None

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _env_config(scene: str, config: Any) -> EnvConfig:
    """The env config: an EnvConfig as given, or the scene's settings updated by a mapping of fields."""
    if isinstance(config, EnvConfig):
        return config
    if config is not None and not isinstance(config, Mapping):
        raise ConfigError(f"config: expected an EnvConfig, a mapping of its fields or None, got {checks.got(config)}")
    return section(EnvConfig, "env", {**SCENES[scene], **(config or {})})


_ACTION = "3 finite numbers (Box(-1, 1, (3,)); entries outside [-1, 1] are clipped)"


def _checked_action(action: Any) -> np.ndarray:
    """The action as 3 floats: a list, tuple or array (any int or float dtype) of real numbers."""
    if not isinstance(action, (list, tuple)) and hasattr(action, "__array__"):  # arrays, tensors, NumPy scalars
        action = np.asarray(action)
        if action.shape == (3,) and action.dtype.kind in "iuf":  # a policy's action: the floats real_vector gives
            a = action.astype(float)
            if math.isfinite(a[0]) and math.isfinite(a[1]) and math.isfinite(a[2]):
                return a
        if action.dtype.kind not in "iuf":  # booleans, complex numbers, objects, strings
            raise ValueError(f"action: expected {_ACTION}, got {checks.got(action)} of dtype {action.dtype}")
    return checks.real_vector("action", action, 3, _ACTION)


_OBSTACLE_FORMS = "each a Circle, (x, y, radius[, vx, vy]) or {'center': [x, y], 'radius': r[, 'velocity': [vx, vy]]}"


def _as_circle(field: str, o: Any) -> Circle:
    """A pinned obstacle in one of the _OBSTACLE_FORMS, with errors naming ``field``."""
    if isinstance(o, Circle):
        return o
    if isinstance(o, Mapping):
        unknown = sorted(map(str, set(o) - {"center", "radius", "velocity"}))
        if unknown or "center" not in o:
            problem = f"unknown key(s) {unknown}" if unknown else "no 'center'"
            raise ValueError(
                f"{field}: a dict obstacle has the keys 'center' and optionally 'radius', 'velocity', "
                f"got {checks.got(o)} ({problem})"
            )
        return Circle(
            checks.pair(f"{field}['center']", o["center"]),
            checks.number(f"{field}['radius']", o.get("radius", 0.0), 0.0),
            checks.pair(f"{field}['velocity']", o.get("velocity", (0.0, 0.0))),
        )
    if not (checks.is_flat(o) and len(o) in (3, 5)):
        raise ValueError(f"{field}: expected {_OBSTACLE_FORMS.removeprefix('each ')}, got {checks.got(o)}")
    # every entry named as the Circle's field it becomes: a NaN radius and a negative one alike (.radius)
    names = [
        f"{field}.center[0]",
        f"{field}.center[1]",
        f"{field}.radius",
        f"{field}.velocity[0]",
        f"{field}.velocity[1]",
    ]
    v = [checks.number(name, x) for name, x in zip(names, o)]
    return Circle((v[0], v[1]), checks.number(f"{field}.radius", v[2], 0.0), tuple(v[3:5]) or (0.0, 0.0))


def _plausible(field: str, o: Circle) -> Circle:
    """A pinned obstacle the observation can hold: centre within ±20 m, radius <= 5 m, speed <= 2.5 m/s."""
    for i, c in enumerate(o.center):
        checks.number(f"{field}.center[{i}]", c, -MAX_EXTENT, MAX_EXTENT, why=_WHY_EXTENT)
    checks.number(f"{field}.radius", o.radius, 0.0, MAX_RADIUS, why=_WHY_RADIUS)
    checks.number(f"{field}.speed", math.hypot(*o.velocity), 0.0, MAX_SPEED, why=_WHY_SPEED)
    return o
