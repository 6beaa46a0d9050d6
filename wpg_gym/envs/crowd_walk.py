"""CrowdWalk: SafeWalk among people moved by a pedestrian engine, sensed and predicted with error.

The levels ``wpg_gym/SafeWalk3-v0`` (CrowdNav's circle crossing) and
``wpg_gym/SafeWalk4-v0`` (a walled room with static obstacles and a crowd),
and the pinned scenarios of :mod:`.crowd_scenes`, all through
:class:`CrowdWalkEnv`. What differs from :class:`~.safe_walk.SafeWalkEnv`:

- **Truth.** A :class:`~wpg_gym.crowd.people.Crowd` holds the people and
  steps them after every MPC cycle, the robot at its executed CoM (visible
  to them, or not: ``robot_visible``).
- **Belief.** After every cycle a :class:`~wpg_gym.crowd.sensing.Sensor`
  reads the people in range and view, with bounded noise, velocities
  estimated from its tracks; the filter is then given the static obstacles,
  the walls and the sensed people as :class:`~wpg_gym.obstacles.Person`
  obstacles widened by the declared :class:`~wpg_gym.crowd.prediction.MotionModel`.
  The filter and the policy never read the simulator.
- **Audit.** Every step's CoM path is checked between samples against the
  people's true paths (:func:`~wpg_gym.crowd.audit.crowd_contacts`), and a
  :class:`~wpg_gym.crowd.audit.ModelCheck` says whether each person stayed
  inside the model: ``info["collision_outside_model"]`` marks contacts with
  people who did not (or were not sensed), outside the claim.
- **Observation.** SafeWalk's vector with ``n_obs_obstacles`` +
  ``n_obs_people`` obstacle slots, holding the nearest (by clearance) of the
  static discs, the walls' nearest points (radius 0) and the sensed people
  (their estimated positions and velocities): what the robot knows, never
  the truth.

Start: standing at the origin facing +x; the people walk ``sensor.window``
cycles before t = 0, so the first estimates have velocities.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from .. import checks
from ..audit import Audit
from ..config import AvoidanceConfig, ConfigError, FilterConfig, MPCConfig, RobotConfig, section
from ..crowd.audit import ModelCheck, crowd_contacts
from ..crowd.people import Crowd, CrowdTruth
from ..crowd.prediction import MODELS, MotionModel
from ..crowd.sensing import Sensor, SensorConfig
from ..geometry import required_distance
from ..obstacles import Circle, ObstacleSet, PendingObstacles, Person, Wall
from .crowd_scenes import SCENE_KINDS, CrowdScene, draw_scene
from .observation import ObservationLayout
from .safe_walk import START, SafeWalkEnv, StepResult

__all__ = ["CrowdConfig", "CrowdWalkEnv", "DENSITIES", "CROWD_ENV_FIELDS", "check_env_config", "crowd_config"]

#: the room's density presets (people per m²)
DENSITIES = {"sparse": 0.05, "medium": 0.1, "dense": 0.2, "packed": 0.3}


@dataclass(frozen=True)
class CrowdConfig:
    """The crowd levels' settings (every field has a default; ``crowd=`` takes a mapping of them).

    Scene: ``scene`` (SCENE_KINDS); ``n_people`` [min, max] (the crossing and,
    without a density, the room); ``density`` (people per m² in the room,
    DENSITIES has presets); ``circle_radius``, ``crossing_noise`` (m);
    ``room_size`` (m); ``n_static``, ``radius`` (static discs);
    ``goal_distance``, ``goal_angle`` (the room's goal); ``person_radius``,
    ``person_speed`` [min, max] (m/s); shares of the room's people:
    ``social_force_share`` (the rest ORCA), ``ignore_share`` (ignore the
    robot: social force only), ``standing_share``, ``group_share``;
    ``regoal_rate`` (1/s); ``start_keep_out`` (m); ``people_max_accel``
    (m/s², None: as the engine moves them): the people's acceleration bound.
    People see the robot: ``robot_visible``.
    Sensing: ``sensor_range`` (m), ``fov`` (rad), ``noise`` (m, a bound),
    ``window`` (cycles), ``occlusion``. Model: ``model`` (MODELS), ``a_max``
    (m/s²), ``v_max`` (m/s). Observation: ``n_obs_people``. ``measure_disturbance``:
    also walk the same people without the robot (a twin crowd that does not see it, the same
    draws), for the people's extra path (``info["people_path"]`` against ``["people_path_alone"]``).
    """

    scene: str = "room"
    n_people: tuple[int, int] = (5, 5)
    density: float | None = 0.2
    circle_radius: float = 4.0
    crossing_noise: float = 0.5
    room_size: float = 10.0
    n_static: tuple[int, int] = (5, 10)
    radius: tuple[float, float] = (0.2, 0.5)
    goal_distance: tuple[float, float] = (5.0, 7.5)
    goal_angle: float = 0.6
    person_radius: float = 0.3
    person_speed: tuple[float, float] = (0.5, 1.5)
    social_force_share: float = 0.3
    ignore_share: float = 0.1
    standing_share: float = 0.1
    group_share: float = 0.2
    regoal_rate: float = 0.05
    start_keep_out: float = 0.5
    people_max_accel: float | None = None
    robot_visible: bool = True
    sensor_range: float = 5.0
    fov: float = 2.0 * math.pi
    noise: float = 0.0
    window: int = 3
    occlusion: bool = False
    model: str = "acceleration"
    a_max: float = 0.25
    v_max: float = 2.0
    n_obs_people: int = 8
    measure_disturbance: bool = False

    def __post_init__(self) -> None:
        def put(name: str, v: Any) -> None:
            object.__setattr__(self, name, v)

        checks.choice("crowd.scene", self.scene, SCENE_KINDS, err=ConfigError)
        checks.choice("crowd.model", self.model, MODELS, err=ConfigError)
        put("n_people", checks.bounds("crowd.n_people", self.n_people, 0, 100, whole=True, err=ConfigError))
        if self.density is not None:
            put("density", checks.number("crowd.density", self.density, 0.0, 1.0, err=ConfigError, why=" per m²"))
        put("n_static", checks.bounds("crowd.n_static", self.n_static, 0, 50, whole=True, err=ConfigError))
        for name in ("radius", "person_speed", "goal_distance"):
            put(name, checks.bounds(f"crowd.{name}", getattr(self, name), 0.0, 15.0, err=ConfigError))
        for name, lo, hi in (
            ("circle_radius", 1.0, 9.0),
            ("crossing_noise", 0.0, 2.0),
            ("room_size", 4.0, 30.0),
            ("goal_angle", 0.0, math.pi),
            ("person_radius", 0.05, 1.0),
            ("social_force_share", 0.0, 1.0),
            ("ignore_share", 0.0, 1.0),
            ("standing_share", 0.0, 1.0),
            ("group_share", 0.0, 1.0),
            ("regoal_rate", 0.0, 10.0),
            ("start_keep_out", 0.0, 5.0),
        ):
            put(name, checks.number(f"crowd.{name}", getattr(self, name), lo, hi, err=ConfigError))
        if self.person_speed[1] > 2.5:
            raise ConfigError(f"crowd.person_speed: at most 2.5 m/s (the observation's bound), got {self.person_speed}")
        if self.standing_share + self.group_share > 1.0:
            raise ConfigError(
                f"crowd.standing_share + crowd.group_share: at most 1, got {self.standing_share + self.group_share:g}"
            )
        if self.people_max_accel is not None:
            put(
                "people_max_accel",
                checks.number("crowd.people_max_accel", self.people_max_accel, 0.0, 20.0, err=ConfigError, why=" m/s²"),
            )
        put("robot_visible", checks.flag("crowd.robot_visible", self.robot_visible, err=ConfigError))
        put("n_obs_people", checks.integer("crowd.n_obs_people", self.n_obs_people, 0, 64, err=ConfigError))
        put("measure_disturbance", checks.flag("crowd.measure_disturbance", self.measure_disturbance, err=ConfigError))
        try:
            self.sensor()
            self.motion_model()
        except ValueError as e:
            raise ConfigError(f"crowd.{e}") from None

    def sensor(self) -> SensorConfig:
        return SensorConfig(self.sensor_range, self.fov, self.noise, self.window, self.occlusion)

    def motion_model(self) -> MotionModel:
        return MotionModel(self.model, self.a_max, self.v_max)


def crowd_config(scene: str | None, crowd: Any) -> CrowdConfig:
    """The CrowdConfig of a ``crowd`` argument (a CrowdConfig, a mapping of its fields, None), checked: a bad
    field raises ConfigError naming it."""
    if isinstance(crowd, CrowdConfig):
        return crowd if scene is None else dataclasses.replace(crowd, scene=scene)
    if crowd is not None and not isinstance(crowd, Mapping):
        raise ConfigError(f"crowd: expected a CrowdConfig, a mapping of its fields or None, got {checks.got(crowd)}")
    fields = dict(crowd or {})
    if scene is not None:
        fields.setdefault("scene", scene)
    if isinstance(fields.get("density"), str):
        name = fields["density"]
        if name not in DENSITIES:
            raise ConfigError(f"crowd.density: a number or one of {sorted(DENSITIES)}, got {name!r}")
        fields["density"] = DENSITIES[name]
    return section(CrowdConfig, "crowd", fields)


def _nearest_on_wall(w: Wall, c: np.ndarray) -> Circle:
    """The wall's point nearest c, as a point obstacle (for the observation's slots)."""
    n = np.asarray(w.normal)
    q = c - ((c - np.asarray(w.point)) @ n) * n
    return Circle((float(q[0]), float(q[1])), 0.0)


#: the SafeWalk settings (EnvConfig fields over the "empty" scene's) of every crowd level
CROWD_ENV_FIELDS = {"goal_distance": (3.0, 15.0), "n_obs_obstacles": 6}
#: SafeWalk's scene fields, which a crowd level does not read (its scene is the crowd config's): where to set
#: each instead (None: nowhere, the crowd levels have no such setting)
_SCENE_FIELDS = {
    "n_static": "crowd.n_static",
    "n_people": "crowd.n_people (or crowd.density)",
    "radius": "crowd.radius",
    "person_radius": "crowd.person_radius",
    "person_speed": "crowd.person_speed",
    "goal_distance": "crowd.goal_distance",
    "goal_angle": "crowd.goal_angle",
    "start_keep_out": "crowd.start_keep_out",
    "goal_keep_out": None,
    "field_x": "crowd.room_size",
    "field_y": "crowd.room_size",
    "max_tries": None,
}


def check_env_config(config: Mapping[str, Any] | None, field: str = "config") -> None:
    """Refuse SafeWalk's scene fields in a crowd level's ``config`` (they would do nothing), naming where
    each is set instead; the rewards, ``goal_radius`` and ``n_obs_obstacles`` are read."""
    for k in config or {}:
        if k in _SCENE_FIELDS:
            where = _SCENE_FIELDS[k]
            instead = f"set {where} instead" if where else "the crowd levels have no such setting"
            raise ConfigError(
                f"{field}.{k}: a crowd level draws its scene from crowd= (CrowdConfig), not {field}: {instead}"
            )


class CrowdWalkEnv(SafeWalkEnv):
    """SafeWalk in a crowd: see the module docstring for what differs, SafeWalkEnv for the rest.

    Arguments: ``scene`` (a CrowdConfig scene, overriding ``crowd["scene"]``),
    ``crowd`` (a CrowdConfig or a mapping of its fields; ``density`` may name
    a preset of DENSITIES), ``level`` (the registered level's CrowdConfig
    fields: a ``crowd`` mapping is applied over them, a CrowdConfig replaces
    them), and SafeWalkEnv's ``safety_filter``,
    ``render_mode``, ``config`` (rewards, goal radius, ``n_obs_obstacles``),
    ``robot``, ``mpc``, ``avoidance``, ``filter_config``.

    Info adds ``collision_outside_model`` (the contact was with a person who
    left the declared model or was not sensed within the last horizon),
    ``people_sensed`` and ``people_in_model`` (counts at the step's end), and
    ``min_person_clearance`` (m): the least distance between the robot's and
    a person's bodies over the step, between samples, against the true paths
    (inf without people; CrowdNav's distance, 0 at contact).
    """

    render_view = 4.0  # a crowd is seen from further

    def __init__(
        self,
        scene: str | None = None,
        crowd: CrowdConfig | Mapping[str, Any] | None = None,
        level: Mapping[str, Any] | None = None,
        safety_filter: str = "mpc",
        render_mode: str | None = None,
        config: Mapping[str, Any] | None = None,
        robot: RobotConfig | Mapping[str, Any] | None = None,
        mpc: MPCConfig | Mapping[str, Any] | None = None,
        avoidance: AvoidanceConfig | Mapping[str, Any] | None = None,
        filter_config: FilterConfig | Mapping[str, Any] | None = None,
    ) -> None:
        check_env_config(config)
        if isinstance(crowd, Mapping) or crowd is None:  # the level's own fields, the user's over them
            crowd = {**dict(level or {}), **dict(crowd or {})}
        self.crowd_cfg = crowd_config(scene, crowd)
        env_fields = {**CROWD_ENV_FIELDS, **dict(config or {})}
        super().__init__("empty", safety_filter, render_mode, env_fields, robot, mpc, avoidance, filter_config)
        # SafeWalk's layout, its slots holding the nearest static discs, walls' points and sensed people together
        self.layout = ObservationLayout(self.cfg.n_obs_obstacles + self.crowd_cfg.n_obs_people)
        self.observation_space = self.layout.space()
        self.filter.on_cycle = self._on_cycle
        self.filter.on_cycle_takes_rows = True  # the hook reads the cycle's starting CoM only
        # a crowd makes many cycles infeasible: their phase-1 measure (a QP as large again) is not taken,
        # unless mpc.measure_infeasible asks for it
        self.filter.mpc.backend.measure_infeasible = self.filter.mpc.config.mpc.measure_infeasible is True
        self.model = self.crowd_cfg.motion_model()
        self.crowd: Crowd | None = None
        self.crowd_alone: Crowd | None = None  # the disturbance's twin crowd (measure_disturbance)
        self.sensor = Sensor(self.crowd_cfg.sensor())
        self._belief_set: tuple | PendingObstacles = ()  # the sensed people, their objects made when read
        self.model_check: ModelCheck | None = None
        self._static_slots: tuple | None = None  # the statics and walls as the observation reads them
        self._cycle_truth: list[tuple[np.ndarray, np.ndarray]] = []
        self._cycle_outside: list[np.ndarray] = []
        self._crowd_step: dict[str, Any] = {}

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        if seed is not None and not (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0):
            raise ValueError(f"seed: expected None or an integer >= 0, got {checks.got(seed)}")
        if options is not None and (not isinstance(options, Mapping) or set(options) - {"scene"}):
            raise ValueError(
                "reset options: None or {'scene': CrowdScene} (a pinned scene; otherwise drawn), "
                f"got {checks.got(options)}"
            )
        gym.Env.reset(self, seed=None if seed is None else int(seed))
        c = self.crowd_cfg
        rng = self.np_random
        scene = (options or {}).get("scene")
        if scene is None:
            scene = draw_scene(c.scene, rng, c)
        elif not isinstance(scene, CrowdScene):
            raise ValueError(f"options['scene']: expected a CrowdScene, got {checks.got(scene)}")
        self.scene_drawn = scene
        child = np.random.default_rng(rng.integers(2**63))
        # the people, the sensor and the model check on the numba kernels when the MPC's engine is compiled
        self.sensor = Sensor(c.sensor(), np.random.default_rng(child.integers(2**63)), compiled=self._compiled)
        T = self.filter.mpc.T
        people_seed = int(child.integers(2**63))

        def crowd(visible: bool) -> Crowd:
            return Crowd(
                scene.people,
                scene.statics,
                scene.walls,
                visible,
                self.robot.robot_radius,
                scene.goal_sampler(),
                np.random.default_rng(people_seed),
                time=-c.window * T,
                compiled=self._compiled,
            )

        self.crowd = crowd(c.robot_visible)
        # the disturbance's reference: the same people, the same draws, walking as if the robot were not there
        self.crowd_alone = crowd(False) if c.measure_disturbance else None
        self.people_path = np.zeros(len(self.crowd))
        self.people_path_alone = np.zeros(len(self.crowd))
        # the statics and walls with their arrays, which every cycle's obstacle set starts with
        self.static_obstacles = ObstacleSet.of((*scene.statics, *scene.walls))
        self._static_slots = None  # the statics' observation arrays (kept for the episode, see _obs)
        # a contact with a person is bodies touching (CrowdNav's collision); the filter keeps the safety margin too
        self.people_required = self.crowd.radii + self.robot.robot_radius
        N = self.filter.mpc.N
        self.model_check = ModelCheck(len(self.crowd), memory=N * T, compiled=self._compiled)
        self.filter.reset(obstacles=self.static_obstacles)
        still = np.zeros(2)
        # the people walk before t = 0, so that the first estimates have velocities; the model check records
        # the predictions from t = 0 only, the first the filter plans with (one made of a single sighting
        # before then, which a walking person leaves at once under the model "none", would label them
        # outside for the episode's first seconds)
        self._sense(-c.window * T, record=c.window == 0)
        for k in range(c.window):
            self.crowd.step(T, START, still)
            if self.crowd_alone is not None:
                self.crowd_alone.step(T, START, still)
            self._sense((k + 1 - c.window) * T, record=k == c.window - 1)
        self._crowd_step = {"outside": False, "sensed": len(self._belief_set), "in_model": len(self.crowd)}
        obs, _ = self._start_episode(np.asarray(scene.goal, dtype=float), self.static_obstacles)
        info = {
            "goal": self.goal.copy(),
            "n_obstacles": len(self.static_obstacles),
            "n_people": len(self.crowd),
            "scene": c.scene,
        }
        return obs, info

    @property
    def beliefs(self) -> tuple[Person, ...]:
        """The sensed people given to the filter at the last cycle: :class:`~wpg_gym.obstacles.Person`
        obstacles (an :class:`~wpg_gym.obstacles.ObstacleSet`), made when first read."""
        b = self._belief_set
        return b.objects() if isinstance(b, PendingObstacles) else b

    @beliefs.setter
    def beliefs(self, people: tuple[Person, ...]) -> None:
        self._belief_set = people

    def _heading(self) -> float:
        return float(self.filter.feet.midpoint()[1])

    def _sense(self, time: float, record: bool = True) -> None:
        """Read the people now; give the filter the statics, the walls and the sensed people (and the model
        check these predictions, when ``record``)."""
        cr = self.crowd
        truth = CrowdTruth(time, cr.positions, cr.velocities, cr.radii)
        eye = self.filter.com[[0, 3]]
        statics = self.scene_drawn.statics if self.crowd_cfg.occlusion else ()
        heading = self._heading() if self.crowd_cfg.fov < 2.0 * math.pi else 0.0  # all around: no heading in it
        self._belief_set, joined = self.sensor.sense_beliefs(
            truth, eye, heading, statics, self.model, self.filter.mpc.T, self.static_obstacles
        )
        if record:  # the last predictions checked, then these recorded
            self.model_check.check_record(truth, self._belief_set)
        self.filter.set_obstacles(joined)

    def _on_cycle(self, rec) -> None:
        """After an executed cycle: the people step (the robot where the cycle started), then are sensed."""
        before = self.crowd.positions
        c0 = np.asarray(rec.com, dtype=float)
        self.crowd.step(self.filter.mpc.T, c0[[0, 3]], c0[[1, 4]])
        if self.crowd_alone is not None:
            alone = self.crowd_alone.positions
            self.crowd_alone.step(self.filter.mpc.T, START, np.zeros(2))
            self.people_path += np.hypot(*(self.crowd.positions - before).T)
            self.people_path_alone += np.hypot(*(self.crowd_alone.positions - alone).T)
        self._cycle_truth.append((before, self.crowd.positions))
        self._sense(float(self.filter.time))
        self._cycle_outside.append(self.model_check.outside_recently(float(self.filter.time)))

    # ------------------------------------------------------------------ step hooks
    def _simulate(self, action: np.ndarray) -> StepResult:
        self._cycle_truth = []
        # who was outside the model before each cycle of the step (a contact is judged by its own cycle's)
        self._cycle_outside = [self.model_check.outside_recently(float(self.filter.time))]
        step = super()._simulate(action)
        out = step.outcome
        m = self.filter.mpc
        P = len(self.crowd)
        n = len(self._cycle_truth)
        starts = np.array([a for a, _ in self._cycle_truth]).reshape(n, P, 2)
        ends = np.array([b for _, b in self._cycle_truth]).reshape(n, P, 2)
        cc = crowd_contacts(
            out.times, out.com, out.cop, m.T, m.omega, starts, ends, self.people_required, compiled=self._compiled
        )
        # a person outside at the start of the cycle of its contact, or at its end (the contact's own cycle)
        P_idx = np.arange(P)
        j = np.maximum(cc.first_cycle, 0)
        flags = np.array(self._cycle_outside)  # (n + 1, P)
        outside = cc.contact & (flags[j, P_idx] | flags[np.minimum(j + 1, n), P_idx]) if n else np.zeros(P, bool)
        s = step.audit
        contact = bool(s.contact or cc.contact.any())
        moving = bool(s.moving_contact or cc.moving.any())
        per = np.concatenate([s.per_obstacle, cc.min_clearance])
        audit = Audit(
            float(per.min()) if len(per) else math.inf, per, contact, moving, max(s.contact_speed, cc.contact_speed)
        )
        self._crowd_step = {
            "outside": bool(outside.any()),
            "moving_in_model": bool((cc.moving & ~outside).any() or s.moving_contact),
            "sensed": len(self._belief_set),
            "in_model": int((~self.model_check.outside_recently(float(self.filter.time))).sum()),
            "contact_people": np.flatnonzero(cc.contact).tolist(),
            "person_clearance": float(cc.min_clearance.min()) if len(cc.min_clearance) else math.inf,
        }
        return dataclasses.replace(step, audit=audit)

    def _record(self, step: StepResult, reward: float) -> None:
        super()._record(step, reward)
        t = self._totals
        t["collisions_outside_model"] = t.get("collisions_outside_model", 0) + int(self._crowd_step["outside"])

    def _info(self, step: StepResult, rewards: dict[str, float]) -> dict[str, Any]:
        info = super()._info(step, rewards)
        cs = self._crowd_step
        info["collision_outside_model"] = bool(cs["outside"])
        info["collision_moving_in_model"] = bool(cs["moving_in_model"])
        info["people_sensed"] = int(cs["sensed"])
        info["people_in_model"] = int(cs["in_model"])
        info["min_person_clearance"] = float(cs["person_clearance"])
        if self.crowd_alone is not None:  # the episode's totals so far (m), over every person
            info["people_path"] = float(self.people_path.sum())
            info["people_path_alone"] = float(self.people_path_alone.sum())
        return info

    # ------------------------------------------------------------------ observation
    def _obs(self) -> np.ndarray:
        c = self.filter.com[[0, 3]]
        rr, margin = self.robot.robot_radius, self.robot.safety_margin
        if not self._compiled:
            walls = tuple(_nearest_on_wall(w, c) for w in self.scene_drawn.walls)
            slots = (*self.scene_drawn.statics, *walls, *self.beliefs)
            return self.layout.fill(self._observed(slots, [o.required(rr, margin) for o in slots]))
        # the same slots as arrays, for the observation kernel: statics, the walls' nearest points (discs of
        # radius 0 at rest, computed as _nearest_on_wall does), the people
        if self._static_slots is None:
            statics = ObstacleSet.of(self.scene_drawn.statics)
            walls = [(np.asarray(w.point), np.asarray(w.normal)) for w in self.scene_drawn.walls]
            W = len(walls)
            self._static_slots = (statics, walls, np.zeros(W, dtype=np.int64), np.zeros((W, 2)), np.zeros(W))
        statics, walls, w_kind, w_zeros2, w_zeros = self._static_slots
        points = np.array([c - ((c - p) @ n) * n for p, n in walls], dtype=float).reshape(-1, 2)
        b = self._belief_set
        radius = np.concatenate([statics.radius, w_zeros, b.radius])
        return self._observe_arrays(
            np.concatenate([statics.kind, w_kind, b.kind]),
            np.concatenate([statics.center, points, b.center]),
            np.concatenate([statics.velocity, w_zeros2, b.velocity]),
            radius,
            np.concatenate([statics.normal, w_zeros2, b.normal]),
            required_distance(radius, rr, margin),
        )

    # ------------------------------------------------------------------ rendering
    def _scene(self):
        """SafeWalk's picture, with the true people and the sensed ones (their widened predicted discs)."""
        scene = super()._scene()
        t = self.filter.time
        # as people (drawn as one even when standing: one who reached its goal is not a static disc)
        true_people = tuple(
            Person.trusted(tuple(p - t * v), float(r), tuple(v), 0.0, (0.0, 0.0, 0.0), i)
            for i, (p, v, r) in enumerate(zip(self.crowd.positions, self.crowd.velocities, self.crowd.radii))
        )
        rr, margin = self.robot.robot_radius, self.robot.safety_margin
        scene.obstacles = (*self.static_obstacles, *true_people)
        scene.required = [*(o.required(rr, margin) for o in self.static_obstacles), *([0.0] * len(true_people))]
        scene.sensed = self.beliefs
        scene.sensed_required = [b.required(rr, margin) for b in self.beliefs]
        sc = self.crowd_cfg
        eye, heading = self.filter.com[[0, 3]], self._heading()
        half = 0.5 * min(sc.fov, 2.0 * math.pi - 1e-9)
        arc = heading + np.linspace(-half, half, 49)
        rim = eye + sc.sensor_range * np.stack([np.cos(arc), np.sin(arc)], 1)
        scene.view_field = rim if sc.fov >= 2.0 * math.pi else np.vstack([eye, rim])
        return scene
