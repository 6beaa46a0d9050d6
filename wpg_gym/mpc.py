"""The walking MPC loop: form, solve, apply the first CoP, land, shift (§2–4).

One cycle of :class:`WalkingMPC`:

1. build the preview horizon from the stance sequence (cached by position);
2. condense it (the S matrices are cached by the horizon's structure, so
   in steady walking the Hessian takes one value per phase of the step);
3. let every task of every level add its rows, and solve the hierarchy
   (hard rows in one QP; one soft level is one QP; more soft levels are a
   lexicographic cascade);
4. apply the first CoP z₁ = p0 + R(θ₀)·Z₁: ĉ ← A ĉ + B z₁;
5. advance the stance; on SS → TDS the swing foot lands at the first
   planned footstep (before the final DS: aligned beside the other foot).

A failed solve never raises: the cycle is reported with its status and the
robot follows the rest of the last accepted plan (its CoPs), then stands
with capture-point feedback (see :meth:`WalkingMPC._fallback_cop`).

:func:`run_walk` runs a whole walk and returns a :class:`WalkResult` of
numpy arrays, one row per cycle, which writes the reference CSV columns.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .condensing import Condensed, condense_structure, offsets, prediction_matrices
from .config import WalkRunConfig
from .gait import Feet, Horizon, Stance, StanceType, preview, rot, structure_key, walk_stances
from .avoidance import CollisionAvoidance
from .hierarchy import solve_hierarchy, solve_qp_level
from .model import omega
from .obstacles import Obstacle, from_spec, trajectory_clearance
from .qp import make_backend, phase1_slack
from .tasks import (Bounds, FormContext, Objective, Rows, Task, convex_hull, feet_corners, make_task,
                    project_to_polygon)

#: entries per cache (horizons, condensed matrices, Hessians): steady walking needs a few dozen; the
#: bound keeps a long training run with ever-new yaws at a few tens of MB per environment
CACHE_SIZE = 512


class _Skipped:
    """The result of a cycle that did not solve (following the committed plan)."""

    x = None
    ok = False
    status = "skipped"
    iterations = 0
    solve_time = 0.0
    phase1_slack = 0.0


_NAN2 = np.full(2, np.nan)
_NAN2.flags.writeable = False

__all__ = ["WalkingMPC", "CycleRecord", "Plan", "WalkResult", "run_walk", "CSV_COLUMNS"]


@dataclass
class Plan:
    """An accepted plan: the CoPs it applies and the footsteps it lands (world frame).

    cop: (N, 2), the CoP at the end of each interval from the cycle it was
    made; com: (N, 6) the predicted CoM states at samples 1..N; steps:
    (M, 2) the planned footsteps; horizon: its structure; cycle: when made.
    """

    cycle: int
    cop: np.ndarray
    com: np.ndarray
    steps: np.ndarray
    horizon: Horizon
    x: np.ndarray


@dataclass
class PendingCycle:
    """A formed and solved cycle, not yet applied."""

    horizon: Horizon
    ctx: FormContext
    qp: dict
    result: Any
    form_time: float


@dataclass
class CycleRecord:
    """What one MPC cycle saw, decided and did."""

    iteration: int
    time: float
    stance: str
    stance_elapsed_ms: int
    stance_duration_ms: int
    nvar: int
    n_var_steps: int
    var_step_intervals: list[int]
    com: np.ndarray
    cop: np.ndarray
    cop_local: np.ndarray
    step1: np.ndarray
    step1_rel: np.ndarray
    step2: np.ndarray
    p0: np.ndarray
    lfoot: np.ndarray
    rfoot: np.ndarray
    com_next: np.ndarray | None = None
    stance_next: str = ""
    p0_next: np.ndarray | None = None
    lfoot_next: np.ndarray | None = None
    rfoot_next: np.ndarray | None = None
    status: str = "solved"
    ok: bool = True
    iterations: int = 0
    max_bound_violation: float = 0.0
    form_time: float = 0.0
    solve_time: float = 0.0
    fallback: bool = False
    phase1_slack: float = 0.0
    landed: str | None = None
    standing: bool = False
    fallen: bool = False
    plan: Plan | None = None


class WalkingMPC:
    """HuMoTo's wpg04 walking pattern generator, with a task hierarchy.

    Parameters
    ----------
    config: the walk, robot, MPC and hierarchy.
    stances: a stance sequence to follow instead of the config's walk.
    levels: task objects per level, instead of the config's hierarchy.
    """

    def __init__(
        self,
        config: WalkRunConfig,
        stances: Sequence[Stance] | None = None,
        levels: Sequence[Sequence[Task]] | None = None,
    ) -> None:
        self.config = config
        r, m = config.robot, config.mpc
        self.omega = omega(r.g, r.com_height)
        self.T, self.N = m.T, m.N
        self.pred = prediction_matrices(self.T, self.omega, self.N)
        self.stances = list(stances) if stances is not None else walk_stances(config.walk, r, self.T)
        if levels is None:
            levels = [[self._task_from_spec(t) for t in level] for level in config.hierarchy]
        self.levels = [list(level) for level in levels]
        for i, level in enumerate(self.levels[1:], start=1):
            for t in level:
                if t.hard:
                    raise ValueError(f"level {i}: hard task {t.name} must be on level 0")
        self.hard_tasks = [t for t in self.levels[0] if t.hard]
        self.soft_levels = [[t for t in lvl if not t.hard] for lvl in self.levels]
        self.soft_levels = [lvl for lvl in self.soft_levels if lvl]
        self.backend = make_backend(m.solver)
        # a level's Hessian can be cached when every objective matrix is structural
        self._soft_structural = len(self.soft_levels) == 1 and all(t.structural for t in self.soft_levels[0])
        self._soft_invariant = self._soft_structural and all(
            getattr(t, "rotation_invariant", False) for t in self.soft_levels[0])
        self._horizon_cache: dict[tuple, Horizon] = {}
        self._position_cache: dict[tuple[int, int], Horizon | None] = {}
        self._struct_cache: dict[tuple, Condensed] = {}
        self._hess_cache: dict[tuple, np.ndarray] = {}
        self.extra: dict[str, Any] = {}
        self.obstacles: tuple[Obstacle, ...] = tuple(from_spec(o) for o in config.obstacles)
        self.reset()

    def _task_from_spec(self, spec: Any) -> Task:
        if spec.task == "CollisionAvoidance":
            a, r = self.config.avoidance, self.config.robot
            opts = dict(shift=a.shift, first_cycle_rows=a.first_cycle_rows, delta=a.delta,
                        stop_margin=a.stop_margin, terminal_normal=a.terminal_normal,
                        capture_point_row=a.capture_point_row, robot_radius=r.robot_radius,
                        safety_margin=r.safety_margin, path_rows=a.path_rows, robot_speed=a.robot_speed)
            opts.update(spec.options)
            return CollisionAvoidance(**opts)
        return make_task(spec.task, spec.effective_gain, dict(spec.options))

    def set_obstacles(self, obstacles: Sequence[Obstacle]) -> None:
        """Replace the obstacles (between runs, or between cycles for a changing scene)."""
        self.obstacles = tuple(obstacles)

    @property
    def avoidance(self) -> CollisionAvoidance | None:
        for t in self.hard_tasks:
            if isinstance(t, CollisionAvoidance):
                return t
        return None

    def required_distances(self) -> list[float]:
        """Required CoM distance to each obstacle (radius + robot radius + safety margin)."""
        av = self.avoidance
        r = self.config.robot
        if av is not None:
            return [av.required(o) for o in self.obstacles]
        return [o.required(r.robot_radius, r.safety_margin) for o in self.obstacles]

    # ------------------------------------------------------------------ state
    def reset(self, com: np.ndarray | None = None, feet: Feet | None = None) -> None:
        """Back to the start: CoM at rest at the origin, feet at (0, ±feet_dist/2)."""
        half = self.config.robot.feet_dist_default / 2.0
        self.com = np.zeros(6) if com is None else np.asarray(com, dtype=float).copy()
        if self.com.shape != (6,) or not np.all(np.isfinite(self.com)):
            raise ValueError(f"com: expected 6 finite numbers [x, dx, ddx, y, dy, ddy], got {self.com.tolist()}")
        self.feet = feet.copy() if feet is not None else Feet(np.array([0.0, half, 0.0]), np.array([0.0, -half, 0.0]))
        for name in ("left", "right"):
            pose = np.asarray(getattr(self.feet, name), dtype=float)
            if pose.shape != (3,) or not np.all(np.isfinite(pose)):
                raise ValueError(f"feet.{name}: expected a finite pose (x, y, yaw), got {pose.tolist()}")
        self.index = 0
        self.elapsed = 0
        self.cycle = 0
        self.time = 0.0
        self.plan: Plan | None = None
        self.standing = False
        self.fallen = False

    def set_schedule(self, stances: Sequence[Stance], index: int = 0, elapsed: int = 0) -> None:
        """Follow another stance sequence from here on (the feet, CoM and plan are kept)."""
        self.stances = list(stances)
        self.index, self.elapsed = index, elapsed
        self._position_cache.clear()

    @property
    def stance(self) -> Stance:
        return self.stances[self.index]

    def horizon(self) -> Horizon | None:
        """The preview from the current stance position (None once the walk is over)."""
        pos = (self.index, self.elapsed)
        h = self._position_cache.get(pos, False)
        if h is False:
            key = structure_key(self.stances, self.index, self.elapsed, self.N)
            if key is None:
                h = None
            else:
                h = self._horizon_cache.get(key)
                if h is None:
                    h = preview(self.stances, self.index, self.elapsed, self.N, self.config.robot)
                    if len(self._horizon_cache) > CACHE_SIZE:
                        self._horizon_cache.clear()
                    self._horizon_cache[key] = h
            if len(self._position_cache) > 8 * CACHE_SIZE:
                self._position_cache.clear()
            self._position_cache[pos] = h
        return h

    def support_position(self, owner: int | None = None) -> np.ndarray:
        """p0: SS → the support foot; DS → the feet midpoint; TDS → its owner's support."""
        if owner is None:
            owner = self.index + 1 if self.stance.type == StanceType.TDS else self.index
        st = self.stances[owner]
        if st.type == StanceType.LSS:
            return self.feet.left[:2].copy()
        if st.type == StanceType.RSS:
            return self.feet.right[:2].copy()
        return self.feet.midpoint()[0]

    # ------------------------------------------------------------------ forming
    def condensed(self, h: Horizon) -> Condensed:
        """The structural condensed matrices of a horizon (shared by equal structures)."""
        cond = h.cache.get("cond")
        if cond is None:
            key = h.signature()
            cond = self._struct_cache.get(key)
            if cond is None:
                cond = condense_structure(self.pred, h)
                if len(self._struct_cache) > CACHE_SIZE:  # bounded: turning walks never repeat a key
                    self._struct_cache.clear()
                self._struct_cache[key] = cond
            h.cache["cond"] = cond
        return cond

    def context(self, h: Horizon) -> FormContext:
        cond = self.condensed(h)
        p0 = self.support_position(self.index + h.owner0)
        s = offsets(self.pred, self.com, p0)
        return FormContext(h, cond, s, self.com, p0, self.omega, self.time, self.extra,
                           T=self.T, cycle=self.cycle, plan=self.plan, obstacles=self.obstacles, feet=self.feet)

    def _hard_bounds(self, ctx: FormContext) -> tuple[np.ndarray, np.ndarray, list[Rows]]:
        """Simple bounds and general rows of the hard tasks.

        Bounds of structural tasks depend on the horizon only and are
        memoised on it; those of the others are applied every cycle.
        """
        h = ctx.horizon
        cached = h.cache.get("bounds")
        rows: list[Rows] = []
        if cached is None:
            n = ctx.nvar
            lb_x = np.full(n, -np.inf)
            ub_x = np.full(n, np.inf)
            for task in self.hard_tasks:
                if not task.structural:
                    continue
                for item in task.form(ctx):
                    if isinstance(item, Bounds):
                        lb_x[item.index] = np.maximum(lb_x[item.index], item.lb)
                        ub_x[item.index] = np.minimum(ub_x[item.index], item.ub)
                    elif isinstance(item, Rows):
                        rows.append(item)
                    else:
                        raise TypeError(f"hard task {task.name} returned an objective")
            h.cache["bounds"] = cached = (lb_x, ub_x, rows)
        lb_x, ub_x, rows = cached[0], cached[1], list(cached[2])
        copied = False
        for task in self.hard_tasks:
            if task.structural:
                continue
            for item in task.form(ctx):
                if isinstance(item, Rows):
                    rows.append(item)
                elif isinstance(item, Bounds):
                    if not copied:
                        lb_x, ub_x, copied = lb_x.copy(), ub_x.copy(), True
                    lb_x[item.index] = np.maximum(lb_x[item.index], item.lb)
                    ub_x[item.index] = np.minimum(ub_x[item.index], item.ub)
                else:
                    raise TypeError(f"hard task {task.name} returned an objective")
        return lb_x, ub_x, rows

    def form(self, ctx: FormContext) -> dict[str, Any]:
        """The hard rows and the soft levels of this cycle, ready for the solver."""
        n = ctx.nvar
        lb_x, ub_x, rows = self._hard_bounds(ctx)
        lazy = [r for r in rows if r.lazy]
        rows = [r for r in rows if not r.lazy]
        if rows:
            A = np.vstack([r.A for r in rows]) if len(rows) > 1 else rows[0].A
            lb = np.concatenate([r.lb for r in rows]) if len(rows) > 1 else rows[0].lb
            ub = np.concatenate([r.ub for r in rows]) if len(rows) > 1 else rows[0].ub
        else:
            A, lb, ub = np.zeros((0, n)), np.zeros(0), np.zeros(0)
        soft: list[list[Objective]] = []
        for level in self.soft_levels:
            objs: list[Objective] = []
            for task in level:
                for item in task.form(ctx):
                    if not isinstance(item, Objective):
                        raise TypeError(f"objective task {task.name} returned constraint rows")
                    objs.append(item)
            soft.append(objs)
        out: dict[str, Any] = dict(A=A, lb=lb, ub=ub, lb_x=lb_x, ub_x=ub_x, soft=soft, lazy=lazy)
        if len(soft) == 1:
            objs = soft[0]
            cacheable = self._soft_structural
            H = ctx.horizon.cache.get("H") if cacheable else None
            if H is None:
                # the Hessian of rotation-invariant objectives depends on the yaws relative to the
                # first interval's only: turning walks and repeated Δθ reuse it
                sig = ctx.horizon.relative_signature() if self._soft_invariant else ctx.horizon.signature()
                key = (sig, tuple(o.A.shape[0] for o in objs))
                H = self._hess_cache.get(key) if cacheable else None
                if H is None:
                    H = np.zeros((n, n))
                    diag = H.reshape(-1)[:: n + 1]  # a view of the diagonal
                    for o in objs:
                        if o.select is not None:
                            diag[o.select] += o.gain * o.gain
                        else:
                            H += (o.gain * o.gain) * (o.A.T @ o.A)
                    if cacheable:
                        if len(self._hess_cache) > CACHE_SIZE:  # bounded: turning walks never repeat a key
                            self._hess_cache.clear()
                        self._hess_cache[key] = H
                if cacheable:
                    ctx.horizon.cache["H"] = H
            g = np.zeros(n)
            for o in objs:
                if o.select is not None:
                    g[o.select] -= (o.gain * o.gain) * o.b
                else:
                    g -= (o.gain * o.gain) * (o.b @ o.A)
            out["H"], out["g"] = H, g
        return out

    # ------------------------------------------------------------------ cycle
    def prepare(self, force_fallback: bool = False) -> "PendingCycle | None":
        """Form and solve this cycle without applying it (None once the walk is over).

        force_fallback: do not solve; the cycle will follow the committed plan (then stand).
        """
        t0 = time.perf_counter()
        h = self.horizon()
        if h is None:
            return None
        ctx = self.context(h)
        if force_fallback:
            return PendingCycle(h, ctx, {"lb_x": None, "ub_x": None}, _Skipped(), time.perf_counter() - t0)
        qp = self.form(ctx)
        t1 = time.perf_counter()
        res = self.solve(ctx, qp)
        return PendingCycle(h, ctx, qp, res, t1 - t0)

    def commit(self, pending: "PendingCycle") -> CycleRecord:
        """Apply a prepared cycle: the first CoP, the landing, the shift of time."""
        return self._apply(pending.horizon, pending.ctx, pending.qp, pending.result, pending.form_time,
                           pending.result.solve_time)

    def step(self, force_fallback: bool = False) -> CycleRecord | None:
        """Run one MPC cycle; None once the walk is over (the horizon cannot be filled)."""
        pending = self.prepare(force_fallback)
        return None if pending is None else self.commit(pending)

    def _solve_once(self, ctx: FormContext, qp: dict) -> Any:
        if "H" in qp:
            return solve_qp_level(qp["H"], qp["g"], qp["A"], qp["lb"], qp["ub"], qp["lb_x"], qp["ub_x"],
                                  self.backend)
        return solve_hierarchy(ctx.nvar, [(qp["A"], qp["lb"], qp["ub"])], qp["lb_x"], qp["ub_x"], qp["soft"],
                               self.backend)

    def solve(self, ctx: FormContext, qp: dict) -> Any:
        """Solve the cycle's hierarchy; lazy rows violated by the solution are added and it is solved again.

        An infeasible hard level is measured by a phase-1 QP (res.phase1_slack).
        """
        res = self._solve_once(ctx, qp)
        total, iters = res.solve_time, res.iterations
        lazy = list(qp["lazy"])
        while res.ok and lazy:
            x = res.x
            added, remaining = [], []
            for r in lazy:
                v = r.A @ x
                bad = (v < r.lb - 1e-12) | (v > r.ub + 1e-12)
                if bad.any():
                    added.append((r.A[bad], r.lb[bad], r.ub[bad]))
                    if not bad.all():
                        keep = ~bad
                        remaining.append(Rows(r.A[keep], r.lb[keep], r.ub[keep], lazy=True, label=r.label))
                else:
                    remaining.append(r)
            if not added:
                break
            lazy = remaining
            qp["A"] = np.vstack([qp["A"]] + [a[0] for a in added])
            qp["lb"] = np.concatenate([qp["lb"]] + [a[1] for a in added])
            qp["ub"] = np.concatenate([qp["ub"]] + [a[2] for a in added])
            res = self._solve_once(ctx, qp)
            total += res.solve_time
            iters += res.iterations
        res.solve_time, res.iterations = total, iters
        if not res.ok and not getattr(res, "phase1_slack", None) and res.status == "infeasible":
            A_all = np.vstack([qp["A"]] + [r.A for r in lazy]) if lazy else qp["A"]
            lb_all = np.concatenate([qp["lb"]] + [r.lb for r in lazy]) if lazy else qp["lb"]
            ub_all = np.concatenate([qp["ub"]] + [r.ub for r in lazy]) if lazy else qp["ub"]
            try:
                slack, _ = phase1_slack(A_all, lb_all, ub_all, qp["lb_x"], qp["ub_x"], self.backend)
            except Exception:  # measuring must never break the loop
                slack = float("nan")
            res.phase1_slack = slack
        return res

    def _plan_from(self, h: Horizon, ctx: FormContext, x: np.ndarray) -> Plan:
        cond = ctx.cond
        N, M = h.N, h.M
        pva = (cond.S_com @ x + ctx.s[:3].ravel()).reshape(3, N, 2)
        com = np.empty((N, 6))
        com[:, 0:3] = pva[:, :, 0].T
        com[:, 3:6] = pva[:, :, 1].T
        # footsteps p_j = p_{j-1} + R(θ_{j-1}) P_j, and the CoPs z_k = p_{step(k)} + R(θ_k) Z_k
        base = np.empty((M + 1, 2))
        base[0] = ctx.p0
        px, py = float(ctx.p0[0]), float(ctx.p0[1])
        for j in range(M):
            th = float(h.step_frame_yaw[j])
            c, s = math.cos(th), math.sin(th)
            rx, ry = float(x[2 * N + 2 * j]), float(x[2 * N + 2 * j + 1])
            px, py = px + c * rx - s * ry, py + s * rx + c * ry
            base[j + 1, 0], base[j + 1, 1] = px, py
        Z = x[: 2 * N].reshape(N, 2)
        c, s = h.cos_yaw, h.sin_yaw
        z = base[h.step_of]
        z[:, 0] += c * Z[:, 0] - s * Z[:, 1]
        z[:, 1] += s * Z[:, 0] + c * Z[:, 1]
        return Plan(self.cycle, z, com, base[1:], h, x)

    def support_rectangle(self) -> tuple[np.ndarray, float, np.ndarray]:
        """(centre, yaw, half-sizes) of the current support's CoP rectangle."""
        r = self.config.robot
        owner = self.index + 1 if self.stance.type == StanceType.TDS else self.index
        st = self.stances[owner]
        if st.type.is_ss:
            foot = self.feet.left if st.type == StanceType.LSS else self.feet.right
            return foot[:2].copy(), float(foot[2]), np.array([r.foot_length / 2, r.foot_width / 2])
        mid, yaw = self.feet.midpoint()
        return mid, yaw, np.array([r.foot_length / 2, (r.foot_width + r.feet_dist_default) / 2])

    def both_feet_down(self) -> bool:
        """Both feet on the ground: a DS or a TDS, or a final stance (a plan that ended standing)."""
        if self.stance.type in (StanceType.DS, StanceType.TDS):
            return True
        return self.stance.final

    def clip_to_support(self, z: np.ndarray) -> np.ndarray:
        """The point of the current support nearest to z.

        In single support the foot's rectangle; with both feet down the
        convex hull of both feet (an aligned DS rectangle would not be the
        support of feet that are not side by side).
        """
        if self.both_feet_down():
            r = self.config.robot
            half = np.array([r.foot_length / 2, r.foot_width / 2])
            return project_to_polygon(z, convex_hull(feet_corners(self.feet, half)))
        c, yaw, half = self.support_rectangle()
        R = rot(yaw)
        local = np.clip(R.T @ (np.asarray(z) - c), -half, half)
        return c + R @ local

    #: gain k of the standing controller z = ξ + k(ξ − ξ_target)
    standing_gain = 1.0
    #: a standing robot whose capture point is this far (m) outside its support has fallen
    fall_tolerance = 0.02

    def standing_cop(self, target: np.ndarray, gain: float | None = None) -> np.ndarray:
        """Capture-point feedback z = ξ + k(ξ − ξ_target), inside the support.

        Holding the CoP still at ξ_target is an unstable equilibrium (the
        capture point diverges as ξ̇ = ω(ξ − z), errors grow e^{ωt}, about
        32× per second); this feedback makes ξ converge to the target.
        """
        w = self.omega
        k = self.standing_gain if gain is None else gain
        xi = np.array([self.com[0] + self.com[1] / w, self.com[3] + self.com[4] / w])
        return self.clip_to_support(xi + k * (xi - target))

    def _fallback(self) -> tuple[np.ndarray, np.ndarray | None]:
        """(CoP, landing) when the QP failed: the rest of the last plan, then standing.

        While the committed plan lasts its CoPs are applied and its steps
        land; after it (or without one) the robot stands: the stance
        sequence is frozen and the CoP comes from capture-point feedback
        towards the plan's final capture point (clipped into the support).
        """
        w = self.omega
        plan = self.plan
        if plan is not None and not self.standing:
            k = self.cycle - plan.cycle
            if k < self.N:
                # a step that starts at the plan's next interval lands at this transition
                landing = None
                for j in range(plan.horizon.M):
                    if plan.horizon.step_start[j] == k + 1:
                        landing = plan.steps[j]
                        break
                return plan.cop[k].copy(), landing
        if not self.standing:
            self.standing = True
            if plan is not None:
                target = plan.com[-1][[0, 3]] + plan.com[-1][[1, 4]] / w
            else:  # no plan yet: hold the capture point where it is
                target = np.array([self.com[0] + self.com[1] / w, self.com[3] + self.com[4] / w])
            self._standing_target = self.clip_to_support(target)
        return self.standing_cop(self._standing_target), None

    def _apply(self, h: Horizon, ctx: FormContext, qp: dict, res: Any, form_time: float, solve_time: float) -> CycleRecord:
        N = h.N
        st = self.stance
        rec = CycleRecord(
            iteration=self.cycle,
            time=self.time,
            stance=st.type.value,
            stance_elapsed_ms=int(round(self.elapsed * self.T * 1000)),
            stance_duration_ms=int(round(st.duration * self.T * 1000)),
            nvar=h.nvar,
            n_var_steps=h.M,
            var_step_intervals=h.step_start_list,
            com=self.com.copy(),
            cop=_NAN2,
            cop_local=_NAN2,
            step1=_NAN2,
            step1_rel=_NAN2,
            step2=_NAN2,
            p0=ctx.p0,
            lfoot=self.feet.left,
            rfoot=self.feet.right,
            status=res.status,
            ok=bool(res.ok),
            iterations=int(res.iterations),
            form_time=form_time,
            solve_time=solve_time,
            phase1_slack=float(getattr(res, "phase1_slack", 0.0) or 0.0),
        )
        x = res.x if res.ok else None
        if x is not None and not np.isfinite(x).all():
            x, rec.ok, rec.status = None, False, "nonfinite_solution"
        landing: np.ndarray | None = None
        if x is not None:
            self.standing = False
            plan = self._plan_from(h, ctx, x)
            self.plan = plan
            rec.plan = plan
            z1 = plan.cop[0]
            rec.cop_local = x[0:2]
            if h.M >= 1:
                rec.step1 = plan.steps[0]
                rec.step1_rel = x[2 * N : 2 * N + 2]
                landing = plan.steps[0]
            if h.M >= 2:
                rec.step2 = plan.steps[1]
            # the backend measured the worst violation of every hard bound and row on x
            viol = getattr(res, "max_violation", None)
            if viol is None:
                lb_x, ub_x = qp["lb_x"], qp["ub_x"]
                viol = max(0.0, float(np.max(lb_x - x)), float(np.max(x - ub_x)))
            rec.max_bound_violation = float(viol)
        else:
            rec.fallback = True
            z1, landing = self._fallback()
        rec.standing = self.standing
        if self.standing and not self.fallen:
            # capturable only while the capture point is within reach of the support: once it has
            # left it by more than the tolerance, no CoP can stop the robot without a step
            w = self.omega
            xi = np.array([self.com[0] + self.com[1] / w, self.com[3] + self.com[4] / w])
            if float(np.hypot(*(xi - self.clip_to_support(xi)))) > self.fall_tolerance:
                self.fallen = True
        if self.fallen:
            rec.fallen = True
            rec.status = "fallen"
        rec.cop = z1
        A, B = self.pred.A, self.pred.B
        c = self.com
        c[0:3] = A @ c[0:3] + B * z1[0]
        c[3:6] = A @ c[3:6] + B * z1[1]
        rec.landed = self._advance(landing)
        rec.com_next = c.copy()
        if self.index < len(self.stances):
            rec.stance_next = self.stance.type.value
            rec.p0_next = self.support_position()
        else:
            rec.p0_next = _NAN2
        rec.lfoot_next = self.feet.left
        rec.rfoot_next = self.feet.right
        return rec

    def _advance(self, landing: np.ndarray | None) -> str | None:
        """Shift time by one sample; returns the foot that landed, if any."""
        prev = self.stance
        self.cycle += 1
        self.time = self.cycle * self.T
        if self.standing:  # the stance sequence waits while the robot stands
            return None
        self.elapsed += 1
        if self.elapsed < prev.duration:
            return None
        self.index += 1
        self.elapsed = 0
        if self.index >= len(self.stances):
            return None
        new = self.stance
        if prev.type.is_ss and new.type == StanceType.TDS:
            owner = self.stances[self.index + 1]
            swing = "right" if prev.type == StanceType.LSS else "left"
            support = self.feet.of("left" if swing == "right" else "right")
            if owner.type == StanceType.DS or landing is None:
                # the closing foot lands aligned beside the support foot
                side = self.config.robot.feet_dist_default * (1.0 if swing == "left" else -1.0)
                pos = support[:2] + rot(support[2]) @ np.array([0.0, side])
                pose = np.array([pos[0], pos[1], support[2]])
            else:
                pose = np.array([landing[0], landing[1], owner.yaw])
            if swing == "left":
                self.feet.left = pose
            else:
                self.feet.right = pose
            return swing
        return None

    # ------------------------------------------------------------------ run
    def run(self, max_cycles: int | None = None) -> "WalkResult":
        """Run until the walk is over, or ``max_cycles``.

        The default cap is twice the stance sequence's length (+100 cycles):
        a robot that stands (every QP infeasible) waits with its stance
        sequence frozen and would otherwise never finish. The walk also ends
        at a fall: a standing robot whose capture point has left its support
        by more than ``fall_tolerance`` (status "fallen"; e.g. every solve
        failing without the terminal constraint, whose plans need not end
        capturable), instead of integrating a diverging CoM.
        """
        if max_cycles is None:
            max_cycles = 2 * sum(min(st.duration, 10**5) for st in self.stances) + 100
        records: list[CycleRecord] = []
        while len(records) < max_cycles:
            rec = self.step()
            if rec is None:
                break
            records.append(rec)
            if rec.fallen:  # the walk is over: the robot can no longer stop without stepping
                break
        return WalkResult.from_records(records, self)


