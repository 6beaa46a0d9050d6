"""The compiled engine: a cycle's QP formed, solved, checked and planned in numba.

With DAQP, :meth:`CompiledEngine.cycle` makes one numba call per cycle
(:mod:`wpg_gym.compiled.fused`: the form kernel, DAQP's C entry point, the
check and the plan). Otherwise, and whenever that call's answer is not
accepted, two kernel calls around the solver's Python call: :meth:`form`,
:meth:`solve` (which checks and plans in one more call).

:class:`CompiledEngine` stands in for the numpy reference path (the task
objects, :class:`~wpg_gym.forming.Former`, the condensing and
:func:`~wpg_gym.plan.plan_from`) when every task of the hierarchy is one it
knows: the hard tasks CoPBounds, FootstepBounds, TerminalConstraint,
RestConstraint, TerminalCoPCentre, FootstepFix, DoubleSupportHull and
CollisionAvoidance (circles and walls), one soft level of CoMVelocity,
CoPVelocity, CoPPosition and FootstepProposal. Anything else (a custom task,
a cascade of soft levels, another obstacle kind) runs on the numpy path:
:func:`supports` says which.

The engine reads the tasks' settings (gains, avoidance options) once, so a
task changed after the MPC was built is not seen: build a new MPC. It
produces the same :class:`~wpg_gym.forming.QPProblem` as the numpy path,
row for row, and the same plan; tests compare both on identical inputs.
"""

from __future__ import annotations

import dataclasses
import math
from time import perf_counter
from typing import TYPE_CHECKING

import numpy as np

from .. import caching
from .. import tasks as T
from ..avoidance import CollisionAvoidance
from ..forming import QPProblem
from ..gait import Horizon
from ..geometry import feet_corners, hull_halfplanes
from ..obstacles import Circle, ObstacleSet, PendingObstacles, Person, Wall
from ..plan import TAIL_STATUS, Plan
from ..qp import Backend, DaqpBackend, QPResult, daqp_c
from ..qp.daqp import _DAQP_STATUS, DAQP_INF
from ..solving import LAZY_TOL, NOT_MEASURED, solve_problem
from ..tasks import Rows
from . import kernels

if TYPE_CHECKING:
    from ..mpc import WalkingMPC

__all__ = ["CompiledEngine", "supports"]

_HARD = (
    T.CoPBounds,
    T.FootstepBounds,
    T.TerminalConstraint,
    T.RestConstraint,
    T.TerminalCoPCentre,
    T.FootstepFix,
    T.DoubleSupportHull,
    CollisionAvoidance,
)
_SOFT = (T.CoMVelocity, T.CoPVelocity, T.CoPPosition, T.FootstepProposal)
_EMPTY2 = np.zeros((0, 2))
_NO_S, _NO_H = np.zeros((0, 0)), np.zeros((0, 0))
_ZERO2 = np.zeros(2)
_NO_HULL = np.zeros(0, dtype=np.int64)
_NO_OFFS = np.zeros(0)
_NO_ROWS = np.zeros((0, 0))
_NO_PLAN = np.zeros((0, 6))
_INFS = [np.zeros(0)]  # read-only +inf, sliced for the lazy rows' upper bounds (grown on demand)


def _infs(k: int) -> np.ndarray:
    a = _INFS[0]
    if a.shape[0] < k:
        a = np.full(max(k, 2 * a.shape[0], 256), np.inf)
        a.flags.writeable = False
        _INFS[0] = a
    return a[:k]


#: DAQP's raw status wording by exit flag (the fused cycle accepts 1 and 2 only)
_RAW = {flag: raw for flag, (_, raw) in _DAQP_STATUS.items()}


def _fused_module():
    """wpg_gym.compiled.fused when DAQP's C entry point can be called from numba, else None."""
    if not daqp_c.available():
        return None
    from . import fused

    return fused


def supports(mpc: WalkingMPC) -> str:
    """'' when the compiled engine can run this MPC's hierarchy, else why not."""
    hard = [type(t) for t in mpc.hard_tasks]
    for t in mpc.hard_tasks:
        if type(t) not in _HARD:
            return f"hard task {t.name} has no compiled form"
    if len(set(hard)) != len(hard):
        return "a hard task appears twice"
    if T.CoPBounds not in hard or T.FootstepBounds not in hard:
        return "the compiled engine needs CoPBounds and FootstepBounds"
    if len(mpc.soft_levels) != 1:
        return "the compiled engine solves one soft level (no cascade)"
    soft = [type(t) for t in mpc.soft_levels[0]]
    for t in mpc.soft_levels[0]:
        if type(t) not in _SOFT:
            return f"objective {t.name} has no compiled form"
    if len(set(soft)) != len(soft):
        return "an objective appears twice"
    return ""


