"""What the robot knows of the people: sensed within range and view, with noise, velocities estimated.

A :class:`Sensor` reads the truth (:class:`~.people.CrowdTruth`) once per
MPC cycle and keeps a short track of every person it sees. A person is
*seen* when its centre lies within ``range`` of the CoM, inside the field of
view (``fov`` radians wide, centred on the robot's heading) and, with
``occlusion``, when no static disc cuts the line of sight. A seen person's
position is read with an error drawn uniformly in a disc of radius
``noise`` (bounded, so that it can be declared), and its velocity is
*estimated* from its track: the difference of the newest sensed position
and the one ``window`` cycles before (fewer while the track is young; none
for a person seen once). Velocities are never read from the simulator.

A person who leaves the view is forgotten: its track starts again when it
comes back. :meth:`Sensor.beliefs` turns the current tracks into the
filter's :class:`~wpg_gym.obstacles.Person` obstacles, each widened by the
declared model (:mod:`.prediction`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .. import checks
from ..obstacles import Circle, ObstacleSet, PendingObstacles, Person
from .people import CrowdTruth, _kernels
from .prediction import MotionModel, widening

__all__ = ["SensorConfig", "Sensed", "Sensor", "in_view"]


@dataclass(frozen=True)
class SensorConfig:
    """range (m), fov (rad, 2π: all around), noise (m, the bound of the position error), window (cycles)."""

    range: float = 5.0
    fov: float = 2.0 * math.pi
    noise: float = 0.0
    window: int = 3
    occlusion: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "range", checks.number("sensor.range", self.range, 0.0, 100.0, lo_open=True))
        object.__setattr__(self, "fov", checks.number("sensor.fov", self.fov, 0.0, 2.0 * math.pi, lo_open=True))
        object.__setattr__(self, "noise", checks.number("sensor.noise", self.noise, 0.0, 1.0, why=" m"))
        object.__setattr__(self, "window", checks.integer("sensor.window", self.window, 1, 50))
        object.__setattr__(self, "occlusion", checks.flag("sensor.occlusion", self.occlusion))


@dataclass(frozen=True)
class Sensed:
    """The sensed people at one time: who (indices into the truth), where, how fast, from how long a track."""

    time: float
    ids: np.ndarray  # (S,) int
    positions: np.ndarray  # (S, 2)
    velocities: np.ndarray  # (S, 2) estimated
    radii: np.ndarray  # (S,)
    windows: np.ndarray  # (S,) int: the cycles the velocity was estimated over (0: none)


def in_view(
    points: np.ndarray,
    eye: np.ndarray,
    heading: float,
    config: SensorConfig,
    statics: tuple[Circle, ...] = (),
) -> np.ndarray:
    """Which points (P, 2) the robot at ``eye`` facing ``heading`` sees: range, field of view, occlusion."""
    d = np.asarray(points, dtype=float).reshape(-1, 2) - np.asarray(eye, dtype=float)
    dist = np.hypot(d[:, 0], d[:, 1])
    seen = dist <= config.range
    if config.fov < 2.0 * math.pi:
        ang = np.arctan2(d[:, 1], d[:, 0]) - heading
        ang = (ang + math.pi) % (2.0 * math.pi) - math.pi
        seen &= np.abs(ang) <= 0.5 * config.fov
    if config.occlusion and statics:
        for c in statics:
            q = np.asarray(c.center, dtype=float) - np.asarray(eye, dtype=float)
            # the segment eye → point passes within the disc's radius of its centre
            s = np.clip((d @ q) / np.maximum(dist * dist, 1e-12), 0.0, 1.0)
            gap = np.hypot(*(s[:, None] * d - q).T)
            seen &= ~((gap < c.radius) & (np.hypot(*q) < dist))
    return seen


_NO_DISCS, _NO_RADII = np.zeros((0, 2)), np.zeros(0)


class Sensor:
    """Tracks of the people in view, from which positions and velocities are estimated."""

    def __init__(
        self, config: SensorConfig | None = None, rng: np.random.Generator | None = None, compiled: bool = False
    ) -> None:
        self.config = config or SensorConfig()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        #: view and tracks by the numba kernels (wpg_gym.compiled.crowd_kernels) instead of the numpy reference
        self.compiled = bool(compiled)
        self.reset()

    def reset(self) -> None:
        #: the tracks: the last window + 1 sensed positions of every person (a ring, slot ``_slot`` newest),
        #: their times, and how many of them each person's current track holds (0: not tracked)
        self._hist = np.zeros((self.config.window + 1, 0, 2))
        self._times = np.full(self.config.window + 1, np.nan)
        self._length = np.zeros(0, dtype=int)
        self._slot = -1
        self.last: Sensed | None = None
        #: the widenings by track length, for a model without speed in them: ((model, noise, T), tuples, array)
        self._widenings: tuple | None = None
        self._occluders: tuple = (None,)  # (the statics, their centres, their radii) for the compiled view

    def _noisy(self, p: np.ndarray) -> np.ndarray:
        e = self.config.noise
        if e <= 0.0 or len(p) == 0:
            return p
        r = e * np.sqrt(self.rng.random(len(p)))
        a = 2.0 * math.pi * self.rng.random(len(p))
        return p + np.stack([r * np.cos(a), r * np.sin(a)], 1)

    def sense(self, truth: CrowdTruth, eye: np.ndarray, heading: float, statics: tuple[Circle, ...] = ()) -> Sensed:
        """Read the people in view at truth.time; extend their tracks, forget the others."""
        c = self.config
        P = len(truth.positions)
        if self._hist.shape[1] != P:  # a new crowd: no tracks
            self._hist = np.zeros((c.window + 1, P, 2))
            self._length = np.zeros(P, dtype=int)
        if self.compiled:
            return self._sense_compiled(truth, eye, heading, statics)
        W1 = c.window + 1
        seen_mask = in_view(truth.positions, eye, heading, c, statics)
        seen = np.flatnonzero(seen_mask)
        measured = self._noisy(truth.positions[seen])
        self._slot = (self._slot + 1) % W1
        self._times[self._slot] = truth.time
        self._hist[self._slot, seen] = measured
        self._length = np.where(seen_mask, np.minimum(self._length + 1, W1), 0)
        n = self._length[seen]  # the samples of each seen person's track, this one included
        oldest = (self._slot - (n - 1)) % W1
        windows = n - 1
        dt = truth.time - self._times[oldest]
        vel = np.zeros((len(seen), 2))
        has = windows > 0
        vel[has] = (measured[has] - self._hist[oldest[has], seen[has]]) / dt[has, None]
        self.last = Sensed(truth.time, seen, measured, vel, truth.radii[seen].copy(), windows)
        return self.last

    def _sense_compiled(
        self, truth: CrowdTruth, eye: np.ndarray, heading: float, statics: tuple[Circle, ...]
    ) -> Sensed:
        """:meth:`sense` with the view and the tracks in numba: one call without noise, two with it (the noise
        drawn between them, as there)."""
        ck = _kernels()
        c = self.config
        occ_c, occ_r = self._occlusion(statics)
        eye = np.asarray(eye, dtype=float)
        if c.noise <= 0.0:  # nothing drawn: the view and the tracks in one call
            self._slot = (self._slot + 1) % (c.window + 1)
            seen, measured, vel, windows, radii = ck.view_track(
                truth.positions,
                truth.radii,
                eye,
                float(heading),
                c.range,
                c.fov,
                occ_c,
                occ_r,
                self._hist,
                self._times,
                self._length,
                self._slot,
                float(truth.time),
            )
            self.last = Sensed(truth.time, seen, measured, vel, radii, windows)
            return self.last
        seen = np.flatnonzero(ck.in_view(truth.positions, eye, float(heading), c.range, c.fov, occ_c, occ_r))
        measured = self._noisy(truth.positions[seen])
        self._slot = (self._slot + 1) % (c.window + 1)
        vel, windows = ck.track(self._hist, self._times, self._length, self._slot, float(truth.time), seen, measured)
        self.last = Sensed(truth.time, seen, measured, vel, truth.radii[seen].copy(), windows)
        return self.last

    def _occlusion(self, statics: tuple[Circle, ...]) -> tuple[np.ndarray, np.ndarray]:
        """The occluding discs' centres and radii for the kernels (kept while the statics are the same)."""
        if not (self.config.occlusion and statics):
            return _NO_DISCS, _NO_RADII
        occ = self._occluders
        if occ[0] is not statics:
            occ = self._occluders = (
                statics,
                np.array([o.center for o in statics], dtype=float).reshape(-1, 2),
                np.array([o.radius for o in statics], dtype=float),
            )
        return occ[1], occ[2]

    def _widening_table(self, model: MotionModel, T: float) -> tuple:
        """For a model without speed in its widening: ((model, noise, T), each track length's widening as a
        tuple, the same as an array (window + 1, 3)), kept while the model, noise and T are the same."""
        key = (model, self.config.noise, float(T))
        table = self._widenings
        if table is None or table[0] != key:
            ws_all = [widening(model, self.config.noise, w, T, 0.0) for w in range(self.config.window + 1)]
            table = self._widenings = (key, ws_all, np.array(ws_all, dtype=float).reshape(-1, 3))
        return table

    def sense_beliefs(
        self,
        truth: CrowdTruth,
        eye: np.ndarray,
        heading: float,
        statics: tuple[Circle, ...],
        model: MotionModel,
        T: float,
        prefix: ObstacleSet,
    ) -> tuple[ObstacleSet | PendingObstacles, ObstacleSet | PendingObstacles]:
        """:meth:`sense`, then (:meth:`belief_arrays`, ``ObstacleSet.join(prefix, beliefs)``): the sensed people
        and the filter's whole obstacle set, the prefix's obstacles (the statics and walls) first.

        On the kernels, without noise and for a model whose widening has no speed in it, one call
        (wpg_gym.compiled.crowd_kernels.perceive: the same sets, the same floats); otherwise the three in turn."""
        c = self.config
        if not (self.compiled and c.noise <= 0.0 and model.kind != "speed" and isinstance(prefix, ObstacleSet)):
            self.sense(truth, eye, heading, statics)
            beliefs = self.belief_arrays(model, T)
            return beliefs, ObstacleSet.join(prefix, beliefs)
        P = len(truth.positions)
        if self._hist.shape[1] != P:  # a new crowd: no tracks
            self._hist = np.zeros((c.window + 1, P, 2))
            self._length = np.zeros(P, dtype=int)
        occ_c, occ_r = self._occlusion(statics)
        table = self._widening_table(model, T)
        self._slot = (self._slot + 1) % (c.window + 1)
        stamp = float(truth.time)
        seen, measured, vel, windows, radii, arrays = _kernels().perceive(
            truth.positions,
            truth.radii,
            np.asarray(eye, dtype=float),
            float(heading),
            c.range,
            c.fov,
            occ_c,
            occ_r,
            self._hist,
            self._times,
            self._length,
            self._slot,
            stamp,
            table[2],
            *map(prefix.__dict__.__getitem__, ObstacleSet._FIELDS),
        )
        self.last = Sensed(truth.time, seen, measured, vel, radii, windows)
        K0 = len(prefix)
        own = [a[K0:] for a in arrays]  # the people's rows: the same floats belief_arrays makes
        center, ws = own[1], table[1]

        def persons() -> tuple[Person, ...]:
            S = len(seen)
            return tuple(
                map(
                    Person.trusted,
                    map(tuple, center.tolist()),
                    radii.tolist(),
                    map(tuple, vel.tolist()),
                    itertools.repeat(stamp, S),
                    [ws[w] for w in windows.tolist()],
                    seen.tolist(),
                )
            )

        beliefs = PendingObstacles(own, True, lambda: ObstacleSet._make(tuple(persons()), True, own))
        # ObstacleSet.join(prefix, beliefs), its arrays the kernel's
        plain = prefix.plain
        joined = PendingObstacles(
            arrays, plain, lambda: ObstacleSet._make((*prefix, *beliefs.objects()), plain, arrays)
        )
        return beliefs, joined

    def beliefs(self, model: MotionModel, T: float) -> ObstacleSet:
        """The last sensed people as the filter's obstacles: predicted at constant velocity, widened by ``model``.

        An :class:`~wpg_gym.obstacles.ObstacleSet` of :class:`~wpg_gym.obstacles.Person`, their fields also
        as arrays (the compiled engine and the model check read those)."""
        b = self.belief_arrays(model, T)
        return b.objects() if isinstance(b, PendingObstacles) else b

    def belief_arrays(self, model: MotionModel, T: float) -> ObstacleSet | PendingObstacles:
        """:meth:`beliefs`, pending: the arrays now, the Person objects made when first asked for."""
        s = self.last
        if s is None:
            return _NO_PEOPLE
        K = len(s.ids)
        noise = self.config.noise
        center = s.positions - s.time * s.velocities
        vels = s.velocities.tolist()
        stamp = float(s.time)
        if model.kind == "speed":  # one widening per track length and speed
            speeds = np.hypot(s.velocities[:, 0], s.velocities[:, 1]).tolist()
            windows = s.windows.tolist()
            rho: dict = {}
            ws = []
            for k in range(K):
                key = (windows[k], speeds[k])
                w = rho.get(key)
                if w is None:
                    w = rho[key] = widening(model, noise, windows[k], T, speeds[k])
                ws.append(w)
            rows = np.array(ws, dtype=float).reshape(K, 3)
        else:  # no speed in it: one widening per track length, kept while the model, noise and T are the same
            table = self._widening_table(model, T)
            ws = [table[1][w] for w in s.windows.tolist()]
            rows = table[2][s.windows]
        widen = np.empty((K, 4))
        widen[:, 0] = stamp
        widen[:, 1:] = rows
        speed = np.array([math.hypot(vx, vy) for vx, vy in vels], dtype=float).reshape(K)  # each Person's speed

        def persons() -> tuple[Person, ...]:
            return tuple(
                map(
                    Person.trusted,
                    map(tuple, center.tolist()),
                    s.radii.tolist(),
                    map(tuple, vels),
                    itertools.repeat(stamp, K),
                    ws,
                    s.ids.tolist(),
                )
            )

        return ObstacleSet.people(persons, center, s.velocities, s.radii, speed, widen, s.ids)  # pending


_NO_PEOPLE = ObstacleSet.people((), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros((0, 4)), ())