CSV_COLUMNS = [
    "iteration", "time_s", "stance", "stance_elapsed_ms", "stance_duration_ms", "nvar", "n_var_steps",
    "var_step_intervals", "com_x", "com_dx", "com_ddx", "com_y", "com_dy", "com_ddy", "cop_x", "cop_y",
    "cop_local_x", "cop_local_y", "step1_x", "step1_y", "step1_rel_x", "step1_rel_y", "step2_x", "step2_y",
    "p0_x", "p0_y", "lfoot_x", "lfoot_y", "lfoot_yaw", "rfoot_x", "rfoot_y", "rfoot_yaw",
    "com_next_x", "com_next_dx", "com_next_ddx", "com_next_y", "com_next_dy", "com_next_ddy",
    "stance_next", "p0_next_x", "p0_next_y", "lfoot_next_x", "lfoot_next_y", "lfoot_next_yaw",
    "rfoot_next_x", "rfoot_next_y", "rfoot_next_yaw", "qp_status", "qp_iterations", "max_bound_violation",
    "solver_status", "fallback", "form_time_us", "solve_time_us",
]


@dataclass
class WalkResult:
    """A whole walk as numpy arrays, one row per MPC cycle."""

    time: np.ndarray
    stance: np.ndarray
    stance_next: np.ndarray
    com: np.ndarray
    com_next: np.ndarray
    cop: np.ndarray
    cop_local: np.ndarray
    p0: np.ndarray
    lfoot: np.ndarray
    rfoot: np.ndarray
    lfoot_next: np.ndarray
    rfoot_next: np.ndarray
    step1: np.ndarray
    step1_rel: np.ndarray
    step2: np.ndarray
    nvar: np.ndarray
    status: np.ndarray
    ok: np.ndarray
    fallback: np.ndarray
    iterations: np.ndarray
    max_bound_violation: np.ndarray
    form_time: np.ndarray
    solve_time: np.ndarray
    records: list[CycleRecord]
    final_com: np.ndarray
    final_feet: Feet
    final_stance: str
    landings: list[tuple[str, np.ndarray]]
    obstacles: tuple = ()
    required: np.ndarray = field(default_factory=lambda: np.zeros(0))
    clearance: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    clearance_between: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def min_clearance(self) -> np.ndarray:
        """Minimum clearance to each obstacle over the run, between samples included (K,)."""
        if self.clearance_between.size == 0:
            return np.full(len(self.obstacles), np.inf)
        return self.clearance_between.min(axis=0)

    @property
    def n_cycles(self) -> int:
        return len(self.time)

    @classmethod
    def from_records(cls, records: list[CycleRecord], mpc: WalkingMPC) -> "WalkResult":
        def arr(name: str, width: int | None = None) -> np.ndarray:
            if not records:
                return np.zeros((0,) if width is None else (0, width))
            return np.array([getattr(r, name) for r in records])

        landings: list[tuple[str, np.ndarray]] = []
        for r in records:
            if r.landed == "left":
                landings.append(("left", r.lfoot_next))
            elif r.landed == "right":
                landings.append(("right", r.rfoot_next))
        obstacles = tuple(mpc.obstacles)
        required = np.array(mpc.required_distances(), dtype=float)
        times, com, cop = arr("time"), arr("com", 6), arr("cop", 2)
        at, between = trajectory_clearance(obstacles, required, times, com, cop, mpc.T, mpc.omega)
        return cls(
            obstacles=obstacles, required=required, clearance=at, clearance_between=between,
            time=arr("time"), stance=arr("stance"), stance_next=arr("stance_next"), com=arr("com", 6),
            com_next=arr("com_next", 6), cop=arr("cop", 2), cop_local=arr("cop_local", 2), p0=arr("p0", 2),
            lfoot=arr("lfoot", 3), rfoot=arr("rfoot", 3), lfoot_next=arr("lfoot_next", 3),
            rfoot_next=arr("rfoot_next", 3), step1=arr("step1", 2), step1_rel=arr("step1_rel", 2),
            step2=arr("step2", 2), nvar=arr("nvar"), status=arr("status"), ok=arr("ok"),
            fallback=arr("fallback"), iterations=arr("iterations"),
            max_bound_violation=arr("max_bound_violation"), form_time=arr("form_time"),
            solve_time=arr("solve_time"), records=records, final_com=mpc.com.copy(),
            final_feet=mpc.feet.copy(),
            final_stance=mpc.stance.type.value if mpc.index < len(mpc.stances) else "",
            landings=landings,
        )

    def rows(self) -> list[dict[str, Any]]:
        out = []
        for r in self.records:
            d: dict[str, Any] = {
                "iteration": r.iteration, "time_s": round(r.time, 10), "stance": r.stance,
                "stance_elapsed_ms": r.stance_elapsed_ms, "stance_duration_ms": r.stance_duration_ms,
                "nvar": r.nvar, "n_var_steps": r.n_var_steps,
                "var_step_intervals": " ".join(str(k) for k in r.var_step_intervals),
            }
            for pre, v in (("com", r.com), ("com_next", r.com_next)):
                for i, s in enumerate(("x", "dx", "ddx", "y", "dy", "ddy")):
                    d[f"{pre}_{s}"] = v[i]
            for pre, v in (("cop", r.cop), ("cop_local", r.cop_local), ("step1", r.step1),
                           ("step1_rel", r.step1_rel), ("step2", r.step2), ("p0", r.p0), ("p0_next", r.p0_next)):
                d[f"{pre}_x"], d[f"{pre}_y"] = v[0], v[1]
            for pre, v in (("lfoot", r.lfoot), ("rfoot", r.rfoot), ("lfoot_next", r.lfoot_next),
                           ("rfoot_next", r.rfoot_next)):
                d[f"{pre}_x"], d[f"{pre}_y"], d[f"{pre}_yaw"] = v[0], v[1], v[2]
            d["stance_next"] = r.stance_next
            d["qp_status"] = 1 if r.ok else 0
            d["qp_iterations"] = r.iterations
            d["max_bound_violation"] = r.max_bound_violation
            d["solver_status"] = r.status
            d["fallback"] = int(r.fallback)
            d["form_time_us"] = r.form_time * 1e6
            d["solve_time_us"] = r.solve_time * 1e6
            d["standing"] = int(r.standing)
            out.append(d)
        for i in range(len(self.obstacles)):
            for d, a, b in zip(out, self.clearance[:, i], self.clearance_between[:, i]):
                d[f"clearance_{i}"] = a
                d[f"clearance_between_{i}"] = b
        return out

    def to_csv(self, path: str | Path, extra_columns: Sequence[str] = ()) -> None:
        """Write one row per cycle with the reference CSV's column names (NaN cells empty)."""
        cols = CSV_COLUMNS + ["standing"]
        for i in range(len(self.obstacles)):
            cols += [f"clearance_{i}", f"clearance_between_{i}"]
        cols += [c for c in extra_columns if c not in cols]
        with open(path, "w", newline="") as f:
            wr = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
            wr.writeheader()
            for d in self.rows():
                wr.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else
                                 (repr(float(v)) if isinstance(v, (float, np.floating)) else v)) for k, v in d.items()})

    def summary(self) -> dict[str, Any]:
        ok = self.ok.astype(bool)
        # the reference README's window: from the end of the first DS to the final DS
        final = np.array([r.stance == "DS" and t > 0.35 for r, t in zip(self.records, self.time)], dtype=bool)
        first_final = int(np.argmax(final)) if final.any() else self.n_cycles
        walking = (self.time > 0.25) & (np.arange(self.n_cycles) < first_final)
        return {
            "cycles": self.n_cycles,
            "final_time_s": float(self.time[-1] + (self.time[1] - self.time[0])) if self.n_cycles > 1 else 0.0,
            "final_stance": self.final_stance,
            "final_com": self.final_com.tolist(),
            "steps_landed": len(self.landings),
            "mean_vx": float(np.mean(self.com[walking, 1])) if walking.any() else 0.0,
            "failed_cycles": int((~ok).sum()),
            "max_bound_violation": float(np.max(self.max_bound_violation)) if self.n_cycles else 0.0,
            "form_us_median": float(np.median(self.form_time) * 1e6) if self.n_cycles else 0.0,
            "solve_us_median": float(np.median(self.solve_time) * 1e6) if self.n_cycles else 0.0,
            "fallback_cycles": int(np.sum(self.fallback)) if self.n_cycles else 0,
            "fallen": bool(self.records[-1].fallen) if self.n_cycles else False,
            "min_clearance": [float(v) for v in self.min_clearance],
        }


def run_walk(config: WalkRunConfig, **kwargs: Any) -> WalkResult:
    """Run the walk a config describes and return its trajectory."""
    return WalkingMPC(config, **kwargs).run()
