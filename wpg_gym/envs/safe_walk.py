"""SafeWalk: walk a biped to a goal among obstacles, through a safety filter.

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

## Action Space

``Box(-1, 1, (3,), float32)``, scaled to the kinematic box of the swing
foot, in the frame of the support foot:

| index | meaning | scaling |
|---|---|---|
| 0 | Δx forward | ``a·step_x_max`` (±0.2 m) |
| 1 | Δy lateral, away from the support | ``step_y_min + (a+1)/2·(step_y_max − step_y_min)`` (0.19–0.3 m), on the swing foot's side |
| 2 | Δθ yaw | ``a·step_yaw_max`` (±0.4 rad) |

The lateral entry is mirrored with the side, so that the same action means
the same step shape for either foot. A NaN or infinite action raises
``ValueError``.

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
| 14:14+6K | per nearest obstacle (by clearance): relative centre (x, y), radius, relative velocity (x, y), present (1) or absent (0; the other five entries are 0) | ±20, [0, 5], ±3, [0, 1] |
| −3: | the filter's last correction (certified − proposed Δx, Δy) and whether it intervened | ±1, [0, 1] |

## Rewards

Every term is reported in ``info["rewards"]``; the reward is their sum.

| term | value |
|---|---|
| progress | ``w_progress`` (1.0) × decrease of the CoM's distance to the goal (m) |
| goal | ``goal_bonus`` (10) once, when the CoM is within ``goal_radius`` (0.3 m) |
| correction | −``w_correction`` (1.0) × the filter's correction (m) |
| step | −``step_cost`` (0.01) every step |
| collision | −``collision_penalty`` (10) when the CoM comes closer to an obstacle than its required distance (checked between samples too) |
| fall | −``fall_penalty`` (10) when the unfiltered robot has no feasible balance plan |

## Starting State

Standing, feet at (0, ±0.095), CoM at rest between them. The goal lies
``goal_distance`` (3–5 m) away within ±``goal_angle`` (0.6 rad) of the x
axis. Obstacles are drawn by rejection sampling (``self.np_random`` only)
with keep-out distances around the start and the goal, and the layout is
accepted only if the filter can certify a first step; after ``max_tries``
(200) the reset raises ``RuntimeError``. ``reset(options={"obstacles": [...],
"goal": (x, y)})`` pins a layout (obstacles: ``Circle`` objects or
``(x, y, radius[, vx, vy])`` tuples).

## Episode End

Terminated on reaching the goal (success), a collision, or a fall;
truncated by the registered time limit (120 policy steps).

## Info

``rewards`` (per term), ``cost`` (1.0 on a step with a collision, else 0),
``collision_standing`` (the robot stood still at that collision: passive
safety allows those with moving obstacles), ``min_clearance`` (over the
step, between samples), ``filter`` (the report as a dict), ``is_success``,
``standing``, and ``episode_stats``: the episode's running totals (return,
length, collisions, interventions, fallbacks, standing steps, mean
correction), so the last step carries the episode's whether it terminated
or was truncated (not ``episode``, which Gymnasium's and SB3's
episode-statistics wrappers own). The report's
wall-clock solve times are left out of info (identical runs must give
identical infos); ``env.unwrapped.last_report`` holds the full report.
"""

from __future__ import annotations

import collections
import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..config import AvoidanceConfig, ConfigError, FilterConfig, MPCConfig, RobotConfig
from ..filter import make_filter
from ..gait import rot
from ..obstacles import Circle, clearance, trajectory_clearance

__all__ = ["SafeWalkEnv", "EnvConfig", "SCENES", "obs_layout"]

#: report fields left out of info (wall-clock): read them from ``env.unwrapped.last_report``
_TIMING_KEYS = ("solve_time", "step_solve_time")
#: CoM samples kept for the rendered trail (0.1 s apart: the last 50 s), only when a render mode is set
TRAIL_POINTS = 500


