"""The compiled cycle's arithmetic: numba kernels, arrays in and arrays out.

Each kernel computes, with explicit loops, exactly what the numpy reference
path computes with task objects (``wpg_gym.condensing``, ``wpg_gym.tasks``,
``wpg_gym.avoidance``, ``wpg_gym.forming``, ``wpg_gym.plan``); the tests
compare them on identical inputs. :func:`form_cycle` is the one call per
cycle: offsets, condensing, the Hessian by 2×2 rotations, the gradient, the
merged bounds and every hard row. :func:`plan_of` turns a solution into the
plan.

Conventions are the numpy path's: X = [Z; P] with Z (2N) and P (2M)
interleaved (x, y); rows of S interleaved [x₁, y₁, x₂, y₂, …].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["condense", "offsets", "hessian", "form_cycle", "far_rows_hold", "plan_of", "lazy_ok", "violation", "accept"]

_CACHE = True  # numba's on-disk cache (see wpg_gym.compiled for where it lives)


@njit(cache=_CACHE)
def offsets(K: np.ndarray, c0: np.ndarray, p0: np.ndarray, N: int) -> np.ndarray:
    """s_p, s_v, s_a, s_ż stacked (4 × 2N) from ĉ₀ (6) and p0 (2): K @ [[c0x, c0y], [p0x, p0y]]."""
    s = np.empty((4, 2 * N))
    for r in range(4 * N):
        blk, k = r // N, r % N
        vx = K[r, 0] * c0[0] + K[r, 1] * c0[1] + K[r, 2] * c0[2] + K[r, 3] * p0[0]
        vy = K[r, 0] * c0[3] + K[r, 1] * c0[4] + K[r, 2] * c0[5] + K[r, 3] * p0[1]
        s[blk, 2 * k] = vx
        s[blk, 2 * k + 1] = vy
    return s


@njit(cache=_CACHE)
def condense(
    U: np.ndarray, CU: np.ndarray, yaw: np.ndarray, step_start: np.ndarray, frame_yaw: np.ndarray, S: np.ndarray
) -> None:
    """S (3·2N × n) = kron(U, I2)·Mz for the CoM positions, velocities, accelerations, block by block.

    (U (4, N, N) per axis: p, v, a, ż; CU its reverse cumsums; the CoP
    velocities need no S: the gradient goes through the CoPs.)

    A Z_k column pair of row block i is U[i, k]·R(θ_k); a P_j pair is
    CU[i, s_j]·R(φ_j) (the response to a step from s_j on). U is lower
    triangular (a CoP acts on later samples only): S must come zeroed, and
    only its lower part is written.
    """
    N = yaw.shape[0]
    M = step_start.shape[0]
    c, s, cf, sf = np.cos(yaw), np.sin(yaw), np.cos(frame_yaw), np.sin(frame_yaw)
    for b in range(3):
        for i in range(N):
            rx = b * 2 * N + 2 * i
            for k in range(i + 1):
                u = U[b, i, k]
                S[rx, 2 * k] = u * c[k]
                S[rx, 2 * k + 1] = -u * s[k]
                S[rx + 1, 2 * k] = u * s[k]
                S[rx + 1, 2 * k + 1] = u * c[k]
            for j in range(M):
                if step_start[j] > i:
                    break
                u = CU[b, i, step_start[j]]
                col = 2 * N + 2 * j
                S[rx, col] = u * cf[j]
                S[rx, col + 1] = -u * sf[j]
                S[rx + 1, col] = u * sf[j]
                S[rx + 1, col + 1] = u * cf[j]


@njit(cache=_CACHE)
def _rot_blocks(H: np.ndarray, r: int, c: int, g: float, ca: float, sa: float) -> None:
    """H[r:r+2, c:c+2] = g·R(a) and its transpose at H[c:c+2, r:r+2], with (ca, sa) = (cos a, sin a)."""
    H[r, c] = g * ca
    H[r, c + 1] = -g * sa
    H[r + 1, c] = g * sa
    H[r + 1, c + 1] = g * ca
    H[c, r] = g * ca
    H[c + 1, r] = -g * sa
    H[c, r + 1] = g * sa
    H[c + 1, r + 1] = g * ca


@njit(cache=_CACHE)
def hessian(
    G: np.ndarray,
    C: np.ndarray,
    D: np.ndarray,
    yaw: np.ndarray,
    step_start: np.ndarray,
    frame_yaw: np.ndarray,
    w_z: float,
    landing: int,
    w_p: float,
    H: np.ndarray,
) -> None:
    """H = Mzᵀ (G ⊗ I2) Mz + w_z·I on Z + w_p·I on the landing step, by 2×2 rotations of yaw differences.

    G (N × N) is the per-axis Hessian of the objectives on the CoPs (Σ w·UᵀU),
    C its reverse cumulative sums over columns, D over rows of C: the Z-Z block
    (k, l) is G[k, l]·R(θ_l − θ_k), the Z-P block (k, j) C[k, s_j]·R(φ_j − θ_k),
    the P-P block (i, j) D[s_i, s_j]·R(φ_j − φ_i). H is symmetric: each block
    is written with its transpose.
    """
    N = yaw.shape[0]
    M = step_start.shape[0]
    c, s, cf, sf = np.cos(yaw), np.sin(yaw), np.cos(frame_yaw), np.sin(frame_yaw)
    for k in range(N):
        for l in range(k, N):  # R(θ_l − θ_k)
            _rot_blocks(H, 2 * k, 2 * l, G[k, l], c[l] * c[k] + s[l] * s[k], s[l] * c[k] - c[l] * s[k])
        for j in range(M):  # R(φ_j − θ_k)
            _rot_blocks(
                H, 2 * k, 2 * N + 2 * j, C[k, step_start[j]], cf[j] * c[k] + sf[j] * s[k], sf[j] * c[k] - cf[j] * s[k]
            )
    for i in range(M):
        for j in range(i, M):  # R(φ_j − φ_i)
            _rot_blocks(
                H,
                2 * N + 2 * i,
                2 * N + 2 * j,
                D[step_start[i], step_start[j]],
                cf[j] * cf[i] + sf[j] * sf[i],
                sf[j] * cf[i] - cf[j] * sf[i],
            )
    for k in range(2 * N):
        H[k, k] += w_z
    if landing >= 0:
        H[2 * N + 2 * landing, 2 * N + 2 * landing] += w_p
        H[2 * N + 2 * landing + 1, 2 * N + 2 * landing + 1] += w_p


@njit(cache=_CACHE)
def _gradient(
    U: np.ndarray,
    CU: np.ndarray,
    yaw: np.ndarray,
    step_start: np.ndarray,
    frame_yaw: np.ndarray,
    s: np.ndarray,
    vref: np.ndarray,
    w_v: float,
    w_zd: float,
    landing: int,
    proposal: np.ndarray,
    has_proposal: bool,
    w_p: float,
    g: np.ndarray,
) -> None:
    """g = −w_v S_vᵀ(v_ref − s_v) + w_ż S_żᵀ s_ż − w_p·(proposal on the landing step), through the CoPs.

    vref (N, 2): the reference CoM velocity of each interval in its support's frame.

    With S = kron(U, I2)·Mz: q = −w_v U_vᵀ(v_ref − s_v) + w_ż O_uᵀ s_ż per axis
    (one entry per interval), then g_Z,k = R(θ_k)ᵀ q_k and g_P,j = R(φ_j)ᵀ Σ_{k ≥ s_j} q_k.
    """
    N = yaw.shape[0]
    M = step_start.shape[0]
    N2 = 2 * N
    q = np.zeros((N, 2))
    vw = np.empty(N2)  # v_ref in the world frame: R(θ_i)·v_ref,local
    for i in range(N):
        ci, si = math.cos(yaw[i]), math.sin(yaw[i])
        vw[2 * i] = ci * vref[i, 0] - si * vref[i, 1]
        vw[2 * i + 1] = si * vref[i, 0] + ci * vref[i, 1]
    for i in range(N):  # U is lower triangular: sample i responds to intervals k ≤ i
        for a in range(2):
            bv = w_v * (vw[2 * i + a] - s[1, 2 * i + a])
            bz = w_zd * s[3, 2 * i + a]
            for k in range(i + 1):
                q[k, a] += -bv * U[1, i, k] + bz * U[3, i, k]
    for k in range(N):
        ck, sk = math.cos(yaw[k]), math.sin(yaw[k])
        g[2 * k] = ck * q[k, 0] + sk * q[k, 1]
        g[2 * k + 1] = -sk * q[k, 0] + ck * q[k, 1]
    for j in range(M):
        qx, qy = 0.0, 0.0
        for k in range(step_start[j], N):
            qx += q[k, 0]
            qy += q[k, 1]
        cj, sj = math.cos(frame_yaw[j]), math.sin(frame_yaw[j])
        g[N2 + 2 * j] = cj * qx + sj * qy
        g[N2 + 2 * j + 1] = -sj * qx + cj * qy
    if landing >= 0 and has_proposal:
        g[N2 + 2 * landing] -= w_p * proposal[0]
        g[N2 + 2 * landing + 1] -= w_p * proposal[1]


@njit(cache=_CACHE)
def _reference(
    plan_com: np.ndarray, has_plan: bool, off: int, c0: np.ndarray, N: int, w: float, ref: np.ndarray, xi: np.ndarray
) -> None:
    """The reference CoM positions (N, 2) and capture point ξ_N (see avoidance.reference_positions)."""
    if not has_plan:
        for k in range(N):
            ref[k, 0] = c0[0]
            ref[k, 1] = c0[3]
        xi[0] = c0[0] + c0[1] / w
        xi[1] = c0[3] + c0[4] / w
        return
    L = plan_com.shape[0]
    for k in range(N):
        q = min(k + off, L - 1)
        ref[k, 0] = plan_com[q, 0]
        ref[k, 1] = plan_com[q, 3]
    last = min(N - 1 + off, L - 1)
    xi[0] = plan_com[last, 0] + plan_com[last, 1] / w
    xi[1] = plan_com[last, 3] + plan_com[last, 4] / w


@njit(cache=_CACHE)
def _unit(x: float, y: float, fx: float, fy: float) -> tuple:
    d = math.sqrt(x * x + y * y)
    if d > 1e-12:
        return x / d, y / d
    return fx, fy


@njit(cache=_CACHE)
def _obstacle_rows(
    S: np.ndarray,
    s: np.ndarray,
    w: float,
    time: float,
    T: float,
    ref: np.ndarray,
    xi_ref: np.ndarray,
    obs: tuple,
    opts: tuple,
    A: np.ndarray,
    lb: np.ndarray,
    near: np.ndarray,
) -> int:
    """Every obstacle's linearised rows (avoidance.CollisionAvoidance.form), written to A / lb.

    Per obstacle i, rows i·R .. i·R + R − 1 with R = N (+1 with the
    capture-point row); then, after all K obstacles, the path rows of the
    moving circles (their count is returned). near[i]: obstacle i is
    within the screening distance (its rows are not lazy).
    """
    K, N = obs[0].shape[0], ref.shape[0]
    nrm = np.empty((K, N, 2))
    rho = np.empty((K, N))
    return _obstacle_rows_into(S, s, w, time, T, ref, xi_ref, obs, opts, A, lb, near, nrm, rho, True)


@njit(cache=_CACHE)
def _obstacle_rows_into(
    S: np.ndarray,
    s: np.ndarray,
    w: float,
    time: float,
    T: float,
    ref: np.ndarray,
    xi_ref: np.ndarray,
    obs: tuple,
    opts: tuple,
    A: np.ndarray,
    lb: np.ndarray,
    near: np.ndarray,
    nrm: np.ndarray,
    rho_all: np.ndarray,
    store_far: bool,
) -> int:
    """:func:`_obstacle_rows`, keeping every obstacle's normals (K, N, 2) and widening ρ (K, N) at the samples
    in nrm and rho_all; without store_far, the far (lazy) obstacles' rows are not written (their places in A
    and lb are left as they were): :func:`far_rows_hold` checks them on a solution from nrm and rho_all."""
    kind, center, vel, wall_normal, d, delta, widen, stop = obs
    stop_margin, cp_row, segment, path_rows, screen, has_anchor, anchor_x, anchor_y, has_side, side_x, side_y = opts
    N = ref.shape[0]
    K = kind.shape[0]
    n = S.shape[1]
    N2 = 2 * N
    R = N + 1 if cp_row else N
    for i in range(K):
        nx = nrm[i, :, 0]
        ny = nrm[i, :, 1]
        rho = rho_all[i]
        is_wall = kind[i] == 1
        clear_min = 1e300
        wide = widen[i, 1] != 0.0 or widen[i, 2] != 0.0 or widen[i, 3] != 0.0
        for k in range(N):
            t = time + T * (k + 1)
            if wide:  # obstacles.widening_at: ρ at the end of the interval after the sample
                tau = max(t + T - widen[i, 0], 0.0)
                rho[k] = widen[i, 1] + tau * (widen[i, 2] + tau * widen[i, 3])
            else:
                rho[k] = 0.0
            mx = center[i, 0] + t * vel[i, 0]
            my = center[i, 1] + t * vel[i, 1]
            if is_wall:
                nx[k], ny[k] = wall_normal[i, 0], wall_normal[i, 1]
                cl = (ref[k, 0] - center[i, 0]) * nx[k] + (ref[k, 1] - center[i, 1]) * ny[k]
            else:
                dx, dy = ref[k, 0] - mx, ref[k, 1] - my
                nx[k], ny[k] = _unit(dx, dy, -1.0, 0.0)
                cl = math.sqrt(dx * dx + dy * dy)
            clear_min = min(clear_min, cl - d[i] - rho[k])
        tN = time + T * N
        mNx = center[i, 0] + tN * vel[i, 0]
        mNy = center[i, 1] + tN * vel[i, 1]
        if is_wall:
            mNx, mNy = center[i, 0], center[i, 1]
        elif segment:
            sx, sy = xi_ref[0] - ref[N - 1, 0], xi_ref[1] - ref[N - 1, 1]
            L = sx * sx + sy * sy
            if L > 1e-24:
                tt = ((mNx - ref[N - 1, 0]) * sx + (mNy - ref[N - 1, 1]) * sy) * (1.0 / L)
                tt = min(max(tt, 0.0), 1.0)
                qx, qy = ref[N - 1, 0] + tt * sx - mNx, ref[N - 1, 1] + tt * sy - mNy
            else:
                qx, qy = ref[N - 1, 0] - mNx, ref[N - 1, 1] - mNy
            nx[N - 1], ny[N - 1] = _unit(qx, qy, -1.0, 0.0)
        near[i] = clear_min <= screen
        if not (store_far or near[i]):
            continue
        base = i * R
        for k in range(N):
            t = time + T * (k + 1)
            if is_wall:
                mx, my = center[i, 0], center[i, 1]
            else:
                mx = center[i, 0] + t * vel[i, 0]
                my = center[i, 1] + t * vel[i, 1]
            row = base + k
            for c in range(n):
                A[row, c] = nx[k] * S[2 * k, c] + ny[k] * S[2 * k + 1, c]
            lb[row] = nx[k] * (mx - s[0, 2 * k]) + ny[k] * (my - s[0, 2 * k + 1]) + (d[i] + delta[i]) + rho[k]
        lb[base + N - 1] += stop[i]
        if cp_row:
            row = base + N
            iw = 1.0 / w
            for c in range(n):
                A[row, c] = nx[N - 1] * (S[N2 - 2, c] + S[2 * N2 - 2, c] * iw) + ny[N - 1] * (
                    S[N2 - 1, c] + S[2 * N2 - 1, c] * iw
                )
            sxi_x = s[0, N2 - 2] + s[1, N2 - 2] * iw
            sxi_y = s[0, N2 - 1] + s[1, N2 - 1] * iw
            lb[row] = nx[N - 1] * (mNx - sxi_x) + ny[N - 1] * (mNy - sxi_y) + d[i] + delta[i] + stop[i] + rho[N - 1]
    npath = 0
    if path_rows:
        stop_x, stop_y = ref[N - 1, 0], ref[N - 1, 1]
        for i in range(K):
            speed = math.hypot(vel[i, 0], vel[i, 1])
            if kind[i] == 1 or speed == 0.0:
                continue
            ux, uy = vel[i, 0] / speed, vel[i, 1] / speed
            px, py = center[i, 0] + time * vel[i, 0], center[i, 1] + time * vel[i, 1]
            along = max((stop_x - px) * ux + (stop_y - py) * uy, 0.0)
            dist = math.hypot(stop_x - px - along * ux, stop_y - py - along * uy)
            if has_anchor:  # avoidance.path_anchor: the final foot may land as deep as it stands now
                a_along = max((anchor_x - px) * ux + (anchor_y - py) * uy, 0.0)
                dist = min(dist, math.hypot(anchor_x - px - a_along * ux, anchor_y - py - a_along * uy))
            lx, ly = (side_x, side_y) if has_side else (stop_x, stop_y)  # the side the row keeps the stop on
            along = max((lx - px) * ux + (ly - py) * uy, 0.0)
            qx, qy = px + along * ux, py + along * uy
            mx, my = _unit(lx - qx, ly - qy, -uy, ux)
            row = K * R + npath
            for c in range(n):
                A[row, c] = mx * S[N2 - 2, c] + my * S[N2 - 1, c]
            lb[row] = mx * (qx - s[0, N2 - 2]) + my * (qy - s[0, N2 - 1]) + min(d[i] + delta[i] + stop_margin, dist)
            npath += 1
    return npath


@njit(cache=_CACHE)
def far_rows_hold(
    S: np.ndarray,
    s: np.ndarray,
    w: float,
    time: float,
    T: float,
    obs: tuple,
    opts: tuple,
    near: np.ndarray,
    nrm: np.ndarray,
    rho_all: np.ndarray,
    x: np.ndarray,
    tol: float,
) -> bool:
    """Every far obstacle's row (those :func:`_obstacle_rows_into` left unwritten) holds at x to tol: the rows
    and the test of :func:`lazy_ok`, each entry computed as :func:`_obstacle_rows` computes it (the same
    floats), so the answer is lazy_ok's on the rows it would have been given."""
    kind, center, vel, wall_normal, d, delta, widen, stop = obs
    cp_row = opts[1]
    K, N = nrm.shape[0], nrm.shape[1]
    n = S.shape[1]
    N2 = 2 * N
    iw = 1.0 / w
    for i in range(K):
        if near[i]:
            continue
        is_wall = kind[i] == 1
        for k in range(N):
            nx, ny = nrm[i, k, 0], nrm[i, k, 1]
            t = time + T * (k + 1)
            if is_wall:
                mx, my = center[i, 0], center[i, 1]
            else:
                mx = center[i, 0] + t * vel[i, 0]
                my = center[i, 1] + t * vel[i, 1]
            b = nx * (mx - s[0, 2 * k]) + ny * (my - s[0, 2 * k + 1]) + (d[i] + delta[i]) + rho_all[i, k]
            if k == N - 1:
                b += stop[i]
            v = 0.0
            for c in range(n):
                v += (nx * S[2 * k, c] + ny * S[2 * k + 1, c]) * x[c]
            if v < b - tol:
                return False
        if cp_row:
            nx, ny = nrm[i, N - 1, 0], nrm[i, N - 1, 1]
            tN = time + T * N
            mNx = center[i, 0] + tN * vel[i, 0]
            mNy = center[i, 1] + tN * vel[i, 1]
            if is_wall:
                mNx, mNy = center[i, 0], center[i, 1]
            sxi_x = s[0, N2 - 2] + s[1, N2 - 2] * iw
            sxi_y = s[0, N2 - 1] + s[1, N2 - 1] * iw
            b = nx * (mNx - sxi_x) + ny * (mNy - sxi_y) + d[i] + delta[i] + stop[i] + rho_all[i, N - 1]
            v = 0.0
            for c in range(n):
                v += (nx * (S[N2 - 2, c] + S[2 * N2 - 2, c] * iw) + ny * (S[N2 - 1, c] + S[2 * N2 - 1, c] * iw)) * x[c]
            if v < b - tol:
                return False
    return True


