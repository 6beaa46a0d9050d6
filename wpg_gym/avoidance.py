"""The CollisionAvoidance task: linearised obstacle rows (§5, the seed).

For a circle at m_k (absolute sample time t_k) and the required distance
d, the non-convex ‖c_k − m_k‖ ≥ d is replaced by its tangent half-plane

    n_kᵀ (S_p X + s_p − m_k) ≥ d + δ,      n_k = (ĉ_k − m_k) / ‖ĉ_k − m_k‖

with ĉ_k the CoM of a *reference* plan: the previous cycle's prediction,
shifted one sample forward (its sample k+1 is this cycle's sample k, its
last sample repeated), or unshifted as in HuMoTo's obstacle module. Since
‖n_k‖ = 1 the half-plane lies outside the circle, and the reference plan
itself satisfies the new rows: the linearisation is conservative and keeps
the old plan feasible. A wall is already a half-plane and is used as is.

Passive safety (Bohórquez et al. 2016): with the TerminalConstraint the
robot, after the horizon, can stop with its CoM moving along the straight
segment [c_N, ξ_N] (ξ the capture point). A row at c_N and one at ξ_N, with
the same normal, keep that whole segment in one half-plane, so the stop is
collision-free for static obstacles. These two rows carry an extra
``stop_margin`` so that the robot does not stop exactly at the required
distance with no room left to start again; a sensed person's carry
``people_stop_margin`` (0 by default: the margin is room, not safety, and a
person's disc moves on, see :meth:`CollisionAvoidance.stop_margins`). ``terminal_normal="segment"``
takes that normal at the point of the reference segment [c_N, ξ_N] nearest
the obstacle; ``"com"`` at c_N.

Degenerate normals: where the reference CoM sits on the centre of a
circle, the normal is undefined; :data:`DEGENERATE_NORMAL` = (−1, 0)
(pointing backwards along the world x axis) is used.

Far obstacles: rows of an obstacle whose reference trajectory keeps more
than ``screen_distance`` of clearance are *lazy* (see
:class:`~wpg_gym.tasks.Rows`): they are not sent to the first solve but
checked on its solution, and the QP is solved again with them when any is
violated. The accepted plan therefore satisfies every row of every
obstacle; screening only saves solver time, never safety.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .geometry import required_distance
from .obstacles import DEGENERATE_NORMAL, HalfPlanes, Obstacle, ObstacleSet, PendingObstacles, path_distance, path_side
from .tasks import FormContext, Rows, Task

if TYPE_CHECKING:
    from .config import AvoidanceConfig, RobotConfig, TaskSpec, WalkRunConfig

__all__ = ["CollisionAvoidance", "reference_positions", "path_anchor", "DEGENERATE_NORMAL"]


def path_anchor(horizon, feet, targets=None) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(anchor, side) of the path rows this cycle (§5, stepping out of a person's path), each (x, y) or None.

    A plan ends standing on the foot that lands last in its horizon. Its stop
    may lie, inside a person's band, as deep as the committed stop or as
    that foot stands now (the **anchor**), whichever is deeper; and on the
    side of the path where the step is proposed to land (the **side**: the
    filter's proposal, in the world), not necessarily the committed stop's.
    The feet of a biped alternate sides: stepping out of a band, each foot
    lands less deep than it stood, on the side the robot leaves towards,
    while its successive stops (one foot, then the other) neither move out
    monotonically nor stay on one side of the path. The shallower of the two
    feet never gets deeper, so the robot cannot walk into a band this way.
    None, None: no foot lands in the horizon (the committed stop alone).
    """
    if feet is None:
        return None, None
    steps = [f for f in horizon.step_foot if f in ("left", "right")]
    if not steps:
        return None, None
    lands = steps[-1]
    anchor = np.asarray(feet.of(lands)[:2], dtype=float)
    side = None
    if targets is not None and targets.proposal is not None:
        sup = feet.of("right" if lands == "left" else "left")
        c, s = math.cos(float(sup[2])), math.sin(float(sup[2]))
        px, py = float(targets.proposal[0]), float(targets.proposal[1])
        side = np.array([sup[0] + c * px - s * py, sup[1] + s * px + c * py])
    return anchor, side


