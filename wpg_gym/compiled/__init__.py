"""The compiled hot path: the walking MPC's cycle in numba (``MPCConfig(engine="compiled")``).

The numpy path (task objects, :mod:`wpg_gym.forming`, :mod:`wpg_gym.plan`)
stays the reference; :mod:`wpg_gym.compiled.engine` computes the same QP
and the same plan for the hierarchies it knows
(:func:`~wpg_gym.compiled.engine.supports`): with DAQP, in one numba call
per cycle that also solves the QP (:mod:`wpg_gym.compiled.fused`), else in
two compiled calls around the solver's. ``engine="auto"`` (the
default) uses it when numba is installed and the hierarchy is supported.

Compilation: the kernels are compiled on first use and cached on disk by
numba (``cache=True``): next to this package when it is writable, else in
the user's cache directory (numba's own fallback for read-only installs),
or wherever ``NUMBA_CACHE_DIR`` points.
"""

from __future__ import annotations

import importlib.util

__all__ = ["available", "ENGINES"]

#: the engine choices of MPCConfig.engine
ENGINES = ("auto", "numpy", "compiled")


def available() -> bool:
    """numba is importable (the compiled engine can run)."""
    return importlib.util.find_spec("numba") is not None