@njit(cache=_CACHE)
def form_cycle(
    # model and structure
    Kmat: np.ndarray,
    U: np.ndarray,
    CU: np.ndarray,
    G: np.ndarray,
    C: np.ndarray,
    D: np.ndarray,
    w: float,
    c0: np.ndarray,
    p0: np.ndarray,
    yaw: np.ndarray,
    step_start: np.ndarray,
    frame_yaw: np.ndarray,
    cop_half: np.ndarray,
    step_lb: np.ndarray,
    step_ub: np.ndarray,
    vref: np.ndarray,
    final_end: bool,
    hull_k: np.ndarray,
    hull_normals: np.ndarray,
    hull_offs: np.ndarray,
    # objectives
    w_v: float,
    w_zd: float,
    w_z: float,
    w_p: float,
    landing: int,
    proposal: np.ndarray,
    has_proposal: bool,
    # hard tasks
    terminal: bool,
    rest: bool,
    centre: bool,
    fix: np.ndarray,
    has_fix: bool,
    # obstacles
    avoid: bool,
    plan_com: np.ndarray,
    has_plan: bool,
    off: int,
    time: float,
    T: float,
    obs: tuple,
    opts: tuple,
    inf: float,
    S_known: np.ndarray,
    H_known: np.ndarray,
    known_S: bool,
    known_H: bool,
    store_far: bool,
) -> tuple:
    """One cycle's QP, in the reference path's row order.

    S_known, H_known: the condensed S and the Hessian of this horizon when
    already computed (known_S, known_H): S depends on its structure and
    yaws, H on its structure and the yaws' differences only.

    Returns (s, S, H, g, lb_x, ub_x, A, lb, ub, lazy_A, lazy_lb, bl, bu,
    sense, finite, near, normals, rho): the offsets (4 × 2N), the condensed S (3·2N × n), the
    objective, the merged bounds, the hard rows a first solve sees (the hull
    of both feet, the terminal constraint, rest, the near obstacles' rows,
    the path rows), the far obstacles' rows (lazy; lower bounds only), the
    solver's stacked view of the bounds (see :func:`assemble`; inf is the
    solver's infinity) and whether every input is finite. obs: the obstacle
    arrays (kind, centre, velocity, wall normal, required distance d, margin
    δ, widening, stop margin); opts: the avoidance settings (stop margin, capture-point row, segment
    normal, path rows, screening distance) and this cycle's path anchor and
    side point (each: has one, x, y; :func:`wpg_gym.avoidance.path_anchor`).
    near, normals, rho: which obstacles are near (their rows not lazy), every obstacle's normals (K, N, 2)
    and widening (K, N) at the samples. Without store_far the far obstacles' rows are not formed (lazy_A
    and lazy_lb are empty): :func:`far_rows_hold` checks them on a solution instead (the fused cycle).
    """
    N = yaw.shape[0]
    M = step_start.shape[0]
    n = 2 * N + 2 * M
    K = obs[0].shape[0] if avoid else 0
    R = N + 1 if opts[1] else N
    if known_S:
        S = S_known
    else:
        S = np.zeros((6 * N, n))
        condense(U, CU, yaw, step_start, frame_yaw, S)
    if known_H:
        H = H_known
    else:
        H = np.empty((n, n))
        hessian(G, C, D, yaw, step_start, frame_yaw, w_z, landing, w_p, H)
    g = np.empty(n)
    lb_x = np.empty(n)
    ub_x = np.empty(n)
    nfix = hull_k.shape[0] * hull_normals.shape[0] + 2 * int(terminal) + 2 * int(rest)
    A = np.empty((nfix, n))
    lb = np.empty(nfix)
    ub = np.empty(nfix)
    OA = np.empty((K * R + K, n))
    olb = np.empty(K * R + K)
    near = np.zeros(K, dtype=np.bool_)
    s = offsets(Kmat, c0, p0, N)
    _gradient(U, CU, yaw, step_start, frame_yaw, s, vref, w_v, w_zd, landing, proposal, has_proposal, w_p, g)
    # simple bounds: CoP boxes, step boxes, the centred last CoP, the pinned landing
    for k in range(N):
        lb_x[2 * k] = -cop_half[k, 0]
        ub_x[2 * k] = cop_half[k, 0]
        lb_x[2 * k + 1] = -cop_half[k, 1]
        ub_x[2 * k + 1] = cop_half[k, 1]
    for j in range(M):
        for a in range(2):
            lb_x[2 * N + 2 * j + a] = step_lb[j, a]
            ub_x[2 * N + 2 * j + a] = step_ub[j, a]
    if centre and final_end:
        for a in range(2):
            lb_x[2 * N - 2 + a] = max(lb_x[2 * N - 2 + a], 0.0)
            ub_x[2 * N - 2 + a] = min(ub_x[2 * N - 2 + a], 0.0)
    if has_fix and landing >= 0:
        for a in range(2):
            lb_x[2 * N + 2 * landing + a] = max(lb_x[2 * N + 2 * landing + a], fix[a])
            ub_x[2 * N + 2 * landing + a] = min(ub_x[2 * N + 2 * landing + a], fix[a])
    # rows: the hull of both feet, the terminal constraint, rest
    r = 0
    L = hull_normals.shape[0]
    for q in range(hull_k.shape[0]):
        k = hull_k[q]
        ck, sk = math.cos(yaw[k]), math.sin(yaw[k])
        for e in range(L):
            for c in range(n):
                A[r, c] = 0.0
            ax, ay = hull_normals[e, 0], hull_normals[e, 1]
            A[r, 2 * k] = ax * ck + ay * sk
            A[r, 2 * k + 1] = -ax * sk + ay * ck
            lb[r] = -np.inf
            ub[r] = hull_offs[e] - (ax * p0[0] + ay * p0[1])
            r += 1
    N2 = 2 * N
    if terminal:
        for a in range(2):
            for c in range(n):
                A[r, c] = S[2 * N2 - 2 + a, c] + S[3 * N2 - 2 + a, c] / w
            b = -(s[1, N2 - 2 + a] + s[2, N2 - 2 + a] / w)
            lb[r] = b
            ub[r] = b
            r += 1
    if rest:
        for a in range(2):
            for c in range(n):
                A[r, c] = S[2 * N2 - 2 + a, c]
            b = -s[1, N2 - 2 + a]
            lb[r] = b
            ub[r] = b
            r += 1
    npath = 0
    nrm = np.empty((K, N, 2))
    rho = np.empty((K, N))
    if K > 0:
        ref = np.empty((N, 2))
        xi = np.empty(2)
        _reference(plan_com, has_plan, off, c0, N, w, ref, xi)
        npath = _obstacle_rows_into(S, s, w, time, T, ref, xi, obs, opts, OA, olb, near, nrm, rho, store_far)
    A, lb, ub, lazy_A, lazy_lb, bl, bu, sense, finite = assemble(
        A, lb, ub, lb_x, ub_x, OA[: K * R + npath], olb[: K * R + npath], near, npath, inf, store_far
    )
    finite = finite and finite_objective(yaw, frame_yaw, g)
    return s, S, H, g, lb_x, ub_x, A, lb, ub, lazy_A, lazy_lb, bl, bu, sense, finite, near, nrm, rho


