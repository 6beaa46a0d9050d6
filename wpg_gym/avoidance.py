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
distance with no room left to start again. ``terminal_normal="segment"``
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

from typing import Any

import numpy as np

from .obstacles import Obstacle
from .tasks import FormContext, Rows, Task

__all__ = ["CollisionAvoidance", "reference_positions", "DEGENERATE_NORMAL"]

#: normal used where the reference CoM coincides with an obstacle's centre
DEGENERATE_NORMAL = np.array([-1.0, 0.0])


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
    if off == 0:
        ref = com[:N, 0::3]
    elif off < L:
        ref = np.empty((N, 2))
        ref[: L - off] = com[off:, 0::3]
        ref[L - off :] = com[-1, 0::3]
    else:
        ref = np.repeat(com[-1:, 0::3], N, axis=0)
    last = com[min(N - 1 + off, L - 1)]
    return ref, last[0::3] + last[1::3] / w


class CollisionAvoidance(Task):
    """Per obstacle, N linearised rows on the CoM, plus the capture-point row."""

    name = "CollisionAvoidance"
    hard = True
    structural = False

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
    ) -> None:
        super().__init__(gain)
        if terminal_normal not in ("segment", "com"):
            raise ValueError(f"CollisionAvoidance.terminal_normal: must be 'segment' or 'com', got {terminal_normal!r}")
        for name, v in (("delta", delta), ("stop_margin", stop_margin), ("robot_radius", robot_radius),
                        ("safety_margin", safety_margin), ("screen_distance", screen_distance),
                        ("robot_speed", robot_speed)):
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
        return self._arrays(obstacles, T)[7]

    def _arrays(self, obstacles: tuple, T: float) -> tuple:
        """Per-obstacle arrays, cached for the current obstacle set."""
        cached = getattr(self, "_cache", None)
        if cached is not None and cached[0] is obstacles and cached[1] == T:
            return cached[2]
        centers = np.array([ob.center for ob in obstacles], dtype=float)
        vels = np.array([ob.velocity for ob in obstacles], dtype=float)
        d = np.array([self.required(ob) for ob in obstacles])
        wall = np.array([ob.kind == "wall" for ob in obstacles])
        wn = np.array([ob.normal if ob.kind == "wall" else (0.0, 0.0) for ob in obstacles], dtype=float)
        speed = np.hypot(vels[:, 0], vels[:, 1])
        moving = (speed > 0) & ~wall
        half_chord = 0.5 * T * (speed + self.robot_speed)
        delta = self.delta + np.where(moving, np.sqrt(d * d + half_chord * half_chord) - d, 0.0)
        arrays = (centers, vels, d, wall, wn, bool(wall.any()), bool(moving.any()), delta, moving, speed)
        self._cache = (obstacles, T, arrays)
        return arrays

    def _static_m(self, obstacles: tuple, centers: np.ndarray, N: int) -> np.ndarray:
        cached = getattr(self, "_m_cache", None)
        if cached is not None and cached[0] is obstacles and cached[1].shape[1] == N:
            return cached[1]
        m = np.repeat(centers[:, None, :], N, axis=1)
        self._m_cache = (obstacles, m)
        return m

    def form(self, ctx: FormContext) -> list[Any]:
        obstacles = ctx.obstacles
        if not obstacles:
            return []
        if ctx.plan is None and not self.first_cycle_rows:
            return []
        ref, xi_ref = reference_positions(ctx, self.shift)
        h, cond, w = ctx.horizon, ctx.cond, ctx.omega
        N = h.N
        centers, vels, d, wall, wn, any_wall, any_moving, delta, moving, speed = self._arrays(obstacles, ctx.T)
        K = len(centers)
        # obstacle positions m (K, N, 2) at the absolute sample times
        if any_moving:
            times = ctx.time + ctx.T * np.arange(1, N + 1)
            m = centers[:, None, :] + times[None, :, None] * vels[:, None, :]
        else:
            m = self._static_m(obstacles, centers, N)
        diff = ref[None] - m
        dist = np.sqrt(np.einsum("knc,knc->kn", diff, diff))
        if dist.min() > 1e-12:
            n = diff / dist[..., None]
        else:
            n = np.where((dist > 1e-12)[..., None], diff / np.maximum(dist, 1e-300)[..., None], DEGENERATE_NORMAL)
        clear = dist - d[:, None]
        if any_wall:
            n[wall] = wn[wall][:, None, :]
            clear[wall] = np.einsum("knc,kc->kn", diff[wall], wn[wall]) - d[wall, None]
        # one normal for c_N and ξ_N (segment: at the point of [c_N, ξ_N] nearest the obstacle)
        mN = m[:, -1, :]
        # the segment normal needs the capture-point row: without it ξ_N is free and
        # the segment [c_N, ξ_N] of the reference plan carries no guarantee
        if self.terminal_normal == "segment" and self.capture_point_row:
            seg = xi_ref - ref[-1]
            L = float(seg @ seg)
            if L > 1e-24:
                tt = np.minimum(np.maximum((mN - ref[-1]) @ seg * (1.0 / L), 0.0), 1.0)
                q = ref[-1] + tt[:, None] * seg - mN
            else:
                q = ref[-1] - mN
            qn = np.sqrt(np.einsum("kc,kc->k", q, q))
            if qn.min() > 1e-12:
                n_term = q / qn[:, None]
            else:
                n_term = np.where((qn > 1e-12)[:, None], q / np.maximum(qn, 1e-300)[:, None], DEGENERATE_NORMAL)
            if any_wall:
                n_term[wall] = wn[wall]
            n[:, -1, :] = n_term
        else:
            n_term = n[:, -1, :]
        sp = ctx.s_p.reshape(N, 2)
        # (K, N, nvar): row k of obstacle i is n_ikᵀ S_p,k (one batched matmul over the samples)
        A = np.matmul(n.transpose(1, 0, 2), cond.S_pxy_batched).transpose(1, 0, 2)
        lb = np.einsum("knc,knc->kn", n, m - sp)
        lb += (d + delta)[:, None]
        lb[:, -1] += self.stop_margin
        if self.capture_point_row:
            Sxi = cond.S_p[-2:] + cond.S_v[-2:] * (1.0 / w)
            sxi = ctx.s_p[-2:] + ctx.s_v[-2:] * (1.0 / w)
            A = np.concatenate([A, (n_term @ Sxi)[:, None, :]], axis=1)
            lb_cp = np.einsum("kc,kc->k", n_term, mN - sxi) + d + delta + self.stop_margin
            lb = np.concatenate([lb, lb_cp[:, None]], axis=1)
        near = clear.min(axis=1) <= self.screen_distance
        nv = A.shape[2]
        out: list[Any] = []
        if near.all():
            lbb = lb.ravel()
            out.append(Rows(A.reshape(-1, nv), lbb, np.full(lbb.shape[0], np.inf), label=self.name))
        else:
            for mask, lazy in ((near, False), (~near, True)):
                if mask.any():
                    lbb = lb[mask].ravel()
                    out.append(Rows(A[mask].reshape(-1, nv), lbb, np.full(lbb.shape[0], np.inf), lazy=lazy,
                                    label=self.name))
        if self.path_rows and any_moving:
            out.append(self._path_rows(ctx, ref[-1], centers[moving], vels[moving], speed[moving],
                                       (d + delta)[moving] + self.stop_margin))
        return out

    def _path_rows(self, ctx: FormContext, stop: np.ndarray, centers: np.ndarray, vels: np.ndarray,
                   speed: np.ndarray, required: np.ndarray) -> Rows:
        """One row per moving obstacle keeping the stop point c_N off its predicted path.

        The path is the ray {m(t) + s·v̂, s ≥ 0} from where the obstacle is
        now: everywhere it will ever be at constant velocity. Linearised at
        the committed plan's stop point ŝ: n·(c_N − q) ≥ D with q the ray's
        point nearest ŝ and n = (ŝ − q)/‖ŝ − q‖; D = d + δ + stop margin,
        as on the terminal rows. As time goes on the ray only shrinks, so a
        stop that was clear stays clear and the committed plan stays
        feasible. A committed stop already inside (‖ŝ − q‖ < D: the robot
        stands in someone's path) relaxes its row to ‖ŝ − q‖: the new stop
        may not get deeper, and the QP stays feasible. On the ray itself the
        normal is the ray's left perpendicular.
        """
        now = centers + ctx.time * vels
        vhat = vels / speed[:, None]
        along = np.maximum(np.einsum("kc,kc->k", stop[None] - now, vhat), 0.0)
        q = now + along[:, None] * vhat
        diff = stop[None] - q
        dist = np.hypot(diff[:, 0], diff[:, 1])
        side = np.stack([-vhat[:, 1], vhat[:, 0]], 1)
        n = np.where((dist > 1e-12)[:, None], diff / np.maximum(dist, 1e-300)[:, None], side)
        S_pN, s_pN = ctx.cond.S_p[-2:], ctx.s_p[-2:]
        lb = np.einsum("kc,kc->k", n, q - s_pN[None]) + np.minimum(required, dist)
        return Rows(n @ S_pN, lb, np.full(len(lb), np.inf), label=self.name + ".path")
