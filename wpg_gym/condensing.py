"""Condensing: the whole preview as affine functions of X = [Z; P] (§3).

The CoP of interval k (at its end) is

    z_k = p0 + Σ_{j ≤ step_of(k)} R(θ_{j−1}) P_j + R(θ_k) Z_k
    z   = V0 + V·P + diag_k(R_k)·Z  =  V0 + Mz·X,        V0 = 1_N ⊗ p0

and the model gives, for the samples k = 1..N, the CoM position C, velocity
Ċ, acceleration C̈ and the CoP velocities Ż (intervals 0..N−1) as

    C = S_p X + s_p,   Ċ = S_v X + s_v,   C̈ = S_a X + s_a,   Ż = S_ż X + s_ż

all interleaved [x₁, y₁, x₂, y₂, …]. The S matrices depend only on the
horizon's structure (cached by the MPC); the s vectors on ĉ₀ and p0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .gait import Horizon
from .model import model_matrices

__all__ = ["Prediction", "prediction_matrices", "cop_map", "Condensed", "condense_structure", "offsets"]


@dataclass(frozen=True)
class Prediction:
    """Per-axis responses of the model over N intervals of T (constant).

    U_p, U_v, U_a (N×N): CoM position, velocity, acceleration at samples
    1..N in response to the CoPs z_1..z_N; F_p, F_v, F_a (N×3): in response
    to ĉ₀. O_u (N×N), O_x (N×3): CoP velocities ż_0..ż_{N−1}. K (4N×4):
    the offsets' map [F | U·1] for [ĉ₀; p0], stacked p, v, a, ż.
    """

    N: int
    T: float
    omega: float
    A: np.ndarray
    B: np.ndarray
    U_p: np.ndarray
    U_v: np.ndarray
    U_a: np.ndarray
    F_p: np.ndarray
    F_v: np.ndarray
    F_a: np.ndarray
    O_u: np.ndarray
    O_x: np.ndarray
    K: np.ndarray
    U2: np.ndarray  # (4·2N × 2N): kron(U_p, I2), kron(U_v, I2), kron(U_a, I2), kron(O_u, I2) stacked
    Ux: np.ndarray  # U2's columns of the x CoPs (4·2N × N), and of the y CoPs
    Uy: np.ndarray
    CUx: np.ndarray  # reverse cumulative sums over the intervals: the response to a step from k on
    CUy: np.ndarray


def prediction_matrices(T: float, w: float, N: int) -> Prediction:
    """Build the condensed per-axis model for N intervals of length T."""
    A, B, D, E = model_matrices(T, w)
    Ak = np.eye(3)
    powers = [Ak]  # A^0 .. A^N
    for _ in range(N):
        Ak = A @ Ak
        powers.append(Ak)
    U = np.zeros((3, N, N))  # U[r, k, i]: row r of ĉ_{k+1} from z_{i+1}
    AB = [p @ B for p in powers]  # A^m B
    for k in range(N):
        for i in range(k + 1):
            U[:, k, i] = AB[k - i]
    Fx = np.stack([powers[k + 1] for k in range(N)])  # (N, 3, 3)
    O_u = np.zeros((N, N))
    O_x = np.zeros((N, 3))
    for k in range(N):
        O_u[k, k] = E
        O_x[k] = D @ powers[k]
        for i in range(k):
            O_u[k, i] = D @ AB[k - 1 - i]
    ones = np.ones(N)
    Fp, Fv, Fa = Fx[:, 0, :], Fx[:, 1, :], Fx[:, 2, :]
    K = np.vstack(
        [
            np.column_stack([Fp, U[0] @ ones]),
            np.column_stack([Fv, U[1] @ ones]),
            np.column_stack([Fa, U[2] @ ones]),
            np.column_stack([O_x, O_u @ ones]),
        ]
    )
    I2 = np.eye(2)
    U2 = np.vstack([np.kron(U[0], I2), np.kron(U[1], I2), np.kron(U[2], I2), np.kron(O_u, I2)])
    Ux, Uy = np.ascontiguousarray(U2[:, 0::2]), np.ascontiguousarray(U2[:, 1::2])
    CUx = np.ascontiguousarray(np.cumsum(Ux[:, ::-1], axis=1)[:, ::-1])
    CUy = np.ascontiguousarray(np.cumsum(Uy[:, ::-1], axis=1)[:, ::-1])
    return Prediction(N, T, w, A, B, U[0], U[1], U[2], Fp, Fv, Fa, O_u, O_x, K, U2, Ux, Uy, CUx, CUy)


def cop_map(h: Horizon) -> np.ndarray:
    """Mz (2N × nvar): z = 1_N ⊗ p0 + Mz·X, with X = [Z; P]."""
    N, M = h.N, h.M
    Mz = np.zeros((2 * N, 2 * N + 2 * M))
    c, s = np.cos(h.yaw), np.sin(h.yaw)
    rows = np.arange(N)
    Mz[2 * rows, 2 * rows] = c
    Mz[2 * rows, 2 * rows + 1] = -s
    Mz[2 * rows + 1, 2 * rows] = s
    Mz[2 * rows + 1, 2 * rows + 1] = c
    if M:
        after = rows[:, None] >= h.step_start[None, :]  # (N, M): interval k lies on or after step j
        cf, sf = np.cos(h.step_frame_yaw), np.sin(h.step_frame_yaw)
        Mz[0::2, 2 * N :: 2] = after * cf
        Mz[0::2, 2 * N + 1 :: 2] = after * -sf
        Mz[1::2, 2 * N :: 2] = after * sf
        Mz[1::2, 2 * N + 1 :: 2] = after * cf
    return Mz


class _MzArgs(NamedTuple):
    """The parts of a horizon the CoP map depends on."""

    N: int
    M: int
    yaw: np.ndarray
    step_start: np.ndarray
    step_frame_yaw: np.ndarray


class Condensed:
    """The structural part of the condensed preview (depends on the horizon only).

    S_p, S_v, S_a, S_zd: (2N × n) each; S_com: S_p, S_v, S_a stacked; Mz,
    the CoP map, is built on first use (the MPC computes CoPs directly).
    """

    __slots__ = ("S_p", "S_v", "S_a", "S_zd", "S_com", "S_px", "S_py", "_h", "_Mz", "_pxy", "_pxyb")

    def __init__(self, S: np.ndarray, n2: int, h: Horizon) -> None:
        self.S_com = S[: 3 * n2]
        self.S_p = S[:n2]
        self.S_v = S[n2 : 2 * n2]
        self.S_a = S[2 * n2 : 3 * n2]
        self.S_zd = S[3 * n2 :]
        self.S_px = S[0:n2:2]  # x rows of the positions (N × n)
        self.S_py = S[1:n2:2]
        # what the CoP map needs, not the horizon itself: the horizon's memo holds this object,
        # and a reference back would make a cycle that only a full garbage collection frees
        self._h = _MzArgs(h.N, len(h.step_start), h.yaw, h.step_start, h.step_frame_yaw)
        self._Mz = None
        self._pxy = None
        self._pxyb = None

    @property
    def S_pxy_batched(self) -> np.ndarray:
        """(N, 2, n): per sample, its x and y position rows."""
        if self._pxyb is None:
            self._pxyb = self.S_p.reshape(-1, 2, self.S_p.shape[1])
        return self._pxyb

    @property
    def S_pxy(self) -> np.ndarray:
        """(2, N, n): the x and y position rows, stacked."""
        if self._pxy is None:
            self._pxy = np.stack([self.S_px, self.S_py])
        return self._pxy

    @property
    def Mz(self) -> np.ndarray:
        if self._Mz is None:
            self._Mz = cop_map(self._h)
        return self._Mz


def condense_structure(pred: Prediction, h: Horizon) -> Condensed:
    """S_p, S_v, S_a, S_ż and Mz of a horizon.

    S = U2·Mz is built column block by column block without the product:
    a Z_k column pair is U2's pair for interval k rotated by R(θ_k); a P_j
    pair is the sum of U2's pairs from its first interval on (a reverse
    cumulative sum), rotated by R(θ_{j−1}).
    """
    N, M = h.N, h.M
    n = 2 * N + 2 * M
    rows = pred.U2.shape[0]
    S = np.empty((rows, n))
    c, s = np.cos(h.yaw), np.sin(h.yaw)
    S[:, 0 : 2 * N : 2] = pred.Ux * c + pred.Uy * s
    S[:, 1 : 2 * N : 2] = pred.Uy * c - pred.Ux * s
    if M:
        k0 = h.step_start
        cf, sf = np.cos(h.step_frame_yaw), np.sin(h.step_frame_yaw)
        Cx, Cy = pred.CUx[:, k0], pred.CUy[:, k0]
        S[:, 2 * N :: 2] = Cx * cf + Cy * sf
        S[:, 2 * N + 1 :: 2] = Cy * cf - Cx * sf
    return Condensed(S, 2 * N, h)


def offsets(pred: Prediction, c0: np.ndarray, p0: np.ndarray) -> np.ndarray:
    """s_p, s_v, s_a, s_ż stacked (4 × 2N), from ĉ₀ (6) and p0 (2)."""
    Q = np.empty((4, 2))
    Q[0:3, 0] = c0[0:3]
    Q[0:3, 1] = c0[3:6]
    Q[3] = p0
    return (pred.K @ Q).reshape(4, -1)