@njit(cache=_CACHE)
def plan_of(
    x: np.ndarray,
    c0: np.ndarray,
    p0: np.ndarray,
    Amat: np.ndarray,
    Bvec: np.ndarray,
    step_of: np.ndarray,
    yaw: np.ndarray,
    frame_yaw: np.ndarray,
) -> tuple:
    """The plan of solution x (see wpg_gym.plan.plan_from): CoM states (N, 6), CoPs (N, 2), footsteps (M, 2).

    The footsteps p_j = p_{j−1} + R(φ_j) P_j and the CoPs z_k = p_{step(k)} + R(θ_k) Z_k, then the CoM
    states by the model from ĉ₀, ĉ_{k+1} = A ĉ_k + B z_k: what S x + s gives (S is built from the same
    A and B), in O(N) instead of O(N·n).
    """
    N = yaw.shape[0]
    M = frame_yaw.shape[0]
    N2 = 2 * N
    com = np.empty((N, 6))
    cop = np.empty((N, 2))
    steps = np.empty((M, 2))
    px, py = p0[0], p0[1]
    base = np.empty((M + 1, 2))
    base[0, 0], base[0, 1] = px, py
    for j in range(M):
        c, sn = math.cos(frame_yaw[j]), math.sin(frame_yaw[j])
        rx, ry = x[N2 + 2 * j], x[N2 + 2 * j + 1]
        px, py = px + c * rx - sn * ry, py + sn * rx + c * ry
        base[j + 1, 0], base[j + 1, 1] = px, py
        steps[j, 0], steps[j, 1] = px, py
    for k in range(N):
        c, sn = math.cos(yaw[k]), math.sin(yaw[k])
        zx, zy = x[2 * k], x[2 * k + 1]
        cop[k, 0] = base[step_of[k], 0] + (c * zx - sn * zy)
        cop[k, 1] = base[step_of[k], 1] + (sn * zx + c * zy)
    for a in range(2):
        o = 3 * a
        q0, q1, q2 = c0[o], c0[o + 1], c0[o + 2]
        for k in range(N):
            z = cop[k, a]
            n0 = Amat[0, 0] * q0 + Amat[0, 1] * q1 + Amat[0, 2] * q2 + Bvec[0] * z
            n1 = Amat[1, 0] * q0 + Amat[1, 1] * q1 + Amat[1, 2] * q2 + Bvec[1] * z
            n2 = Amat[2, 0] * q0 + Amat[2, 1] * q1 + Amat[2, 2] * q2 + Bvec[2] * z
            q0, q1, q2 = n0, n1, n2
            com[k, o], com[k, o + 1], com[k, o + 2] = q0, q1, q2
    return com, cop, steps