def obs_layout(n_obstacles: int = 5) -> dict[str, slice]:
    """Named slices of the observation vector (see the table above)."""
    k = 14 + 6 * n_obstacles
    return {
        "goal": slice(0, 2), "com_pos": slice(2, 4), "com_vel": slice(4, 6), "com_acc": slice(6, 8),
        "swing": slice(8, 12), "support": slice(12, 13), "standing": slice(13, 14),
        "obstacles": slice(14, k), "correction": slice(k, k + 2), "intervened": slice(k + 2, k + 3),
    }


@dataclass(frozen=True)
class EnvConfig:
    """The environment's settings; every field has a default (highway-env style)."""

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
    w_progress: float = 1.0
    goal_bonus: float = 10.0
    w_correction: float = 1.0
    step_cost: float = 0.01
    collision_penalty: float = 10.0
    fall_penalty: float = 10.0
    max_tries: int = 200

    def __post_init__(self) -> None:
        def rng(name: str, lo_min: float) -> None:
            v = getattr(self, name)
            if (not isinstance(v, (tuple, list)) or len(v) != 2 or not all(map(math.isfinite, v))
                    or v[0] > v[1] or v[0] < lo_min):
                raise ConfigError(f"env.{name}: expected [min, max] with {lo_min} <= min <= max, got {v!r}")
            object.__setattr__(self, name, tuple(v))

        for name in ("n_static", "n_people"):
            rng(name, 0)
            v = getattr(self, name)
            if any(int(x) != x for x in v) or v[1] > 50:
                raise ConfigError(f"env.{name}: expected whole numbers in [0, 50], got {v!r}")
            object.__setattr__(self, name, (int(v[0]), int(v[1])))
        for name in ("radius", "person_speed", "goal_distance"):
            rng(name, 0.0)
        for name in ("field_x", "field_y"):
            rng(name, -math.inf)
        for name in ("person_radius", "goal_angle", "goal_radius", "start_keep_out", "goal_keep_out",
                     "w_progress", "goal_bonus", "w_correction", "step_cost", "collision_penalty", "fall_penalty"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ConfigError(f"env.{name}: must be a finite number >= 0, got {v!r}")
        if self.goal_distance[0] <= self.goal_radius:
            raise ConfigError(f"env.goal_distance: the minimum must exceed goal_radius={self.goal_radius}")
        if not (isinstance(self.n_obs_obstacles, int) and 0 <= self.n_obs_obstacles <= 32):
            raise ConfigError(f"env.n_obs_obstacles: must be an integer in [0, 32], got {self.n_obs_obstacles!r}")
        if not (isinstance(self.max_tries, int) and 1 <= self.max_tries <= 100000):
            raise ConfigError(f"env.max_tries: must be an integer in [1, 100000], got {self.max_tries!r}")


#: the registered scenes
SCENES: dict[str, dict[str, Any]] = {
    "empty": {"n_static": (0, 0), "n_people": (0, 0)},
    "static": {"n_static": (3, 6), "n_people": (0, 0)},
    "crowd": {"n_static": (2, 4), "n_people": (1, 3)},
}


class SafeWalkEnv(gym.Env):
    """Walk to a goal among obstacles; every footstep goes through a safety filter."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}

    def __init__(
        self,
        scene: str = "static",
        safety_filter: str = "mpc",
        render_mode: str | None = None,
        config: EnvConfig | dict | None = None,
        robot: RobotConfig | None = None,
        mpc: MPCConfig | None = None,
        avoidance: AvoidanceConfig | None = None,
        filter_config: FilterConfig | None = None,
    ) -> None:
        if scene not in SCENES:
            raise ValueError(f"scene: must be one of {sorted(SCENES)}, got {scene!r}")
        if safety_filter not in ("mpc", "none"):
            raise ValueError(f"safety_filter: must be one of ['mpc', 'none'], got {safety_filter!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        base = dict(SCENES[scene])
        if isinstance(config, EnvConfig):
            cfg = config
        else:
            extra = dict(config or {})
            allowed = {f.name for f in dataclasses.fields(EnvConfig)}
            unknown = sorted(set(extra) - allowed)
            if unknown:
                raise ConfigError(f"env: unknown key(s) {unknown}; allowed: {sorted(allowed)}")
            base.update(extra)
            cfg = EnvConfig(**base)
        self.cfg = cfg
        self.scene = scene
        self.render_mode = render_mode
        self.robot = robot or RobotConfig()
        self.filter = make_filter(safety_filter, robot=self.robot, mpc=mpc, avoidance=avoidance,
                                  config=filter_config)
        self.safety_filter = safety_filter
        K = cfg.n_obs_obstacles
        low = np.concatenate([
            [-20, -20], [-2, -2, -3, -3, -30, -30], [-1, -1, -1, -1], [-1], [0],
            np.tile([-20, -20, 0, -3, -3, 0], K), [-1, -1, 0],
        ]).astype(np.float32)
        high = np.concatenate([
            [20, 20], [2, 2, 3, 3, 30, 30], [1, 1, 1, 1], [1], [1],
            np.tile([20, 20, 5, 3, 3, 1], K), [1, 1, 1],
        ]).astype(np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        self._renderer = None
        self.last_report = None  # the filter's full report of the last step (with its solve times)
        self.goal = np.zeros(2)
        self.obstacles: tuple[Circle, ...] = ()
        self.required: np.ndarray = np.zeros(0)
        self._last = None
        self._trail: collections.deque | None = None

    # ------------------------------------------------------------------ layout
    def _sample_layout(self) -> tuple[np.ndarray, list[Circle]]:
        cfg, rng, r = self.cfg, self.np_random, self.robot
        d = rng.uniform(*cfg.goal_distance)
        ang = rng.uniform(-cfg.goal_angle, cfg.goal_angle)
        goal = np.array([d * math.cos(ang), d * math.sin(ang)])
        obs: list[Circle] = []
        n_static = int(rng.integers(cfg.n_static[0], cfg.n_static[1] + 1))
        n_people = int(rng.integers(cfg.n_people[0], cfg.n_people[1] + 1))
        for _ in range(n_static):
            c = rng.uniform([cfg.field_x[0], cfg.field_y[0]], [cfg.field_x[1], cfg.field_y[1]])
            obs.append(Circle((float(c[0]), float(c[1])), float(rng.uniform(*cfg.radius))))
        for _ in range(n_people):
            # a person crosses the line from the start to the goal, from one side to the other
            s = rng.uniform(0.3, 1.0) * d
            along = np.array([math.cos(ang), math.sin(ang)])
            side = 1.0 if rng.random() < 0.5 else -1.0
            offset = rng.uniform(1.5, 3.0)
            speed = rng.uniform(*cfg.person_speed)
            start = along * s + side * offset * np.array([-along[1], along[0]])
            vel = -side * speed * np.array([-along[1], along[0]])
            obs.append(Circle((float(start[0]), float(start[1])), float(cfg.person_radius),
                              (float(vel[0]), float(vel[1]))))
        return goal, obs

    def _layout_ok(self, goal: np.ndarray, obs: Sequence[Circle]) -> bool:
        cfg, r = self.cfg, self.robot
        start = np.zeros(2)
        for o in obs:
            req = o.required(r.robot_radius, r.safety_margin)
            if float(clearance(o, start, 0.0, req)) < cfg.start_keep_out:
                return False
            if not o.moving and float(clearance(o, goal, 0.0, req)) < cfg.goal_keep_out + cfg.goal_radius:
                return False
        return True

    def _first_plan_ok(self) -> bool:
        """The filter can certify a first step (standing in place is always offered)."""
        _, report = self.filter.certify(None, self._proposal(np.zeros(3, dtype=np.float32)))
        return not report.fallback

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - {"obstacles", "goal"})
        if unknown:
            raise ValueError(f"reset options: unknown key(s) {unknown}; allowed: ['goal', 'obstacles']")
        pinned_obs = options.get("obstacles")
        pinned_goal = options.get("goal")
        for attempt in range(self.cfg.max_tries):
            goal, obs = self._sample_layout()
            if pinned_goal is not None:
                goal = np.asarray(pinned_goal, dtype=float).reshape(2)
                if not np.all(np.isfinite(goal)):
                    raise ValueError(f"reset options: goal must be finite, got {pinned_goal!r}")
            if pinned_obs is not None:
                obs = [_as_circle(o) for o in pinned_obs]
            self.filter.reset(obstacles=obs)
            if pinned_obs is not None:
                break  # a pinned layout is used as given
            if self._layout_ok(goal, obs) and self._first_plan_ok():
                break
        else:
            raise RuntimeError(
                f"SafeWalk reset: no valid layout after max_tries={self.cfg.max_tries} draws; relax the "
                f"keep-out distances or the obstacle counts (env config)"
            )
        self.goal = goal
        self.obstacles = tuple(obs)
        self.required = np.array([o.required(self.robot.robot_radius, self.robot.safety_margin) for o in obs])
        self._dist = self._goal_distance()
        self._last = {"proposal": None, "report": None, "correction": np.zeros(2), "intervened": False,
                      "collided": False}
        self._trail = self._new_trail()
        self._totals = {"return": 0.0, "length": 0, "collisions": 0, "interventions": 0, "fallbacks": 0,
                        "standing_steps": 0, "correction": 0.0}
        if self.render_mode == "human":
            self.render()
        return self._obs(), {"goal": self.goal.copy(), "n_obstacles": len(self.obstacles)}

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

    def _goal_distance(self) -> float:
        return float(np.hypot(*(self.filter.com[[0, 3]] - self.goal)))

    def step(self, action):
        a = np.asarray(action, dtype=float)
        if a.shape != (3,):
            raise ValueError(f"action: expected shape (3,), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action: contains NaN or inf: {a.tolist()}")
        cfg = self.cfg
        support = self.filter.support
        proposal = self._proposal(a)
        outcome = self.filter.step(proposal)
        report = outcome.report
        # clearance over the executed cycles, inside every interval as well as at the samples
        if self.obstacles and outcome.records:
            _, between = trajectory_clearance(self.obstacles, self.required, outcome.times, outcome.com,
                                              outcome.cop, self.filter.mpc.T, self.filter.mpc.omega)
            per_ob = between.min(axis=0)
            min_clear = float(per_ob.min())
            bad = between.min(axis=1) < -1e-9
            collided = bool(bad.any())
            speeds = np.hypot(outcome.com[:, 1], outcome.com[:, 4])
            collision_standing = bool(collided and np.all(speeds[bad] < 1e-2))
        else:
            min_clear, collided, collision_standing = math.inf, False, False
        dist = self._goal_distance()
        progress = self._dist - dist
        self._dist = dist
        reached = dist < cfg.goal_radius
        # the observed correction, in the proposal's frame (a mirrored start is reported in it too)
        correction = np.zeros(2) if np.isnan(report.certified).any() else report.certified[:2] - proposal[:2]
        rewards = {
            "progress": cfg.w_progress * progress,
            "goal": cfg.goal_bonus if reached else 0.0,
            "correction": -cfg.w_correction * report.correction,
            "step": -cfg.step_cost,
            "collision": -cfg.collision_penalty if collided else 0.0,
            "fall": -cfg.fall_penalty if report.fell else 0.0,
        }
        reward = float(sum(rewards.values()))
        terminated = bool(reached or collided or report.fell)
        t = self._totals
        t["return"] += reward
        t["length"] += 1
        t["collisions"] += int(collided)
        t["interventions"] += int(report.intervened)
        t["fallbacks"] += int(report.fallback)
        t["standing_steps"] += int(report.standing)
        t["correction"] += report.correction
        self._last = {"proposal": proposal, "support": support, "report": report,
                      "correction": np.clip(correction, -1, 1), "intervened": report.intervened,
                      "collided": collided}
        if self._trail is not None:
            self._trail.extend(map(tuple, outcome.com[:, [0, 3]].tolist()))
        self.last_report = report
        filt = report.as_dict()
        for k in _TIMING_KEYS:  # wall-clock times would make identical runs differ: see last_report
            filt.pop(k)
        info = {
            "rewards": rewards,
            "cost": 1.0 if collided else 0.0,
            "collision": collided,
            "collision_standing": collision_standing,
            "min_clearance": min_clear,
            "filter": filt,
            "is_success": bool(reached),
            "standing": bool(report.standing),
            "fell": bool(report.fell),
            "distance_to_goal": dist,
        }
        # running totals: on the last step (terminated, or truncated by a TimeLimit wrapper the
        # env cannot see) they are the episode's
        info["episode_stats"] = self._episode_totals()
        if self.render_mode == "human":
            self.render()
        return self._obs(), reward, terminated, False, info

    def _episode_totals(self) -> dict[str, float]:
        t = dict(self._totals)
        t["mean_correction"] = t.pop("correction") / max(1, t["length"])
        return t

    # ------------------------------------------------------------------ observation
    def _obs(self) -> np.ndarray:
        f = self.filter
        feet = f.feet
        sup = feet.of(f.support)
        swing = feet.of("left" if f.support == "right" else "right")
        R = rot(float(sup[2]))
        o = sup[:2]
        com = f.com
        goal = R.T @ (self.goal - o)
        cpos = R.T @ (com[[0, 3]] - o)
        cvel = R.T @ com[[1, 4]]
        cacc = R.T @ com[[2, 5]]
        sw = R.T @ (swing[:2] - o)
        dth = float(swing[2] - sup[2])
        parts = [goal, cpos, cvel, cacc, sw, [math.cos(dth), math.sin(dth)],
                 [1.0 if f.support == "left" else -1.0], [1.0 if f.standing else 0.0]]
        K = self.cfg.n_obs_obstacles
        ob = np.zeros((K, 6))
        if self.obstacles and K:
            t = f.time
            cl = np.array([float(clearance(x, com[[0, 3]], t, d)) for x, d in zip(self.obstacles, self.required)])
            order = np.argsort(cl, kind="stable")[:K]
            for i, j in enumerate(order):
                x = self.obstacles[j]
                ob[i, 0:2] = R.T @ (x.position(t) - o)
                ob[i, 2] = x.radius
                ob[i, 3:5] = R.T @ (np.asarray(x.velocity) - com[[1, 4]])
                ob[i, 5] = 1.0
        parts.append(ob.ravel())
        last = self._last or {}
        parts.append(last.get("correction", np.zeros(2)))
        parts.append([1.0 if last.get("intervened") else 0.0])
        obs = np.concatenate([np.asarray(p, dtype=float).ravel() for p in parts])
        return np.clip(obs, self.observation_space.low, self.observation_space.high).astype(np.float32)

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
        text = [f"t = {f.time:5.1f} s   filter: {self.safety_filter}",
                f"distance to goal {self._dist:.2f} m" if hasattr(self, "_dist") else ""]
        if report is not None:
            text.append(("intervened " if report.intervened else "") + ("fallback " if report.fallback else "")
                        + ("standing" if report.standing else ""))
        return Scene(
            feet=(f.feet.left.copy(), f.feet.right.copy()), support=f.support,
            foot_size=(self.robot.foot_length, self.robot.foot_width), proposal=proposal, certified=certified,
            obstacles=self.obstacles, required=list(self.required), time=f.time,
            plan_com=None if plan is None else plan.com[:, [0, 3]],
            plan_cop=None if plan is None else plan.cop, com=f.com[[0, 3]].copy(),
            com_trail=np.array(self._trail) if self._trail else None,
            goal=self.goal.copy(), goal_radius=self.cfg.goal_radius, text=text,
            collided=bool(last.get("collided")),
        )

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        from ..rendering import Renderer

        if self._renderer is None:
            self._renderer = Renderer(view=2.0)
        scene = self._scene()
        if self.render_mode == "rgb_array":
            return self._renderer.rgb_array(scene)
        self._renderer.human(scene)
        return None

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _as_circle(o: Any) -> Circle:
    if isinstance(o, Circle):
        return o
    t = tuple(float(v) for v in o)
    if len(t) == 3:
        return Circle((t[0], t[1]), t[2])
    if len(t) == 5:
        return Circle((t[0], t[1]), t[2], (t[3], t[4]))
    raise ValueError(f"reset options: an obstacle is a Circle or (x, y, radius[, vx, vy]), got {o!r}")