@dataclasses.dataclass(slots=True)
class Tail:
    """What the next cycle needs to take this one's tail instead of solving (see CompiledEngine._tail_of).

    backend and its settings, schedule, obstacle set, targets key (by value), static (no obstacle moves):
    what must not change; cycle and start (the preview's first sample), h, x, p0: this cycle's; c_next: the
    state its plan predicts after it; com, cop, steps: its plan; viol: the worst violation of the solve
    the chain of tails began with."""

    backend: Backend
    settings: dict
    schedule: object
    obstacles: object
    key: tuple
    static: bool
    viol: float
    cycle: int
    start: int
    h: Horizon
    x: np.ndarray
    p0: np.ndarray
    c_next: np.ndarray
    com: np.ndarray
    cop: np.ndarray
    steps: np.ndarray

    def next(self, cycle: int, start: int, h: Horizon, x, key: tuple, com, cop, steps) -> Tail:
        """The tail of the cycle that took this one's: the same context, that cycle's solution and plan (a new
        object, made positionally: this runs on most cycles)."""
        return Tail(
            self.backend,
            self.settings,
            self.schedule,
            self.obstacles,
            key,
            self.static,
            self.viol,
            cycle,
            start,
            h,
            x,
            self.p0,
            com[0],
            com,
            cop,
            steps,
        )


def _targets_key(targets) -> tuple:
    """The proposal and the pinned landing of the filter's StepTargets, by value (None where absent)."""
    if targets is None:
        return (None, None)
    prop, fix = targets.proposal, targets.fixed_landing
    return (
        None if prop is None else np.asarray(prop, float).tobytes(),
        None if fix is None else np.asarray(fix, float).tobytes(),
    )


def _landing_foot(h: Horizon) -> str | None:
    """The foot that lands last in the horizon ("left", "right"), or None."""
    for f in reversed(h.step_foot):
        if f == "left" or f == "right":
            return f
    return None