@njit(cache=_CACHE)
def integrate(A: np.ndarray, B: np.ndarray, c: np.ndarray, z: np.ndarray) -> None:
    """One interval of the model, in place: ĉ ← A ĉ + B z per axis (c the 6-state [x, ẋ, ẍ, y, ẏ, ÿ])."""
    for a in range(2):
        o = 3 * a
        c0, c1, c2 = c[o], c[o + 1], c[o + 2]
        for r in range(3):
            c[o + r] = A[r, 0] * c0 + A[r, 1] * c1 + A[r, 2] * c2 + B[r] * z[a]


@njit(cache=_CACHE)
def assemble(
    A: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    lb_x: np.ndarray,
    ub_x: np.ndarray,
    OA: np.ndarray,
    olb: np.ndarray,
    near: np.ndarray,
    npath: int,
    inf: float,
    store_far: bool = True,
) -> tuple:
    """The rows a first solve sees, stacked, and the solver's view of the bounds.

    Rows: the fixed hard rows, the rows of the near obstacles, the path rows
    (the numpy path's order); lazy: the far obstacles' rows (none without
    store_far: they were not formed). Returns
    (A_all, lb_all, ub_all, lazy_A, lazy_lb, bl, bu, sense, finite): bl / bu
    stacked [simple; rows] and clipped to ±inf (DAQP's infinity), sense 5
    (an equality) where they meet, finite: H-free inputs all finite.
    """
    K = near.shape[0]
    n = A.shape[1]
    nobs = OA.shape[0] - npath
    R = nobs // K if K > 0 else 0
    nnear = 0
    for i in range(K):
        if near[i]:
            nnear += 1
    m0 = A.shape[0]
    m = m0 + nnear * R + npath
    nl = (K - nnear) * R if store_far else 0
    A_all = np.empty((m, n))
    lb_all = np.empty(m)
    ub_all = np.empty(m)
    lazy_A = np.empty((nl, n))
    lazy_lb = np.empty(nl)
    A_all[:m0] = A
    lb_all[:m0] = lb
    ub_all[:m0] = ub
    r, q = m0, 0
    for i in range(K):
        for k in range(R):
            src = i * R + k
            if near[i]:
                A_all[r] = OA[src]
                lb_all[r] = olb[src]
                ub_all[r] = np.inf
                r += 1
            elif store_far:
                lazy_A[q] = OA[src]
                lazy_lb[q] = olb[src]
                q += 1
    for p in range(npath):
        A_all[r] = OA[nobs + p]
        lb_all[r] = olb[nobs + p]
        ub_all[r] = np.inf
        r += 1
    bl = np.empty(n + m)
    bu = np.empty(n + m)
    sense = np.zeros(n + m, dtype=np.intc)
    finite = True
    for i in range(n + m):
        lo = lb_x[i] if i < n else lb_all[i - n]
        hi = ub_x[i] if i < n else ub_all[i - n]
        if lo != lo or hi != hi:
            finite = False
        bl[i] = max(lo, -inf)
        bu[i] = min(hi, inf)
        if bl[i] == bu[i]:
            sense[i] = 5
        elif bl[i] > bu[i]:
            finite = False
    for r in range(m):
        for c in range(n):
            if not math.isfinite(A_all[r, c]):
                finite = False
    return A_all, lb_all, ub_all, lazy_A, lazy_lb, bl, bu, sense, finite


