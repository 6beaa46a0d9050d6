"""The crowd checked from the truth: contacts between samples, and who stayed inside the declared model.

:func:`crowd_contacts` rebuilds the executed CoM path inside every cycle
(:func:`wpg_gym.audit.substep_path`) and measures it against every person's
true path, piecewise linear between cycle times as the crowd steps it.

:class:`ModelCheck` keeps the predictions the filter was given of each
person over the last ``memory`` seconds (a plan's horizon) and, at every
cycle, whether the true position lies inside all of them (within their
widening ρ). A person not sensed at a cycle is outside too: the filter
knew nothing of it. A contact with a person who was outside at some cycle
of the last ``memory`` seconds is *outside the declared model*: the claim
(no contact while the CoM moves) is made for the others only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..audit import REST_SPEED, substep_path
from ..obstacles import ObstacleSet, PendingObstacles, Person
from .people import CrowdTruth, _kernels

__all__ = ["CrowdContacts", "crowd_contacts", "ModelCheck"]


@dataclass(frozen=True)
class CrowdContacts:
    """Per person (P,): the least clearance over the cycles, contact, contact while the CoM moved."""

    min_clearance: np.ndarray
    contact: np.ndarray
    moving: np.ndarray
    contact_speed: float
    #: the first cycle (index into the cycles audited) of each person's contact, −1 without one
    first_cycle: np.ndarray | None = None


def crowd_contacts(
    times: np.ndarray,
    com: np.ndarray,
    cop_next: np.ndarray,
    T: float,
    w: float,
    starts: np.ndarray,
    ends: np.ndarray,
    required: np.ndarray,
    rest_speed: float = REST_SPEED,
    tol: float = 1e-9,
    substeps: int = 10,
    compiled: bool = False,
) -> CrowdContacts:
    """The executed cycles (times (n,), com (n, 6), cop (n, 2)) against the people's true paths.

    starts, ends (n, P, 2): each person's true position at the start and the
    end of every cycle; required (P,): each person's required distance.
    compiled: the clearances in a numba kernel (wpg_gym.compiled.crowd_kernels.contacts, the same floats).
    """
    P = starts.shape[1] if starts.ndim == 3 else 0
    if P == 0 or len(times) == 0:
        z = np.zeros(P, dtype=bool)
        return CrowdContacts(np.full(P, np.inf), z, z.copy(), 0.0, np.full(P, -1))
    tt, pos, vel = substep_path(times, com, cop_next, T, w, substeps)  # (n, S), (n, S, 2)
    if compiled:
        from ..compiled import crowd_kernels

        times = np.asarray(times, dtype=float)
        mn, contact, moving, first, vmax = crowd_kernels.contacts(
            times, tt, pos, vel, float(T), starts, ends, np.asarray(required, dtype=float), rest_speed, tol
        )
        return CrowdContacts(mn, contact, moving, float(vmax) if contact.any() else 0.0, first)
    frac = (tt - np.asarray(times, dtype=float)[:, None]) / T  # (n, S) in [0, 1]
    people = starts[:, None, :, :] + frac[:, :, None, None] * (ends - starts)[:, None, :, :]  # (n, S, P, 2)
    diff = pos[:, :, None, :] - people
    cl = np.hypot(diff[..., 0], diff[..., 1]) - required[None, None, :]  # (n, S, P)
    speed = np.hypot(vel[..., 0], vel[..., 1])  # (n, S)
    bad = cl < -tol
    contact = bad.any(axis=(0, 1))
    moving = (bad & (speed[..., None] >= rest_speed)).any(axis=(0, 1))
    vmax = float(np.broadcast_to(speed[..., None], bad.shape)[bad].max()) if contact.any() else 0.0
    per_cycle = bad.any(axis=1)  # (n, P)
    first = np.where(contact, per_cycle.argmax(axis=0), -1)
    return CrowdContacts(cl.min(axis=(0, 1)), contact, moving, vmax, first)


class ModelCheck:
    """Whether each person stayed inside every prediction the filter was given over the last ``memory`` s."""

    def __init__(self, n_people: int, memory: float, tol: float = 1e-6, compiled: bool = False) -> None:
        #: the check by a numba kernel (wpg_gym.compiled.crowd_kernels.model_inside) instead of numpy
        self.compiled = bool(compiled)
        self.memory = float(memory)
        self.tol = float(tol)
        self.last_outside = np.full(n_people, -np.inf)
        #: the live predictions, rows [lo, hi) of a buffer: (their times (R,), per person (R, P, 8): centre,
        #: velocity, ρ, stamp; NaN where a person had none), oldest first (see _times and _rows)
        self._tbuf = np.zeros(0)
        self._buf = np.zeros((0, n_people, 8))
        self._lo = self._hi = 0

    @property
    def _times(self) -> np.ndarray:
        """The times of the live predictions (R,), oldest first."""
        return self._tbuf[self._lo : self._hi]

    @property
    def _rows(self) -> np.ndarray:
        """The live predictions (R, P, 8): per person centre, velocity, (ρ₀, ρ₁, ρ₂), stamp (NaN: none)."""
        return self._buf[self._lo : self._hi]

    def record(self, beliefs: tuple[Person, ...], time: float) -> None:
        """The predictions given to the filter at ``time`` (unsensed people are outside from then).

        beliefs: Person objects, or an :class:`~wpg_gym.obstacles.ObstacleSet` (read from its arrays)."""
        P = len(self.last_outside)
        # the live rows: those of the last memory seconds (a suffix when the times increase, as they do)
        live = self._times >= time - self.memory - 1e-9
        n_live = int(np.count_nonzero(live))
        if n_live < len(live):
            if live[len(live) - n_live :].all():
                self._lo = self._hi - n_live
            else:  # pragma: no cover - times recorded out of order: keep the live ones, in order
                keep = self._rows[live].copy(), self._times[live].copy()
                self._buf[:n_live], self._tbuf[:n_live] = keep
                self._lo, self._hi = 0, n_live
        if self._hi == len(self._tbuf):  # full: the live rows to the front, or a larger buffer
            cap = max(2 * n_live + 2, 8)
            buf, tbuf = np.empty((cap, P, 8)), np.empty(cap)
            buf[:n_live], tbuf[:n_live] = self._rows, self._times
            self._buf, self._tbuf, self._lo, self._hi = buf, tbuf, 0, n_live
        row = self._buf[self._hi]
        row.fill(np.nan)  # no prediction: nothing to check against
        sensed = np.zeros(P, dtype=bool)
        if isinstance(beliefs, (ObstacleSet, PendingObstacles)):
            known = (beliefs.ident >= 0) & (beliefs.ident < P)
            ids = beliefs.ident[known]
            row[ids, 0:2] = beliefs.center[known]
            row[ids, 2:4] = beliefs.velocity[known]
            row[ids, 4:7] = beliefs.widen[known, 1:4]
            row[ids, 7] = beliefs.widen[known, 0]
            sensed[ids] = True
        else:
            known = [b for b in beliefs if 0 <= b.ident < P]
            if known:
                ids = [b.ident for b in known]
                row[ids] = [(*b.center, *b.velocity, *b.widening, b.stamp) for b in known]
                sensed[ids] = True
        self.last_outside[~sensed] = time
        self._tbuf[self._hi] = time
        self._hi += 1

    def check_record(self, truth: CrowdTruth, beliefs: tuple[Person, ...]) -> np.ndarray:
        """:meth:`check` at truth.time, then :meth:`record` of the beliefs at that time; who was inside (P,).

        On the kernels with an :class:`~wpg_gym.obstacles.ObstacleSet`, one call
        (wpg_gym.compiled.crowd_kernels.model_cycle: the same rows, the same answers)."""
        if not (self.compiled and isinstance(beliefs, (ObstacleSet, PendingObstacles))):
            inside = self.check(truth)
            self.record(beliefs, truth.time)
            return inside
        P = len(self.last_outside)
        n = self._hi - self._lo
        if self._hi + 1 >= len(self._tbuf):  # room for one more row: the live ones to the front, or a larger buffer
            cap = max(2 * n + 2, 8, len(self._tbuf))
            buf, tbuf = np.empty((cap, P, 8)), np.empty(cap)
            buf[:n], tbuf[:n] = self._rows, self._times
            self._buf, self._tbuf, self._lo, self._hi = buf, tbuf, 0, n
        inside, self._lo, self._hi = _kernels().model_cycle(
            self._buf,
            self._tbuf,
            self._lo,
            self._hi,
            float(truth.time),
            truth.positions,
            self.tol,
            self.memory,
            beliefs.ident,
            beliefs.center,
            beliefs.velocity,
            beliefs.widen,
            self.last_outside,
        )
        return inside

    def check(self, truth: CrowdTruth) -> np.ndarray:
        """Mark the people whose true position lies outside a live prediction; returns who is inside (P,)."""
        t = truth.time
        r = self._rows
        if not len(r):
            return np.ones(len(self.last_outside), dtype=bool)
        if self.compiled:
            from ..compiled import crowd_kernels

            inside = crowd_kernels.model_inside(r, float(t), truth.positions, self.tol)
            self.last_outside[~inside] = t
            return inside
        m = r[..., 0:2] + t * r[..., 2:4]
        tau = np.maximum(t - r[..., 7], 0.0)
        rho = r[..., 4] + tau * (r[..., 5] + tau * r[..., 6])
        off = np.hypot(*(truth.positions[None] - m).transpose(2, 0, 1)) > rho + self.tol  # NaN rows: False
        inside = ~off.any(axis=0)
        self.last_outside[~inside] = t
        return inside

    def outside_recently(self, time: float) -> np.ndarray:
        """Who was outside the model (or unsensed) at some cycle of the last ``memory`` s before ``time``."""
        return self.last_outside >= time - self.memory - 1e-9
