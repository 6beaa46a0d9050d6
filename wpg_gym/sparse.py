"""The sparse (non-condensed) formulation for OSQP: the MPC's OSQP path when the compiled engine runs.

:class:`~wpg_gym.compiled.sparse_engine.SparseEngine` forms each cycle twice
from the same inputs: the condensed QP of
:class:`~wpg_gym.compiled.engine.CompiledEngine` (the problem of record: the
accuracy contract is measured on its rows, and the plan is built from its
matrices) and the same optimisation problem in the non-condensed form of
:mod:`wpg_gym.compiled.sparse_kernels`: CoM states and global CoPs as
variables, the model as equality rows, so every collision row touches two
variables and the KKT matrix is banded (one OSQP iteration about 3 µs, a
refactorisation for new collision rows about 30 µs, where the condensed
form's dense rows cost 5–10 µs and 0.1–0.7 ms). All obstacle rows are in
every QP (no screening: a fixed pattern, and a far row costs two entries).

OSQP (:class:`~wpg_gym.qp.osqp_sparse.SparseOsqpSolver`) runs ADMM on the
sparse QP, warm started (primal and dual) from the solution the current
plan came from, shifted one sample; the active set its iterate gives is
then polished on the condensed QP: those rows as equalities, the small
dense KKT system solved exactly, kept only when every multiplier has its
sign and every condensed row holds to 1e-9 (so it is the optimum, to
rounding, as DAQP's is). ADMM continues in chunks until a polish passes.

It runs when ``mpc.solver`` is ``"osqp"`` and the compiled engine runs the
hierarchy (``MPCConfig.osqp_form``: ``"auto"`` uses it then, ``"sparse"``
requires it, ``"condensed"`` keeps the condensed OSQP path). A non-finite
or crossed input, or a failure of the sparse solve, is handed to the
condensed path (:func:`~wpg_gym.solving.solve_problem`), which reports it;
an infeasible problem (OSQP's certificate) is measured by phase 1 as there.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .compiled.engine import CompiledEngine
    from .mpc import WalkingMPC

__all__ = ["with_sparse_osqp", "FORMS"]

#: the choices of MPCConfig.osqp_form
FORMS = ("auto", "sparse", "condensed")


def with_sparse_osqp(mpc: WalkingMPC, engine: CompiledEngine | None) -> CompiledEngine | None:
    """The MPC's engine: the sparse OSQP engine where it applies (see the module docstring), else ``engine``."""
    m = mpc.config.mpc
    form = m.osqp_form
    if m.solver != "osqp" or form == "condensed":
        return engine
    if engine is None:
        if form == "sparse":
            raise ValueError("mpc.osqp_form: 'sparse' needs the compiled engine (numba, and a hierarchy it runs)")
        return None
    from .compiled.sparse_engine import SparseEngine

    return SparseEngine(mpc)
