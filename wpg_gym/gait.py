"""The gait: the stance sequence and the preview horizon built from it (§2).

Stances (names from the field):

- **DS**, double support: both feet on the ground; the support is the hull
  of both feet, approximated by the rectangle around their midpoint. The
  walk starts and ends in DS.
- **LSS / RSS**, single support on the left / right foot; the other foot
  swings.
- **TDS**, transitional double support: the short DS in which the swing
  foot lands. A TDS interval belongs to the stance that FOLLOWS it: its
  support and CoP bounds are the next stance's, so the CoP must reach the
  new foot by the end of the TDS.

The preview horizon is N intervals of T. Each interval has an *owner*
stance (itself, or the following one for a TDS) that gives its support.
Every change of owner after interval 0 starts a new *variable footstep*
P_j, expressed relative to the preceding support in its frame; some are
fixed (lb = ub) as in HuMoTo: the first SS after the first DS is the
standing foot, and the final DS centre sits beside the last SS foot.

Everything here is structure: it depends on the stance sequence and the
position in it, not on the feet or the CoM. The MPC adds p0 (the current
support position) when it forms the QP.

The gait reads a walk and a robot by their fields (:class:`WalkSpec`, :class:`StepLimits`:
:class:`~wpg_gym.config.WalkConfig` and :class:`~wpg_gym.config.RobotConfig` are such), and imports
nothing of :mod:`wpg_gym.config`, which checks hierarchies against the tasks built on this module.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Protocol

import numpy as np

from .caching import hash_once, memo, state_without_hash

__all__ = [
    "StanceType",
    "Stance",
    "Schedule",
    "walk_stances",
    "Horizon",
    "preview",
    "preview_covered",
    "structure_key",
    "Feet",
    "WalkSpec",
    "StepLimits",
]


class WalkSpec(Protocol):
    """What :func:`walk_stances` reads of a walk (:class:`~wpg_gym.config.WalkConfig`)."""

    @property
    def com_velocity(self) -> tuple[float, float]: ...
    @property
    def first_stance_velocity(self) -> tuple[float, float] | None: ...
    @property
    def num_steps(self) -> int: ...
    @property
    def theta_increment(self) -> float: ...
    @property
    def ss_duration(self) -> float: ...
    @property
    def tds_duration(self) -> float: ...
    @property
    def first_ds_duration(self) -> float: ...
    @property
    def last_ds_duration(self) -> float: ...
    @property
    def first_support(self) -> str: ...


class StepLimits(Protocol):
    """What the gait reads of a robot (:class:`~wpg_gym.config.RobotConfig`): the feet and the step box."""

    @property
    def foot_length(self) -> float: ...
    @property
    def foot_width(self) -> float: ...
    @property
    def feet_dist_default(self) -> float: ...
    @property
    def step_x_min(self) -> float: ...
    @property
    def step_x_max(self) -> float: ...
    @property
    def step_y_min(self) -> float: ...
    @property
    def step_y_max(self) -> float: ...


class StanceType(str, Enum):
    DS = "DS"
    TDS = "TDS"
    LSS = "LSS"
    RSS = "RSS"

    @property
    def is_ss(self) -> bool:
        return self in (StanceType.LSS, StanceType.RSS)


@dataclass(frozen=True)
class Stance:
    """One stance of the sequence.

    duration: in samples of T. velocity: reference CoM velocity in the
    support frame. yaw: orientation of the stance's support (SS: the foot;
    DS: the feet's mean). fixed: for a stance whose support is a fixed step,
    its offset from the preceding support in that support's frame. final:
    the last stance of a plan (the safety filter's plans end standing on the
    landed foot). hull: a DS whose CoP region is the hull of both feet
    (rows added by the DoubleSupportHull task; CoPBounds then only boxes it).
    """

    __hash__ = hash_once  # stances key the horizon memos: hashed once
    __getstate__ = state_without_hash

    type: StanceType
    duration: int
    velocity: tuple[float, float] = (0.0, 0.0)
    yaw: float = 0.0
    fixed: tuple[float, float] | None = None
    final: bool = False
    hull: bool = False  # a DS whose CoP region is the convex hull of both (fixed) feet


@dataclass
class Feet:
    """Poses (x, y, yaw) of both feet, in the world frame."""

    left: np.ndarray
    right: np.ndarray

    def copy(self) -> Feet:
        return Feet(self.left.copy(), self.right.copy())

    def midpoint(self) -> tuple[np.ndarray, float]:
        yaw = 0.5 * (self.left[2] + self.right[2])
        return 0.5 * (self.left[:2] + self.right[:2]), yaw

    def of(self, foot: str) -> np.ndarray:
        return self.left if foot == "left" else self.right


def _samples(d: float, T: float) -> int:
    return int(round(d / T))


def walk_stances(walk: WalkSpec, robot: StepLimits, T: float, initial_yaw: float = 0.0) -> list[Stance]:
    """The stance sequence of a walk, HuMoTo's wpg04 order.

    DS (first) → TDS → SS (fixed: the standing foot) → TDS → SS → … →
    TDS → DS (final, fixed beside the last SS foot). Each new SS foot has
    the other foot's yaw + theta_increment, except the first SS (the
    standing foot) and the final DS (the last foot's yaw).
    """
    half = robot.feet_dist_default / 2.0
    first_v = walk.first_stance_velocity if walk.first_stance_velocity is not None else walk.com_velocity
    stances = [Stance(StanceType.DS, _samples(walk.first_ds_duration, T), first_v, initial_yaw)]
    tds = _samples(walk.tds_duration, T)
    ss = _samples(walk.ss_duration, T)
    foot = walk.first_support
    yaw = initial_yaw
    for q in range(walk.num_steps):
        if q > 0:
            yaw = yaw + walk.theta_increment
        typ = StanceType.RSS if foot == "right" else StanceType.LSS
        fixed = (0.0, -half if foot == "right" else half) if q == 0 else None
        stances.append(Stance(StanceType.TDS, tds, walk.com_velocity, yaw))
        stances.append(Stance(typ, ss, walk.com_velocity, yaw, fixed))
        foot = "left" if foot == "right" else "right"
    last_side = half if stances[-1].type == StanceType.RSS else -half
    stances.append(Stance(StanceType.TDS, tds, (0.0, 0.0), yaw))
    stances.append(
        Stance(StanceType.DS, _samples(walk.last_ds_duration, T), (0.0, 0.0), yaw, (0.0, last_side), final=True)
    )
    return stances


@dataclass
class Horizon:
    """The structure of one preview: supports, steps, bounds, references.

    Arrays are per interval k = 0..N−1 (the interval [t_k, t_k + T]) or per
    variable step j = 1..M (index j−1).
    """

    N: int
    stance_index: np.ndarray  # (N,) stance each interval lies in, relative to the current one
    owner: np.ndarray  # (N,) stance each interval belongs to (a TDS: the next one), relative
    step_of: np.ndarray  # (N,) 0 = the current support, j = variable step j
    yaw: np.ndarray  # (N,) yaw of each interval's support
    cop_half: np.ndarray  # (N, 2) half-sizes of the CoP rectangle in the support frame
    vref_local: np.ndarray  # (N, 2) reference CoM velocity in the support frame
    is_ds: np.ndarray  # (N,) bool, support is a double support
    is_final: np.ndarray  # (N,) bool, interval belongs to a final stance
    is_hull: np.ndarray  # (N,) bool, interval's CoP region is the hull of both feet
    step_start: np.ndarray  # (M,) first interval of each variable step
    step_frame_yaw: np.ndarray  # (M,) yaw of the preceding support (frame of P_j)
    step_lb: np.ndarray  # (M, 2) relative bounds of P_j
    step_ub: np.ndarray  # (M, 2)
    step_fixed: np.ndarray  # (M,) bool
    step_foot: list[str] = field(default_factory=list)  # "left", "right" or "ds"
    step_owner: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))  # stance of P_j (relative)
    step_prev_owner: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))  # its preceding support
    yaw0: float = 0.0
    owner0: int = 0  # owner of interval 0, relative to the current stance (0, or 1 in a TDS)
    hull_intervals: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))  # where is_hull
    landing: int = -1  # the variable step that lands into a final stance (the filter's), or -1
    key: tuple = ()
    cache: dict = field(default_factory=dict)  # per-horizon memo of derived matrices (MPC-owned)

    @property
    def M(self) -> int:
        return len(self.step_start)

    @property
    def nvar(self) -> int:
        return 2 * self.N + 2 * self.M

    def signature(self) -> tuple:
        """What the condensed matrices and the Hessian depend on (computed once).

        preview() sets it from the skeleton and the covered stances' yaws.
        """
        if not self.key:
            self.key = (
                self.N,
                tuple(self.step_of.tolist()),
                tuple(np.round(self.yaw, 12).tolist()),
                tuple(np.round(self.step_frame_yaw, 12).tolist()),
            )
        return self.key

    def relative_signature(self) -> tuple:
        """The signature with the yaws taken relative to the first covered stance's."""
        v = self.cache.get("relsig")
        if v is None:
            if len(self.key) == 2 and isinstance(self.key[1], tuple):  # set by preview()
                y = self.key[1]
                v = (self.key[0], tuple(round(a - y[0], 12) for a in y))
            else:  # a horizon built by hand: rotate its arrays
                v = (
                    self.N,
                    tuple(self.step_of.tolist()),
                    tuple(np.round(self.yaw - self.yaw[0], 12).tolist()),
                    tuple(np.round(self.step_frame_yaw - self.yaw[0], 12).tolist()),
                )
            self.cache["relsig"] = v
        return v

    def rotation_signature(self) -> tuple:
        """What a Hessian of rotation-invariant objectives that do not read the feet's sides depends on.

        preview() sets it: the skeleton's shape (N, the stance each interval and each step frame takes its
        yaw from, the step starts, the landing step) and the relative yaws; a left and a right step of the
        same timing share it. For a horizon built by hand: the relative signature and the landing step.
        """
        v = self.cache.get("rotation")
        if v is None:
            shape = self.cache.get("shape")  # preview()'s: the skeleton's side-free shape
            if shape is None:
                v = (self.relative_signature(), self.landing)
            else:
                v = (shape, self.relative_signature()[1])
            self.cache["rotation"] = v
        return v

    def _memo(self, key: str, build):
        v = self.cache.get(key)
        if v is None:
            v = self.cache[key] = build()
        return v

    @property
    def vref(self) -> np.ndarray:
        """(N, 2) the reference CoM velocity in the world frame: R(θ_k)·vref_local[k]."""

        def build() -> np.ndarray:
            c, s, v = self.cos_yaw, self.sin_yaw, self.vref_local
            out = np.empty((self.N, 2))
            out[:, 0] = c * v[:, 0] - s * v[:, 1]
            out[:, 1] = s * v[:, 0] + c * v[:, 1]
            return out

        return self._memo("vref", build)

    @property
    def step_start_list(self) -> list[int]:
        return self._memo("starts", self.step_start.tolist)

    @property
    def cos_yaw(self) -> np.ndarray:
        return self._memo("cos", lambda: np.cos(self.yaw))

    @property
    def sin_yaw(self) -> np.ndarray:
        return self._memo("sin", lambda: np.sin(self.yaw))


def _owner(stances: list[Stance], i: int) -> int:
    if stances[i].type == StanceType.TDS:
        if i + 1 >= len(stances):
            raise ValueError("a TDS stance must be followed by another stance")
        return i + 1
    return i


def _support_kind(st: Stance) -> str:
    if st.type == StanceType.LSS:
        return "left"
    if st.type == StanceType.RSS:
        return "right"
    return "ds"


#: preview skeletons by pattern of stance types and durations
_SKELETONS = memo("gait.skeletons", 4096)
_SERIAL = [0]  # a unique number per skeleton built, part of the horizons' signatures


class Schedule:
    """A stance sequence with what every preview of it reads, gathered once.

    stances; patterns: per stance (type, duration, fixed?, final, hull), what
    the structure depends on (plain values: hashed in C); yaws (a list, and
    yaw_array the same as an array) and velocities (array): what its values
    depend on, sliced by each preview; keys: per stance every
    field, as a plain tuple (what a preview depends on: :func:`structure_key`
    slices it, hashed in C).
    """

    __slots__ = (
        "stances",
        "durations",
        "ends",
        "patterns",
        "yaws",
        "yaw_array",
        "velocities",
        "keys",
        "first_final",
        "_windows",
    )

    def __init__(self, stances: Sequence[Stance]) -> None:
        self.stances = list(stances)
        durations, patterns, yaws, velocities, keys = [], [], [], [], []
        for st in self.stances:  # one pass: a policy step builds a new schedule
            typ, d, fixed, yaw = st.type.value, st.duration, st.fixed, float(st.yaw)
            durations.append(d)
            patterns.append((typ, d, fixed is not None, st.final, st.hull))
            yaws.append(yaw)
            velocities.append(st.velocity)
            keys.append(
                (typ, d, tuple(st.velocity), st.yaw, None if fixed is None else tuple(fixed), st.final, st.hull)
            )
        self.durations = durations
        self.ends = list(itertools.accumulate(durations))  # ends[j]: samples up to the end of stance j
        self.patterns = tuple(patterns)
        self.yaws = yaws
        self.yaw_array = np.array(yaws, dtype=float)
        self.velocities = np.array(velocities, dtype=float).reshape(-1, 2)
        self.keys = tuple(keys)
        #: the index of the first final stance (a plan that ends standing), or None
        self.first_final = next((i for i, st in enumerate(self.stances) if st.final), None)
        #: per window of stances (index, end): what every preview over it reads (see _window)
        self._windows: dict[tuple[int, int], tuple] = {}

    def _window(self, index: int, end: int) -> tuple:
        """(patterns, yaws as a tuple, yaws as an array, velocities) of stances index..end−1, sliced once per
        window (a schedule's previews cover a few windows, one per elapsed sample)."""
        v = self._windows.get((index, end))
        if v is None:
            v = self._windows[(index, end)] = (
                self.patterns[index:end],
                tuple(self.yaws[index:end]),
                self.yaw_array[index:end],
                self.velocities[index:end],
            )
        return v

    def key_at(self, index: int, elapsed: int, end: int) -> tuple:
        """:func:`structure_key` with the end of the covered stances known."""
        return (elapsed, self.keys[index:end])

    def covered(self, index: int, elapsed: int, N: int) -> int | None:
        """The end (exclusive) of the stances a preview from (index, elapsed) reads (plus the one after,
        for a TDS owner); None when they cannot fill N intervals (the walk is over)."""
        start = self.ends[index - 1] if index else 0
        j = bisect.bisect_left(self.ends, start + N + elapsed, lo=index)  # the stance that fills the horizon
        n = len(self.ends)
        if j >= n:
            return None
        return min(j + 2, n)


def preview(stances: list[Stance] | Schedule, index: int, elapsed: int, N: int, robot: StepLimits) -> Horizon | None:
    """The preview horizon from stance ``index``, ``elapsed`` samples into it.

    Returns None when the stance sequence can no longer fill N intervals
    (the walk is over). The structure (which interval belongs to which
    stance, where steps start, bounds) is built once per pattern of stance
    types and durations and cached; yaws, velocities and fixed offsets are
    filled in per call.
    """
    sched = stances if isinstance(stances, Schedule) else Schedule(stances)
    end = sched.covered(index, elapsed, N)
    if end is None:
        return None
    return preview_covered(sched, index, elapsed, end, N, robot)


def preview_covered(sched: Schedule, index: int, elapsed: int, end: int, N: int, robot: StepLimits) -> Horizon:
    """:func:`preview` with the end of the covered stances known (``sched.covered(index, elapsed, N)``)."""
    w = sched._windows.get((index, end))
    pats, yaw_t, yaws, velocities = w if w is not None else sched._window(index, end)
    sk = _SKELETONS.get((N, elapsed, robot, pats), lambda: _skeleton(sched.stances[index:end], elapsed, N, robot))
    skc = sk.cache
    owner = sk.owner
    h = object.__new__(Horizon)  # a shallow copy: it shares the skeleton's structural arrays
    d = h.__dict__
    d.update(sk.__dict__)
    fixed = skc["fixed"]
    if fixed:
        step_lb, step_ub = sk.step_lb.copy(), sk.step_ub.copy()
        for jj in fixed:
            step_lb[jj] = step_ub[jj] = sched.stances[index + sk.step_owner[jj]].fixed
        d["step_lb"], d["step_ub"] = step_lb, step_ub
    d["yaw"] = yaws[owner]
    d["vref_local"] = velocities.take(owner, axis=0)  # velocities[owner], without fancy indexing's overhead
    d["step_frame_yaw"] = yaws[sk.step_prev_owner]
    d["yaw0"] = yaw_t[sk.owner0]
    serial = skc["serial"]
    d["key"] = (serial, yaw_t)
    #: shape: the skeleton's side-free shape, for Horizon.rotation_signature (made, with the relative yaws
    #: from key, when a Hessian is looked up: a cycle that takes a tail never needs them)
    d["cache"] = {"shape": skc["shape"]}
    return h


def _skeleton(covered: list[Stance], elapsed: int, N: int, robot: StepLimits) -> Horizon | None:
    """The structure of a preview over these stances, ``elapsed`` samples into the first.

    Which interval lies in (and belongs to) which stance, where the variable
    steps start and their boxes, the CoP boxes; the values (yaws, velocities,
    fixed offsets) are zeros: :func:`preview` fills them per call. None when
    the stances cannot fill N intervals.
    """
    runs: list[int] = []  # the stance of each run of intervals
    counts: list[int] = []
    filled, i, e = 0, 0, elapsed
    while filled < N:
        if i >= len(covered):
            return None
        take = min(covered[i].duration - e, N - filled)
        runs.append(i)
        counts.append(take)
        filled, i, e = filled + take, i + 1, 0
    stance_index = np.repeat(np.array(runs), counts)
    owner = np.repeat(np.array([_owner(covered, r) for r in runs]), counts)
    starts = (np.flatnonzero(owner[1:] != owner[:-1]) + 1).tolist()
    step_of = np.zeros(N, dtype=int)
    step_of[starts] = 1
    step_of = np.cumsum(step_of)
    lbs: list[tuple[float, float]] = []
    ubs: list[tuple[float, float]] = []
    fixed: list[bool] = []
    feet: list[str] = []
    for k in starts:
        st, prev = covered[owner[k]], covered[owner[k - 1]]
        kind = _support_kind(st)
        feet.append(kind)
        fixed.append(st.fixed is not None)
        if st.fixed is not None:  # filled per call by preview()
            lbs.append((0.0, 0.0))
            ubs.append((0.0, 0.0))
            continue
        # the reachable box relative to the preceding support
        y_lo, y_hi = robot.step_y_min, robot.step_y_max
        if _support_kind(prev) == "ds":
            y_lo, y_hi = y_lo - robot.feet_dist_default / 2, y_hi - robot.feet_dist_default / 2
        if kind == "left":
            lbs.append((robot.step_x_min, y_lo))
            ubs.append((robot.step_x_max, y_hi))
        elif kind == "right":
            lbs.append((robot.step_x_min, -y_hi))
            ubs.append((robot.step_x_max, -y_lo))
        else:
            raise ValueError("a free double-support step is not supported; give it a fixed offset")
    flags = np.array([(st.type == StanceType.DS, st.final, st.hull) for st in covered], dtype=bool)[owner]
    is_ds, is_final, is_hull = flags[:, 0], flags[:, 1], flags[:, 2]
    l2, w2 = robot.foot_length / 2.0, robot.foot_width / 2.0
    ds_w2 = (robot.foot_width + robot.feet_dist_default) / 2.0
    cop_half = np.where(is_ds[:, None], [[l2, ds_w2]], [[l2, w2]])
    # a hull DS is boxed loosely by CoPBounds (the hull rows bind): feet up to the step box apart
    # generous: the hull of two feet a whole step box apart, whatever their yaws
    reach = math.hypot(max(abs(robot.step_x_min), abs(robot.step_x_max)), robot.step_y_max)
    hull_half = [reach + l2 + w2, reach + l2 + w2]
    cop_half = np.where(is_hull[:, None], [hull_half], cop_half)
    M = len(starts)
    sk = Horizon(
        N=N,
        stance_index=stance_index,
        owner=owner,
        step_of=step_of,
        yaw=np.zeros(N),
        cop_half=cop_half,
        vref_local=np.zeros((N, 2)),
        is_ds=is_ds,
        is_final=is_final,
        is_hull=is_hull,
        step_start=np.array(starts, dtype=int),
        step_frame_yaw=np.zeros(M),
        step_lb=np.array(lbs, dtype=float).reshape(M, 2),
        step_ub=np.array(ubs, dtype=float).reshape(M, 2),
        step_fixed=np.array(fixed, dtype=bool),
        step_foot=feet,
        step_owner=owner[starts] if M else np.zeros(0, dtype=int),
        step_prev_owner=owner[np.array(starts, dtype=int) - 1] if M else np.zeros(0, dtype=int),
        yaw0=0.0,
        owner0=int(owner[0]),
        hull_intervals=np.flatnonzero(is_hull).astype(np.int64),
        landing=next((j for j in range(M) if is_final[starts[j]]), -1),
    )
    _SERIAL[0] += 1
    sk.cache["serial"] = _SERIAL[0]
    # what a Hessian of standard objectives depends on besides the relative yaws: which stance each
    # interval and each step frame takes its yaw from, where the steps start and which one lands (not
    # the feet's sides, so a left and a right step of the same timing share it)
    sk.cache["shape"] = (
        N,
        tuple(owner.tolist()),
        tuple(sk.step_prev_owner.tolist()),
        tuple(starts),
        sk.landing,
    )
    sk.cache["fixed"] = [j for j in range(M) if fixed[j]]
    return sk


def structure_key(stances: list[Stance] | Schedule, index: int, elapsed: int, N: int) -> tuple | None:
    """A key equal for every position whose preview has the same structure and values.

    The preview depends on the stances it covers (plus the one after, for
    a TDS owner) and the time elapsed in the first; in steady walking the
    key repeats once per step, so horizons and their matrices are reused.
    """
    sched = stances if isinstance(stances, Schedule) else Schedule(stances)
    end = sched.covered(index, elapsed, N)
    if end is None:
        return None
    return sched.key_at(index, elapsed, end)
