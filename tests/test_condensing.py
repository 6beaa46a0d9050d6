"""Condensing (formulation §3) against step-by-step simulation, and the §2 gait pattern."""

from __future__ import annotations

import numpy as np
import pytest

from wpg_gym.condensing import condense_structure, cop_map, offsets, prediction_matrices
from wpg_gym.config import MPCConfig, RobotConfig, WalkConfig
from wpg_gym.gait import StanceType, preview, walk_stances
from wpg_gym.geometry import rot
from wpg_gym.model import cop_of, model_matrices, omega, state_at

ROBOT = RobotConfig()
MPC = MPCConfig()
T, N = MPC.T, MPC.N
W = omega(ROBOT.g, ROBOT.com_height)


def positions(stances):
    """(stance index, elapsed samples) of every MPC cycle, in order."""
    for i, st in enumerate(stances):
        for e in range(st.duration):
            yield i, e


def horizons(stances, n=N):
    """Every preview horizon of a walk, in cycle order (stops when the walk is over)."""
    out = []
    for i, e in positions(stances):
        h = preview(stances, i, e, n, ROBOT)
        if h is None:
            break
        out.append(((i, e), h))
    return out


@pytest.fixture(scope="module")
def pred():
    return prediction_matrices(T, W, N)


@pytest.fixture(scope="module")
def turning_horizons():
    stances = walk_stances(WalkConfig(theta_increment=0.1), ROBOT, T)
    return horizons(stances)


@pytest.fixture(scope="module")
def default_stances():
    return walk_stances(WalkConfig(), ROBOT, T)


# --------------------------------------------------------------------------- by hand


def cop_by_hand(h, X, p0):
    """z_k = p0 + Σ_{j ≤ step_of(k)} R(θ_{j−1}) P_j + R(θ_k) Z_k, (N, 2)."""
    Z = X[: 2 * h.N].reshape(h.N, 2)
    P = X[2 * h.N :].reshape(h.M, 2)
    z = np.empty((h.N, 2))
    for k in range(h.N):
        acc = np.array(p0, dtype=float)
        for j in range(h.M):
            if h.step_start[j] <= k:
                acc = acc + rot(h.step_frame_yaw[j]) @ P[j]
        z[k] = acc + rot(h.yaw[k]) @ Z[k]
    return z


def simulate(c0, z):
    """Step-by-step: states at samples 1..N (N, 6) and CoP velocities ż_0..ż_{N−1} (N, 2)."""
    c = np.array(c0, dtype=float)
    states, zdots = [], []
    for k in range(len(z)):
        zdots.append((z[k] - cop_of(c, W)) / T)  # the CoP ramps linearly over the interval
        c = state_at(c, z[k], T, T, W)
        states.append(c)
    return np.array(states), np.array(zdots)


def _selected(turning_horizons):
    """Horizons covering every kind: first DS, TDS, SS, rotated frames, final DS."""
    hs = turning_horizons
    picks = list(range(0, len(hs), 3)) + [len(hs) - 1]
    return [hs[i] for i in sorted(set(picks))]


def test_selection_covers_yaw_and_all_step_counts(turning_horizons):
    sel = _selected(turning_horizons)
    assert {h.M for _, h in sel} == {0, 1, 2}
    # frames that differ within one horizon (the CoP frames and the step frames turn)
    assert any(np.ptp(h.yaw) > 0.05 for _, h in sel)
    assert any(h.M == 2 and abs(h.step_frame_yaw[1] - h.step_frame_yaw[0]) > 0.05 for _, h in sel)
    assert any(abs(h.yaw0) > 0.05 for _, h in sel)


def test_condensed_prediction_equals_simulation(pred, turning_horizons):
    rng = np.random.default_rng(12345)
    A, B, _, _ = model_matrices(T, W)
    np.testing.assert_allclose(pred.A, A, rtol=0, atol=0)
    for (i, e), h in _selected(turning_horizons):
        cond = condense_structure(pred, h)
        assert cond.S_p.shape == (2 * N, h.nvar)
        for _ in range(3):
            X = rng.normal(scale=0.05, size=h.nvar)
            c0 = rng.normal(scale=[0.2, 0.1, 0.5, 0.2, 0.1, 0.5])
            p0 = rng.normal(scale=0.3, size=2)
            s = offsets(pred, c0, p0)
            assert s.shape == (4, 2 * N)
            z = cop_by_hand(h, X, p0)
            states, zdots = simulate(c0, z)
            ctx = f"horizon at stance {i} + {e}"
            np.testing.assert_allclose(cond.S_p @ X + s[0], states[:, [0, 3]].ravel(), rtol=0, atol=1e-11, err_msg=ctx)
            np.testing.assert_allclose(cond.S_v @ X + s[1], states[:, [1, 4]].ravel(), rtol=0, atol=1e-11, err_msg=ctx)
            np.testing.assert_allclose(cond.S_a @ X + s[2], states[:, [2, 5]].ravel(), rtol=0, atol=1e-10, err_msg=ctx)
            np.testing.assert_allclose(cond.S_zd @ X + s[3], zdots.ravel(), rtol=0, atol=1e-10, err_msg=ctx)