def reference_positions(ctx: FormContext, shift: bool) -> tuple[np.ndarray, np.ndarray] | None:
    """CoM positions (N, 2) at samples 1..N and the capture point ξ_N of the reference plan.

    Shifted: the plan's sample k + (cycles since it was made), held after
    its end. Unshifted: the plan's sample k. Without a plan: the current
    CoM for every sample (the seed's n₋₁, eq. 19).
    """
    N, w = ctx.horizon.N, ctx.omega
    plan = ctx.plan
    if plan is None:
        c = ctx.c0[[0, 3]]
        xi = c + ctx.c0[[1, 4]] / w
        return np.tile(c, (N, 1)), xi
    com = plan.com
    off = max(0, ctx.cycle - plan.cycle) if shift else 0
    L = len(com)
    if off + N <= L:
        ref = com[off : off + N, 0::3]
    elif off < L:  # the plan ends inside this horizon (a longer one, or the plan shifted): held after its end
        ref = np.empty((N, 2))
        ref[: L - off] = com[off:, 0::3]
        ref[L - off :] = com[-1, 0::3]
    else:
        ref = np.repeat(com[-1:, 0::3], N, axis=0)
    last = com[min(N - 1 + off, L - 1)]
    return ref, last[0::3] + last[1::3] / w


