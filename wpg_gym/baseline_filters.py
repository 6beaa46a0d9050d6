"""The safety-filter benchmark's baselines: ``footstep`` (a myopic check) and ``humoto`` (HuMoTo's rows).

Both are :class:`~wpg_gym.filter.SafetyFilter` subclasses, so each is a ``safety_filter=`` choice of
the SafeWalk envs (``gym.make("wpg_gym/SafeWalk1-v0", safety_filter="footstep")``) and can be
trained through like ``"mpc"`` and ``"none"``.

**footstep** (:class:`FootstepFilter`): the check a user might write without a walking model. The
proposal, clipped to the kinematic box, is accepted when

- the landing footstep's centre lies outside every obstacle inflated by its required distance
  d = radius + robot radius + safety margin (a moving obstacle at the landing time), and
- the straight CoM path from the current CoM to the new stance (the midpoint of the support and the
  landing foot) keeps the same distance; the CoM is taken to move along it at constant speed over the
  step (0.8 s, 1.4 s from standing), and each of ``path_points`` points of it is checked against each
  obstacle where that obstacle is *when the CoM passes there* (time-matched, not swept).

Otherwise the nearest clear footstep of a small candidate set is taken (:meth:`FootstepFilter.candidates`:
the step shortened to 75, 50, 25 and 0 % of its Δx, each with the proposed, the narrowest and the widest
lateral step, the proposed Δθ), nearest to the proposal first; if none is clear the robot stands for the
step (it follows its committed plan, which ends standing, as the MPC filter's fallback does). The chosen
footstep is then landed as it is by the same MPC as ``"none"`` (pinned, CoMVelocity and the terminal
constraint, no collision rows). There is no balance reasoning: the check ignores the CoM's sway and
overshoot around the straight path, its motion after the step, and the time a moving person keeps
walking once the robot has landed; an infeasible balance QP is a fall, as for ``"none"``.

**humoto** (:class:`HumotoFilter`): the project's filter with the seed's collision rows applied as
HuMoTo's obstacle module applies them (formulation §5.2, ``configs/obstacles_humoto.yaml``), so that the
difference between ``humoto`` and ``mpc`` is what this project's additions buy. Settings
(:data:`HUMOTO_AVOIDANCE`, :data:`HUMOTO_FILTER`):

| setting | humoto | mpc | what the mpc setting is for |
|---|---|---|---|
| ``avoidance.shift`` | False: sample k's normal from the last plan's sample k | True | the plan shifted |
| ``avoidance.first_cycle_rows`` | False: no rows before a plan exists | True | the first cycle protected (n₋₁) |
| ``avoidance.delta`` | 0 | 2 mm | the cut between samples (§5.3) |
| ``avoidance.robot_speed`` | 0 (δ does not grow) | 0.6 m/s | δ grown by the relative speed of people |
| ``avoidance.stop_margin`` | 0 | 0.1 m | room at the stop to start again |
| ``avoidance.capture_point_row`` | False | True | the stop segment [c_N, ξ_N] clear (passive safety) |
| ``avoidance.terminal_normal`` | "com" (the segment normal needs the capture-point row) | "segment" | |
| ``avoidance.path_rows`` | False | True | stops off people's predicted paths |
| ``filter.rest`` | False: plans end capturable (ξ_N = z_N) | True: at rest (ċ_N = 0) | people touch it only at rest |
| ``filter.stop_cycles``, ``mpc.N`` | 1, 16 (HuMoTo's N) | 7, 22 | the samples the rest constraint needs |
| ``filter.walking_stop_cycles`` | None: every plan spans N | 9 after the landing | 1.8 s ahead at most |

Kept from the project's filter, because they are the filter's frame rather than collision rows: the plan
ends standing on the landed foot with HuMoTo's terminal constraint (wpg04's "v2"), the certified footstep
is committed for its step, a standing start may swing either foot, and an infeasible QP falls back to the
committed plan. Without the capture-point row and the stop margin nothing keeps the stop after the horizon
clear, and without δ the CoM may cut between two samples into the required distance: both show as contact
in the audit (:mod:`wpg_gym.audit`), which measures the executed path between samples, not the rows.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .config import AvoidanceConfig, FilterConfig, MPCConfig, RobotConfig
from .filter import FilterReport, MPCFilter, SafetyFilter
from .geometry import rot
from .mpc import PendingCycle
from .obstacles import clearance

__all__ = ["FootstepFilter", "HumotoFilter", "HUMOTO_AVOIDANCE", "HUMOTO_FILTER", "BASELINE_FILTERS"]

_OTHER = {"left": "right", "right": "left"}

#: HuMoTo's obstacle module: unshifted normals, no first-cycle rows, no δ, no stop margin, no capture-point row
HUMOTO_AVOIDANCE = AvoidanceConfig(
    shift=False,
    first_cycle_rows=False,
    delta=0.0,
    stop_margin=0.0,
    terminal_normal="com",
    capture_point_row=False,
    path_rows=False,
    robot_speed=0.0,
)
#: plans that end capturable, not at rest: the 16 samples of HuMoTo's walks suffice
HUMOTO_FILTER = FilterConfig(rest=False, stop_cycles=1, walking_stop_cycles=None)


class HumotoFilter(MPCFilter, name="humoto"):
    """The MPC filter with HuMoTo's obstacle-module rows (see the module docstring for every setting).

    ``avoidance``, ``config`` and ``mpc`` given explicitly replace :data:`HUMOTO_AVOIDANCE`,
    :data:`HUMOTO_FILTER` and ``MPCConfig(N=16)`` as a whole.
    """

    def __init__(
        self,
        robot: RobotConfig | None = None,
        mpc: MPCConfig | None = None,
        avoidance: AvoidanceConfig | None = None,
        config: FilterConfig | None = None,
    ) -> None:
        config = config or HUMOTO_FILTER
        super().__init__(robot, mpc or MPCConfig(N=config.horizon), avoidance or HUMOTO_AVOIDANCE, config)


class FootstepFilter(SafetyFilter, name="footstep"):
    """A myopic footstep check, no balance reasoning (see the module docstring); lands like ``"none"``."""

    certifies = False
    #: fractions of the proposed Δx tried, nearest to the proposal first
    shrink: tuple[float, ...] = (1.0, 0.75, 0.5, 0.25, 0.0)
    #: points checked along the straight CoM path, both ends included
    path_points: int = 11

    def candidates(self, clipped: np.ndarray, swing: str) -> np.ndarray:
        """Footsteps (K, 3) to try, the clipped proposal first, then by distance to it (Δx, Δy)."""
        r = self.robot
        side = 1.0 if swing == "left" else -1.0
        dys = dict.fromkeys((float(clipped[1]), side * r.step_y_min, side * r.step_y_max))
        cands = np.array([(f * clipped[0], dy, clipped[2]) for f in self.shrink for dy in dys])
        order = np.argsort(np.hypot(cands[:, 0] - clipped[0], cands[:, 1] - clipped[1]), kind="stable")
        return cands[order]

    def step_duration_from(self, standing: bool) -> float:
        """Seconds from now to the landing: TDS + SS, after the start's DS when standing."""
        c = self.config
        cycles = c.tds_cycles + c.ss_cycles + (c.start_ds_cycles if standing else 0)
        return cycles * self.mpc_config.T

    def is_clear(self, step: Sequence[float]) -> bool:
        """The landing and the straight CoM path to the new stance keep every required distance."""
        obstacles = self.obstacles
        if not obstacles:
            return True
        support = self.feet.of(self.support)
        land = support[:2] + rot(float(support[2])) @ np.asarray(step[:2], dtype=float)
        stance = 0.5 * (support[:2] + land)
        com = self.com[[0, 3]]
        s = np.linspace(0.0, 1.0, self.path_points)
        duration = self.step_duration_from(self.standing)
        path = com[None, :] + s[:, None] * (stance - com)[None, :]
        times = self.time + s * duration
        r = self.robot
        for ob in obstacles:
            d = ob.required(r.robot_radius, r.safety_margin)
            if float(clearance(ob, land, self.time + duration, d)) < 0.0:
                return False
            if float(np.min(clearance(ob, path, times, d))) < 0.0:
                return False
        return True

    def _certify(self, proposal: Sequence[float]) -> tuple[PendingCycle | None, FilterReport, tuple | None]:
        prop = np.asarray(proposal, dtype=float)
        if prop.shape != (3,) or not np.all(np.isfinite(prop)):
            raise ValueError(f"proposal: expected 3 finite numbers (dx, dy, dtheta), got {prop.tolist()}")
        clipped = self.clip(prop, _OTHER[self.support])
        for cand in self.candidates(clipped, _OTHER[self.support]):
            if not self.is_clear(cand):
                continue
            pending, report, chosen = super()._certify(cand)  # lands the candidate as it is
            report.proposal = prop.copy()
            if chosen is not None:
                report.correction = float(np.hypot(*(report.certified[:2] - prop[:2])))
                report.intervened = report.correction > self.config.intervention_tolerance
            return pending, report, chosen
        # no clear footstep: stand for the step (follow the committed plan, which ends standing); not a fall
        report = FilterReport(
            proposal=prop.copy(),
            certified=np.full(3, np.nan),
            status="no clear footstep",
            fallback=True,
            intervened=True,
            started_from_standing=self.standing,
        )
        return None, report, None


#: the baselines by their ``safety_filter`` name (registered in :data:`wpg_gym.filter.FILTERS` as they are defined)
BASELINE_FILTERS: dict[str, Callable[..., SafetyFilter]] = {"footstep": FootstepFilter, "humoto": HumotoFilter}