def test_cop_map_equals_hand_formula(turning_horizons):
    rng = np.random.default_rng(7)
    for (i, e), h in turning_horizons:
        Mz = cop_map(h)
        assert Mz.shape == (2 * h.N, h.nvar)
        X = rng.normal(size=h.nvar)
        p0 = rng.normal(size=2)
        z = np.tile(p0, h.N) + Mz @ X
        np.testing.assert_allclose(z, cop_by_hand(h, X, p0).ravel(), rtol=0, atol=1e-13, err_msg=f"{i}+{e}")


def test_offsets_are_the_free_response(pred, turning_horizons):
    """X = 0: the prediction is the model driven by the CoP held at p0."""
    c0 = np.array([0.01, 0.2, -0.3, -0.02, 0.05, 0.4])
    p0 = np.array([0.3, -0.1])
    s = offsets(pred, c0, p0)
    states, zdots = simulate(c0, np.tile(p0, (N, 1)))
    np.testing.assert_allclose(s[0], states[:, [0, 3]].ravel(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(s[1], states[:, [1, 4]].ravel(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(s[2], states[:, [2, 5]].ravel(), rtol=0, atol=1e-11)
    np.testing.assert_allclose(s[3], zdots.ravel(), rtol=0, atol=1e-11)


@pytest.mark.parametrize("n", [2, 5, 16])
def test_short_horizons(n):
    """The prediction for other horizon lengths matches the simulation too."""
    stances = walk_stances(WalkConfig(theta_increment=0.1, num_steps=4), ROBOT, T)
    p = prediction_matrices(T, W, n)
    rng = np.random.default_rng(n)
    for _, h in horizons(stances, n)[::4]:
        cond = condense_structure(p, h)
        X = rng.normal(scale=0.05, size=h.nvar)
        c0 = rng.normal(scale=0.1, size=6)
        p0 = rng.normal(size=2)
        s = offsets(p, c0, p0)
        states, _ = simulate(c0, cop_by_hand(h, X, p0))
        np.testing.assert_allclose(cond.S_p @ X + s[0], states[:, [0, 3]].ravel(), rtol=0, atol=1e-11)


# --------------------------------------------------------------------------- the §2 pattern


def expected_nvar(stances, i):
    """§2: 36 in SS and the first DS; 34 in a TDS and the last SS; 32 in the final DS and the TDS before it."""
    st = stances[i]
    if st.type == StanceType.DS:
        return 32 if st.final else 36
    if st.type == StanceType.TDS:
        return 32 if stances[i + 1].final else 34
    # SS: 34 once the final DS enters the horizon (the last SS: TDS then the final DS follow)
    last_ss = i + 2 < len(stances) and stances[i + 2].final
    return 34 if last_ss else 36


def test_nvar_pattern_of_default_walk(default_stances):
    hs = horizons(default_stances)
    assert len(hs) == 74
    got = [h.nvar for _, h in hs]
    want = [expected_nvar(default_stances, i) for (i, _), _ in hs]
    assert got == want
    assert set(got) == {32, 34, 36}


def test_default_walk_structure(default_stances):
    st = default_stances
    types = [s.type.value for s in st]
    assert types[0] == "DS" and types[-1] == "DS" and st[-1].final
    assert types[1:-1] == ["TDS", "RSS", "TDS", "LSS"] * 3 + ["TDS", "RSS"] + ["TDS"]  # 7 single supports
    assert [s.duration for s in st[:3]] == [3, 1, 7] and st[-1].duration == 29
    assert st[2].fixed == (0.0, -0.095)
    assert st[-1].fixed == (0.0, 0.095)  # the last SS is a right one: the closing left foot is at +y


def test_nvar_and_var_steps_match_reference(default_stances, ref_default, ref_terminal):
    hs = horizons(default_stances)
    for ref in (ref_default, ref_terminal):
        assert ref.n_cycles == len(hs) == 74
        stance = ref.col("stance")
        elapsed = ref.col("stance_elapsed_ms")
        for row, ((i, e), h), intervals, s, el in zip(ref.rows, hs, ref.var_step_intervals(), stance, elapsed):
            it = int(row["iteration"])
            assert default_stances[i].type.value == s, it
            assert round(el) == 100 * e, it
            assert h.nvar == int(row["nvar"]), it
            assert h.M == int(row["n_var_steps"]), it
            assert h.step_start.tolist() == intervals, it


def test_reference_solutions_through_condensing(pred, default_stances, ref_default, ref_terminal):
    """HuMoTo's own QP solutions, condensed by us, give its applied CoP, next CoM and planned steps."""
    hs = horizons(default_stances)
    for ref in (ref_default, ref_terminal):
        com = ref.com("com")
        com_next = ref.com("com_next")
        p0s = ref.cols("p0_x", "p0_y")
        cop = ref.cols("cop_x", "cop_y")
        step1 = ref.cols("step1_x", "step1_y")
        step2 = ref.cols("step2_x", "step2_y")
        for k, ((_, _), h) in enumerate(hs):
            X = ref.solutions[k]
            assert len(X) == h.nvar
            cond = condense_structure(pred, h)
            s = offsets(pred, com[k], p0s[k])
            z = p0s[k] + (cond.Mz @ X).reshape(N, 2)
            np.testing.assert_allclose(z[0], cop[k], rtol=0, atol=1e-12, err_msg=f"cycle {k}")
            np.testing.assert_allclose((cond.S_p @ X + s[0])[:2], com_next[k, [0, 3]], rtol=0, atol=1e-12)
            np.testing.assert_allclose((cond.S_v @ X + s[1])[:2], com_next[k, [1, 4]], rtol=0, atol=1e-11)
            np.testing.assert_allclose((cond.S_a @ X + s[2])[:2], com_next[k, [2, 5]], rtol=0, atol=1e-10)
            steps = [p0s[k] + rot(h.step_frame_yaw[0]) @ X[2 * N : 2 * N + 2]] if h.M else []
            if h.M >= 2:
                steps.append(steps[0] + rot(h.step_frame_yaw[1]) @ X[2 * N + 2 : 2 * N + 4])
            if h.M >= 1:
                np.testing.assert_allclose(steps[0], step1[k], rtol=0, atol=1e-12)
            if h.M >= 2:
                np.testing.assert_allclose(steps[1], step2[k], rtol=0, atol=1e-12)


def test_horizon_bounds_and_references_follow_section4(default_stances, turning_horizons):
    """CoP rectangles, step boxes, fixed steps and v_ref of every horizon (§2, §4)."""
    ss_half, ds_half = [0.0686, 0.029], [0.0686, 0.124]
    turning = walk_stances(WalkConfig(theta_increment=0.1), ROBOT, T)
    for hs, stances in ((horizons(default_stances), default_stances), (turning_horizons, turning)):
        for (i, e), h in hs:
            for k in range(h.N):
                np.testing.assert_allclose(h.cop_half[k], ds_half if h.is_ds[k] else ss_half, rtol=0, atol=1e-15)
            for j in range(h.M):
                foot, lb, ub = h.step_foot[j], h.step_lb[j], h.step_ub[j]
                if h.step_fixed[j]:
                    np.testing.assert_array_equal(lb, ub)
                    # the first SS is the standing right foot; the final DS centre beside the last foot
                    assert foot in ("right", "ds")
                    assert lb.tolist() in ([0.0, -0.095], [0.0, 0.095])
                    continue
                prev_ds = h.step_start[j] > 0 and h.is_ds[h.step_start[j] - 1]
                assert not prev_ds  # free steps follow a single support in these walks
                if foot == "left":
                    np.testing.assert_allclose(lb, [-0.2, 0.19], atol=1e-15)
                    np.testing.assert_allclose(ub, [0.2, 0.3], atol=1e-15)
                else:
                    assert foot == "right"
                    np.testing.assert_allclose(lb, [-0.2, -0.3], atol=1e-15)
                    np.testing.assert_allclose(ub, [0.2, -0.19], atol=1e-15)
            # v_ref = R(θ_support)·(0.1, 0), zero in the final DS and the TDS before it
            for k in range(h.N):
                final = stances[i + h.owner[k]].final  # owner is relative to the current stance
                assert final == (h.is_ds[k] and i + h.owner[k] > 0)
                want = np.zeros(2) if final else rot(h.yaw[k]) @ np.array([0.1, 0.0])
                np.testing.assert_allclose(h.vref[k], want, rtol=0, atol=1e-15, err_msg=f"{i}+{e} k={k}")
