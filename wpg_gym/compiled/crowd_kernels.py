"""The crowd levels' per-cycle arithmetic in numba: the social force, the sensor's view and tracks, the model check.

References (numpy, kept as the readable definitions): :meth:`wpg_gym.crowd.people.Crowd._social_force`,
:func:`wpg_gym.crowd.sensing.in_view` and :meth:`~wpg_gym.crowd.sensing.Sensor.sense`,
:meth:`wpg_gym.crowd.audit.ModelCheck.check`; ``tests/test_crowd_kernels.py`` compares each pair on
random inputs and the crowd levels' rollouts. Each kernel takes plain arrays and floats, so a call costs
microseconds where the numpy reference makes some thirty small array operations per cycle.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "social_force",
    "in_view",
    "track",
    "model_inside",
    "goal_events",
    "contacts",
    "model_cycle",
    "view_track",
    "py_hypot",
    "perceive",
    "rows_f32",
    "engine_advance",
]


@njit(cache=True, nogil=True)
def social_force(
    pos: np.ndarray,
    vel: np.ndarray,
    radii: np.ndarray,
    goals: np.ndarray,
    speeds: np.ndarray,
    accel: np.ndarray,
    idx: np.ndarray,
    sees: np.ndarray,
    robot: np.ndarray,
    robot_reach: float,
    robot_in: bool,
    static_c: np.ndarray,
    static_r: np.ndarray,
    wall_p: np.ndarray,
    wall_n: np.ndarray,
    dt: float,
    A: float,
    B: float,
    lam: float,
    AW: float,
    BW: float,
    tau: float,
    max_factor: float,
) -> np.ndarray:
    """The new velocities (k, 2) of the social-force people idx (k,): Helbing and Molnár's forces over dt.

    robot_in: the robot (at ``robot``, of radius ``robot_reach``) is a neighbour for the people whose
    ``sees`` is True. A person without a goal (NaN) has no drive and slows to a stop."""
    k = idx.shape[0]
    P = pos.shape[0]
    out = np.empty((k, 2))
    for a in range(k):
        i = idx[a]
        px, py = pos[i, 0], pos[i, 1]
        vx, vy = vel[i, 0], vel[i, 1]
        tx, ty = goals[i, 0] - px, goals[i, 1] - py
        if math.isnan(tx) or math.isnan(ty):
            tx = ty = 0.0
        d = math.hypot(tx, ty)
        if d > 1e-9:
            s = speeds[i] * min(1.0, d / 0.5) / max(d, 1e-9)
        else:
            s = 0.0
        fx, fy = (tx * s - vx) / tau, (ty * s - vy) / tau
        hv = max(math.hypot(vx, vy), 1e-9)
        hx, hy = vx / hv, vy / hv
        ri = radii[i]
        n_others = P + 1 if robot_in else P
        for j in range(n_others):
            if j < P:
                if j == i:
                    continue
                ox, oy, orad = pos[j, 0], pos[j, 1], radii[j]
            else:
                if not sees[a]:
                    continue
                ox, oy, orad = robot[0], robot[1], robot_reach
            dx, dy = px - ox, py - oy
            dist = math.hypot(dx, dy)
            m = max(dist, 1e-9)
            nx, ny = dx / m, dy / m
            mag = A * math.exp((ri + orad - dist) / B)
            cos_phi = -(hx * nx + hy * ny)
            w = mag * (lam + (1.0 - lam) * 0.5 * (1.0 + cos_phi))
            fx += w * nx
            fy += w * ny
        for s_ in range(static_r.shape[0]):
            dx, dy = px - static_c[s_, 0], py - static_c[s_, 1]
            dd = math.hypot(dx, dy)
            mag = AW * math.exp((ri + static_r[s_] - dd) / BW) / max(dd, 1e-9)
            fx += mag * dx
            fy += mag * dy
        for w_ in range(wall_n.shape[0]):
            dd = (px - wall_p[w_, 0]) * wall_n[w_, 0] + (py - wall_p[w_, 1]) * wall_n[w_, 1]
            mag = AW * math.exp((ri - dd) / BW)
            fx += mag * wall_n[w_, 0]
            fy += mag * wall_n[w_, 1]
        dvx, dvy = dt * fx, dt * fy
        lim = accel[i] * dt
        n = math.hypot(dvx, dvy)
        if n > lim:
            c = lim / max(n, 1e-300)
            dvx *= c
            dvy *= c
        nvx, nvy = vx + dvx, vy + dvy
        sp = math.hypot(nvx, nvy)
        cap = max_factor * speeds[i]
        if sp > cap:
            c = cap / max(sp, 1e-12)
            nvx *= c
            nvy *= c
        out[a, 0] = nvx
        out[a, 1] = nvy
    return out


@njit(cache=True, nogil=True)
def in_view(
    points: np.ndarray,
    eye: np.ndarray,
    heading: float,
    rng: float,
    fov: float,
    occ_c: np.ndarray,
    occ_r: np.ndarray,
) -> np.ndarray:
    """Which points (P, 2) are within rng of eye, inside the fov (rad, 2π: all) about heading, and not
    hidden behind a disc (occ_c, occ_r: empty without occlusion)."""
    P = points.shape[0]
    seen = np.zeros(P, dtype=np.bool_)
    narrow = fov < 2.0 * math.pi
    for p in range(P):
        dx, dy = points[p, 0] - eye[0], points[p, 1] - eye[1]
        dist = math.hypot(dx, dy)
        if not dist <= rng:
            continue
        if narrow:
            ang = math.atan2(dy, dx) - heading
            ang = (ang + math.pi) % (2.0 * math.pi) - math.pi
            if not abs(ang) <= 0.5 * fov:
                continue
        hidden = False
        for c in range(occ_r.shape[0]):
            qx, qy = occ_c[c, 0] - eye[0], occ_c[c, 1] - eye[1]
            s = (dx * qx + dy * qy) / max(dist * dist, 1e-12)
            s = min(max(s, 0.0), 1.0)
            gap = math.hypot(s * dx - qx, s * dy - qy)
            if gap < occ_r[c] and math.hypot(qx, qy) < dist:
                hidden = True
                break
        seen[p] = not hidden
    return seen


@njit(cache=True, nogil=True)
def track(
    hist: np.ndarray,
    times: np.ndarray,
    length: np.ndarray,
    slot: int,
    time: float,
    seen: np.ndarray,
    measured: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Extend the tracks in place at ``slot`` (the ring's new newest, at ``time``) with the measured
    positions of the seen people (indices, in order); forget the others. Returns (velocities (S, 2), the
    cycles each was estimated over (S,))."""
    W1 = hist.shape[0]
    times[slot] = time
    S = seen.shape[0]
    P = length.shape[0]
    is_seen = np.zeros(P, dtype=np.bool_)
    for s in range(S):
        is_seen[seen[s]] = True
        hist[slot, seen[s], 0] = measured[s, 0]
        hist[slot, seen[s], 1] = measured[s, 1]
    for p in range(P):
        length[p] = min(length[p] + 1, W1) if is_seen[p] else 0
    vel = np.zeros((S, 2))
    windows = np.zeros(S, dtype=np.int64)
    for s in range(S):
        n = length[seen[s]]
        windows[s] = n - 1
        if n > 1:
            old = (slot - (n - 1)) % W1
            dt = time - times[old]
            vel[s, 0] = (measured[s, 0] - hist[old, seen[s], 0]) / dt
            vel[s, 1] = (measured[s, 1] - hist[old, seen[s], 1]) / dt
    return vel, windows