class CompiledEngine:
    """Forms a cycle's QPProblem and its plan with the numba kernels (see the module docstring)."""

    #: DAQP keeps its factor of a shared Hessian after this many earlier hits (see _structure)
    KEEP_FROM = 4

    def __init__(self, mpc: WalkingMPC) -> None:
        why = supports(mpc)
        if why:
            raise ValueError(f"compiled engine: {why}")
        pred = mpc.pred
        self.omega, self.T = float(mpc.omega), float(mpc.T)
        self.A, self.B = np.ascontiguousarray(pred.A), np.ascontiguousarray(pred.B)  # one interval of the model
        gains = {type(t): t.gain * t.gain for t in mpc.soft_levels[0]}
        self.w_v = gains.get(T.CoMVelocity, 0.0)
        self.w_zd = gains.get(T.CoPVelocity, 0.0)
        self.w_z = gains.get(T.CoPPosition, 0.0)
        self.w_p = gains.get(T.FootstepProposal, 0.0)
        #: the kernels' model arrays (K, U, CU, G, C, D) per horizon length (a filter's shrinks, see
        #: WalkingMPC.final_samples); the MPC's own length first
        self._models: dict[int, tuple] = {}
        self.K, self.U, self.CU, self.G, self.C, self.D = self.model(mpc, mpc.N)
        hard = {type(t): t for t in mpc.hard_tasks}
        self.terminal = T.TerminalConstraint in hard
        self.rest = T.RestConstraint in hard
        self.centre = T.TerminalCoPCentre in hard
        self.fix = T.FootstepFix in hard
        self.hull = hard.get(T.DoubleSupportHull)
        self.avoid: CollisionAvoidance | None = hard.get(CollisionAvoidance)
        av = self.avoid
        #: the avoidance settings the kernels read: stop margin, capture-point row, segment normal, path rows,
        #: screening distance
        self.avoid_options = (
            (
                av.stop_margin,
                av.capture_point_row,
                av.terminal_normal == "segment" and av.capture_point_row,
                av.path_rows,
                av.screen_distance,
            )
            if av
            else (0.0, False, False, False, 0.0)
        )
        self._obstacles: tuple | None = None
        self._known_H: np.ndarray | None = None
        self._keep_factor = False  # DAQP keeps its factor of this cycle's H (see _structure)
        self._prepared: tuple = ()
        #: the fused cycle's kernels (None: DAQP's C entry point is not laid out for the installed release)
        self._fused = _fused_module()
        self._settings: tuple | None = None  # (backend, its settings, their DAQPSettings struct)
        #: (x, com, cop, steps): the last accepted solution and its plan (computed with its checks, for plan())
        self._accepted: tuple | None = None
        #: Hessians by the horizon's relative signature (structure, yaws relative to the first): per engine,
        #: since they also depend on its weights; 64 entries (a walk's step holds a few dozen horizon
        #: patterns), or as few as the MPC keeps horizons (the filter's, with the policy's yaws, never repeat)
        self._hessians = caching.Memo("compiled.hessians", min(64, mpc.horizons_kept))
        self._arrays: tuple = ()
        self._static = True  # no obstacle of self._arrays moves (their velocities are all zero)
        #: what the next cycle needs to take this one's tail instead of solving (see _tail_of), or None
        self._tail: Tail | None = None
        #: the hierarchies _tail_of's argument covers: no avoidance, or avoidance rows linearised around the
        #: shifted last plan (shift) with every plan ending at rest (its stop and capture points one point)
        self._tails_covered = av is None or (self.rest and av.shift)

    def model(self, mpc: WalkingMPC, n: int) -> tuple:
        """(K, U, CU, G, C, D) of an n-sample horizon: the prediction and the objective's structural sums."""
        kept = self._models.get(n)
        if kept is None:
            pred = mpc.prediction(n)
            U = np.ascontiguousarray(np.stack([pred.U_p, pred.U_v, pred.U_a, pred.O_u]))
            CU = np.ascontiguousarray(np.cumsum(U[:, :, ::-1], axis=2)[:, :, ::-1])
            G = self.w_v * (pred.U_v.T @ pred.U_v) + self.w_zd * (pred.O_u.T @ pred.O_u)
            C = np.cumsum(G[:, ::-1], axis=1)[:, ::-1]
            D = np.cumsum(C[::-1], axis=0)[::-1]
            kept = self._models[n] = (
                np.ascontiguousarray(pred.K),
                U,
                CU,
                np.ascontiguousarray(G),
                np.ascontiguousarray(C),
                np.ascontiguousarray(D),
            )
        return kept

    def __getstate__(self) -> dict:
        """Pickled without the fused cycle's module and the settings struct (restored on unpickling)."""
        state = dict(self.__dict__)
        state["_fused"] = state["_fused"] is not None
        state["_settings"] = None
        state["_tail"] = None  # a restored MPC solves its next cycle
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._fused = _fused_module() if state["_fused"] else None

    def options(self, mpc: WalkingMPC, h: Horizon) -> tuple:
        """The kernels' avoidance options: the engine's settings and this cycle's path anchor.

        The anchor and the side point of :func:`~wpg_gym.avoidance.path_anchor`, computed as floats (the same
        arithmetic, without its arrays)."""
        return self._options(mpc, _landing_foot(h))

    def _options(self, mpc: WalkingMPC, lands: str | None) -> tuple:
        """:meth:`options` with the foot that lands last in the horizon known."""
        feet = mpc.feet
        if lands is None or feet is None:
            return (*self.avoid_options, False, 0.0, 0.0, False, 0.0, 0.0)
        foot, sup = (feet.left, feet.right) if lands == "left" else (feet.right, feet.left)
        targets = mpc.targets
        prop = targets.proposal if targets is not None else None
        if prop is None:
            return (*self.avoid_options, True, float(foot[0]), float(foot[1]), False, 0.0, 0.0)
        th = float(sup[2])
        c, s = math.cos(th), math.sin(th)
        px, py = float(prop[0]), float(prop[1])
        sx, sy = float(sup[0]), float(sup[1])
        side = (True, sx + c * px - s * py, sy + s * px + c * py)
        return (*self.avoid_options, True, float(foot[0]), float(foot[1]), *side)

    # ------------------------------------------------------------------ obstacles
    def accepts(self, obstacles: tuple) -> bool:
        """Obstacles of the kinds the kernels know (circles, people and walls)."""
        if obstacles is self._obstacles:
            return True
        if isinstance(obstacles, (ObstacleSet, PendingObstacles)):
            return obstacles.plain
        return all(type(o) in (Circle, Person, Wall) for o in obstacles)

    def _avoidance(self, mpc: WalkingMPC) -> tuple[bool, int]:
        """(rows on this cycle, the shift of the reference plan): the CollisionAvoidance task's rules."""
        av, plan = self.avoid, mpc.plan
        rows_on = av is not None and len(mpc.obstacle_set) > 0 and (plan is not None or av.first_cycle_rows)
        off = max(0, mpc.cycle - plan.cycle) if (plan is not None and av is not None and av.shift) else 0
        return rows_on, off

    def _obstacle_arrays(self, obstacles: tuple) -> tuple:
        """(kind, centre, velocity, wall normal, required distance, margin δ, (stamp, ρ₀, ρ₁, ρ₂), stop margin)
        of the obstacles, for the kernels (a person's widening, zeros for the other kinds): an
        :class:`~wpg_gym.obstacles.ObstacleSet`'s own arrays (a crowd's, built with its people)."""
        if obstacles is not self._obstacles:
            av = self.avoid
            K = len(obstacles)
            cols = obstacles if isinstance(obstacles, PendingObstacles) else ObstacleSet.of(obstacles)
            if av and K:  # the task's required distances and margins (computed together, kept for these obstacles)
                d, delta = av.distances(cols, self.T)
                stop = av.stop_margins(cols, self.T)
            else:
                d = np.zeros(K) if not av else np.array([], dtype=float)
                delta = np.zeros(K)
                stop = np.zeros(K)
            self._arrays = (cols.kind, cols.center, cols.velocity, cols.normal, d, delta, cols.widen, stop)
            self._static = not (K and cols.velocity.any())
            self._obstacles = obstacles
        return self._arrays

    # ------------------------------------------------------------------ the cycle
    def _form_args(self, mpc: WalkingMPC, h: Horizon, p0: np.ndarray) -> tuple:
        """The arguments of :func:`~wpg_gym.compiled.kernels.form_cycle` for this cycle (sets the
        Hessian's reuse state, see :meth:`_structure`)."""
        kept = h.cache.get("args")
        if kept is None or kept[0] is not self:
            kept = self._horizon_args(mpc, h)
        _, model, horizon, hull_k, weights, lands = kept
        targets = mpc.targets
        if len(hull_k):
            normals, offs = self._hull_rows(mpc.feet)
        else:
            normals, offs = _EMPTY2, _NO_OFFS
        plan = mpc.plan
        obstacles = mpc.obstacle_set
        rows_on, off = self._avoidance(mpc)
        prop = targets.proposal
        fix = targets.fixed_landing if self.fix else None
        return (
            *model,
            self.omega,
            mpc.com,
            p0,
            *horizon,
            hull_k,
            normals,
            offs,
            *weights,
            _ZERO2 if prop is None else prop,
            prop is not None,
            self.terminal,
            self.rest,
            self.centre,
            _ZERO2 if fix is None else fix,
            fix is not None,
            rows_on,
            plan.com if plan is not None else _NO_PLAN,
            plan is not None,
            off,
            float(mpc.time),
            self.T,
            self._obstacle_arrays(obstacles),
            self._options(mpc, lands),
            DAQP_INF,
            *self._structure(h),
        )

    def _horizon_args(self, mpc: WalkingMPC, h: Horizon) -> tuple:
        """(engine, model arrays, the horizon's arrays, hull intervals, weights and landing step, the foot that
        lands last) of a horizon, for :meth:`_form_args`: kept on the horizon (its arrays do not change)."""
        lands = _landing_foot(h)
        kept = h.cache["args"] = (
            self,
            self._models.get(h.N) or self.model(mpc, h.N),
            (
                h.yaw,
                h.step_start,
                h.step_frame_yaw,
                h.cop_half,
                h.step_lb,
                h.step_ub,
                h.vref_local,
                bool(h.is_final[-1]),
            ),
            h.hull_intervals if self.hull is not None else _NO_HULL,
            (self.w_v, self.w_zd, self.w_z, self.w_p, h.landing),
            lands,
        )
        return kept

    def _hull_rows(self, feet) -> tuple[np.ndarray, np.ndarray]:
        """The half-planes of both feet's hull (DoubleSupportHull's), kept while the feet stay where they are
        (a start from standing forms them on each of its double-support cycles)."""
        half = np.asarray(self.hull.half, dtype=float)
        left, right = np.asarray(feet.left, dtype=float), np.asarray(feet.right, dtype=float)
        key = (left.tobytes(), right.tobytes(), half.tobytes())
        kept = self.__dict__.get("_hull_kept")
        if kept is None or kept[0] != key:
            normals, offs = hull_halfplanes(feet_corners(feet, half))  # writeable: numba types a read-only array apart
            kept = self._hull_kept = (key, normals, offs)
        return kept[1], kept[2]

    def _keep_structure(self, h: Horizon, S: np.ndarray, H: np.ndarray) -> None:
        """Keep a new horizon's S and H (it may come again) and a new H for its shape and relative yaws."""
        cache = h.cache
        if "compiled" not in cache and caching.enabled():
            cache["compiled"] = (S, H)  # structural: reused when this horizon comes again
            if self._known_H is None:
                self._hessians.put(h.rotation_signature(), [H, 0])

    def form(self, mpc: WalkingMPC, h: Horizon, p0: np.ndarray, args: tuple | None = None) -> tuple[QPProblem, tuple]:
        """The cycle's QPProblem (as the numpy path forms it) and what :meth:`plan` needs.

        args: the kernel's arguments when already built (:meth:`cycle`)."""
        out = kernels.form_cycle(*(args if args is not None else self._form_args(mpc, h, p0)), True)
        s, S, H, g, lb_x, ub_x, A, lb, ub, lazy_A, lazy_lb, bl, bu, sense, clean = out[:15]
        self._keep_structure(h, S, H)
        lazy = (
            [Rows(lazy_A, lazy_lb, _infs(len(lazy_lb)), lazy=True, label=CollisionAvoidance.name)]
            if len(lazy_lb)
            else []
        )
        c0 = mpc.com.copy()  # the CoM state the cycle was formed at (the plan starts from it)
        #: the stacked bounds, whether DAQP keeps its factor of H (see _structure), what the plan needs
        self._prepared = (bl, bu, sense, clean, self._keep_factor and H is self._known_H, h, c0, p0)
        #: the last cycle's condensed S and offsets s (the sparse engine's polish reads them)
        self._condensed = (S, s)
        return QPProblem(A, lb, ub, lb_x, ub_x, [], lazy, H, g), (c0, p0)

    def _structure(self, h: Horizon) -> tuple[np.ndarray, np.ndarray, bool, bool]:
        """(S, H, S known, H known) for the kernel: the horizon's own when it comes again; else a Hessian of
        the same structure and yaw differences (turning walks, a walk's later steps: H is invariant under a
        rotation of every yaw; a left and a right step share it: the engine's objectives do not read the
        feet's sides).

        DAQP keeps its factor for a known H (``self._keep_factor``): always for the horizon's own (a walk that
        comes again), and for a shared one from its fifth use on (``KEEP_FROM`` earlier hits). A kept
        workspace costs about 2.5 cold solves to set up and saves about half a cold solve per later use
        (DAQP 0.11, n = 36, on this project's machines). Measured in one process, walks alternated
        (``benchmarks/compare.py``'s method): on 10-step walks never seen, keeping from the second use
        made cycles 3–4% slower than never keeping, from the fifth 2–3%; on 30-step walks, keeping from
        the fifth use made them 8–12% faster.
        """
        known = h.cache.get("compiled")
        if known is not None:
            self._known_H, self._keep_factor = known[1], True
            return known[0], known[1], True, True
        entry = self._hessians.lookup(h.rotation_signature())
        if entry is None:
            self._known_H, self._keep_factor = None, False
            return _NO_S, _NO_H, False, False
        entry[1] += 1
        H = self._known_H = entry[0]
        self._keep_factor = entry[1] >= self.KEEP_FROM
        return _NO_S, H, False, True

    def cycle(
        self, mpc: WalkingMPC, h: Horizon, p0: np.ndarray, backend: Backend
    ) -> tuple[QPProblem | None, tuple, QPResult, float]:
        """Form and solve this cycle: (problem, plan data, result, seconds forming).

        With DAQP and the installed DAQP release laid out in
        :mod:`wpg_gym.qp.daqp_c`, one numba call forms, solves and checks the
        cycle (:func:`wpg_gym.compiled.fused.form_solve`; problem is then None:
        nothing reads it on success). It factors H every cycle, and is still
        faster than the Python call on a kept factor: 11% per cycle on HuMoTo's
        default walk repeated, measured in one process. Otherwise, or when that
        solve is not accepted (not optimal, inaccurate, a lazy row violated,
        non-finite input), :meth:`form` and :meth:`solve`: the same QP, formed
        again, and the full loop that adds lazy rows and measures an infeasible
        problem. An infeasible first solve (DAQP's exit flag -1) with the phase-1 measure off
        (``backend.measure_infeasible``, a crowd level's setting) is that loop's answer already: it is
        returned as it would (infeasible, not measured), without solving the QP twice more.
        The result's solve time is DAQP's own measure of its setup and solve.
        """
        t0 = perf_counter()
        self._accepted = self._fused_x = None
        start = self._start_sample(mpc)
        tail = self._tail
        self._tail = None
        new_key = None  # the targets by value: made when a tail is looked at, or a new one kept
        if tail is not None and self.reuse_tails:
            new_key = _targets_key(mpc.targets)
            x = self._tail_of(tail, mpc, h, p0, start, new_key)
            if x is not None:
                if new_key == tail.key:  # the last plan less its first sample: what plan_of gives, bit for bit
                    com, cop, steps = tail.com[1:], tail.cop[1:], tail.steps
                else:  # the landing pinned (within 1e-12 of where it lay)
                    com, cop, steps = kernels.plan_of(
                        x, mpc.com, p0, self.A, self.B, h.step_of, h.yaw, h.step_frame_yaw
                    )
                self._accepted = (x, com, cop, steps)
                self._fused_x = x
                self._tail = tail.next(mpc.cycle, start, h, x, new_key, com, cop, steps)
                res = QPResult(x, "solved", True, 0, 0.0, tail.viol, backend.name, TAIL_STATUS)
                return None, (mpc.com.copy(), p0), res, perf_counter() - t0
        args = self._form_args(mpc, h, p0)
        rows_on = args[32]  # form_cycle's avoid: the avoidance rows are formed on this cycle
        settings = self._fused_settings(backend)
        if settings is not None:
            out = self._fused.form_solve(args, settings, backend.feas_tol, LAZY_TOL, self.A, self.B, h.step_of)
            S, H, x, com, cop, steps, flag, iters, viol, ok, t_setup, t_solve, free = out
            self._keep_structure(h, S, H)
            if ok:
                solve_time = t_setup + t_solve
                self._accepted = (x, com, cop, steps)
                self._fused_x = x
                res = QPResult(x, "solved", True, int(iters), solve_time, float(viol), backend.name, _RAW[flag])
                # (no avoidance task: no rows to cover; with one, a solve whose rows were off starts no chain)
                if free and self._tails_covered and (self.avoid is None or rows_on or not len(mpc.obstacle_set)):
                    self._tail = Tail(
                        backend,
                        backend.settings,
                        mpc.schedule,
                        mpc.obstacle_set,
                        _targets_key(mpc.targets) if new_key is None else new_key,
                        self._static,  # no obstacle moves
                        float(viol),
                        mpc.cycle,
                        start,
                        h,
                        x,
                        p0,
                        com[0],
                        com,
                        cop,
                        steps,
                    )
                return None, (mpc.com.copy(), p0), res, perf_counter() - t0 - solve_time
            if flag == -1 and not backend.measure_infeasible:
                # DAQP found the first solve's rows infeasible: the thin path and solve_problem's loop would
                # solve the same QP again (twice) to the same answer, and the lazy rows only add to it; the
                # phase-1 measure is off, so the result is theirs: infeasible, not measured
                solve_time = t_setup + t_solve
                res = QPResult(None, "infeasible", False, int(iters), solve_time, math.inf, backend.name, _RAW[flag])
                res.phase1_slack, res.phase1_status = None, NOT_MEASURED
                return None, (mpc.com.copy(), p0), res, perf_counter() - t0 - solve_time
        problem, data = self.form(mpc, h, p0, args)  # the same arguments: the same QP
        t1 = perf_counter()
        return problem, data, self.solve(problem, backend), t1 - t0

    #: take a cycle's answer from the last one's tail when it is that cycle's optimum (see _tail_of)
    reuse_tails = True

    @staticmethod
    def _start_sample(mpc: WalkingMPC) -> int:
        """The sample of the schedule the cycle's preview starts at."""
        ends = mpc.schedule.ends
        return (ends[mpc.index - 1] if mpc.index else 0) + mpc.elapsed

    @staticmethod
    def _same_context(tail: Tail, mpc: WalkingMPC, start: int) -> bool:
        """This cycle is the one after the tail's, one sample on, in the same schedule, obstacles and solver
        settings."""
        return (
            tail.schedule is mpc.schedule
            and mpc.cycle == tail.cycle + 1
            and start == tail.start + 1
            and mpc.obstacle_set is tail.obstacles
            and tail.backend is mpc.backend
            and tail.backend.settings == tail.settings
        )

    def _tail_of(
        self, tail: Tail, mpc: WalkingMPC, h: Horizon, p0: np.ndarray, start: int, new_key: tuple
    ) -> np.ndarray | None:
        """This cycle's solution, when it is the last cycle's without its first interval; else None (solve).

        The last cycle was accepted from DAQP (or so taken) with no avoidance row active. When this cycle's
        preview is the last one's less its first interval (the same schedule, one sample on, the same last
        sample: a walking plan's end stays put within a step), from the state that cycle predicted (to the
        bit), with the same support position, obstacles, targets (or, among static obstacles, the certified
        landing pinned where the last solution put it) and settings, its QP is the last one's over the
        remaining intervals: the same objective terms (each interval's, the CoP's rate from the CoP just
        applied), bounds, fixed rows and the same terminal rows. The tail of the last optimum is then
        the optimum of this QP without its avoidance rows (the last x was the optimum without its own, whose
        multipliers were all 0, and a tail of an optimum is the tail problem's), and it satisfies this
        QP's avoidance rows: each is linearised around the last plan, which is this tail, and a tangent
        row of a disc holds at its own reference point whenever the last cycle's row held there (its value
        is the reference's distance, at least the last row's value). So it is this QP's optimum, unique
        (H is positive definite), and a solve would return it up to DAQP's rounding (3e-13 m measured).
        That covers static discs and walls; a moving disc's path row starts where the person is predicted
        now and changes every cycle, and that the tail keeps it is measured (within 2.3e-12 of a solve over
        about 404,000 tails), not proven. Only hierarchies whose rows are linearised around the shifted last
        plan and whose plans end at rest take tails (``_tails_covered``). A tail is in any case the rest of
        the plan the last solve certified, the one the filter follows when a solve fails.
        The numpy engine solves every cycle: ``tests/test_tails.py`` compares the two, and
        ``tests/test_daqp_c.py`` solves every QP a tail answered."""
        h0, x0, p00 = tail.h, tail.x, tail.p0
        N0 = h0.N
        if not self._same_context(tail, mpc, start) or h.N != N0 - 1 or h.N < 2:
            return None
        if len(h.step_start) != len(h0.step_start):
            return None
        # the same schedule, one sample on, to the same last sample: each interval is the last preview's next
        # (previews are made from the schedule's stances alone); the same support position and variable
        # steps keep the variables' frames (a new first interval of another support moves p0)
        if not (
            p0[0] == p00[0]
            and p0[1] == p00[1]
            and h.landing == h0.landing
            and h.yaw[0] == h0.yaw[1]
            and mpc.com.tobytes() == tail.c_next.tobytes()  # the state the last plan predicted, exactly
        ):
            return None
        N2 = 2 * N0
        x = np.concatenate((x0[2:N2], x0[N2:]))
        if new_key == tail.key:  # the same proposal and pinned landing, by value
            return x
        new = mpc.targets
        # the filter's certified landing pinned (FootstepFix) where the last solve put it, freely: the QP is the
        # last one's restricted to that landing, the proposal term constant on it; among static obstacles only
        # (a moving one's path rows read the proposal), and a hierarchy that pins it
        fix, j = new.fixed_landing, N2 + 2 * h0.landing
        if not (
            tail.static
            and self.fix
            and h0.landing >= 0
            and tail.key[1] is None
            and fix is not None
            and abs(x0[j] - fix[0]) <= 1e-12
            and abs(x0[j + 1] - fix[1]) <= 1e-12
        ):
            return None
        x[j - 2 : j] = fix  # within 1e-12 of the last solution's landing: exactly the pinned value
        return x

    def chain_tail(self, mpc: WalkingMPC) -> Tail | None:
        """The tail a chain of tails (:meth:`WalkingMPC.step_tails`) starts from: the last cycle's, when the
        next cycle is one sample on in the same schedule, obstacles, targets and solver settings (what
        :meth:`_tail_of` checks that a chain does not change); else None."""
        tail = self._tail
        if tail is None or not self.reuse_tails:
            return None
        if not self._same_context(tail, mpc, self._start_sample(mpc)) or _targets_key(mpc.targets) != tail.key:
            return None
        return tail

    def chain_end(self, tail: Tail) -> None:
        """After a chain of tails: ``tail`` (its last cycle's) kept, as :meth:`cycle` would have kept it."""
        self._tail = tail
        self._accepted = (tail.x, tail.com, tail.cop, tail.steps)
        self._fused_x = tail.x

    def finite_solution(self, x: np.ndarray) -> bool:
        """x is the solution the fused call of this cycle accepted: its kernel found every entry finite and
        within its simple bounds to the feasibility tolerance (the CoP and step boxes, clipped to DAQP's
        infinity, 1e30), so x needs no other finiteness check (its sum cannot overflow)."""
        return x is self.__dict__.get("_fused_x")

    def _fused_settings(self, backend: Backend) -> np.ndarray | None:
        """The DAQPSettings struct of this backend when the fused cycle can serve it, else None."""
        if self._fused is None or type(backend) is not DaqpBackend or "solve" in backend.__dict__:
            return None
        kept = self._settings
        if kept is not None and kept[0] is backend and kept[1] == backend.settings:
            return kept[2]
        try:
            buf = daqp_c.settings_buffer(backend.settings)
        except ValueError:  # a setting the C layout does not place: the Python call serves it
            buf = None
        self._settings = (backend, dict(backend.settings), buf)
        return buf

    def solve(self, problem: QPProblem, backend: Backend) -> QPResult:
        """The thin path: one DAQP call on the kernels' stacked bounds; one kernel call on its answer
        measures every bound and row, checks the lazy rows and computes the plan (kept for :meth:`plan`).

        Falls back to :func:`~wpg_gym.solving.solve_problem` (the numpy path's
        loop, which also measures an infeasible problem) for another backend
        (or one whose ``solve`` was replaced on the instance), non-finite or
        crossed inputs, a violated lazy row or a failed solve.
        """
        bl, bu, sense, clean, keep, h, c0, p0 = self._prepared
        self._accepted = None
        # a backend whose solve was replaced (instrumented, or failing on purpose in a test) is always called
        if not (clean and isinstance(backend, DaqpBackend) and "solve" not in backend.__dict__):
            return solve_problem(problem, backend)
        A = problem.A
        if problem.lazy:
            lazy_A, lazy_lb = problem.lazy[0].A, problem.lazy[0].lb
        else:
            lazy_A, lazy_lb = _NO_ROWS, _NO_OFFS
        accepted = []

        def measure(x: np.ndarray) -> float:
            v, ok, com, cop, steps = kernels.accept(
                x, A, bl, bu, lazy_A, lazy_lb, LAZY_TOL, c0, p0, self.A, self.B, h.step_of, h.yaw, h.step_frame_yaw
            )
            accepted.append((x, ok, com, cop, steps))
            return v

        res = backend.solve_prepared(problem.H, problem.g, A, bl, bu, sense, measure, keep_factor=keep)
        if not res.ok or not accepted or accepted[-1][0] is not res.x:
            return solve_problem(problem, backend)
        x, lazy_held, com, cop, steps = accepted[-1]
        if not lazy_held:  # a lazy row is violated: the loop adds it and solves again
            return solve_problem(problem, backend)
        self._accepted = (x, com, cop, steps)
        return res

    #: one interval of the model, in place (ĉ ← A ĉ + B z per axis)
    integrate = staticmethod(kernels.integrate)

    def plan(self, h: Horizon, data: tuple, cycle: int, x: np.ndarray) -> Plan:
        acc = self._accepted
        if acc is not None and acc[0] is x:  # computed with the solve's checks
            com, cop, steps = acc[1:]
        else:
            c0, p0 = data  # the CoM state and the support position the cycle was formed at
            com, cop, steps = kernels.plan_of(x, c0, p0, self.A, self.B, h.step_of, h.yaw, h.step_frame_yaw)
        return Plan(cycle, cop, com, steps, h, x)
