"""The point-mass model ("6z") of the walking MPC (formulation §1).

Names used throughout the package:

- **CoM** (centre of mass): per axis the state ĉ = [c, ċ, c̈]; the 6-vector
  of both axes is ordered [x, ẋ, ẍ, y, ẏ, ÿ]. The CoM height h is constant.
- **CoP** (centre of pressure) z = c − c̈/ω² with ω = √(g/h): the point of
  the ground the contact forces act through. It must stay inside the
  support (the foot, or the hull of both feet in double support).
- **Capture point** ξ = c + ċ/ω: where the CoP must be for the CoM to come
  to rest above it. It moves as ξ̇ = ω(ξ − z).

The control of one interval of length T is the CoP z₁ at its END; the CoP
moves linearly over the interval (piecewise linear and continuous), so

    ĉ_{k+1} = A ĉ_k + B z_{k+1}        ż_k = D ĉ_k + E z_{k+1}

per axis. Every function here is pure: numbers in, arrays out.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "omega",
    "cop_row",
    "jerk_matrices",
    "model_matrices",
    "intra_interval_matrices",
    "state_at",
    "cop_of",
    "capture_point",
]


def omega(g: float, h: float) -> float:
    """ω = √(g/h), the inverse time constant of the linear inverted pendulum."""
    if not (g > 0 and h > 0 and math.isfinite(g) and math.isfinite(h)):
        raise ValueError(f"omega: g and h must be finite and > 0, got g={g}, h={h}")
    return math.sqrt(g / h)


def cop_row(w: float) -> np.ndarray:
    """Ddz = [1, 0, −1/ω²]: the CoP of one axis is Ddz·ĉ."""
    return np.array([1.0, 0.0, -1.0 / (w * w)])


def jerk_matrices(t: float, w: float) -> tuple[np.ndarray, np.ndarray]:
    """Adz(t), Bdz(t): state transition over time t under a constant CoP velocity.

    ĉ(t) = Adz(t)·ĉ(0) + Bdz(t)·ż.
    """
    ch, sh = math.cosh(w * t), math.sinh(w * t)
    adz = np.array(
        [
            [1.0, sh / w, (ch - 1.0) / (w * w)],
            [0.0, ch, sh / w],
            [0.0, w * sh, ch],
        ]
    )
    bdz = np.array([t - sh / w, 1.0 - ch, -w * sh])
    return adz, bdz


def model_matrices(T: float, w: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """A (3×3), B (3), D (3), E of one axis for an interval of length T.

    A = Adz − Bdz·Ddz/T, B = Bdz/T, D = −Ddz/T, E = 1/T.
    """
    if not (T > 0 and math.isfinite(T)):
        raise ValueError(f"model_matrices: T must be finite and > 0, got {T}")
    adz, bdz = jerk_matrices(T, w)
    ddz = cop_row(w)
    A = adz - np.outer(bdz, ddz) / T
    B = bdz / T
    D = -ddz / T
    E = 1.0 / T
    return A, B, D, E


def intra_interval_matrices(t: float, T: float, w: float) -> tuple[np.ndarray, np.ndarray]:
    """(A(t), B(t)) such that ĉ(t) = A(t)·ĉ_k + B(t)·z_{k+1} for 0 ≤ t ≤ T.

    The CoP ramps from Ddz·ĉ_k to z_{k+1} over the WHOLE interval T, so the
    CoP velocity keeps its 1/T scaling; at t = T this is (A, B).
    """
    if not (T > 0 and math.isfinite(T)):
        raise ValueError(f"intra_interval_matrices: T must be finite and > 0, got {T}")
    if not (0.0 <= t <= T):
        raise ValueError(f"intra_interval_matrices: t must lie in [0, T={T}], got {t}")
    adz, bdz = jerk_matrices(t, w)
    ddz = cop_row(w)
    return adz - np.outer(bdz, ddz) / T, bdz / T


def state_at(c6: np.ndarray, z1: np.ndarray, t: float, T: float, w: float) -> np.ndarray:
    """CoM 6-state [x, ẋ, ẍ, y, ẏ, ÿ] at time t inside an interval.

    c6 is the state at the start of the interval, z1 = (zx, zy) the CoP at
    its end.
    """
    a, b = intra_interval_matrices(t, T, w)
    c6 = np.asarray(c6, dtype=float)
    out = np.empty(6)
    out[0:3] = a @ c6[0:3] + b * z1[0]
    out[3:6] = a @ c6[3:6] + b * z1[1]
    return out


def cop_of(c6: np.ndarray, w: float) -> np.ndarray:
    """CoP (x, y) of a CoM 6-state: z = c − c̈/ω²."""
    c6 = np.asarray(c6, dtype=float)
    return np.array([c6[0] - c6[2] / (w * w), c6[3] - c6[5] / (w * w)])


def capture_point(c6: np.ndarray, w: float) -> np.ndarray:
    """Capture point ξ = c + ċ/ω (x, y) of a CoM 6-state."""
    c6 = np.asarray(c6, dtype=float)
    return np.array([c6[0] + c6[1] / w, c6[3] + c6[4] / w])