@njit(cache=True, nogil=True)
def model_inside(rows: np.ndarray, t: float, positions: np.ndarray, tol: float) -> np.ndarray:
    """Who (P,) lies inside every live prediction rows (R, P, 8: centre, velocity, ρ₀ ρ₁ ρ₂, stamp) at t
    (a NaN row predicts nothing and is passed)."""
    R, P = rows.shape[0], rows.shape[1]
    inside = np.ones(P, dtype=np.bool_)
    for r in range(R):
        for p in range(P):
            if not inside[p]:
                continue
            w = rows[r, p]
            mx, my = w[0] + t * w[2], w[1] + t * w[3]
            tau = max(t - w[7], 0.0)
            rho = w[4] + tau * (w[5] + tau * w[6])
            if math.hypot(positions[p, 0] - mx, positions[p, 1] - my) > rho + tol:
                inside[p] = False
    return inside


@njit(cache=True, nogil=True)
def goal_events(
    positions: np.ndarray,
    goals: np.ndarray,
    tasked: np.ndarray,
    tol: float,
    draws: np.ndarray,
    rates: np.ndarray,
    dt: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(arrived, regoal): the indices of the tasked people within tol of their goal (NaN: none), and of the
    tasked people with a goal whose draw (draws (P,), or empty: none) is below rate·dt (a random change)."""
    P = positions.shape[0]
    arrived = np.empty(P, dtype=np.int64)
    regoal = np.empty(P, dtype=np.int64)
    na = nr = 0
    drawn = draws.shape[0] == P
    for p in range(P):
        if not tasked[p]:
            continue
        if math.hypot(positions[p, 0] - goals[p, 0], positions[p, 1] - goals[p, 1]) < tol:
            arrived[na] = p
            na += 1
        if drawn and draws[p] < rates[p] * dt and not math.isnan(goals[p, 0]):
            regoal[nr] = p
            nr += 1
    return arrived[:na], regoal[:nr]


@njit(cache=True, nogil=True)
def contacts(
    times: np.ndarray,
    tt: np.ndarray,
    pos: np.ndarray,
    vel: np.ndarray,
    T: float,
    starts: np.ndarray,
    ends: np.ndarray,
    required: np.ndarray,
    rest_speed: float,
    tol: float,
) -> tuple:
    """:func:`wpg_gym.crowd.audit.crowd_contacts` on its substep path (tt (n, S), pos, vel (n, S, 2)): per
    person the least clearance, contact, contact while moving, the first cycle of a contact (−1: none), and
    the largest CoM speed at a contact; each clearance computed as there (the same floats)."""
    n, S = tt.shape[0], tt.shape[1]
    P = starts.shape[1]
    mn = np.full(P, np.inf)
    contact = np.zeros(P, dtype=np.bool_)
    moving = np.zeros(P, dtype=np.bool_)
    first = np.full(P, -1, dtype=np.int64)
    vmax = -np.inf
    for c in range(n):
        for q in range(S):
            frac = (tt[c, q] - times[c]) / T
            speed = math.hypot(vel[c, q, 0], vel[c, q, 1])
            for p in range(P):
                mx = starts[c, p, 0] + frac * (ends[c, p, 0] - starts[c, p, 0])
                my = starts[c, p, 1] + frac * (ends[c, p, 1] - starts[c, p, 1])
                cl = math.hypot(pos[c, q, 0] - mx, pos[c, q, 1] - my) - required[p]
                if cl < mn[p]:
                    mn[p] = cl
                if cl < -tol:
                    if not contact[p]:
                        first[p] = c
                    contact[p] = True
                    if speed >= rest_speed:
                        moving[p] = True
                    if speed > vmax:
                        vmax = speed
    return mn, contact, moving, first, vmax


@njit(cache=True, nogil=True)
def model_cycle(
    buf: np.ndarray,
    tbuf: np.ndarray,
    lo: int,
    hi: int,
    t: float,
    positions: np.ndarray,
    tol: float,
    memory: float,
    ident: np.ndarray,
    center: np.ndarray,
    velocity: np.ndarray,
    widen: np.ndarray,
    last_outside: np.ndarray,
) -> tuple:
    """:meth:`wpg_gym.crowd.audit.ModelCheck.check` at t, then ``record`` of the new predictions at t, on the
    check's buffer of rows [lo, hi) (buf (C, P, 8), their times tbuf (C,); hi < C): who is inside (P,), and
    the new (lo, hi). last_outside is updated in place."""
    P = positions.shape[0]
    if hi > lo:
        inside = model_inside(buf[lo:hi], t, positions, tol)
        for p in range(P):
            if not inside[p]:
                last_outside[p] = t
    else:
        inside = np.ones(P, dtype=np.bool_)
    # the live rows: those of the last memory seconds, kept in order at the front of the buffer when it is full
    keep = t - memory - 1e-9
    n = 0
    for r in range(lo, hi):
        if tbuf[r] >= keep:
            n += 1
    start = hi - n
    suffix = True
    for r in range(start, hi):
        if not tbuf[r] >= keep:
            suffix = False
    if suffix:
        lo = start
    else:  # times out of order: the live ones, in order
        q = lo
        for r in range(lo, hi):
            if tbuf[r] >= keep:
                buf[q] = buf[r]
                tbuf[q] = tbuf[r]
                q += 1
        hi = q
    row = buf[hi]
    row[:] = np.nan
    sensed = np.zeros(P, dtype=np.bool_)
    for k in range(ident.shape[0]):
        p = ident[k]
        if 0 <= p < P:
            row[p, 0], row[p, 1] = center[k, 0], center[k, 1]
            row[p, 2], row[p, 3] = velocity[k, 0], velocity[k, 1]
            row[p, 4], row[p, 5], row[p, 6] = widen[k, 1], widen[k, 2], widen[k, 3]
            row[p, 7] = widen[k, 0]
            sensed[p] = True
    for p in range(P):
        if not sensed[p]:
            last_outside[p] = t
    tbuf[hi] = t
    return inside, lo, hi + 1


@njit(cache=True, nogil=True)
def view_track(
    points: np.ndarray,
    radii: np.ndarray,
    eye: np.ndarray,
    heading: float,
    rng: float,
    fov: float,
    occ_c: np.ndarray,
    occ_r: np.ndarray,
    hist: np.ndarray,
    times: np.ndarray,
    length: np.ndarray,
    slot: int,
    time: float,
) -> tuple:
    """:func:`in_view` then :func:`track` of the seen points as measured (a sensor without noise): (seen
    indices (S,), their positions (S, 2), velocities (S, 2), windows (S,), radii (S,))."""
    mask = in_view(points, eye, heading, rng, fov, occ_c, occ_r)
    seen = np.flatnonzero(mask)
    S = seen.shape[0]
    measured = np.empty((S, 2))
    r = np.empty(S)
    for s in range(S):
        measured[s, 0], measured[s, 1] = points[seen[s], 0], points[seen[s], 1]
        r[s] = radii[seen[s]]
    vel, windows = track(hist, times, length, slot, time, seen, measured)
    return seen, measured, vel, windows, r


@njit(cache=True, nogil=True, inline="always")
def _square(x: float) -> tuple[float, float]:
    """x·x as an unevaluated sum (hi, lo), exactly (Veltkamp–Dekker splitting)."""
    t = x * 134217729.0  # 2**27 + 1
    hi = t - (t - x)
    lo = x - hi
    p = hi * hi
    q = hi * lo + lo * hi
    z = p + q
    return z, p - z + q + lo * lo


@njit(cache=True, nogil=True)
def py_hypot(x: float, y: float) -> float:
    """Python's ``math.hypot(x, y)``, bit for bit (CPython's ``vector_norm``: lossless scaling, exact squares,
    compensated sums, a corrected square root), which libm's ``hypot`` (numba's ``math.hypot``) is not: they
    differ in the last bit for about one pair in 200. A Person's ``speed`` is Python's."""
    x, y = abs(x), abs(y)
    if math.isinf(x) or math.isinf(y):
        return math.inf
    if math.isnan(x) or math.isnan(y):
        return math.nan
    mx = x if x > y else y
    if mx == 0.0:
        return mx
    e = math.frexp(mx)[1]
    if e < -1023:  # subnormal: scaled up to normal numbers first, as CPython does
        tiny = 2.2250738585072014e-308
        return tiny * py_hypot(x / tiny, y / tiny)
    scale = math.ldexp(1.0, -e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (x * scale, y * scale):
        hi, lo = _square(v)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _square(h)
    hi, lo = -hi, -lo
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    r = csum - 1.0 + (frac1 + frac2)
    h += r / (2.0 * h)
    return h / scale


@njit(cache=True, nogil=True)
def perceive(
    points: np.ndarray,
    radii: np.ndarray,
    eye: np.ndarray,
    heading: float,
    rng: float,
    fov: float,
    occ_c: np.ndarray,
    occ_r: np.ndarray,
    hist: np.ndarray,
    times: np.ndarray,
    length: np.ndarray,
    slot: int,
    time: float,
    table: np.ndarray,
    pre_kind: np.ndarray,
    pre_center: np.ndarray,
    pre_velocity: np.ndarray,
    pre_normal: np.ndarray,
    pre_radius: np.ndarray,
    pre_speed: np.ndarray,
    pre_widen: np.ndarray,
    pre_ident: np.ndarray,
    pre_person: np.ndarray,
) -> tuple:
    """:func:`view_track` (a sensor without noise), then the sensed people as the filter's obstacle arrays
    after the ``pre_`` ones (the statics and walls): :meth:`wpg_gym.crowd.sensing.Sensor.belief_arrays` for a
    model whose widening depends on the track's length only (``table`` (window + 1, 3): each length's
    (ρ₀, ρ₁, ρ₂)) and the arrays of :meth:`wpg_gym.obstacles.ObstacleSet.join`, in one call and with the
    same floats.

    Returns (seen (S,), measured (S, 2), velocities (S, 2), windows (S,), radii (S,)) and the joined set's
    arrays (kind, center, velocity, normal, radius, speed, widen, ident, person: ObstacleSet._FIELDS), the
    people's rows last."""
    seen, measured, vel, windows, r = view_track(
        points, radii, eye, heading, rng, fov, occ_c, occ_r, hist, times, length, slot, time
    )
    S = seen.shape[0]
    K0 = pre_kind.shape[0]
    K = K0 + S
    kind = np.zeros(K, dtype=np.int64)
    center = np.empty((K, 2))
    velocity = np.empty((K, 2))
    normal = np.zeros((K, 2))
    radius = np.empty(K)
    speed = np.empty(K)
    widen = np.empty((K, 4))
    ident = np.empty(K, dtype=np.int64)
    person = np.ones(K, dtype=np.bool_)
    for k in range(K0):
        kind[k] = pre_kind[k]
        center[k, 0], center[k, 1] = pre_center[k, 0], pre_center[k, 1]
        velocity[k, 0], velocity[k, 1] = pre_velocity[k, 0], pre_velocity[k, 1]
        normal[k, 0], normal[k, 1] = pre_normal[k, 0], pre_normal[k, 1]
        radius[k] = pre_radius[k]
        speed[k] = pre_speed[k]
        for c in range(4):
            widen[k, c] = pre_widen[k, c]
        ident[k] = pre_ident[k]
        person[k] = pre_person[k]
    for s in range(S):
        k = K0 + s
        vx, vy = vel[s, 0], vel[s, 1]
        center[k, 0] = measured[s, 0] - time * vx
        center[k, 1] = measured[s, 1] - time * vy
        velocity[k, 0], velocity[k, 1] = vx, vy
        radius[k] = r[s]
        speed[k] = py_hypot(vx, vy)
        widen[k, 0] = time
        for c in range(3):
            widen[k, c + 1] = table[windows[s], c]
        ident[k] = seen[s]
    return seen, measured, vel, windows, r, (kind, center, velocity, normal, radius, speed, widen, ident, person)


