"""Quadratic-programming layer behind a small backend interface.

The package holds one small module per concern:

* :mod:`~wpg_gym.qp.problem`: the problem form (:class:`QP`), the result
  (:class:`QPResult`), the accuracy contract (:data:`FEAS_TOL`,
  :func:`max_violation`), the input checks and the :class:`Backend` base
  class whose ``solve`` makes those checks once for every backend;
* :mod:`~wpg_gym.qp.daqp` and :mod:`~wpg_gym.qp.osqp`: one backend each;
* :mod:`~wpg_gym.qp.phase1`: :func:`phase1_slack`.

Backends
--------
* :class:`DaqpBackend` (``"daqp"``): dense active set, one ``daqp.solve`` call
  per QP, needs a positive-definite ``H`` (a singular ``H`` is reported as
  ``"numerical_error"``; :mod:`wpg_gym.hierarchy` regularises such levels).
* :class:`OsqpBackend` (``"osqp"``): ADMM + polishing, one cached solver per
  problem structure, values updated in place and warm started.

:func:`make_backend` builds one by name; :func:`phase1_slack` measures by how
much infeasible hard rows are infeasible.
"""

from __future__ import annotations

from .daqp import DAQP_INF, DaqpBackend
from .osqp import OsqpBackend
from .phase1 import phase1_measure, phase1_slack
from .problem import FEAS_TOL, QP, STATUSES, Backend, QPResult, max_violation

__all__ = [
    "STATUSES",
    "FEAS_TOL",
    "QP",
    "QPResult",
    "Backend",
    "DaqpBackend",
    "OsqpBackend",
    "make_backend",
    "max_violation",
    "phase1_slack",
    "phase1_measure",
    "BACKENDS",
    "DAQP_INF",
]

BACKENDS = {"daqp": DaqpBackend, "osqp": OsqpBackend}


def make_backend(name: str, **kwargs) -> Backend:
    """Backend by name (``"daqp"`` or ``"osqp"``); ``kwargs`` go to its constructor."""
    cls = BACKENDS.get(name.lower()) if isinstance(name, str) else None
    if cls is None:
        raise ValueError(f"unknown QP backend {name!r}; allowed: {', '.join(sorted(BACKENDS))}")
    return cls(**kwargs)
