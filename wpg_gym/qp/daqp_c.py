"""DAQP's C entry point for numba kernels: ``daqp_quadprog`` called without the Python wrapper.

The compiled engine's fused cycle (:mod:`wpg_gym.compiled.fused`) forms a
QP, solves it and checks the answer in one numba call; this module gives it
DAQP's ``daqp_quadprog(DAQPResult*, DAQPProblem*, DAQPSettings*)``, the very
function ``daqp.solve`` calls after filling the same three structs.

The structs are laid out by hand, so this holds only for the DAQP release
whose header they were read from (:data:`LAYOUT_VERSION`, its
``csrc/include/types.h`` and ``api.h``; x86-64 alignment). For any other
installed release, or a platform whose pointers are not 8 bytes,
:func:`available` is False and the engine keeps the Python call.
``tests/test_daqp_c.py`` checks the call against ``daqp.solve``: the same
solution, bit for bit, the same objective, exit flag and iterations.

Layouts (byte offsets), DAQP 0.11.0:

- DAQPProblem (80): int n 0, m 4, ms 8; double* H 16, f 24, A 32,
  bupper 40, blower 48; int* sense 56, break_points 64; int nh 72,
  problem_type 76.
- DAQPSettings (136): doubles primal_tol 0, dual_tol 8, zero_tol 16,
  pivot_tol 24, progress_tol 32; ints cycle_tol 40, iter_limit 44; doubles
  fval_bound 48, eps_prox 56, eta_prox 64, rho_soft 72, rel_subopt 80,
  abs_subopt 88, sing_tol 96, refactor_tol 104, time_limit 112, w_soft 120;
  ints eq_reduction 128, presolve 132.
- DAQPResult (64): double* x 0, lam 8; doubles fval 16, soft_slack 24;
  ints exitflag 32, iter 36, nodes 40; doubles solve_time 48, setup_time 56.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.metadata
import inspect

import numpy as np

__all__ = ["LAYOUT_VERSION", "available", "settings_buffer"]

#: the DAQP release whose structs the offsets above were read from
LAYOUT_VERSION = "0.11.0"

# DAQPSettings fields: (name, kind, index) with index in 8-byte words (doubles) or 4-byte ints
_SETTINGS_DOUBLES = {
    "primal_tol": 0,
    "dual_tol": 1,
    "zero_tol": 2,
    "pivot_tol": 3,
    "progress_tol": 4,
    "fval_bound": 6,
    "eps_prox": 7,
    "eta_prox": 8,
    "rho_soft": 9,
    "rel_subopt": 10,
    "abs_subopt": 11,
    "sing_tol": 12,
    "refactor_tol": 13,
    "time_limit": 14,
    "w_soft": 15,
}
_SETTINGS_INTS = {"cycle_tol": 10, "iter_limit": 11, "eq_reduction": 32, "presolve": 33}
_SETTINGS_WORDS = 17  # 136 bytes


@functools.cache
def available() -> bool:
    """DAQP's C entry point can be called from numba: the installed release is the one laid out here,
    pointers are 8 bytes, and the library's ``daqp_quadprog`` symbol is loaded for the JIT."""
    try:
        if importlib.metadata.version("daqp") != LAYOUT_VERSION or ctypes.sizeof(ctypes.c_void_p) != 8:
            return False
        import daqp
        import llvmlite.binding as llvm

        lib = ctypes.CDLL(daqp.__file__)
        if not hasattr(lib, "daqp_quadprog"):
            return False
        llvm.load_library_permanently(daqp.__file__)  # the kernels resolve daqp_quadprog by name
    except (ImportError, OSError, importlib.metadata.PackageNotFoundError):
        return False
    return True


def _solve_defaults() -> dict:
    """The settings ``daqp.solve`` uses when it is given none (its keyword defaults)."""
    import daqp

    skip = {"H", "f", "A", "bupper", "blower", "sense", "break_points", "is_avi", "primal_start", "dual_start"}
    return {k: p.default for k, p in inspect.signature(daqp.solve).parameters.items() if k not in skip}


def settings_buffer(settings: dict) -> np.ndarray:
    """A DAQPSettings struct (as int64 words) for these settings over ``daqp.solve``'s defaults.

    Raises ValueError naming a setting this layout does not know (it would be ignored silently).
    """
    values = _solve_defaults()
    for k, v in settings.items():
        if k not in values:
            raise ValueError(f"daqp setting {k!r}: not a setting of daqp.solve; known: {sorted(values)}")
        values[k] = v
    unknown = set(values) - set(_SETTINGS_DOUBLES) - set(_SETTINGS_INTS)
    if unknown:  # a daqp.solve keyword this layout does not place: refuse rather than drop it
        raise ValueError(f"daqp settings {sorted(unknown)}: not in the DAQP {LAYOUT_VERSION} settings layout")
    buf = np.zeros(_SETTINGS_WORDS, dtype=np.int64)
    as_f, as_i = buf.view(np.float64), buf.view(np.int32)
    for k, i in _SETTINGS_DOUBLES.items():
        as_f[i] = float(values[k])
    for k, i in _SETTINGS_INTS.items():
        as_i[i] = int(values[k])
    return buf