@njit(cache=True, nogil=True)
def rows_f32(a: np.ndarray, b: np.ndarray, idx: np.ndarray, out_a: np.ndarray, out_b: np.ndarray) -> None:
    """out_a[k] = a[idx[k]] and out_b[k] = b[idx[k]], cast to float32 (out_a, out_b (K, 2) float32): the rows
    navground is given, as ``a[idx].astype(np.float32)`` casts them."""
    for k in range(idx.shape[0]):
        i = idx[k]
        out_a[k, 0], out_a[k, 1] = a[i, 0], a[i, 1]
        out_b[k, 0], out_b[k, 1] = b[i, 0], b[i, 1]


@njit(cache=True, nogil=True)
def engine_advance(
    positions: np.ndarray,
    velocities: np.ndarray,
    new_v: np.ndarray,
    v: np.ndarray,
    idx: np.ndarray,
    accel: np.ndarray,
    dt: float,
    bounded: bool,
    pos32: np.ndarray,
) -> tuple:
    """After navground's step (:meth:`wpg_gym.crowd.people.Crowd.step`): the engine people idx (K,) take
    navground's velocities v (K, 2), each change from ``velocities`` clamped to accel·dt when ``bounded``
    (v updated in place), into new_v (P, 2) (in place); every person moves by dt·new_v. Returns the new
    positions (P, 2) and which of the K were clamped; pos32 (K, 2) float32 gets the engine people's new
    positions, cast as navground holds them. The same floats as the numpy there."""
    K = idx.shape[0]
    over = np.empty(K, dtype=np.int64)
    n_over = 0
    for k in range(K):
        i = idx[k]
        vx, vy = v[k, 0], v[k, 1]
        if bounded:
            dvx, dvy = vx - velocities[i, 0], vy - velocities[i, 1]
            n = math.hypot(dvx, dvy)
            lim = accel[i] * dt
            if n > lim:
                c = lim / n
                vx, vy = velocities[i, 0] + dvx * c, velocities[i, 1] + dvy * c
                v[k, 0], v[k, 1] = vx, vy
                over[n_over] = k
                n_over += 1
        new_v[i, 0], new_v[i, 1] = vx, vy
    P = positions.shape[0]
    out = np.empty((P, 2))
    for p in range(P):
        out[p, 0] = positions[p, 0] + dt * new_v[p, 0]
        out[p, 1] = positions[p, 1] + dt * new_v[p, 1]
    for k in range(K):
        pos32[k, 0], pos32[k, 1] = out[idx[k], 0], out[idx[k], 1]
    return out, over[:n_over]
