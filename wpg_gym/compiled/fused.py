"""One numba call per MPC cycle: form the QP, solve it with DAQP's C entry point, check and plan.

:func:`form_solve` runs :func:`~wpg_gym.compiled.kernels.form_cycle`, then
``daqp_quadprog`` (:mod:`wpg_gym.qp.daqp_c`: the function ``daqp.solve``
calls, with the same structs and settings), then
:func:`~wpg_gym.compiled.kernels.accept`, without returning to Python in
between: none of the QP's arrays is boxed, and DAQP's Python wrapper is
skipped. It returns the solution, the plan and what the cycle's record
needs.

Import this module only when :func:`wpg_gym.qp.daqp_c.available` is True:
its kernel resolves ``daqp_quadprog`` by name when it is compiled or loaded.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types

from ..qp import daqp_c
from . import kernels

__all__ = ["form_solve"]

if not daqp_c.available():  # loads DAQP's library for the JIT: the kernel below links to it by name
    raise ImportError(f"wpg_gym.compiled.fused needs DAQP {daqp_c.LAYOUT_VERSION} (its C structs are laid out here)")

#: the exit flag of a call refused for inconsistent shapes (DAQP's own flags are -7 .. 2)
SHAPE_ERROR = -100

_quadprog = types.ExternalFunction("daqp_quadprog", types.void(types.voidptr, types.voidptr, types.voidptr))


#: the one type signature _daqp compiles for: C-contiguous float64 arrays, an int32 sense, the settings
#: struct's int64 words (any other layout or dtype is refused by numba, never handed to C)
_DAQP_SIGNATURE = types.Tuple((types.int32, types.int32, types.float64, types.float64, types.int64))(
    types.float64[:, ::1],
    types.float64[::1],
    types.float64[:, ::1],
    types.float64[::1],
    types.float64[::1],
    types.int32[::1],
    types.int64[::1],
    types.float64[::1],
    types.float64[::1],
)


@njit(_DAQP_SIGNATURE, cache=True, nogil=True)
def _daqp(H, f, A, bu, bl, sense, settings, x, lam):
    """daqp_quadprog on these arrays (as daqp.solve fills its structs): (exit flag, iterations, setup and
    solve seconds as DAQP measures them).

    DAQP reads the sizes from the struct only and checks nothing: every shape is checked here first, and a
    mismatch returns exit flag SHAPE_ERROR without calling it (a wrong size would read or write past an
    array); the signature admits C-contiguous arrays of the struct's dtypes only. The GIL is released
    during the call, as daqp.solve does."""
    n = H.shape[0]
    m = bu.shape[0]
    mA = A.shape[0]
    if (
        H.shape[1] != n
        or f.shape[0] != n
        or (mA > 0 and A.shape[1] != n)
        or m != n + mA
        or bl.shape[0] != m
        or sense.shape[0] != m
        or x.shape[0] != n
        or lam.shape[0] != m
        or settings.shape[0] != 17
    ):
        return SHAPE_ERROR, 0, 0.0, 0.0, 0
    prob = np.zeros(10, dtype=np.int64)  # DAQPProblem, 80 bytes (see wpg_gym.qp.daqp_c)
    pi = prob.view(np.int32)
    pi[0] = n
    pi[1] = m
    pi[2] = m - mA
    prob[2] = H.ctypes.data
    prob[3] = f.ctypes.data
    prob[4] = A.ctypes.data if mA > 0 else 0
    prob[5] = bu.ctypes.data if m > 0 else 0
    prob[6] = bl.ctypes.data if m > 0 else 0
    prob[7] = sense.ctypes.data if m > 0 else 0
    res = np.zeros(8, dtype=np.int64)  # DAQPResult, 64 bytes
    res[0] = x.ctypes.data
    res[1] = lam.ctypes.data if m > 0 else 0
    _quadprog(res.ctypes.data, prob.ctypes.data, settings.ctypes.data)
    ri = res.view(np.int32)
    rf = res.view(np.float64)
    # every array handed to C is read after the call, so none is released before it returns
    alive = prob[0] + H.shape[0] + f.shape[0] + A.shape[0] + bu.shape[0] + bl.shape[0] + sense.shape[0]
    alive += x.shape[0] + lam.shape[0] + settings.shape[0]
    return ri[8], ri[9], rf[7], rf[6], alive


@njit(cache=True, nogil=True)
def form_solve(form_args, settings, feas_tol, lazy_tol, Amat, Bvec, step_of):
    """One cycle: the QP of form_cycle(*form_args), DAQP's solution and its checks.

    Returns (S, H, x, com, cop, steps, flag, iterations, violation, ok,
    setup_time, solve_time, free): S and H as form_cycle gives them (kept for a
    horizon that comes again), DAQP's x and exit flag, the worst violation of
    every bound and row at x, ok (flag 1 or 2, violation ≤ feas_tol, every
    lazy row held to lazy_tol), the plan of x (empty unless ok) and free: no
    avoidance row (a near obstacle's or a path row: the rows after the hull,
    terminal and rest rows) in DAQP's active set, its multiplier exactly 0,
    so that x is also the optimum of the QP without them. DAQP is not called
    when an input is not finite (flag 0, not ok).
    """
    # the far obstacles' rows are not formed: checked on DAQP's solution instead (kernels.far_rows_hold)
    out = kernels.form_cycle(*form_args, False)
    s, S, H, g, A, lazy_A, lazy_lb, bl, bu, sense, finite = (
        out[0],
        out[1],
        out[2],
        out[3],
        out[6],
        out[9],
        out[10],
        out[11],
        out[12],
        out[13],
        out[14],
    )
    near, nrm, rho = out[15], out[16], out[17]
    n = H.shape[0]
    x = np.empty(n)
    no6, no2 = np.empty((0, 6)), np.empty((0, 2))
    if not finite:
        return S, H, x, no6, no2, no2, 0, 0, np.inf, False, 0.0, 0.0, False
    lam = np.empty(bu.shape[0])
    flag, iters, setup_time, solve_time, _ = _daqp(H, g, A, bu, bl, sense, settings, x, lam)
    if flag != 1 and flag != 2:
        return S, H, x, no6, no2, no2, flag, iters, np.inf, False, setup_time, solve_time, False
    c0, p0, yaw, frame_yaw = form_args[7], form_args[8], form_args[9], form_args[11]
    v, lazy_held, com, cop, steps = kernels.accept(
        x, A, bl, bu, lazy_A, lazy_lb, lazy_tol, c0, p0, Amat, Bvec, step_of, yaw, frame_yaw
    )
    if lazy_held and v <= feas_tol and near.shape[0]:  # the lazy rows: those of the far obstacles
        w, time, T, obs, opts = form_args[6], form_args[36], form_args[37], form_args[38], form_args[39]
        lazy_held = kernels.far_rows_hold(S, s, w, time, T, obs, opts, near, nrm, rho, x, lazy_tol)
    ok = v <= feas_tol and lazy_held
    # the avoidance rows: after the n simple bounds and the fixed rows (hull, terminal, rest; form_cycle's order)
    hull_k, hull_normals, terminal, rest = form_args[17], form_args[18], form_args[27], form_args[28]
    first = n + hull_k.shape[0] * hull_normals.shape[0] + 2 * int(terminal) + 2 * int(rest)
    free = True
    for i in range(first, lam.shape[0]):
        if lam[i] != 0.0:
            free = False
            break
    return S, H, x, com, cop, steps, flag, iters, v, ok, setup_time, solve_time, free
