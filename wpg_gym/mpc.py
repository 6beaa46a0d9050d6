"""The walking MPC loop: form, solve, apply the first CoP, land, shift (§2–4).

One cycle of :class:`WalkingMPC`:

1. build the preview horizon from the stance sequence (memoised by position);
2. condense it (the S matrices depend on the horizon's structure only and
   are memoised, so in steady walking they take one value per phase of the
   step);
3. let every task of every level add its rows (:class:`~wpg_gym.forming.Former`)
   and solve the hierarchy (:func:`~wpg_gym.solving.solve_problem`: hard
   rows in one QP; one soft level is one QP; more soft levels are a
   lexicographic cascade);
4. apply the first CoP z₁ = p0 + R(θ₀)·Z₁: ĉ ← A ĉ + B z₁;
5. advance the stance; on SS → TDS the swing foot lands at the first
   planned footstep (before the final DS: aligned beside the other foot).

A failed solve never raises: the cycle is reported with its status and the
robot follows the rest of the last accepted plan (its CoPs), then stands
with capture-point feedback (:class:`~wpg_gym.standing.Fallback`).

:func:`run_walk` runs a whole walk and returns a
:class:`~wpg_gym.records.WalkResult`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .caching import Memo, memo
from .condensing import Condensed, condense_structure, offsets, prediction_matrices
from .config import WalkRunConfig
from .engines import EngineFactory, default_factory
from .forming import Former, QPProblem
from .gait import Feet, Horizon, Schedule, Stance, StanceType, preview_covered, walk_stances
from .geometry import convex_hull, feet_corners, polygon_edges, project_to_polygon, rot
from .model import omega
from .obstacles import Obstacle, PendingObstacles, from_spec
from .plan import TAIL_STATUS, Plan, plan_from
from .qp import QPResult, make_backend
from .records import CSV_COLUMNS, CycleRecord, WalkResult
from .solving import solve_problem
from .standing import Fallback, StandingState
from .tasks import FormContext, StepTargets, Task, build_task

__all__ = ["WalkingMPC", "CycleRecord", "CycleRow", "Plan", "WalkResult", "run_walk", "CSV_COLUMNS", "PendingCycle"]

_NAN2 = np.full(2, np.nan)
_NAN2.flags.writeable = False

#: condensed matrices by (T, ω, horizon structure): shared by every MPC of the process
_CONDENSED = memo("mpc.condensed")


@dataclass
class PendingCycle:
    """A formed and solved cycle, not yet applied.

    problem is None for a cycle that follows its plan, and for one the
    compiled engine formed, solved and checked in one call (nothing reads it).

    p0: the support position it was formed at; plan_data: what the engine
    needs to turn the solution into a plan.
    """

    horizon: Horizon
    p0: np.ndarray
    problem: QPProblem | None
    result: QPResult
    form_time: float
    plan_data: object = None


def _new_record(
    cycle: int, time: float, sched, i: int, elapsed: int, T: float, pending: PendingCycle, M: int, com, left, right
) -> CycleRecord:
    """A cycle's record as formed (the stance's type value and duration as the schedule gathered them:
    st.type.value, st.duration); what the cycle did is filled in by its caller."""
    h, res = pending.horizon, pending.result
    return CycleRecord(
        cycle,
        time,
        sched.patterns[i][0],
        int(round(elapsed * T * 1000)),
        int(round(sched.durations[i] * T * 1000)),
        2 * h.N + 2 * M,
        M,
        h.step_start_list,
        com,
        _NAN2,
        _NAN2,
        _NAN2,
        _NAN2,
        _NAN2,
        pending.p0,
        left,
        right,
        status=res.status,
        ok=bool(res.ok),
        iterations=int(res.iterations),
        form_time=pending.form_time,
        solve_time=res.solve_time,
        phase1_slack=res.phase1_slack,
        phase1_status=res.phase1_status,
    )


class CycleRow:
    """An accepted cycle of :meth:`WalkingMPC.step_lean`: what its record needs, the record made when read.

    time, com (the state the cycle started from), cop (the applied CoP), landed, solve_time, ok and fallen
    are read as a :class:`CycleRecord`'s; :meth:`record` is the whole record, as :meth:`WalkingMPC.step`
    makes it (made once).
    """

    __slots__ = (
        "iteration",
        "time",
        "com",
        "cop",
        "landed",
        "solve_time",
        "_pending",
        "_at",
        "_feet",
        "_next",
        "_record",
        "_lazy",
    )
    ok = True
    fallen = False

    def __init__(self, mpc: WalkingMPC, pending: PendingCycle, com: np.ndarray, left, right) -> None:
        self.iteration = mpc.cycle
        self.time = mpc.time
        self.com = com
        self.solve_time = pending.result.solve_time
        self._pending = pending
        self._at = (mpc.schedule, mpc.index, mpc.elapsed, mpc.T)
        self._feet = (left, right)
        self._record = None
        self._lazy = None

    def finish(self, mpc: WalkingMPC, plan: Plan) -> None:
        """What the cycle left (after its shift of time): the next state, position and feet, the plan."""
        feet = mpc.feet
        self._next = (mpc.com.copy(), mpc.index, feet.left, feet.right, plan)

    def record(self) -> CycleRecord:
        """The cycle's CycleRecord (the one :meth:`WalkingMPC.step` returns for it)."""
        rec = self._record
        if rec is not None:
            return rec
        if self._lazy is not None:  # a cycle of a chain of tails (WalkingMPC.step_tails): its result and plan now
            self._make_lazy()
        pending = self._pending
        h, res = pending.horizon, pending.result
        sched, i, elapsed, T = self._at
        com_next, i_next, left_next, right_next, plan = self._next
        N, M = h.N, len(h.step_start)
        x = res.x
        rec = _new_record(self.iteration, self.time, sched, i, elapsed, T, pending, M, self.com, *self._feet)
        rec.plan = plan
        rec.cop_local = x[0:2]
        if M >= 1:
            rec.step1 = plan.steps[0]
            rec.step1_rel = x[2 * N : 2 * N + 2]
            if M >= 2:
                rec.step2 = plan.steps[1]
        rec.max_bound_violation = float(res.max_violation)
        rec.standing = False
        rec.cop = self.cop
        rec.landed = self.landed
        rec.com_next = com_next
        stances = sched.stances
        if i_next < len(stances):
            rec.stance_next = sched.patterns[i_next][0]
            rec.p0_next = _support_at(stances, i_next, left_next, right_next)
        else:
            rec.p0_next = _NAN2
        rec.lfoot_next = left_next
        rec.rfoot_next = right_next
        self._record = rec
        return rec

    def _make_lazy(self) -> Plan:
        """A chain cycle's result and plan, made now (from its _ChainCycle); the plan."""
        self._pending, plan = self._lazy()
        self._next = (*self._next[:4], plan)
        self._lazy = None
        return plan


