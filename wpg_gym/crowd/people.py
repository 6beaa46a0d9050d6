"""The people as they truly are: a pedestrian engine steps them, one MPC cycle at a time.

A :class:`Crowd` holds the true positions and velocities of its people and
moves them by ``step(dt, robot_position, robot_velocity)``. Every person
has a :class:`PersonSpec`: a radius, a preferred speed, a behaviour and a
task (goals to walk to, what to do on arrival, a rate of changing goal at
random, standing still, a group to walk with).

Behaviours (:data:`BEHAVIORS`):

- ``"ORCA"``, ``"HL"``: navground's C++ behaviours (optimal reciprocal
  collision avoidance; the human-like heuristic of Guzzi et al.), each
  person an agent of a navground world with the static obstacles and walls.
- ``"SocialForce"``: Helbing and Molnár's social-force model, here in
  NumPy (navground ships it in Python, ~2 ms per person and step, too slow
  to train with): a drive towards the goal at the preferred speed, an
  exponential repulsion from people, the robot, discs and walls.
- scripted motions, for the tests of the safety claim: ``"straight"``
  (constant velocity), ``"curve"`` (constant speed, turning at
  ``turn_rate``: acceleration ``speed·turn_rate``), ``"pursue"``
  (accelerating at ``max_accel`` towards the robot, speed at most
  ``speed``: a person who uses the whole declared bound to reach it).

The robot is an agent of the navground world when ``robot_visible`` (its
pose is set from the executed CoM before every step, so the people avoid
it), and absent otherwise: CrowdNav's invisible robot, walked through.

Every person moves as navground integrates: the velocity chosen at t is
held over [t, t + dt], so the true path is piecewise linear between cycle
times, and a velocity changes by at most ``a·dt`` per step for a person of
bounded acceleration a (:mod:`.prediction` widens for exactly that).

Everything random (new goals) is drawn from the generator given at
construction, so a crowd reproduces bit for bit under a seed.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .. import checks
from ..obstacles import Circle, Wall

__all__ = ["PersonSpec", "CrowdTruth", "Crowd", "BEHAVIORS", "ENGINE_BEHAVIORS", "SCRIPTED", "ON_ARRIVAL"]

#: behaviours stepped by navground
ENGINE_BEHAVIORS = ("ORCA", "HL")
#: scripted motions (the tests of the claim)
SCRIPTED = ("straight", "curve", "pursue")
BEHAVIORS = (*ENGINE_BEHAVIORS, "SocialForce", *SCRIPTED)
#: what a person does on reaching its last goal: stand, start the goals again, or walk to a new goal
ON_ARRIVAL = ("stop", "loop", "new")
#: the extra distance (m) the engine's people keep from the robot (see Crowd)
ROBOT_BERTH = 0.15
#: how close (m) counts as reaching a goal
GOAL_TOLERANCE = 0.3

# social force (Helbing & Molnár 1995), with the magnitudes of Helbing, Farkas & Vicsek 2000 per unit mass
# (A = 2000 N over 80 kg, B = 0.08 m): a person walking at 1 m/s towards one standing stops ~0.2 m short of touching
_SF_TAU = 0.5  # s: relaxation towards the desired velocity
_SF_A, _SF_B = 25.0, 0.08  # m/s², m: person-person repulsion
_SF_LAMBDA = 0.35  # anisotropy: less repulsion from what is behind
_SF_AW, _SF_BW = 25.0, 0.08  # walls and discs
_SF_MAX_SPEED_FACTOR = 1.3  # a social-force person walks at most this times its preferred speed


@dataclass(frozen=True)
class PersonSpec:
    """One person: where it starts, how it moves, where it goes.

    ``goals``: points visited in order (none: the person stands, unless
    scripted); ``on_arrival``: "stop", "loop" (the goals again) or "new"
    (a new goal drawn by the crowd's goal sampler); ``regoal_rate`` (1/s):
    the rate of taking a new goal at random, before arrival (needs a goal
    sampler); ``sees_robot``: False makes a social-force or scripted person
    ignore the robot (navground's people see every agent in range);
    ``velocity``: the scripted people's initial velocity (its norm is their
    speed); ``turn_rate`` (rad/s, "curve"); ``max_accel`` (m/s²): the bound
    of a "pursue" person's acceleration, and, when not None, of an engine or
    social-force person's (navground's LimitAcceleration modulation, and
    a clamp of each velocity change after navground's step, whose collision
    handling stops an agent whatever the modulation; a clamp for social force). None: as the engine
    moves them (ORCA and HL change velocity at once);
    ``group``: people of the same group ≥ 0 share their leader's (the
    first member's) goals, offset as they start.
    """

    position: tuple[float, float]
    goals: tuple[tuple[float, float], ...] = ()
    radius: float = 0.3
    speed: float = 1.0
    behavior: str = "ORCA"
    on_arrival: str = "stop"
    regoal_rate: float = 0.0
    sees_robot: bool = True
    velocity: tuple[float, float] = (0.0, 0.0)
    turn_rate: float = 0.0
    max_accel: float | None = None
    group: int = -1

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "position", checks.pair("person.position", self.position))
        set_(self, "goals", tuple(checks.pair(f"person.goals[{i}]", g) for i, g in enumerate(self.goals)))
        set_(self, "radius", checks.number("person.radius", self.radius, 0.0, 5.0))
        set_(self, "speed", checks.number("person.speed", self.speed, 0.0, 2.5, why=" m/s"))
        checks.choice("person.behavior", self.behavior, BEHAVIORS)
        checks.choice("person.on_arrival", self.on_arrival, ON_ARRIVAL)
        set_(self, "regoal_rate", checks.number("person.regoal_rate", self.regoal_rate, 0.0, 10.0, why=" per s"))
        set_(self, "velocity", checks.pair("person.velocity", self.velocity))
        set_(self, "turn_rate", checks.number("person.turn_rate", self.turn_rate, -10.0, 10.0, why=" rad/s"))
        if self.max_accel is not None:
            set_(self, "max_accel", checks.number("person.max_accel", self.max_accel, 0.0, 20.0, why=" m/s²"))
        elif self.behavior == "pursue":
            raise ValueError("person.max_accel: a 'pursue' person needs its acceleration bound (m/s²), got None")


_KERNELS: list = []
_NO_DRAWS = np.zeros(0)


def _property(cls: type, name: str) -> property:
    """The property ``name`` of a class (navground's agents' position and velocity, on a base class)."""
    for k in cls.__mro__:
        if name in k.__dict__:
            return k.__dict__[name]
    raise AttributeError(f"{cls.__name__} has no property {name!r}")


def _kernels():
    """The compiled crowd kernels (a module, looked up when first used: numba loads only for a compiled crowd)."""
    if not _KERNELS:
        from ..compiled import crowd_kernels

        _KERNELS.append(crowd_kernels)
    return _KERNELS[0]


@dataclass(frozen=True)
class CrowdTruth:
    """The people at one time: positions (P, 2), velocities (P, 2) held over the next step, radii (P,)."""

    time: float
    positions: np.ndarray
    velocities: np.ndarray
    radii: np.ndarray


class Crowd:
    """People stepped together; the truth the env audits against and the sensor reads.

    statics, walls: the scene's static discs and walls (people avoid them);
    goal_sampler(rng) → (x, y): new goals for "new" arrivals and random
    goal changes; rng: the generator of every random draw.
    """

    def __init__(
        self,
        specs: Sequence[PersonSpec],
        statics: Sequence[Circle] = (),
        walls: Sequence[Wall] = (),
        robot_visible: bool = True,
        robot_radius: float = 0.3,
        goal_sampler: Callable[[np.random.Generator], tuple[float, float]] | None = None,
        rng: np.random.Generator | None = None,
        time: float = 0.0,
        compiled: bool = False,
    ) -> None:
        self.specs = tuple(specs)
        #: step with the numba kernels (wpg_gym.compiled.crowd_kernels) instead of the numpy reference
        self.compiled = bool(compiled)
        P = len(self.specs)
        self.statics = tuple(statics)
        self.walls = tuple(walls)
        self.robot_visible = bool(robot_visible)
        self.robot_radius = float(robot_radius)
        self.goal_sampler = goal_sampler
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.time = float(time)
        self.positions = np.array([s.position for s in self.specs], dtype=float).reshape(P, 2)
        self.velocities = np.array([s.velocity for s in self.specs], dtype=float).reshape(P, 2)
        self.radii = np.array([s.radius for s in self.specs], dtype=float)
        self.speeds = np.array([s.speed for s in self.specs], dtype=float)
        self.behavior = [s.behavior for s in self.specs]
        self._goals = [list(s.goals) for s in self.specs]
        self._goal_index = np.zeros(P, dtype=int)
        self._leaders = self._group_leaders()
        #: each leader's group (itself included), in order: who takes its goals
        self._followers = {int(i): np.flatnonzero(self._leaders == i).tolist() for i in np.unique(self._leaders)}
        #: the people whose goals the crowd follows (leaders, not scripted), their regoal rates
        self._tasked = np.array(
            [self._leaders[i] == i and s.behavior not in SCRIPTED for i, s in enumerate(self.specs)], dtype=bool
        )
        self._regoal = np.array([s.regoal_rate for s in self.specs], dtype=float)
        self._any_regoal = bool((self._regoal > 0).any())
        #: every person's current goal (NaN: none), kept as goals change
        self.goals = np.full((P, 2), np.nan)
        for i in range(P):
            self._refresh_goal(i)
        self._engine = [i for i, b in enumerate(self.behavior) if b in ENGINE_BEHAVIORS]
        self._engine_idx = np.array(self._engine, dtype=np.int64)
        self._puppet_idx = np.array(
            [i for i, b in enumerate(self.behavior) if b not in ENGINE_BEHAVIORS], dtype=np.int64
        )
        self._sf = np.array([b == "SocialForce" for b in self.behavior], dtype=bool)
        # the per-step work's constants, as arrays
        self._sf_idx = np.flatnonzero(self._sf)
        self._sf_sees = np.array([self.specs[i].sees_robot for i in self._sf_idx], dtype=bool)
        #: the robot as the social-force people see it: its reach, and whether any of them does
        self._robot_reach = self.robot_radius + ROBOT_BERTH
        self._robot_in_sf = bool(self.robot_visible and self._sf_sees.any())
        self._accel = np.array([np.inf if s.max_accel is None else s.max_accel for s in self.specs], dtype=float)
        #: some engine person has an acceleration bound (its velocity changes are clamped after navground's step)
        self._engine_bounded = bool(np.isfinite(self._accel[self._engine_idx]).any())
        self._scripted_idx = [i for i, b in enumerate(self.behavior) if b in SCRIPTED]
        self._static_c = np.array([c.center for c in self.statics], dtype=float).reshape(-1, 2)
        self._static_r = np.array([c.radius for c in self.statics], dtype=float)
        self._wall_p = np.array([w.point for w in self.walls], dtype=float).reshape(-1, 2)
        self._wall_n = np.array([w.normal for w in self.walls], dtype=float).reshape(-1, 2)
        self._world = None
        self._robot_agent = None
        if self._engine:
            self._build_world()
        if goal_sampler is None and any(s.on_arrival == "new" or s.regoal_rate > 0 for s in self.specs):
            raise ValueError("Crowd: people with on_arrival='new' or a regoal_rate need a goal_sampler")

    # ------------------------------------------------------------------ state
    def truth(self) -> CrowdTruth:
        return CrowdTruth(self.time, self.positions.copy(), self.velocities.copy(), self.radii.copy())

    def __len__(self) -> int:
        return len(self.specs)

    def goal_of(self, i: int) -> np.ndarray | None:
        """Person i's current goal (None: standing)."""
        g = self.goals[i]
        return None if np.isnan(g[0]) else g.copy()

    def _refresh_goal(self, i: int) -> None:
        lead = self._leaders[i]
        goals = self._goals[lead]
        k = self._goal_index[lead]
        self.goals[i] = np.nan if k >= len(goals) else np.asarray(goals[k], dtype=float) + self._offsets[i]

    def _group_leaders(self) -> np.ndarray:
        P = len(self.specs)
        leaders = np.arange(P)
        first: dict[int, int] = {}
        for i, s in enumerate(self.specs):
            if s.group >= 0:
                lead = first.setdefault(s.group, i)
                leaders[i] = lead
        self._offsets = self.positions - self.positions[leaders] if P else np.zeros((0, 2))
        return leaders

    # ------------------------------------------------------------------ pickling
    _WORLD = (
        "_world",
        "_agents",
        "_puppets",
        "_robot_agent",
        "_core",
        "_agent_list",
        "_puppet_list",
        "_pup_pos32",
        "_pup_vel32",
        "_eng_pos32",
        "_pup_pos_rows",
        "_pup_vel_rows",
        "_eng_pos_rows",
        "_ng_access",
    )

    def __getstate__(self) -> dict:
        """Pickled without navground's world (its objects do not pickle): rebuilt on unpickling."""
        state = {k: v for k, v in self.__dict__.items() if k not in self._WORLD}
        agents = getattr(self, "_agents", {}) if self._world is not None else {}
        state["_poses"] = {i: (float(a.orientation), np.asarray(a.velocity).copy()) for i, a in agents.items()}
        return state

    def __setstate__(self, state: dict) -> None:
        poses = state.pop("_poses", {})
        self.__dict__.update(state)
        self._world = self._robot_agent = None
        if self._engine:
            self._build_world()  # at the pickled positions; each engine person's heading and velocity given back
            for i, a in self._agents.items():
                if i in poses:
                    a.orientation, a.velocity = poses[i][0], poses[i][1]

    # ------------------------------------------------------------------ navground
    def _build_world(self) -> None:
        try:
            import navground.core as core
            import navground.sim as sim
        except ImportError as e:  # pragma: no cover - navground is a dependency
            raise ImportError('the crowd levels need navground: pip install "navground>=0.7"') from e
        world = sim.World()
        self._agents = {}
        for i in self._engine:
            s = self.specs[i]
            a = sim.Agent(radius=float(s.radius))
            a.kinematics = core.kinematics.OmnidirectionalKinematics(max_speed=float(max(s.speed, 1e-3)) * 1.2)
            b = core.Behavior.make_type(s.behavior)
            b.optimal_speed = float(s.speed)
            b.horizon = 5.0  # the neighbours considered (m)
            b.safety_margin = 0.05
            if s.behavior == "ORCA":  # CrowdNav's ORCA settings: a 5 s horizon for people, 5 s for obstacles
                b.time_horizon = 5.0
                b.static_time_horizon = 5.0
            if s.max_accel is not None:
                lim = core.BehaviorModulation.make_type("LimitAcceleration")
                lim.max_acceleration = float(s.max_accel)
                b.add_modulation(lim)
            a.behavior = b
            est = sim.StateEstimation.make_type("Bounded")
            est.range = 6.0
            a.state_estimation = est
            a.position = self.positions[i]
            g = self.goal_of(i)
            a.orientation = 0.0 if g is None else math.atan2(g[1] - self.positions[i, 1], g[0] - self.positions[i, 0])
            world.add_agent(a)
            self._agents[i] = a
        # the other people (social force, scripted) as agents navground does not move: their pose is set
        self._puppets = {}
        for i, b in enumerate(self.behavior):
            if b not in ENGINE_BEHAVIORS:
                a = sim.Agent(radius=float(self.specs[i].radius))
                a.position = self.positions[i]
                world.add_agent(a)
                self._puppets[i] = a
        if self.robot_visible:
            # people keep ROBOT_BERTH more from the robot than its radius: ORCA shares the avoidance with an
            # agent it expects to reciprocate, and the robot does not (it may stand), so without it they graze
            self._robot_agent = sim.Agent(radius=self.robot_radius + ROBOT_BERTH)
            world.add_agent(self._robot_agent)
        for c in self.statics:
            world.add_obstacle(sim.Obstacle(np.asarray(c.center, dtype=float), float(c.radius)))
        for w in self.walls:
            p, n = np.asarray(w.point), np.asarray(w.normal)
            t = np.array([-n[1], n[0]])
            world.add_wall(sim.Wall(p - 50.0 * t, p + 50.0 * t))
        # people who overlap are not stopped (navground would zero their velocities): contacts are ours to audit
        world.ignore_collisions = True
        self._world = world
        # the agents in the order of _engine_idx and _puppet_idx, for the per-step loops
        self._agent_list = list(self._agents.values())
        self._puppet_list = list(self._puppets.values())
        position, velocity = _property(sim.Agent, "position"), _property(sim.Agent, "velocity")
        self._ng_access = (position.fset, velocity.fset, velocity.fget)
        # the compiled step's float32 rows for navground, and a view of each row (made once)
        self._pup_pos32 = np.zeros((len(self._puppet_list), 2), dtype=np.float32)
        self._pup_vel32 = np.zeros((len(self._puppet_list), 2), dtype=np.float32)
        self._eng_pos32 = np.zeros((len(self._agent_list), 2), dtype=np.float32)
        self._pup_pos_rows, self._pup_vel_rows, self._eng_pos_rows = (
            list(self._pup_pos32),
            list(self._pup_vel32),
            list(self._eng_pos32),
        )
        self._core = core
        for i in self._engine:
            self._set_target(i)

    def _set_target(self, i: int) -> None:
        a = self._agents[i]
        g = self.goal_of(i)
        if g is None:
            a.behavior.target = self._core.Target.Point(self.positions[i].astype(np.float32), 0.05)
            a.behavior.optimal_speed = 0.0
        else:
            a.behavior.target = self._core.Target.Point(g.astype(np.float32), 0.05)
            a.behavior.optimal_speed = float(self.specs[i].speed)

    # ------------------------------------------------------------------ tasks
    def _update_goals(self, dt: float) -> None:
        """Arrivals and random changes of goal, for the leaders that follow goals (their groups follow)."""
        g = self.goals
        draws = self.rng.random(len(g)) if self._any_regoal else None
        if self.compiled:  # the arrivals and the random changes in one call (the same draws)
            arrived_idx, regoal_idx = _kernels().goal_events(
                self.positions, g, self._tasked, GOAL_TOLERANCE, _NO_DRAWS if draws is None else draws, self._regoal, dt
            )
        else:
            with np.errstate(invalid="ignore"):
                arrived_idx = np.flatnonzero(self._tasked & (np.hypot(*(self.positions - g).T) < GOAL_TOLERANCE))
            regoal_idx = (
                None
                if draws is None
                else np.flatnonzero(self._tasked & (draws < self._regoal * dt) & ~np.isnan(g[:, 0]))
            )
        if not len(arrived_idx) and (regoal_idx is None or not len(regoal_idx)):
            return
        changed = []
        for i in arrived_idx:
            s = self.specs[i]
            self._goal_index[i] += 1
            if self._goal_index[i] >= len(self._goals[i]):
                if s.on_arrival == "loop" and self._goals[i]:
                    self._goal_index[i] = 0
                elif s.on_arrival == "new":
                    self._goals[i].append(tuple(self.goal_sampler(self.rng)))
            changed.append(i)
        if regoal_idx is not None:
            for i in regoal_idx:
                self._goals[i] = self._goals[i][: self._goal_index[i]] + [tuple(self.goal_sampler(self.rng))]
                changed.append(i)
        for i in changed:
            for j in self._followers[i]:
                self._refresh_goal(j)
                if self._world is not None and j in self._agents:
                    self._set_target(j)

    # ------------------------------------------------------------------ step
    def step(self, dt: float, robot_position: np.ndarray, robot_velocity: np.ndarray) -> None:
        """Move every person over dt (s), the robot at ``robot_position`` moving at ``robot_velocity``."""
        if len(self.specs) == 0:
            self.time += dt
            return
        self._update_goals(dt)
        robot_position = np.asarray(robot_position, dtype=float)
        robot_velocity = np.asarray(robot_velocity, dtype=float)
        new_v = self.velocities.copy()
        if len(self._sf_idx):
            sf = self._social_force_compiled if self.compiled else self._social_force
            new_v[self._sf_idx] = sf(dt, robot_position, robot_velocity)
        for i in self._scripted_idx:
            new_v[i] = self._scripted(i, dt, robot_position)
        if self._world is not None and self.compiled:
            self._engine_step_compiled(dt, robot_position, robot_velocity, new_v)
            self.time += dt
            return
        if self._world is not None:
            # navground holds float32: the rows are given to it cast (as it would cast them), in one cast each
            pi = self._puppet_idx
            for a, p, v in zip(
                self._puppet_list, self.positions[pi].astype(np.float32), self.velocities[pi].astype(np.float32)
            ):
                a.position = p
                a.velocity = v
            if self._robot_agent is not None:
                self._robot_agent.position = robot_position
                self._robot_agent.velocity = robot_velocity
            self._world.update(dt)
            idx = self._engine_idx
            agents = self._agent_list
            v = np.array([a.velocity for a in agents], dtype=float)
            # navground's LimitAcceleration bounds the behaviour's command, but its world stops an agent in
            # collision (a person, a wall, the robot) whatever the bound: clamp the change here, where it is
            # declared, and give navground the velocity the person really has (no bound: nothing to clamp)
            if self._engine_bounded:
                dv = v - self.velocities[idx]
                n = np.hypot(dv[:, 0], dv[:, 1])
                lim = self._accel[idx] * dt
                over = n > lim
                if over.any():
                    v[over] = self.velocities[idx][over] + dv[over] * (lim[over] / n[over])[:, None]
                    for k in np.flatnonzero(over):
                        agents[k].velocity = v[k]
            new_v[idx] = v
        self.velocities = new_v
        self.positions = self.positions + dt * new_v
        if self._world is not None:  # navground's own integration, in float32: take ours, from its velocities
            for a, p in zip(self._agent_list, self.positions[self._engine_idx].astype(np.float32)):
                a.position = p
        self.time += dt

    def _engine_step_compiled(
        self, dt: float, robot_position: np.ndarray, robot_velocity: np.ndarray, new_v: np.ndarray
    ) -> None:
        """The navground part of :meth:`step` on the kernels (the same values given to navground and taken from
        it): the puppets' float32 rows and the engine people's clamp, move and float32 positions in one call
        each, written into buffers whose row views are given to navground (it copies them)."""
        k = _kernels()
        k.rows_f32(self.positions, self.velocities, self._puppet_idx, self._pup_pos32, self._pup_vel32)
        set_position, set_velocity, get_velocity = self._ng_access
        # the properties' own setters and getter, mapped over the agents (no Python loop, no attribute look-up)
        deque(map(set_position, self._puppet_list, self._pup_pos_rows), 0)
        deque(map(set_velocity, self._puppet_list, self._pup_vel_rows), 0)
        if self._robot_agent is not None:
            self._robot_agent.position = robot_position
            self._robot_agent.velocity = robot_velocity
        self._world.update(dt)
        agents = self._agent_list
        v = np.array(list(map(get_velocity, agents)), dtype=float).reshape(-1, 2)
        self.positions, over = k.engine_advance(
            self.positions,
            self.velocities,
            new_v,
            v,
            self._engine_idx,
            self._accel,
            float(dt),
            self._engine_bounded,
            self._eng_pos32,
        )
        for i in over.tolist():  # navground is given the velocity the person really has
            agents[i].velocity = v[i]
        self.velocities = new_v
        deque(map(set_position, agents, self._eng_pos_rows), 0)

    def _scripted(self, i: int, dt: float, robot: np.ndarray) -> np.ndarray:
        s, v = self.specs[i], self.velocities[i]
        if s.behavior == "straight":
            return v
        if s.behavior == "curve":
            a = s.turn_rate * dt
            c, sn = math.cos(a), math.sin(a)
            return np.array([c * v[0] - sn * v[1], sn * v[0] + c * v[1]])
        # pursue: full acceleration towards where the robot is, speed capped (the cap never adds to |Δv|)
        to = robot - self.positions[i]
        dist = float(np.hypot(*to))
        want = (to / dist) * s.speed if dist > 1e-9 else np.zeros(2)
        dv = want - v
        n = float(np.hypot(*dv))
        step = s.max_accel * dt
        w = v + (dv if n <= step else dv * (step / n))
        sp = float(np.hypot(*w))
        return w if sp <= s.speed else w * (s.speed / sp)

    def _social_force_compiled(self, dt: float, robot: np.ndarray, robot_vel: np.ndarray) -> np.ndarray:
        """:meth:`_social_force` in one numba call (wpg_gym.compiled.crowd_kernels.social_force)."""
        return _kernels().social_force(
            self.positions,
            self.velocities,
            self.radii,
            self.goals,
            self.speeds,
            self._accel,
            self._sf_idx,
            self._sf_sees,
            robot,
            self._robot_reach,
            self._robot_in_sf,
            self._static_c,
            self._static_r,
            self._wall_p,
            self._wall_n,
            float(dt),
            _SF_A,
            _SF_B,
            _SF_LAMBDA,
            _SF_AW,
            _SF_BW,
            _SF_TAU,
            _SF_MAX_SPEED_FACTOR,
        )

    def _social_force(self, dt: float, robot: np.ndarray, robot_vel: np.ndarray) -> np.ndarray:
        """Helbing and Molnár's forces on the social-force people; their new velocities."""
        idx = self._sf_idx
        p, v = self.positions[idx], self.velocities[idx]
        to = np.nan_to_num(self.goals[idx] - p)  # no goal: no drive (the person stops)
        dist = np.hypot(to[:, 0], to[:, 1])
        scale = self.speeds[idx] * np.minimum(1.0, dist / 0.5) / np.maximum(dist, 1e-9)
        drive = to * np.where(dist > 1e-9, scale, 0.0)[:, None]
        f = (drive - v) / _SF_TAU
        # others: every person, and the robot for those who see it
        others_p, others_r = self.positions, self.radii
        sees = self._sf_sees
        if self.robot_visible and sees.any():
            others_p = np.vstack([others_p, robot[None]])
            others_r = np.append(others_r, self.robot_radius + ROBOT_BERTH)
        diff = p[:, None, :] - others_p[None, :, :]
        dist = np.hypot(diff[..., 0], diff[..., 1])
        dist[np.arange(len(idx)), idx] = np.inf  # not oneself
        if others_p.shape[0] > self.positions.shape[0]:
            dist[~sees, -1] = np.inf
        n = diff / np.maximum(dist, 1e-9)[..., None]
        reach = self.radii[idx][:, None] + others_r[None, :]
        mag = _SF_A * np.exp((reach - dist) / _SF_B)
        heading = v / np.maximum(np.hypot(v[:, 0], v[:, 1]), 1e-9)[:, None]
        cos_phi = -np.einsum("kc,kjc->kj", heading, n)
        aniso = _SF_LAMBDA + (1.0 - _SF_LAMBDA) * 0.5 * (1.0 + cos_phi)
        f += np.einsum("kj,kjc->kc", np.where(np.isfinite(dist), mag * aniso, 0.0), n)
        r = self.radii[idx]
        if len(self._static_r):
            d = p[:, None, :] - self._static_c[None]  # (k, S, 2)
            dd = np.hypot(d[..., 0], d[..., 1])
            mag = _SF_AW * np.exp((r[:, None] + self._static_r[None] - dd) / _SF_BW) / np.maximum(dd, 1e-9)
            f += np.einsum("ks,ksc->kc", mag, d)
        if len(self._wall_n):
            dd = np.einsum("kwc,wc->kw", p[:, None, :] - self._wall_p[None], self._wall_n)  # (k, W)
            f += (_SF_AW * np.exp((r[:, None] - dd) / _SF_BW)) @ self._wall_n
        dv = dt * f
        lim = self._accel[idx] * dt
        n = np.hypot(dv[:, 0], dv[:, 1])
        dv *= np.where(n > lim, lim / np.maximum(n, 1e-300), 1.0)[:, None]
        new_v = v + dv
        sp = np.hypot(new_v[:, 0], new_v[:, 1])
        cap = _SF_MAX_SPEED_FACTOR * self.speeds[idx]
        scale = np.where(sp > cap, cap / np.maximum(sp, 1e-12), 1.0)
        return new_v * scale[:, None]
