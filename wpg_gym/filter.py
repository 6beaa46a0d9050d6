"""The safety filter: an RL proposal in, the nearest safe footstep out (§6).

A **policy step** is the cycles from the TDS in which the previous swing
foot lands (it becomes the support) through the following single support
of that foot (7 cycles): 8 cycles of T. At its start the policy proposes
where the swing foot lands, a = (Δx, Δy, Δθ) in the frame of the current
support foot; :meth:`SafetyFilter.certify` projects it onto the footsteps
from which the robot stays balanced and collision-free, for ever.

How (each rule was found necessary on a prototype, formulation §6):

- **Every plan ends standing.** The preview is: the rest of this step
  (TDS, SS), one TDS in which the swing foot lands at the variable step
  P (yaw fixed by the clipped Δθ), then double support held on the landed
  foot until the end of the horizon, its last CoP at the foot's centre,
  with the TerminalConstraint: ξ_N = z_N, the robot ends at rest over its
  new foot. No forced step ever enters the horizon, so the continuation of
  the committed plan stays feasible at every cycle of the step.
- **Collision rows** (CollisionAvoidance, hard): normals from the
  continuation of the committed plan, the segment normal and the stop
  margin on the terminal and capture-point rows, δ between samples.
- **Objective**: FootstepProposal pulling P to (Δx, Δy) (weight 1000),
  CoMVelocity with v_ref from the proposal (the CoM displacement of the
  step over its duration, see :func:`step_velocity`), CoPVelocity, and
  CoPPosition ≥ 10. All hard rows in one QP on DAQP.
- **Commitment**: the footstep certified at the step's first cycle is held
  (FootstepFix) for the rest of the step, so the certified footstep is the
  one that lands, and the committed plan's continuation (same footstep)
  keeps every later QP of the step feasible while the obstacles are the
  ones it was planned against (static ones). A person's motion can make a
  later cycle infeasible, typically where the robot stands inside their
  path (``tests/test_moving_safety.py``: people converging on the robot);
  the robot then follows the committed plan, which ends at rest, and the
  report counts the cycle (``infeasible_cycles``).
- **Fallback**: if the QP is infeasible the robot follows the committed
  plan (its CoPs, its landing), which ends standing, and the report says
  so, with the phase-1 slack. After the plan, it stands by capture-point
  feedback z = ξ + k(ξ − ξ_N) (a held CoP diverges).
- **Start from standing**: 6 DS cycles with the CoP in the convex hull of
  both (fixed) feet, then TDS and SS, and either foot may swing (the one
  alternation gives is tried first, then the other, with the proposal
  mirrored). If no start is feasible the robot stands for the step.

:class:`PassThroughFilter` ("none", the benchmark's baseline) lands the
proposal clipped to the kinematic box as it is, walked by the same MPC
with CoMVelocity and the terminal constraint but no collision rows; an
infeasible balance QP there is a **fall**.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .avoidance import CollisionAvoidance
from .config import AvoidanceConfig, FilterConfig, MPCConfig, RobotConfig, WalkRunConfig
from .gait import Feet, Stance, StanceType
from .geometry import rot
from .mpc import CycleRecord, CycleRow, PendingCycle, Plan, WalkingMPC
from .obstacles import Obstacle
from .standing import StandingState
from .tasks import (
    CoMVelocity,
    CoPBounds,
    CoPPosition,
    CoPVelocity,
    DoubleSupportHull,
    FootstepBounds,
    FootstepFix,
    FootstepProposal,
    RestConstraint,
    StepTargets,
    TerminalConstraint,
    TerminalCoPCentre,
    landing_step,
)

__all__ = [
    "FilterReport",
    "RobotState",
    "StepOutcome",
    "SafetyFilter",
    "MPCFilter",
    "PassThroughFilter",
    "make_filter",
    "FILTERS",
    "FILTER_NAMES",
    "step_velocity",
]

_SS = {"left": StanceType.LSS, "right": StanceType.RSS}
_OTHER = {"left": "right", "right": "left"}
_LONG = 10**6  # samples: a final stance that outlasts any horizon
#: horizons the filter's MPC keeps (see WalkingMPC): a step's own few, not a memo of steps that never repeat
_HORIZONS_KEPT = 16


@dataclass
class FilterReport:
    """What the filter did with one proposal.

    proposal / certified: (Δx, Δy, Δθ) in the support frame (certified is
    NaN when nothing lands); correction: ‖certified − proposal‖ over
    (Δx, Δy) in metres (0 when nothing lands); intervened: correction above
    the tolerance, or a fallback; status: the certifying QP's status;
    solve_time: its solve time (s); step_solve_time: all QPs of the step;
    phase1_slack: by how much the hard rows failed (when infeasible, the
    largest over the step's cycles): the least t (m) such that every row
    relaxed by t holds, i.e. the worst row's violation at the best point
    (``phase1_slack(norm="linf")``), None when no failed cycle of the step
    was measured; phase1_status: "measured", or why a failed cycle has no
    measure (the first such cycle's: "not measured ...", "failed: <the
    phase-1 QP's status>"), "" when nothing failed; fallback: the committed plan was
    followed (at the step's start or inside it); standing: the robot ends
    the step in standing mode — both feet down, on its stop plan or held by
    capture-point feedback (the CoM may still be settling); the next step
    starts from standing; started_from_standing: the step began standing;
    swing_foot: the foot that stepped (None if none did); swapped_foot: a
    start from standing swung the other foot than the proposal's (then
    certified is mirrored back into the proposal's frame, and correction is
    the distance between the proposed and the actual landing point in the
    world); fell: the unfiltered mode had no feasible balance plan.
    """

    proposal: np.ndarray
    certified: np.ndarray
    correction: float = 0.0
    intervened: bool = False
    status: str = ""
    solve_time: float = 0.0
    step_solve_time: float = 0.0
    phase1_slack: float | None = 0.0
    phase1_status: str = ""
    fallback: bool = False
    standing: bool = False
    started_from_standing: bool = False
    swing_foot: str | None = None
    swapped_foot: bool = False
    fell: bool = False
    cycles: int = 0
    infeasible_cycles: int = 0

    def as_dict(self) -> dict[str, Any]:
        d = {f.name: getattr(self, f.name) for f in _REPORT_FIELDS}
        d["proposal"] = self.proposal.tolist()
        d["certified"] = self.certified.tolist()
        return d


_REPORT_FIELDS = dataclasses.fields(FilterReport)


@dataclass
class RobotState:
    """A snapshot of the walking robot at a policy-step boundary."""

    com: np.ndarray
    feet: Feet
    support: str  # the foot that landed last (the support of the next step)
    standing: bool
    plan: Plan | None
    cycle: int
    time: float
    standing_state: StandingState = field(default_factory=StandingState)
    schedule: tuple = ()
    index: int = 0
    elapsed: int = 0
    targets: StepTargets = field(default_factory=StepTargets)


class StepOutcome:
    """One executed policy step: the report and the cycles it ran.

    records: the cycles' CycleRecords. The filter's accepted cycles come as rows
    (:class:`~wpg_gym.mpc.CycleRow`) and become records when ``records`` is first read; ``times``, ``com``
    and ``cop`` read the rows themselves.
    """

    __slots__ = ("report", "_rows", "_records")

    def __init__(self, report: FilterReport, records: Sequence[CycleRecord | CycleRow] = ()) -> None:
        self.report = report
        self._rows = list(records)
        self._records: list[CycleRecord] | None = None

    @property
    def records(self) -> list[CycleRecord]:
        recs = self._records
        if recs is None:
            recs = self._records = [r.record() if type(r) is CycleRow else r for r in self._rows]
            self._rows = recs
        return recs

    @records.setter
    def records(self, records: Sequence[CycleRecord]) -> None:
        self._rows = self._records = list(records)

    def __repr__(self) -> str:
        return f"StepOutcome(report={self.report!r}, records=<{len(self._rows)} cycles>)"

    @property
    def times(self) -> np.ndarray:
        return np.array([r.time for r in self._rows])

    @property
    def com(self) -> np.ndarray:
        return np.array([r.com for r in self._rows]).reshape(-1, 6)

    @property
    def cop(self) -> np.ndarray:
        return np.array([r.cop for r in self._rows]).reshape(-1, 2)


def step_velocity(dx: float, dy: float, swing: str, feet_dist: float, duration: float) -> tuple[float, float]:
    """v_ref of a step, in the support frame: the CoM displacement over its duration.

    The CoM travels about (Δx, Δy ∓ feet_dist) per step: the lateral offset
    of a foot beside its support is not CoM motion.
    """
    side = 1.0 if swing == "left" else -1.0
    return dx / duration, (dy - side * feet_dist) / duration


#: the filters by their ``safety_filter`` name, filled as the classes are defined (``class F(SafetyFilter, name=...)``)
FILTERS: dict[str, type[SafetyFilter]] = {}


class SafetyFilter:
    """Base class: the robot, its MPC, and the policy-step loop.

    Subclasses say whether collision rows are used and whether the
    proposal may be corrected (:class:`MPCFilter`) or is landed as it is
    (:class:`PassThroughFilter`).
    """

    name = "base"
    certifies = True
    #: a policy step's accepted cycles are applied as rows, their records made when read (see StepOutcome):
    #: the same walk, less Python per cycle; False makes every record as the cycle runs
    lean_cycles = True

    def __init_subclass__(cls, name: str | None = None, **kwargs: Any) -> None:
        """``class MyFilter(SafetyFilter, name="mine")`` names the filter and registers it in :data:`FILTERS`."""
        super().__init_subclass__(**kwargs)
        if name is not None:
            old = FILTERS.get(name)
            if old is not None and (old.__module__, old.__qualname__) != (cls.__module__, cls.__qualname__):
                raise ValueError(f"filter name {name!r} is already registered by {old.__module__}.{old.__qualname__}")
            cls.name = name
            FILTERS[name] = cls

    def __init__(
        self,
        robot: RobotConfig | None = None,
        mpc: MPCConfig | None = None,
        avoidance: AvoidanceConfig | None = None,
        config: FilterConfig | None = None,
    ) -> None:
        self.robot = robot or RobotConfig()
        self.config = c = config or FilterConfig(mode="mpc" if self.certifies else "none")
        self.mpc_config = mpc or MPCConfig(N=c.horizon)
        self.avoidance_config = avoidance or AvoidanceConfig()
        if self.mpc_config.N < c.horizon:
            raise ValueError(
                f"mpc.N: the filter needs a horizon of at least {c.horizon} intervals (start DS "
                f"{c.start_ds_cycles} + TDS + SS {c.ss_cycles} + TDS + filter.stop_cycles {c.stop_cycles}), "
                f"got {self.mpc_config.N}"
            )
        r = self.robot
        hard: list[Any] = [
            FootstepBounds(),
            CoPBounds(),
            DoubleSupportHull(foot_length=r.foot_length, foot_width=r.foot_width),
            TerminalConstraint(),
            TerminalCoPCentre(),
            FootstepFix(),
        ]
        if c.rest:
            hard.append(RestConstraint())
        if self.certifies:
            hard.append(CollisionAvoidance.from_settings(self.avoidance_config, r))
        soft = [
            FootstepProposal(math.sqrt(c.proposal_weight)),
            CoMVelocity(math.sqrt(c.com_velocity_weight)),
            CoPVelocity(math.sqrt(c.cop_velocity_weight)),
            CoPPosition(math.sqrt(c.cop_position_weight)),
        ]
        cfg = WalkRunConfig(robot=self.robot, mpc=self.mpc_config, avoidance=self.avoidance_config)
        # a new schedule every step, with the policy's values: its horizons never come again
        self.mpc = WalkingMPC(
            cfg, stances=[Stance(StanceType.DS, _LONG)], levels=[hard, soft], horizons_kept=_HORIZONS_KEPT
        )
        self.mpc.fallback.gain = c.standing_gain
        self.mpc.final_samples = c.walking_stop_cycles
        self.step_duration = (c.ss_cycles + c.tds_cycles) * self.mpc_config.T
        #: called after every executed cycle with its record, before the next is formed: the world moves
        #: (people step, the sensor reads them) and may give the filter new obstacles (set_obstacles)
        self.on_cycle: Callable[[CycleRecord], None] | None = None
        #: the on_cycle hook reads only what a :class:`~wpg_gym.mpc.CycleRow` carries (time, com, cop,
        #: landed, solve_time, ok, fallen): the filter may give it an accepted cycle's row, not its record
        self.on_cycle_takes_rows = False
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(
        self,
        com: np.ndarray | None = None,
        feet: Feet | None = None,
        obstacles: Sequence[Obstacle] = (),
        support: str = "right",
    ) -> None:
        """A standing robot (CoM at rest over the feet midpoint by default)."""
        if support not in ("left", "right"):
            raise ValueError(f"support: must be 'left' or 'right', got {support!r}")
        self.mpc.reset(com=com, feet=feet)
        self.mpc.set_obstacles(obstacles)
        if com is None:
            mid, _ = self.mpc.feet.midpoint()
            self.mpc.com[[0, 3]] = mid
        self.support = support  # the foot that landed last
        self.standing = True
        self.mpc.set_schedule(self._stand_schedule())

    def set_obstacles(self, obstacles: Sequence[Obstacle]) -> None:
        self.mpc.set_obstacles(obstacles)

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        return self.mpc.obstacles

    @property
    def feet(self) -> Feet:
        return self.mpc.feet

    @property
    def com(self) -> np.ndarray:
        return self.mpc.com

    @property
    def time(self) -> float:
        return self.mpc.time

    def state(self) -> RobotState:
        m = self.mpc
        return RobotState(
            m.com.copy(),
            m.feet.copy(),
            self.support,
            self.standing,
            m.plan,
            m.cycle,
            m.time,
            m.fallback.snapshot(),
            tuple(m.stances),
            m.index,
            m.elapsed,
            m.targets.copy(),
        )

    def load(self, state: RobotState) -> None:
        m = self.mpc
        m.com = state.com.copy()
        m.feet = state.feet.copy()
        m.plan = state.plan
        m.cycle = state.cycle
        m.time = state.time
        m.fallback.restore(state.standing_state)
        self.support = state.support
        self.standing = state.standing
        if state.schedule:
            m.set_schedule(state.schedule, state.index, state.elapsed)
        else:
            m.set_schedule(self._stand_schedule())
        m.targets = state.targets.copy()

    # ------------------------------------------------------------------ schedules
    def _stand_schedule(self) -> list[Stance]:
        foot = self.mpc.feet.of(self.support)
        return [Stance(_SS[self.support], _LONG, (0.0, 0.0), float(foot[2]), final=True)]

    def _step_schedule(self, dx: float, dy: float, dth: float, support: str, start: bool = False) -> list[Stance]:
        c = self.config
        swing = _OTHER[support]
        foot = self.mpc.feet.of(support)
        yaw_s = float(foot[2])
        v = step_velocity(dx, dy, swing, self.robot.feet_dist_default, self.step_duration)
        sched: list[Stance] = []
        fixed = None
        if start:
            mid, yaw_m = self.mpc.feet.midpoint()
            sched.append(Stance(StanceType.DS, c.start_ds_cycles, (0.0, 0.0), float(yaw_m), hull=True))
            off = rot(yaw_m).T @ (foot[:2] - mid)
            fixed = (float(off[0]), float(off[1]))
        sched.append(Stance(StanceType.TDS, c.tds_cycles, v, yaw_s))
        sched.append(Stance(_SS[support], c.ss_cycles, v, yaw_s, fixed))
        sched.append(Stance(StanceType.TDS, c.tds_cycles, (0.0, 0.0), yaw_s + dth))
        sched.append(Stance(_SS[swing], _LONG, (0.0, 0.0), yaw_s + dth, final=True))
        return sched

    # ------------------------------------------------------------------ proposals
    def clip(self, proposal: Sequence[float], swing: str) -> np.ndarray:
        """The proposal clipped to the kinematic box of the swing foot and the yaw bound."""
        r = self.robot
        p = np.asarray(proposal, dtype=float)
        if p.shape != (3,):
            raise ValueError(f"proposal: expected (dx, dy, dtheta), got shape {p.shape}")
        if not np.all(np.isfinite(p)):
            raise ValueError(f"proposal: must be finite, got {p.tolist()}")
        y_lo, y_hi = (r.step_y_min, r.step_y_max) if swing == "left" else (-r.step_y_max, -r.step_y_min)
        return np.array(
            [
                min(max(p[0], r.step_x_min), r.step_x_max),
                min(max(p[1], y_lo), y_hi),
                min(max(p[2], -r.step_yaw_max), r.step_yaw_max),
            ]
        )

    def _options(self, proposal: np.ndarray) -> list[tuple[str, np.ndarray]]:
        """(support, proposal for it) to try, in order."""
        first = [(self.support, proposal)]
        if self.standing and self.certifies:
            mirrored = np.array([proposal[0], -proposal[1], -proposal[2]])
            first.append((_OTHER[self.support], mirrored))
        return first

    def _try(self, support: str, prop: np.ndarray, start: bool) -> tuple[PendingCycle, np.ndarray]:
        swing = _OTHER[support]
        clipped = self.clip(prop, swing)
        self.mpc.set_schedule(self._step_schedule(clipped[0], clipped[1], clipped[2], support, start))
        # unfiltered, the clipped proposal lands as it is
        self.mpc.targets = StepTargets(clipped[:2], None if self.certifies else clipped[:2])
        return self.mpc.prepare(), clipped

    # ------------------------------------------------------------------ API
    def certify(self, state: RobotState | None, proposal: Sequence[float]) -> tuple[np.ndarray, FilterReport]:
        """The certified next footstep (Δx, Δy, Δθ) for a proposal, and the report.

        Does not move the robot: the state (the filter's own when None) is
        restored afterwards. NaN footstep when no step can be certified (the
        robot would follow its committed plan and stand).
        """
        saved = self.state()
        if state is not None:
            self.load(state)
        try:
            pending, report, _ = self._certify(proposal)
        finally:
            self.load(saved)
        return report.certified.copy(), report

    def _certify(self, proposal: Sequence[float]) -> tuple[PendingCycle | None, FilterReport, tuple | None]:
        prop = np.asarray(proposal, dtype=float)
        if prop.shape != (3,) or not (math.isfinite(prop[0]) and math.isfinite(prop[1]) and math.isfinite(prop[2])):
            raise ValueError(f"proposal: expected 3 finite numbers (dx, dy, dtheta), got {prop.tolist()}")
        start = self.standing
        report = FilterReport(proposal=prop.copy(), certified=np.full(3, np.nan), started_from_standing=start)
        total = 0.0
        chosen = None
        first_status, first_slack, first_measure = "", 0.0, ""
        for support, p in self._options(prop):
            pending, clipped = self._try(support, p, start)
            res = pending.result
            total += res.solve_time
            if not first_status:
                first_status, first_slack, first_measure = res.status, res.phase1_slack, res.phase1_status
            if res.ok:
                chosen = (support, clipped, pending)
                break
        report.solve_time = total
        if chosen is None:
            report.status = first_status
            report.phase1_slack, report.phase1_status = first_slack, first_measure
            report.fallback = True
            report.intervened = True
            if not self.certifies:
                report.fell = True
            return None, report, None
        support, clipped, pending = chosen
        h = pending.horizon
        x = pending.result.x
        j = landing_step(h)
        # the landing is pinned (FootstepFix) for the rest of the step: it must lie inside the very box
        # FootstepBounds gives it, or the pinned bounds are empty (a solution may sit 1 ulp outside)
        land = np.clip(x[2 * h.N + 2 * j : 2 * h.N + 2 * j + 2], h.step_lb[j], h.step_ub[j])
        cert = np.array([land[0], land[1], clipped[2]])
        report.status = pending.result.status
        if support != self.support:
            # the other foot swings: express the landing as the proposal was (mirrored), and
            # measure the correction between the proposed and the actual landing points
            report.certified = np.array([cert[0], -cert[1], -cert[2]])
            report.swapped_foot = True
            ps, ss = self.mpc.feet.of(self.support), self.mpc.feet.of(support)
            proposed = ps[:2] + rot(float(ps[2])) @ prop[:2]
            actual = ss[:2] + rot(float(ss[2])) @ cert[:2]
            report.correction = float(np.hypot(*(actual - proposed)))
            report.intervened = True
        else:
            report.certified = cert
            report.correction = float(np.hypot(*(cert[:2] - prop[:2])))
            report.intervened = report.correction > self.config.intervention_tolerance
        report.swing_foot = _OTHER[support]
        return pending, report, (support, cert)

    def _cycle_done(self, rec: CycleRecord) -> None:
        if self.on_cycle is not None:
            self.on_cycle(rec)

    def step(self, proposal: Sequence[float]) -> StepOutcome:
        """Certify a proposal and walk the policy step; never raises for a failed QP."""
        pending, report, chosen = self._certify(proposal)
        records: list[CycleRecord | CycleRow] = []
        c = self.config
        step_solve = report.solve_time
        if chosen is None:
            # follow the committed plan (it ends standing), then stand; nothing lands
            self.mpc.set_schedule(self._stand_schedule())
            self.mpc.targets = StepTargets()
            for _ in range(c.ss_cycles + c.tds_cycles):
                rec = self.mpc.step(force_fallback=True)
                records.append(rec)
                self._cycle_done(rec)
            self.standing = True
            report.standing = True
            report.cycles = len(records)
            report.step_solve_time = step_solve
            return StepOutcome(report, records)
        support, cert = chosen
        self.support = support
        self.mpc.targets = StepTargets(cert[:2], cert[:2])
        # nobody reads a cycle's record before the step ends: the accepted ones come as rows (CycleRow),
        # made records when read; a hook that reads each record (on_cycle, unless it takes rows) gets every
        # one made, and so does an MPC whose step or commit was replaced on the instance
        m = self.mpc
        lean = (
            self.lean_cycles
            and (self.on_cycle is None or self.on_cycle_takes_rows)
            and "step" not in m.__dict__
            and "commit" not in m.__dict__
        )
        commit, step_cycle = (m.commit_lean, m.step_lean) if lean else (m.commit, m.step)
        rec = commit(pending)
        records.append(rec)
        self._cycle_done(rec)
        swing = _OTHER[support]
        landed = False
        infeasible = 0
        fallback = False
        measures: list[tuple[float | None, str]] = []  # the failed cycles' phase-1 (slack, status)
        # a step lands after at most start DS + TDS + SS cycles; the cap only guards the loop
        cap = c.start_ds_cycles + c.tds_cycles + c.ss_cycles + 1
        chain = m.step_tails if lean and self.on_cycle is None else None
        while not landed and len(records) < cap:
            if chain is not None:  # the stance's cycles that take the last cycle's tail, in one go
                rows = chain(cap - len(records))
                if rows:
                    records.extend(rows)
                    landed = rows[-1].landed is not None
                    continue
            rec = step_cycle()
            if rec is None:  # pragma: no cover - the final stance outlasts any horizon
                break
            records.append(rec)
            self._cycle_done(rec)
            step_solve += rec.solve_time
            if not rec.ok:
                infeasible += 1
                if not fallback:
                    report.status = rec.status
                fallback = True
                measures.append((rec.phase1_slack, rec.phase1_status))
                if not self.certifies:
                    report.fell = True
                    break
            landed = rec.landed is not None
        report.infeasible_cycles = infeasible
        if measures:
            figures = [s for s, _ in measures if s is not None]
            missing = [st for s, st in measures if s is None]
            report.phase1_slack = max(figures) if figures else None
            report.phase1_status = missing[0] if missing else next((st for _, st in measures if st), "")
        if any(r.fallen for r in records):  # a stop plan that cannot be held: never expected with the filter
            report.fell = True
        report.fallback = report.fallback or fallback
        report.intervened = report.intervened or fallback
        report.cycles = len(records)
        report.step_solve_time = step_solve
        if landed:
            self.support = swing  # the landed foot supports the next step
            self.standing = bool(fallback)
        else:
            self.standing = True
        if self.standing:
            self.mpc.set_schedule(self._stand_schedule())
        report.standing = self.standing
        return StepOutcome(report, records)


class MPCFilter(SafetyFilter, name="mpc"):
    """The collision-avoidance MPC as a safety filter (formulation §6)."""

    certifies = True


class PassThroughFilter(SafetyFilter, name="none"):
    """No filter: the clipped proposal lands as it is (§6's unfiltered mode)."""

    certifies = False


#: the env's ``safety_filter`` choices: this module's two and the benchmark's baselines, which
#: :mod:`wpg_gym.baseline_filters` registers when it is imported (the env package imports it)
FILTER_NAMES = ("mpc", "none", "footstep", "humoto")


def make_filter(name: str, **kwargs: Any) -> SafetyFilter:
    """A registered filter by name (:data:`FILTERS`): "mpc", "none", or a baseline ("footstep", "humoto")."""
    cls = FILTERS.get(name)
    if cls is not None:
        return cls(**kwargs)
    if name in FILTER_NAMES:
        raise ValueError(
            f"safety_filter: {name!r} is registered by wpg_gym.baseline_filters, not imported yet "
            "(import wpg_gym.envs or wpg_gym.baseline_filters first)"
        )
    raise ValueError(f"safety_filter: must be one of {list(dict.fromkeys((*FILTER_NAMES, *FILTERS)))}, got {name!r}")
