"""The point-mass model ("6z"), formulation §1."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wpg_gym.model import (
    capture_point,
    cop_of,
    cop_row,
    intra_interval_matrices,
    jerk_matrices,
    model_matrices,
    omega,
    state_at,
)

G = 9.8
PERIODS = [0.005, 0.05, 0.1, 0.2, 0.5]
HEIGHTS = [0.3, 0.814, 1.2]


def _w(h: float = 0.814) -> float:
    return omega(G, h)


# --------------------------------------------------------------------------- exactness of the CoP


@pytest.mark.parametrize("T", PERIODS)
@pytest.mark.parametrize("h", HEIGHTS)
def test_cop_is_exact_at_the_samples(T, h):
    """Ddz·A = 0 and Ddz·B = 1: z_{k+1} = Ddz·ĉ_{k+1} whatever ĉ_k."""
    w = omega(G, h)
    A, B, D, E = model_matrices(T, w)
    ddz = cop_row(w)
    np.testing.assert_allclose(ddz @ A, np.zeros(3), rtol=0, atol=1e-12)
    assert abs(ddz @ B - 1.0) <= 1e-12
    # and the CoP velocity row is (z_{k+1} − Ddz·ĉ_k)/T
    np.testing.assert_allclose(D, -ddz / T, rtol=0, atol=1e-12)
    assert E == pytest.approx(1.0 / T, rel=1e-15)


@pytest.mark.parametrize("T", PERIODS)
@pytest.mark.parametrize("h", HEIGHTS)
def test_next_cop_equals_control(T, h):
    """Applying z₁ from any state gives a state whose CoP is z₁ (random states)."""
    w = omega(G, h)
    A, B, _, _ = model_matrices(T, w)
    rng = np.random.default_rng(int(1000 * T + 10 * h))
    for _ in range(5):
        c = rng.normal(size=3)
        z1 = rng.normal()
        c1 = A @ c + B * z1
        assert c1[0] - c1[2] / w**2 == pytest.approx(z1, abs=1e-12)


def test_omega_value():
    assert omega(9.8, 0.814) == pytest.approx(math.sqrt(9.8 / 0.814), rel=1e-15)
    assert omega(9.8, 0.814) == pytest.approx(3.4697712, abs=1e-6)


# --------------------------------------------------------------------------- §1 numbers


def test_section1_numbers():
    """h = 0.814, T = 0.1: the figures quoted in formulation §1 (to 1e-6)."""
    A, B, D, E = model_matrices(0.1, _w(0.814))
    np.testing.assert_allclose(A[0], [1.020187, 0.1020187, 0.003373637], rtol=0, atol=1e-6)
    np.testing.assert_allclose(B, [-0.020187, -0.608029, -12.282345], rtol=0, atol=1e-6)
    np.testing.assert_allclose(D, [-10.0, 0.0, 0.830612], rtol=0, atol=1e-6)
    assert E == pytest.approx(10.0, abs=1e-12)


def test_reference_readme_matrix():
    """The full A of the reference README (7 significant digits)."""
    A, _, _, _ = model_matrices(0.1, _w(0.814))
    expected = np.array(
        [
            [1.020187, 0.1020187, 0.003373637],
            [0.6080293, 1.060803, 0.05151501],
            [12.28235, 1.228235, 0.04061627],
        ]
    )
    np.testing.assert_allclose(A, expected, rtol=1e-6, atol=0)


def test_jerk_matrices_formula():
    """Adz, Bdz written out by hand (formulation §1)."""
    w, t = _w(), 0.137
    ch, sh = math.cosh(w * t), math.sinh(w * t)
    adz, bdz = jerk_matrices(t, w)
    np.testing.assert_allclose(
        adz, [[1, sh / w, (ch - 1) / w**2], [0, ch, sh / w], [0, w * sh, ch]], rtol=1e-14, atol=1e-15
    )
    np.testing.assert_allclose(bdz, [t - sh / w, 1 - ch, -w * sh], rtol=1e-14, atol=1e-15)


# --------------------------------------------------------------------------- inside an interval


@pytest.mark.parametrize("T", [0.05, 0.1, 0.3])
def test_intra_interval_at_T_is_the_model(T):
    w = _w()
    A, B, _, _ = model_matrices(T, w)
    At, Bt = intra_interval_matrices(T, T, w)
    np.testing.assert_allclose(At, A, rtol=0, atol=1e-15)
    np.testing.assert_allclose(Bt, B, rtol=0, atol=1e-15)


def test_intra_interval_at_zero_is_identity():
    A0, B0 = intra_interval_matrices(0.0, 0.1, _w())
    np.testing.assert_allclose(A0, np.eye(3), rtol=0, atol=1e-15)
    np.testing.assert_allclose(B0, np.zeros(3), rtol=0, atol=1e-15)


def _random_state(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    c6 = rng.normal(scale=[0.1, 0.3, 1.0, 0.1, 0.3, 1.0])
    z1 = rng.normal(scale=0.1, size=2)
    return c6, z1


def test_state_at_T_is_the_next_sample():
    T, w = 0.1, _w()
    A, B, _, _ = model_matrices(T, w)
    rng = np.random.default_rng(1)
    for _ in range(10):
        c6, z1 = _random_state(rng)
        expected = np.concatenate([A @ c6[:3] + B * z1[0], A @ c6[3:] + B * z1[1]])
        np.testing.assert_allclose(state_at(c6, z1, T, T, w), expected, rtol=0, atol=1e-13)
        np.testing.assert_allclose(state_at(c6, z1, 0.0, T, w), c6, rtol=0, atol=1e-15)
        np.testing.assert_allclose(cop_of(state_at(c6, z1, T, T, w), w), z1, rtol=0, atol=1e-13)


def test_cop_ramps_linearly_over_the_interval():
    """Inside an interval the CoP moves linearly from Ddz·ĉ_k to z₁ over the whole T."""
    T, w = 0.1, _w()
    rng = np.random.default_rng(2)
    for _ in range(5):
        c6, z1 = _random_state(rng)
        z0 = cop_of(c6, w)
        for t in (0.013, 0.05, 0.071, 0.099):
            np.testing.assert_allclose(
                cop_of(state_at(c6, z1, t, T, w), w), z0 + (t / T) * (z1 - z0), rtol=0, atol=1e-13
            )


def test_state_derivatives_by_finite_differences():
    """Inside an interval: d/dt c = ċ and d/dt ċ = c̈ (central differences)."""
    T, w, dt = 0.1, _w(), 1e-6
    rng = np.random.default_rng(3)
    c6, z1 = _random_state(rng)
    for t in (0.02, 0.05, 0.08):
        d = (state_at(c6, z1, t + dt, T, w) - state_at(c6, z1, t - dt, T, w)) / (2 * dt)
        s = state_at(c6, z1, t, T, w)
        np.testing.assert_allclose(d[[0, 3]], s[[1, 4]], rtol=0, atol=1e-7)
        np.testing.assert_allclose(d[[1, 4]], s[[2, 5]], rtol=0, atol=1e-7)


def test_capture_point_dynamics():
    """ξ̇ = ω(ξ − z) inside an interval (finite differences, z the ramping CoP)."""
    T, w, dt = 0.1, _w(), 1e-6
    rng = np.random.default_rng(4)
    for _ in range(5):
        c6, z1 = _random_state(rng)
        for t in (0.01, 0.04, 0.066, 0.09):
            xi_dot = (
                capture_point(state_at(c6, z1, t + dt, T, w), w) - capture_point(state_at(c6, z1, t - dt, T, w), w)
            ) / (2 * dt)
            s = state_at(c6, z1, t, T, w)
            expected = w * (capture_point(s, w) - cop_of(s, w))
            np.testing.assert_allclose(xi_dot, expected, rtol=0, atol=1e-6)


def test_capture_point_and_cop_definitions():
    w = _w()
    c6 = np.array([0.1, 0.2, 0.3, -0.4, 0.5, -0.6])
    np.testing.assert_allclose(capture_point(c6, w), [0.1 + 0.2 / w, -0.4 + 0.5 / w], rtol=1e-15)
    np.testing.assert_allclose(cop_of(c6, w), [0.1 - 0.3 / w**2, -0.4 + 0.6 / w**2], rtol=1e-15)


# --------------------------------------------------------------------------- bad inputs


@pytest.mark.parametrize("T", [0.0, -0.1, math.nan, math.inf, -math.inf])
def test_bad_period_raises(T):
    with pytest.raises(ValueError):
        model_matrices(T, _w())


@pytest.mark.parametrize("h", [0.0, -0.814, math.nan, math.inf])
def test_bad_height_raises(h):
    with pytest.raises(ValueError):
        omega(G, h)


@pytest.mark.parametrize("g", [0.0, -9.8, math.nan])
def test_bad_gravity_raises(g):
    with pytest.raises(ValueError):
        omega(g, 0.814)


@pytest.mark.parametrize("t", [-1e-3, 0.1 + 1e-3, math.nan])
def test_time_outside_interval_raises(t):
    with pytest.raises(ValueError):
        intra_interval_matrices(t, 0.1, _w())
    with pytest.raises(ValueError):
        state_at(np.zeros(6), np.zeros(2), t, 0.1, _w())


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("T", [0.0, math.inf])
def test_intra_interval_bad_period_raises(T):
    with pytest.raises(ValueError):
        intra_interval_matrices(0.0, T, _w())