class _ChainCycle:
    """What a cycle of a chain of tails (:meth:`WalkingMPC.step_tails`) needs to make its result and plan when
    its record is read: (PendingCycle, Plan), the ones :meth:`WalkingMPC.step_lean` would have made."""

    __slots__ = ("cycle", "h", "p0", "c0", "x", "com", "cop", "steps", "viol", "backend")

    def __init__(self, cycle, h, p0, c0, x, com, cop, steps, viol, backend) -> None:
        self.cycle, self.h, self.p0, self.c0, self.x = cycle, h, p0, c0, x
        self.com, self.cop, self.steps, self.viol, self.backend = com, cop, steps, viol, backend

    def __call__(self) -> tuple[PendingCycle, Plan]:
        h = self.h
        res = QPResult(self.x, "solved", True, 0, 0.0, self.viol, self.backend.name, TAIL_STATUS)
        pending = PendingCycle(h, self.p0, None, res, 0.0, (self.c0, self.p0))
        return pending, Plan(self.cycle, self.cop, self.com, self.steps, h, self.x)


def _support_of(typ: StanceType, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """p0 of a stance of this type with these feet: SS → the support foot; DS → the feet midpoint."""
    if typ == StanceType.LSS:
        return left[:2].copy()
    if typ == StanceType.RSS:
        return right[:2].copy()
    return 0.5 * (left[:2] + right[:2])


def _support_at(stances: Sequence[Stance], index: int, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """:meth:`WalkingMPC.support_position` at stance ``index`` with these feet."""
    owner = index + 1 if stances[index].type == StanceType.TDS else index
    return _support_of(stances[owner].type, left, right)


class WalkingMPC:
    """HuMoTo's wpg04 walking pattern generator, with a task hierarchy.

    Parameters
    ----------
    config: the walk, robot, MPC and hierarchy.
    stances: a stance sequence to follow instead of the config's walk.
    levels: task objects per level, instead of the config's hierarchy.
    horizons_kept: how many horizons (with their matrices) are kept for the same stances coming again.
        The default suits walks, whose steps repeat. A caller whose stances never repeat (the safety
        filter: a new schedule with the policy's values every step) keeps a few only: a large memo of
        horizons that never come again is megabytes of memory that crowd the CPU's caches, freed in
        bursts.
    engine_factory: makes this MPC's engine (:mod:`wpg_gym.engines`): ``engine_factory(mpc)`` is the
        engine, or None for the numpy path. Default: the registered one, the compiled engine
        (:func:`wpg_gym.compiled.choose_engine`, following ``mpc.engine`` and ``mpc.osqp_form``).
    """

    def __init__(
        self,
        config: WalkRunConfig,
        stances: Sequence[Stance] | None = None,
        levels: Sequence[Sequence[Task]] | None = None,
        horizons_kept: int | None = None,
        engine_factory: EngineFactory | None = None,
    ) -> None:
        self.config = config
        r, m = config.robot, config.mpc
        self.omega = omega(r.g, r.com_height)
        self.T, self.N = m.T, m.N
        self.pred = prediction_matrices(self.T, self.omega, self.N)
        self._preds = {self.N: self.pred}
        #: where each preview ends: None, N samples ahead (a walk's horizon); an int s, s samples into the
        #: final stance, at most N (the safety filter's plans, which end at rest ``walking_stop_cycles``
        #: after their landing: the horizon shrinks as the landing nears)
        self.final_samples: int | None = None
        self.schedule = Schedule(stances if stances is not None else walk_stances(config.walk, r, self.T))
        if levels is None:
            levels = [[build_task(t, config) for t in level] for level in config.hierarchy]
        self.former = Former(levels, self.T, self.omega)
        self.levels = self.former.levels
        self.hard_tasks = self.former.hard_tasks
        self.soft_levels = self.former.soft_levels
        # horizons by structure and by position in the stance sequence (this MPC's: they memoise
        # matrices formed with its tasks)
        self._horizons = Memo("mpc.horizons") if horizons_kept is None else Memo("mpc.horizons", horizons_kept)
        self._positions = Memo("mpc.positions", 8 * self._horizons.size)
        self.horizons_kept = self._horizons.size
        self.backend = make_backend(m.solver)
        self.backend.measure_infeasible = m.measure_infeasible is not False  # None: on
        self.engine = (engine_factory or default_factory())(self)
        self.fallback = Fallback(self.omega)
        self.targets = StepTargets()
        self.obstacles: tuple[Obstacle, ...] = tuple(from_spec(o) for o in config.obstacles)
        self.reset()

    def set_obstacles(self, obstacles: Sequence[Obstacle] | PendingObstacles) -> None:
        """Replace the obstacles (between runs, or between cycles for a changing scene); a tuple is kept as it
        is (an :class:`~wpg_gym.obstacles.ObstacleSet` with its arrays), and so is a
        :class:`~wpg_gym.obstacles.PendingObstacles` (its objects made when :attr:`obstacles` is read)."""
        self._obstacles = obstacles if isinstance(obstacles, (tuple, PendingObstacles)) else tuple(obstacles)

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        """The obstacles (a pending set's objects made now)."""
        ob = self._obstacles
        return ob.objects() if isinstance(ob, PendingObstacles) else ob

    @obstacles.setter
    def obstacles(self, obstacles: Sequence[Obstacle]) -> None:
        self.set_obstacles(obstacles)

    @property
    def obstacle_set(self) -> tuple[Obstacle, ...] | PendingObstacles:
        """The obstacles as given (a pending set stays pending): what an engine that reads arrays takes."""
        return self._obstacles

    @property
    def avoidance(self):
        """The CollisionAvoidance task of the hierarchy, if any."""
        from .avoidance import CollisionAvoidance

        for t in self.hard_tasks:
            if isinstance(t, CollisionAvoidance):
                return t
        return None

    def required_distances(self) -> list[float]:
        """Required CoM distance to each obstacle (radius + robot radius + safety margin)."""
        r = self.config.robot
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
        self.fallback.reset()

    @property
    def standing(self) -> bool:
        """The robot stands: no plan left to follow (the stance sequence waits)."""
        return self.fallback.state.standing

    @property
    def fallen(self) -> bool:
        return self.fallback.state.fallen

    @property
    def standing_state(self) -> StandingState:
        return self.fallback.state

    def set_schedule(self, stances: Sequence[Stance], index: int = 0, elapsed: int = 0) -> None:
        """Follow another stance sequence from here on (the feet, CoM and plan are kept)."""
        self.schedule = Schedule(stances)
        self.index, self.elapsed = index, elapsed
        self._positions.clear()

    @property
    def stances(self) -> list[Stance]:
        """The stance sequence being followed (set it with :meth:`set_schedule`)."""
        return self.schedule.stances

    @property
    def stance(self) -> Stance:
        return self.stances[self.index]

    def horizon(self) -> Horizon | None:
        """The preview from the current stance position (None once the walk is over)."""
        return self._positions.get((self.index, self.elapsed), self._horizon_here)

    def _horizon_here(self) -> Horizon | None:
        sched, index, elapsed, N = self.schedule, self.index, self.elapsed, self.N
        if self.final_samples is not None:
            N = self.horizon_length(index, elapsed)
        end = sched.covered(index, elapsed, N)
        if end is None:
            return None
        return self._horizons.get(
            (N, sched.key_at(index, elapsed, end)),
            lambda: preview_covered(sched, index, elapsed, end, N, self.config.robot),
        )

    def horizon_length(self, index: int, elapsed: int) -> int:
        """The preview's length from (index, elapsed): N, or ``final_samples`` into the schedule's first
        final stance when that comes sooner (at least 2 samples)."""
        if self.final_samples is None:
            return self.N
        sched = self.schedule
        final = sched.first_final
        if final is None:
            return self.N
        start = sched.ends[index - 1] if index else 0
        to_final = max(0, (sched.ends[final - 1] if final else 0) - start - elapsed)
        return max(2, min(self.N, to_final + self.final_samples))

    def prediction(self, n: int):
        """The prediction matrices of an n-sample horizon (kept per length)."""
        pred = self._preds.get(n)
        if pred is None:
            pred = self._preds[n] = prediction_matrices(self.T, self.omega, n)
        return pred

    def support_position(self, owner: int | None = None) -> np.ndarray:
        """p0: SS → the support foot; DS → the feet midpoint; TDS → its owner's support."""
        stances = self.schedule.stances
        if owner is None:
            owner = self.index + 1 if stances[self.index].type == StanceType.TDS else self.index
        feet = self.feet
        return _support_of(stances[owner].type, feet.left, feet.right)

    # ------------------------------------------------------------------ forming
    def condensed(self, h: Horizon) -> Condensed:
        """The structural condensed matrices of a horizon (shared by equal structures)."""
        cond = h.cache.get("cond")
        if cond is None:
            cond = h.cache["cond"] = _CONDENSED.get(
                (self.T, self.omega, h.signature()), lambda: condense_structure(self.prediction(h.N), h)
            )
        return cond

    def context(self, h: Horizon, p0: np.ndarray | None = None) -> FormContext:
        """What the tasks read to form this cycle's rows (the numpy path)."""
        cond = self.condensed(h)
        if p0 is None:
            p0 = self.support_position(self.index + h.owner0)
        s = offsets(self.prediction(h.N), self.com, p0)
        return FormContext(
            h,
            cond,
            s,
            self.com,
            p0,
            self.omega,
            self.time,
            T=self.T,
            cycle=self.cycle,
            plan=self.plan,
            obstacles=self.obstacles,
            feet=self.feet,
            targets=self.targets,
        )

    def form(self, ctx: FormContext) -> QPProblem:
        """The hard rows and the soft levels of this cycle, ready for the solver."""
        return self.former.form(ctx)

    def solve(self, problem: QPProblem) -> QPResult:
        """Solve the cycle's problem (lazy rows checked and added; a failure measured by phase 1)."""
        return solve_problem(problem, self.backend)

    def plan_of(self, pending: PendingCycle, x: np.ndarray) -> Plan:
        """The plan of a cycle's solution (by the engine that formed it)."""
        data = pending.plan_data
        if isinstance(data, FormContext):
            return plan_from(pending.horizon, data.cond, data.s, data.p0, self.cycle, x)
        return self.engine.plan(pending.horizon, data, self.cycle, x)

    # ------------------------------------------------------------------ cycle
    def prepare(self, force_fallback: bool = False) -> PendingCycle | None:
        """Form and solve this cycle without applying it (None once the walk is over).

        force_fallback: do not solve; the cycle will follow the committed plan (then stand).
        """
        t0 = time.perf_counter()
        h = self.horizon()
        if h is None:
            return None
        return self._prepare_at(h, self.support_position(self.index + h.owner0), t0, force_fallback)

    def _prepare_at(self, h: Horizon, p0: np.ndarray, t0: float, force_fallback: bool = False) -> PendingCycle:
        """:meth:`prepare` from its horizon and support position (t0: when the cycle began)."""
        if force_fallback:
            return PendingCycle(h, p0, None, QPResult.skipped(), time.perf_counter() - t0)
        if self.engine is not None and self.engine.accepts(self._obstacles):
            t1 = time.perf_counter()
            problem, data, res, form_time = self.engine.cycle(self, h, p0, self.backend)
            return PendingCycle(h, p0, problem, res, t1 - t0 + form_time, data)
        else:
            ctx = self.context(h, p0)
            problem, data = self.form(ctx), ctx
            t1 = time.perf_counter()
            res = self.solve(problem)
        return PendingCycle(h, p0, problem, res, t1 - t0, data)

    def commit(self, pending: PendingCycle) -> CycleRecord:
        """Apply a prepared cycle: the first CoP, the landing, the shift of time."""
        return self._apply(pending)

    def step(self, force_fallback: bool = False) -> CycleRecord | None:
        """Run one MPC cycle; None once the walk is over (the horizon cannot be filled)."""
        pending = self.prepare(force_fallback)
        return None if pending is None else self.commit(pending)

    def step_lean(self) -> CycleRecord | CycleRow | None:
        """:meth:`step` for a caller that reads the cycle's record later, or not at all (the safety filter's
        cycles): an accepted cycle of the fused call is applied without its record object and returned as a
        :class:`CycleRow` (``row.record()`` is the CycleRecord :meth:`step` returns); any other cycle is
        :meth:`step`'s own (its CycleRecord). The robot moves exactly as with :meth:`step`."""
        pending = self.prepare()
        return None if pending is None else self.commit_lean(pending)

    def step_tails(self, limit: int) -> list[CycleRow]:
        """Up to ``limit`` cycles of the stance being walked that take the last cycle's tail, as
        :meth:`step_lean` takes them, without a result or a plan object for each: their QPs are the last
        one's less its first interval (the compiled engine's rule, ``CompiledEngine._tail_of``), so each
        cycle applies the last plan's next CoP; its horizon is made as :meth:`step_lean` makes it (the MPC's
        memos see the same horizons, so later cycles find what they would), its result and plan when its
        record is read. The MPC is left as :meth:`step_lean` leaves it (its plan, and the engine's tail of the
        last cycle). A single support only, after its first cycle; empty when the next cycle would solve."""
        eng = self.engine
        begin = getattr(eng, "chain_tail", None)
        # an MPC whose prepare, or an engine whose cycle, was replaced (instrumented) sees every cycle
        if begin is None or limit <= 0 or "prepare" in self.__dict__ or "cycle" in eng.__dict__:
            return []
        if self.fallback.state.fallen:
            return []
        tail = begin(self)
        if tail is None:
            return []
        cycle, x, p0, c_next, com, cop, steps = tail.cycle, tail.x, tail.p0, tail.c_next, tail.com, tail.cop, tail.steps
        index = self.index
        if not self.schedule.stances[index].type.is_ss:
            return []
        N = tail.h.N
        M = len(tail.h.step_start)
        land = steps[0] if M else None
        A, B = self.pred.A, self.pred.B
        rows: list[CycleRow] = []
        while len(rows) < limit:
            # the last cycle's stance goes on (its first interval's), to the same last sample, from the state
            # the last plan predicted: this cycle's QP is the last one's less its first interval
            el = self.elapsed
            if self.index != index or el < 1 or self.cycle != cycle + 1 or self.com.tobytes() != c_next.tobytes():
                break
            n = self.horizon_length(index, el)
            if n != N - 1 or n < 2:
                break
            # the horizon as step_lean makes it (through the MPC's memos, which later cycles may find it in)
            h = self.horizon()
            N2 = 2 * N
            x = np.concatenate((x[2:N2], x[N2:]))
            com, cop = com[1:], cop[1:]
            N, cycle = n, self.cycle
            feet = self.feet
            row = CycleRow.__new__(CycleRow)
            row.iteration, row.time, row.com, row.solve_time = cycle, self.time, self.com.copy(), 0.0
            row._pending, row._record = None, None
            row._at = (self.schedule, index, el, self.T)
            row._feet = (feet.left, feet.right)
            row._lazy = _ChainCycle(cycle, h, p0, row.com, x, com, cop, steps, tail.viol, tail.backend)
            self.fallback.resume()
            z1 = row.cop = cop[0]
            eng.integrate(A, B, self.com, z1)
            row.landed = self._advance(land)
            feet = self.feet
            row._next = (self.com.copy(), self.index, feet.left, feet.right, None)
            rows.append(row)
            c_next = com[0]
            if row.landed is not None:
                break
        if rows:  # the last cycle's horizon and plan made now: the MPC and the engine as step_lean leaves them
            last = rows[-1]
            self.plan = last._make_lazy()
            start = tail.start + len(rows)
            eng.chain_end(tail.next(cycle, start, last._pending.horizon, x, tail.key, com, cop, steps))
        return rows

    def commit_lean(self, pending: PendingCycle) -> CycleRecord | CycleRow:
        """:meth:`commit`, as a :class:`CycleRow` for a cycle the fused call accepted (see :meth:`step_lean`)."""
        res = pending.result
        x = res.x
        eng = self.engine
        # what _apply does for an accepted solution the engine vouched for, a walking robot that has not fallen
        # (resume: standing is False; check_fall: False), without the record's object
        if x is None or not res.ok or eng is None or not eng.finite_solution(x) or self.fallback.state.fallen:
            return self._apply(pending)
        h = pending.horizon
        com0 = self.com.copy()
        feet = self.feet
        row = CycleRow(self, pending, com0, feet.left, feet.right)
        self.fallback.resume()
        plan = self.plan = eng.plan(h, pending.plan_data, self.cycle, x)
        z1 = row.cop = plan.cop[0]
        eng.integrate(self.pred.A, self.pred.B, self.com, z1)
        row.landed = self._advance(plan.steps[0] if len(h.step_start) else None)
        row.finish(self, plan)
        return row

    def _record(self, pending: PendingCycle, M: int) -> CycleRecord:
        feet = self.feet
        return _new_record(
            self.cycle,
            self.time,
            self.schedule,
            self.index,
            self.elapsed,
            self.T,
            pending,
            M,
            self.com.copy(),
            feet.left,
            feet.right,
        )

    def _apply(self, pending: PendingCycle) -> CycleRecord:
        h, res = pending.horizon, pending.result
        N, M = h.N, len(h.step_start)
        rec = self._record(pending, M)
        x = res.x if res.ok else None
        # NaN or inf anywhere (or an absurd overflow); an engine may vouch for a solution it measured itself
        vouched = x is not None and getattr(self.engine, "finite_solution", None)
        if x is not None and not (vouched and vouched(x)) and not math.isfinite(float(x.sum())):
            x, rec.ok, rec.status = None, False, "nonfinite_solution"
        landing: np.ndarray | None = None
        if x is not None:
            self.fallback.resume()
            plan = self.plan_of(pending, x)
            self.plan = plan
            rec.plan = plan
            z1 = plan.cop[0]
            rec.cop_local = x[0:2]
            if M >= 1:
                steps = plan.steps
                rec.step1 = landing = steps[0]
                rec.step1_rel = x[2 * N : 2 * N + 2]
                if M >= 2:
                    rec.step2 = steps[1]
            # the backend measured the worst violation of every hard bound and row on x
            rec.max_bound_violation = float(res.max_violation)
        else:
            rec.fallback = True
            z1, landing = self.fallback.cop(self.cycle, self.plan, self.com, self.clip_to_support)
        rec.standing = self.standing
        if self.fallback.check_fall(self.com, self.clip_to_support):
            rec.fallen = True
            rec.status = "fallen"
        rec.cop = z1
        A, B = self.pred.A, self.pred.B
        c = self.com
        if self.engine is not None:
            self.engine.integrate(A, B, c, z1)
        else:
            c[0:3] = A @ c[0:3] + B * z1[0]
            c[3:6] = A @ c[3:6] + B * z1[1]
        rec.landed = self._advance(landing)
        rec.com_next = c.copy()
        sched = self.schedule
        if self.index < len(sched.stances):
            rec.stance_next = sched.patterns[self.index][0]
            rec.p0_next = self.support_position()
        else:
            rec.p0_next = _NAN2
        feet = self.feet
        rec.lfoot_next = feet.left
        rec.rfoot_next = feet.right
        return rec

    def _advance(self, landing: np.ndarray | None) -> str | None:
        """Shift time by one sample; returns the foot that landed, if any."""
        stances = self.schedule.stances
        prev = stances[self.index]
        self.cycle += 1
        self.time = self.cycle * self.T
        if self.fallback.state.standing:  # the stance sequence waits while the robot stands
            return None
        self.elapsed += 1
        if self.elapsed < prev.duration:
            return None
        self.index += 1
        self.elapsed = 0
        if self.index >= len(stances):
            return None
        new = stances[self.index]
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

    # ------------------------------------------------------------------ support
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
            key = (*self.feet.left.tolist(), *self.feet.right.tolist())
            kept = self.__dict__.get("_support_hull")
            if kept is None or kept[0] != key:  # the hull of the feet as they are (a standing robot keeps them)
                r = self.config.robot
                half = np.array([r.foot_length / 2, r.foot_width / 2])
                hull = convex_hull(feet_corners(self.feet, half))
                edges = polygon_edges(hull)
                sides = tuple(zip(*(a.tolist() for a in (hull[:, 0], hull[:, 1], edges[:, 0], edges[:, 1]))))
                kept = self._support_hull = (key, hull, edges, sides)
            # inside (left of every edge, as project_to_polygon tests it): z itself, tested in floats
            z = np.array(z, dtype=float)
            zx, zy = float(z[0]), float(z[1])
            for ax, ay, ex, ey in kept[3]:
                if not ex * (zy - ay) - ey * (zx - ax) >= 0:
                    return project_to_polygon(z, kept[1], kept[2])
            return z
        c, yaw, half = self.support_rectangle()
        R = rot(yaw)
        local = np.clip(R.T @ (np.asarray(z) - c), -half, half)
        return c + R @ local

    def standing_cop(self, target: np.ndarray, gain: float | None = None) -> np.ndarray:
        """Capture-point feedback z = ξ + k(ξ − ξ_target), inside the support (see :mod:`wpg_gym.standing`)."""
        return self.fallback.standing_cop(self.com, target, self.clip_to_support, gain)

    # ------------------------------------------------------------------ run
    def run(self, max_cycles: int | None = None) -> WalkResult:
        """Run until the walk is over, or ``max_cycles``.

        The default cap is twice the stance sequence's length (+100 cycles):
        a robot that stands (every QP infeasible) waits with its stance
        sequence frozen and would otherwise never finish. The walk also ends
        at a fall (status "fallen", see :mod:`wpg_gym.standing`) instead of
        integrating a diverging CoM.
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
        return WalkResult.from_records(
            records,
            T=self.T,
            omega=self.omega,
            obstacles=self.obstacles,
            required=self.required_distances(),
            final_com=self.com.copy(),
            final_feet=self.feet.copy(),
            final_stance=self.stance.type.value if self.index < len(self.stances) else "",
        )


def run_walk(config: WalkRunConfig, **kwargs) -> WalkResult:
    """Run the walk a config describes and return its trajectory."""
    return WalkingMPC(config, **kwargs).run()
