"""Phase 1: by how much infeasible hard rows are infeasible (:func:`phase1_slack`)."""

from __future__ import annotations

import math

import numpy as np

from .problem import QP, Backend

__all__ = ["phase1_slack", "phase1_measure"]


def phase1_slack(
    A, lb, ub, lb_x, ub_x, backend: Backend, eps: float = 1e-6, prox_steps: int = 2, norm: str = "l1", why=None
):
    """Minimum total (L1) violation needed to make ``lb <= A x <= ub`` feasible (``norm="l1"``), or the
    minimum worst-row violation (``norm="linf"``: the least t such that every row relaxed by t holds).

    Simple bounds ``lb_x <= x <= ub_x`` stay hard.  Every finite row side gets
    its own slack ``s >= 0`` (``A_i x + s_lo >= lb_i``, ``A_i x - s_up <= ub_i``)
    and ``min sum(s)`` is solved as a QP with the small quadratic term
    ``eps/2 |z - z_c|^2`` (``z = (x, s)``) that makes ``H = eps I`` positive
    definite.  The centre ``z_c`` starts at 0 and is then moved to the last
    answer for ``prox_steps`` proximal-point steps, which removes the bias of
    the quadratic term (an LP is solved exactly by a few proximal steps; the
    first answer is off by at most ``eps/2 |z*|^2``).  ``eps`` is not taken
    tiny on purpose: with ``eps = 1e-9`` DAQP was observed to fail (cycling,
    undocumented exit flag 4) on MPC-sized phase-1 problems, with ``1e-6`` and
    one proximal step it matched an LP solver (HiGHS) to ~1e-14.

    Returns ``(total, per_row)``: ``per_row[i]`` is the violation of row ``i``
    at the phase-1 point, ``max(lb_i - A_i x, 0) + max(A_i x - ub_i, 0)``
    (for a row with crossed bounds this is at least ``lb_i - ub_i``), and
    ``total = per_row.sum()`` is the minimal total violation (unique, unlike
    the split between rows, which the L1 objective leaves free; use
    ``per_row.max()`` for the worst single row).

    ``norm="linf"`` shares one slack ``t >= 0`` between every row
    (``A_i x + t >= lb_i``, ``A_i x - t <= ub_i``): a QP of ``n + 1``
    variables, about as costly as the problem itself, where the L1 form has
    a variable per row side (the MPC's infeasible cycles with obstacles: 1 ms
    against 15 ms, and 0.1 s with many obstacles close by). It returns
    ``(per_row.max(), per_row)``. Returns ``(inf, nan...)`` when
    the box itself is empty (``lb_x > ub_x``) and ``(nan, nan...)`` if the
    phase-1 QP fails (it never raises for a solver failure).  The measure is
    taken at the phase-1 point clipped to the box; an ``"inaccurate"`` phase-1
    answer (e.g. OSQP's polishing failing on this degenerate, LP-like problem)
    is still used, since any box point gives an upper bound that is tight up
    to the solver's accuracy. ``why``: a list, given the phase-1 QP's status when it fails.
    """
    A = np.atleast_2d(np.asarray(A, dtype=np.float64))
    m, n = A.shape
    lb = np.full(m, -np.inf) if lb is None else np.asarray(lb, dtype=np.float64)
    ub = np.full(m, np.inf) if ub is None else np.asarray(ub, dtype=np.float64)
    lb_x = np.full(n, -np.inf) if lb_x is None else np.asarray(lb_x, dtype=np.float64)
    ub_x = np.full(n, np.inf) if ub_x is None else np.asarray(ub_x, dtype=np.float64)
    if m == 0:
        return 0.0, np.zeros(0)
    if np.any(lb_x > ub_x):
        return math.inf, np.full(m, np.nan)
    if norm not in ("l1", "linf"):
        raise ValueError(f"norm: must be 'l1' or 'linf', got {norm!r}")
    lo_rows = np.flatnonzero(np.isfinite(lb))
    up_rows = np.flatnonzero(np.isfinite(ub))
    nlo = lo_rows.size
    rows = nlo + up_rows.size
    k = rows if norm == "l1" else 1  # the slack variables
    N = n + k
    # Rows: [A_lo  I  0] z >= lb_lo ;  [A_up  0  -I] z <= ub_up   (L∞: one slack column, +1 / -1)
    Ap = np.zeros((rows, N))
    Ap[:nlo, :n] = A[lo_rows]
    Ap[nlo:, :n] = A[up_rows]
    if norm == "l1":
        Ap[np.arange(nlo), n + np.arange(nlo)] = 1.0
        Ap[nlo + np.arange(up_rows.size), n + nlo + np.arange(up_rows.size)] = -1.0
    else:
        Ap[:nlo, n] = 1.0
        Ap[nlo:, n] = -1.0
    plb = np.concatenate((lb[lo_rows], np.full(up_rows.size, -np.inf)))
    pub = np.concatenate((np.full(nlo, np.inf), ub[up_rows]))
    zlb = np.concatenate((lb_x, np.zeros(k)))
    zub = np.concatenate((ub_x, np.full(k, np.inf)))
    H = eps * np.eye(N)
    c = np.concatenate((np.zeros(n), np.ones(k)))

    best = None
    z = None
    for _ in range(1 + max(0, int(prox_steps))):
        g = c if z is None else c - eps * z
        res = backend.solve(QP(H, g, Ap, plb, pub, zlb, zub))
        if res.x is None or res.status not in ("solved", "inaccurate"):
            if why is not None:
                why.append(f"{res.status} ({res.raw_status})" if res.raw_status else res.status)
            break
        z = res.x
        # The phase-1 QP is LP-like and often degenerate (OSQP's polishing may
        # then fail and leave ~1e-8 errors).  Any point of the box gives an
        # upper bound on the minimal violation: clip to the hard box, measure.
        x = np.minimum(np.maximum(z[:n], lb_x), ub_x)
        ax = A @ x
        per_row = np.maximum(lb - ax, 0.0) + np.maximum(ax - ub, 0.0)
        total = float(per_row.sum() if norm == "l1" else per_row.max())
        converged = best is not None and best[0] - total <= 1e-12 * (1.0 + total)
        if best is None or total < best[0]:
            best = (total, per_row)
        if converged:
            break
    if best is None:
        return math.nan, np.full(m, np.nan)
    return best


def phase1_measure(A, lb, ub, lb_x, ub_x, backend: Backend, norm: str = "l1") -> tuple[float | None, str]:
    """(slack, status) of :func:`phase1_slack`: a figure, or None and why there is none (never NaN).

    status: ``"measured"``; ``"empty box"`` (slack inf: ``lb_x > ub_x``); ``"failed: <the phase-1 QP's
    status> (<the solver's wording>)"``, or ``"failed: <exception>"`` (it never raises).
    """
    why: list[str] = []
    try:
        slack, _ = phase1_slack(A, lb, ub, lb_x, ub_x, backend, norm=norm, why=why)
    except Exception as e:  # measuring must never break a caller's loop
        return None, f"failed: {type(e).__name__}: {e}"
    if math.isnan(slack):
        return None, f"failed: {why[0] if why else 'no point'}"
    return float(slack), "empty box" if math.isinf(slack) else "measured"