class CollisionAvoidance(Task, name="CollisionAvoidance", hard=True, structural=False):
    """Per obstacle, N linearised rows on the CoM, plus the capture-point row (and, when moving, its path row).

    Built from the config's ``avoidance`` and ``robot`` sections by
    :meth:`from_settings` (the walking MPC's hierarchy and the safety filter
    both build it so).
    """

    def __init__(
        self,
        gain: float = 1.0,
        shift: bool = True,
        first_cycle_rows: bool = True,
        delta: float = 0.002,
        stop_margin: float = 0.1,
        terminal_normal: str = "segment",
        capture_point_row: bool = True,
        robot_radius: float = 0.3,
        safety_margin: float = 0.05,
        screen_distance: float = 0.3,
        path_rows: bool = True,
        robot_speed: float = 0.6,
        people_stop_margin: float | None = 0.0,
    ) -> None:
        super().__init__(gain)
        if terminal_normal not in ("segment", "com"):
            raise ValueError(f"CollisionAvoidance.terminal_normal: must be 'segment' or 'com', got {terminal_normal!r}")
        for name, v in (
            ("delta", delta),
            ("stop_margin", stop_margin),
            ("robot_radius", robot_radius),
            ("safety_margin", safety_margin),
            ("screen_distance", screen_distance),
            ("robot_speed", robot_speed),
            ("people_stop_margin", stop_margin if people_stop_margin is None else people_stop_margin),
        ):
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"CollisionAvoidance.{name}: must be finite and >= 0, got {v}")
        self.shift = bool(shift)
        self.first_cycle_rows = bool(first_cycle_rows)
        self.delta = float(delta)
        self.stop_margin = float(stop_margin)
        self.terminal_normal = terminal_normal
        self.capture_point_row = bool(capture_point_row)
        self.robot_radius = float(robot_radius)
        self.safety_margin = float(safety_margin)
        self.screen_distance = float(screen_distance)
        self.path_rows = bool(path_rows)
        self.robot_speed = float(robot_speed)
        self.people_stop_margin = self.stop_margin if people_stop_margin is None else float(people_stop_margin)

    @classmethod
    def from_settings(cls, avoidance: AvoidanceConfig, robot: RobotConfig, **options: Any) -> CollisionAvoidance:
        """The task with the settings of an AvoidanceConfig and a RobotConfig (options override them)."""
        a = avoidance
        kwargs: dict[str, Any] = dict(
            shift=a.shift,
            first_cycle_rows=a.first_cycle_rows,
            delta=a.delta,
            stop_margin=a.stop_margin,
            terminal_normal=a.terminal_normal,
            capture_point_row=a.capture_point_row,
            path_rows=a.path_rows,
            robot_speed=a.robot_speed,
            people_stop_margin=a.people_stop_margin,
            robot_radius=robot.robot_radius,
            safety_margin=robot.safety_margin,
        )
        kwargs.update(options)
        return cls(**kwargs)

    @classmethod
    def from_config(cls, spec: TaskSpec, config: WalkRunConfig) -> CollisionAvoidance:
        opts = dict(spec.options)
        if spec.gain is not None:
            opts["gain"] = spec.gain
        return cls.from_settings(config.avoidance, config.robot, **opts)

    def required(self, ob: Obstacle) -> float:
        return ob.required(self.robot_radius, self.safety_margin)

    def margins(self, obstacles: tuple, T: float) -> np.ndarray:
        """The between-sample margin δ_i of each obstacle (K,).

        The rows hold at the samples; between two samples the CoM, moving at
        the relative speed V past a circle of required distance d, cuts the
        chord between two points at d + δ by up to √(d² + (V·T/2)²) − d
        (about (V·T)²/(8d): 11 mm at 2.4 m/s). A moving obstacle's δ adds
        that cut, with V = its speed + ``robot_speed`` (a bound on the CoM
        speed), to the base δ, which covers the curvature of the CoM path
        (measured ≤ 0.66 mm against static circles). Static obstacles keep δ.
        """
        return self._arrays(obstacles, T)[1]

    def distances(self, obstacles: tuple, T: float) -> tuple[np.ndarray, np.ndarray]:
        """(required distance d (K,), margin δ (K,)) of each obstacle: :meth:`required` and :meth:`margins`."""
        d, delta, _ = self._arrays(obstacles, T)
        return d, delta

    def stop_margins(self, obstacles: tuple, T: float) -> np.ndarray:
        """The stop margin (K,) of each obstacle's rows on c_N and ξ_N: ``people_stop_margin`` for a person.

        It is room to start again, never part of the claim: a plan ends at rest at c_N, and a contact from
        then on is one at rest, so the rows of a moving sample (d + δ + ρ) are what keep the moving robot
        clear. A person's disc moves on; a static one stays where the robot stopped.
        """
        return self._arrays(obstacles, T)[2]

    def _arrays(self, obstacles: tuple, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(required d, margin δ, stop margins) for the current obstacle set (an ObstacleSet's from its arrays)."""
        cached = getattr(self, "_cache", None)
        if cached is not None and cached[0] is obstacles and cached[1] == T:
            return cached[2]
        people, other = self.people_stop_margin, self.stop_margin
        if isinstance(obstacles, (ObstacleSet, PendingObstacles)):  # the same floats as required() and speed
            d = required_distance(obstacles.radius, self.robot_radius, self.safety_margin)
            speed = obstacles.speed
            stop = np.where(obstacles.person, people, other)
        else:
            d = np.array([self.required(ob) for ob in obstacles])
            speed = np.array([ob.speed for ob in obstacles])
            stop = np.array([people if getattr(ob, "kind", None) == "person" else other for ob in obstacles])
        half_chord = 0.5 * T * (speed + self.robot_speed)
        delta = self.delta + np.where(speed > 0, np.sqrt(d * d + half_chord * half_chord) - d, 0.0)
        arrays = (d, delta, stop)
        self._cache = (obstacles, T, arrays)
        return arrays

    @staticmethod
    def _groups(obstacles: tuple) -> list[tuple[type, np.ndarray]]:
        """The obstacles' indices by kind (each kind forms its rows in one call)."""
        groups: dict[type, list[int]] = {}
        for i, ob in enumerate(obstacles):
            groups.setdefault(type(ob), []).append(i)
        return [(cls, np.array(idx)) for cls, idx in groups.items()]

    def form(self, ctx: FormContext) -> list[Any]:
        obstacles = ctx.obstacles
        if not obstacles:
            return []
        if ctx.plan is None and not self.first_cycle_rows:
            return []
        ref, xi_ref = reference_positions(ctx, self.shift)
        h, cond, w = ctx.horizon, ctx.cond, ctx.omega
        N = h.N
        d, delta, stop = self._arrays(obstacles, ctx.T)
        groups = self._groups(obstacles)
        times = ctx.time + ctx.T * np.arange(1, N + 1)
        # the segment normal needs the capture-point row: without it ξ_N is free and
        # the segment [c_N, ξ_N] of the reference plan carries no guarantee
        segment = self.terminal_normal == "segment" and self.capture_point_row
        stop_required = d + delta + self.stop_margin  # the terminal rows' margin, for the path rows
        parts = [
            (
                idx,
                cls.half_planes([obstacles[i] for i in idx], ref, xi_ref, times, ctx.time, stop_required[idx], segment),
            )
            for cls, idx in groups
        ]
        if len(parts) == 1:
            idx, hp = parts[0]
            order = idx
        else:
            order = np.concatenate([idx for idx, _ in parts])
            hp = HalfPlanes(
                np.concatenate([p.n for _, p in parts]),
                np.concatenate([p.m for _, p in parts]),
                np.concatenate([p.clear for _, p in parts]),
            )
            stops = [p for _, p in parts if p.stop_rows is not None]
            if stops:
                hp.stop_rows = tuple(np.concatenate(a) for a in zip(*(p.stop_rows for p in stops)))
                hp.path_origin = np.concatenate([p.path_origin for p in stops])
                hp.path_direction = np.concatenate([p.path_direction for p in stops])
        d, delta, stop = d[order], delta[order], stop[order]
        n, m = hp.n, hp.m
        n_term, mN = n[:, -1, :], m[:, -1, :]
        sp = ctx.s_p.reshape(N, 2)
        # (K, N, nvar): row k of obstacle i is n_ikᵀ S_p,k (one batched matmul over the samples)
        A = np.matmul(n.transpose(1, 0, 2), cond.S_pxy_batched).transpose(1, 0, 2)
        lb = np.einsum("knc,knc->kn", n, m - sp)
        lb += (d + delta)[:, None]
        lb[:, -1] += stop
        if self.capture_point_row:
            Sxi = cond.S_p[-2:] + cond.S_v[-2:] * (1.0 / w)
            sxi = ctx.s_p[-2:] + ctx.s_v[-2:] * (1.0 / w)
            A = np.concatenate([A, (n_term @ Sxi)[:, None, :]], axis=1)
            lb_cp = np.einsum("kc,kc->k", n_term, mN - sxi) + d + delta + stop
            lb = np.concatenate([lb, lb_cp[:, None]], axis=1)
        near = (hp.clear - d[:, None]).min(axis=1) <= self.screen_distance
        nv = A.shape[2]
        out: list[Any] = []
        if near.all():
            lbb = lb.ravel()
            out.append(Rows(A.reshape(-1, nv), lbb, np.full(lbb.shape[0], np.inf), label=self.name))
        else:
            for mask, lazy in ((near, False), (~near, True)):
                if mask.any():
                    lbb = lb[mask].ravel()
                    out.append(
                        Rows(A[mask].reshape(-1, nv), lbb, np.full(lbb.shape[0], np.inf), lazy=lazy, label=self.name)
                    )
        if self.path_rows and hp.stop_rows is not None:
            sn, q, b = hp.stop_rows
            anchor, side = path_anchor(h, ctx.feet, ctx.targets)
            if anchor is not None:
                b = np.minimum(b, path_distance(hp.path_origin, hp.path_direction, anchor))
            if side is not None:
                sn, q = path_side(hp.path_origin, hp.path_direction, side)
            S_pN, s_pN = cond.S_p[-2:], ctx.s_p[-2:]
            lbp = np.einsum("kc,kc->k", sn, q - s_pN[None]) + b
            out.append(Rows(sn @ S_pN, lbp, np.full(len(lbp), np.inf), label=self.name + ".path"))
        return out