@njit(cache=_CACHE)
def finite_objective(yaw: np.ndarray, frame_yaw: np.ndarray, g: np.ndarray) -> bool:
    """H and g finite: H is made of constants and rotations of the yaws, so finite yaws and g suffice."""
    for v in (yaw, frame_yaw, g):
        for i in range(v.shape[0]):
            if not math.isfinite(v[i]):
                return False
    return True


@njit(cache=_CACHE)
def violation(x: np.ndarray, A: np.ndarray, bl: np.ndarray, bu: np.ndarray) -> float:
    """max(bl − [x; A x], [x; A x] − bu, 0); inf for a non-finite x."""
    n = x.shape[0]
    v = 0.0
    for i in range(n):
        if not math.isfinite(x[i]):
            return np.inf
        v = max(v, bl[i] - x[i], x[i] - bu[i])
    for r in range(A.shape[0]):
        z = 0.0
        for c in range(n):
            z += A[r, c] * x[c]
        v = max(v, bl[n + r] - z, z - bu[n + r])
    return v


@njit(cache=_CACHE)
def lazy_ok(lazy_A: np.ndarray, lazy_lb: np.ndarray, x: np.ndarray, tol: float) -> bool:
    """Every lazy row lb ≤ A x holds (to tol) at x."""
    for r in range(lazy_A.shape[0]):
        v = 0.0
        for c in range(x.shape[0]):
            v += lazy_A[r, c] * x[c]
        if v < lazy_lb[r] - tol:
            return False
    return True


@njit(cache=_CACHE)
def accept(
    x: np.ndarray,
    A: np.ndarray,
    bl: np.ndarray,
    bu: np.ndarray,
    lazy_A: np.ndarray,
    lazy_lb: np.ndarray,
    tol: float,
    c0: np.ndarray,
    p0: np.ndarray,
    Amat: np.ndarray,
    Bvec: np.ndarray,
    step_of: np.ndarray,
    yaw: np.ndarray,
    frame_yaw: np.ndarray,
) -> tuple:
    """What the thin path asks of a solution, in one call: (:func:`violation`, :func:`lazy_ok`, and the
    plan of :func:`plan_of`: CoM states, CoPs, footsteps). The plan of a non-finite x is not computed
    (empty arrays): it is never accepted."""
    v = violation(x, A, bl, bu)
    if not math.isfinite(v):
        return v, False, np.empty((0, 6)), np.empty((0, 2)), np.empty((0, 2))
    ok = lazy_ok(lazy_A, lazy_lb, x, tol)
    com, cop, steps = plan_of(x, c0, p0, Amat, Bvec, step_of, yaw, frame_yaw)
    return v, ok, com, cop, steps
