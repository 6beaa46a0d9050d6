"""What the robot does when a cycle has no new plan: follow the committed one, then stand.

A failed solve never stops the robot abruptly. While the last accepted plan
lasts, its CoPs are applied and its steps land; after it (or without one)
the robot *stands*: the stance sequence is frozen and the CoP comes from
capture-point feedback z = ξ + k(ξ − ξ_target), clipped into the support,
towards the plan's final capture point. Holding the CoP still at the target
instead is an unstable equilibrium (ξ̇ = ω(ξ − z): errors grow e^{ωt},
about 32× per second).

A standing robot whose capture point has left its support by more than
``fall_tolerance`` can no longer stop without a step: it has *fallen*
(possible only when plans do not end capturable, e.g. every solve failing
without the terminal constraint).

:class:`Fallback` holds this state (:class:`StandingState`); the filter
saves and restores it with :meth:`Fallback.snapshot` and
:meth:`Fallback.restore`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .model import capture_point
from .plan import Plan

__all__ = ["StandingState", "Fallback"]

Clip = Callable[[np.ndarray], np.ndarray]


@dataclass
class StandingState:
    """standing: the robot stands (no plan left to follow); target: the capture point it holds; fallen."""

    standing: bool = False
    target: np.ndarray | None = None
    fallen: bool = False

    def copy(self) -> StandingState:
        return StandingState(self.standing, None if self.target is None else self.target.copy(), self.fallen)


class Fallback:
    """Follow the committed plan, then stand by capture-point feedback; detect falls."""

    def __init__(self, omega: float, gain: float = 1.0, fall_tolerance: float = 0.02) -> None:
        self.omega = float(omega)
        #: gain k of the standing controller z = ξ + k(ξ − ξ_target)
        self.gain = float(gain)
        #: a standing robot whose capture point is this far (m) outside its support has fallen
        self.fall_tolerance = float(fall_tolerance)
        self.state = StandingState()

    def reset(self) -> None:
        self.state = StandingState()

    def snapshot(self) -> StandingState:
        return self.state.copy()

    def restore(self, state: StandingState) -> None:
        self.state = state.copy()

    def resume(self) -> None:
        """A new plan was accepted: the robot walks again."""
        self.state.standing = False

    def standing_cop(self, com: np.ndarray, target: np.ndarray, clip: Clip, gain: float | None = None) -> np.ndarray:
        """Capture-point feedback z = ξ + k(ξ − ξ_target), inside the support."""
        k = self.gain if gain is None else gain
        xi = capture_point(com, self.omega)
        return clip(xi + k * (xi - target))

    def cop(self, cycle: int, plan: Plan | None, com: np.ndarray, clip: Clip) -> tuple[np.ndarray, np.ndarray | None]:
        """(CoP, landing) of a cycle without a new plan: the rest of the plan, then standing."""
        st = self.state
        if plan is not None and not st.standing:
            k = cycle - plan.cycle
            if k < len(plan.cop):
                # a step that starts at the plan's next interval lands at this transition
                landing = None
                for j in range(plan.horizon.M):
                    if plan.horizon.step_start[j] == k + 1:
                        landing = plan.steps[j]
                        break
                return plan.cop[k].copy(), landing
        if not st.standing:
            st.standing = True
            # the plan's final capture point; without a plan, the capture point where it is
            target = capture_point(plan.com[-1] if plan is not None else com, self.omega)
            st.target = clip(target)
        return self.standing_cop(com, st.target, clip), None

    def check_fall(self, com: np.ndarray, clip: Clip) -> bool:
        """Standing, and the capture point out of reach of the support: fallen (and it stays so)."""
        st = self.state
        if st.standing and not st.fallen:
            xi = capture_point(com, self.omega)
            if float(np.hypot(*(xi - clip(xi)))) > self.fall_tolerance:
                st.fallen = True
        return st.fallen
