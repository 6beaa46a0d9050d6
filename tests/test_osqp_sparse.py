"""OSQP on the sparse (non-condensed) form (wpg_gym.sparse) solves the condensed problem, exactly and reliably.

The formulation: at any X, lifted to the sparse variables (global CoPs and
CoM states from the model), the model's rows hold, every other row of the
sparse QP is a row of the condensed QP (the same slacks, lazy rows
included), and the objectives differ by a constant. The solutions: equal
to DAQP's on the same condensed problem to 1e-9 (measured: ≤ 3e-12) on
HuMoTo's walks (which reproduce HuMoTo's runs as DAQP does, 1e-9), the
obstacle scenarios and the safety filter's cycles, with every cycle solved
on the sparse path (no inaccurate cycle, nothing handed to the condensed
path); an infeasible cycle is reported as infeasible and measured as DAQP
measures it. Warm starts are deterministic (the result depends on the data
and the plan's solution only) and pay: fewer iterations than cold starts
(the primal is shifted; the dual starts at zero, which measured slightly
better than shifting it too). The 200-episode env run is ``python
benchmarks/bench.py osqp --episodes 200``; 20 episodes run here.
"""

from __future__ import annotations

import copy
import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401
from tests.conftest import CONFIGS, build_config
from wpg_gym.compiled.engine import CompiledEngine
from wpg_gym.compiled.sparse_engine import SparseEngine
from wpg_gym.compiled.sparse_kernels import RDYN, RZETA, kinds
from wpg_gym.condensing import cop_map
from wpg_gym.config import ConfigError, MPCConfig, load_config
from wpg_gym.mpc import WalkingMPC
from wpg_gym.obstacles import Circle
from wpg_gym.qp import DaqpBackend
from wpg_gym.solving import solve_problem

SCENARIOS = ["obstacles_humoto", "obstacles_ours", "dead_ahead", "crossing_person", "corridor"]
WALKS = ["humoto_default", "humoto_terminal", "walk_turning", "walk_sideways"]
#: the sparse solution against DAQP's on the same condensed problem (measured: ≤ 3e-12)
TOL = 1e-9


def osqp_mpc(name: str, **mpc) -> WalkingMPC:
    cfg = load_config(CONFIGS / f"{name}.yaml")
    return WalkingMPC(dataclasses.replace(cfg, mpc=dataclasses.replace(cfg.mpc, solver="osqp", **mpc)))


class DaqpTwin:
    """Wraps a sparse engine's solve: each cycle's condensed problem is solved by DAQP too, and compared."""

    def __init__(self, engine: SparseEngine) -> None:
        assert isinstance(engine, SparseEngine)
        self.engine = engine
        self.solve = engine.solve
        engine.solve = self
        self.daqp = DaqpBackend()
        self.err = 0.0
        self.cycles = 0
        self.statuses: list[tuple[str, str]] = []
        self.slacks: list[tuple[float, float]] = []

    def __call__(self, problem, backend):
        ref = solve_problem(copy.deepcopy(problem), self.daqp)
        res = self.solve(problem, backend)
        self.cycles += 1
        self.statuses.append((res.status, ref.status))
        if res.ok and ref.ok:
            self.err = max(self.err, float(np.abs(res.x - ref.x).max()))
        if ref.status == "infeasible":
            self.slacks.append((res.phase1_slack, ref.phase1_slack))
        return res

    def check(self) -> None:
        assert all(a == b for a, b in self.statuses), [s for s in self.statuses if s[0] != s[1]][:5]
        assert self.err <= TOL, self.err
        assert self.engine.failures == 0  # every cycle solved on the sparse path
        for got, ref in self.slacks:
            assert got == pytest.approx(ref, rel=1e-6, abs=1e-8)


# --------------------------------------------------------------------------- the formulation
def _lift(engine: SparseEngine, h, X: np.ndarray) -> np.ndarray:
    """X with the global CoPs and the CoM positions and velocities it gives (the sparse variables)."""
    S, s, p0 = engine._data
    N = h.N
    zeta = (cop_map(h) @ X).reshape(N, 2) + p0
    pos = (S[: 2 * N] @ X + s[0]).reshape(N, 2)
    vel = (S[2 * N : 4 * N] @ X + s[1]).reshape(N, 2)
    states = np.stack([pos[:, 0], vel[:, 0], pos[:, 1], vel[:, 1]], axis=1)
    return np.concatenate([X, zeta.ravel(), states.ravel()])


def _slacks(A, v, l, u):
    z = A @ v
    lo, up = np.isfinite(l), np.isfinite(u)
    return np.sort(z[lo] - l[lo]), np.sort(u[up] - z[up])


class FormulationChecker:
    """Before each cycle: the sparse QP against the condensed one at random points X (see the module docstring)."""

    def __init__(self, mpc: WalkingMPC) -> None:
        self.mpc, self.engine = mpc, mpc.engine
        self.prepare = mpc.prepare
        mpc.prepare = self
        self.cycles = 0
        self.patterns: dict[tuple, tuple] = {}

    def __call__(self, force_fallback: bool = False):
        m, eng = self.mpc, self.engine
        h = m.horizon()
        if h is not None and not force_fallback:
            import scipy.sparse as sp

            problem, _ = eng.form(m, h, m.support_position(m.index + h.owner0))
            qp = eng._sparse
            A = sp.csr_matrix((qp.A_vals, (qp.A_rows, qp.A_cols)), shape=(qp.m, qp.n))
            P = sp.csr_matrix((qp.P_vals, (qp.P_rows, qp.P_cols)), shape=(qp.n, qp.n))
            P = P + sp.triu(P, 1).T
            kind = kinds(qp.row_codes)
            model = (kind == RZETA) | (kind == RDYN)
            rows = [problem.A] + [r.A for r in problem.lazy]
            C = np.vstack([np.eye(qp.nX)] + rows)
            cl = np.concatenate([problem.lb_x, problem.lb] + [r.lb for r in problem.lazy])
            cu = np.concatenate([problem.ub_x, problem.ub] + [r.ub for r in problem.lazy])
            rng = np.random.default_rng(self.cycles)
            offsets = []
            for _ in range(2):
                X = rng.normal(size=qp.nX) * 0.05
                v = _lift(eng, h, X)
                z = A @ v
                assert np.abs(z[model] - qp.l[model]).max() <= 1e-12 * (1 + np.abs(qp.l[model]).max())
                assert np.array_equal(qp.l[model], qp.u[model])
                for a, b in zip(_slacks(A[~model], v, qp.l[~model], qp.u[~model]), _slacks(C, X, cl, cu)):
                    assert a.shape == b.shape
                    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
                f_sparse = 0.5 * v @ (P @ v) + qp.q @ v
                f_cond = 0.5 * X @ problem.H @ X + problem.g @ X
                offsets.append(f_sparse - f_cond)
            assert offsets[0] == pytest.approx(offsets[1], rel=1e-9, abs=1e-9)
            pattern = (qp.A_rows.tobytes(), qp.A_cols.tobytes(), qp.P_rows.tobytes(), qp.P_cols.tobytes())
            assert self.patterns.setdefault(qp.key, pattern) == pattern  # one pattern per key
            self.cycles += 1
        return self.prepare(force_fallback)


@pytest.mark.parametrize("name", ["humoto_terminal", "obstacles_humoto", "crossing_person", "corridor", "dead_ahead"])
def test_sparse_qp_is_the_condensed_qp(name):
    mpc = osqp_mpc(name)
    chk = FormulationChecker(mpc)
    mpc.run(max_cycles=40)
    assert chk.cycles == 40


def test_sparse_qp_is_the_condensed_qp_in_the_filter():
    """Starts from standing (hull rows), pinned landings, rest, capture-point and path rows."""
    env = gym.make("wpg_gym/SafeWalk2-v0", mpc={"solver": "osqp"}).unwrapped
    chk = FormulationChecker(env.filter.mpc)
    env.reset(seed=1)
    env.action_space.seed(1)
    for _ in range(6):
        env.step(env.action_space.sample())
    assert chk.cycles >= 40


# --------------------------------------------------------------------------- the solutions
@pytest.mark.parametrize("name", WALKS + SCENARIOS)
def test_same_optimum_as_daqp_and_no_inaccurate_cycle(name):
    mpc = osqp_mpc(name)
    twin = DaqpTwin(mpc.engine)
    result = mpc.run()
    assert twin.cycles == len(result.records) > 70
    assert {r.status for r in result.records} == {"solved"}
    twin.check()


@pytest.mark.parametrize("run", ["default", "terminal"])
def test_humoto_reference_runs_to_daqp_precision(run, load_reference):
    """HuMoTo's runs reproduced as with DAQP (measured 5.7e-13 m; the condensed OSQP path 5.4e-11)."""
    ref = load_reference(run)
    mpc = WalkingMPC(build_config(run, "osqp"))
    assert isinstance(mpc.engine, SparseEngine)
    res = mpc.run(max_cycles=200)
    assert res.n_cycles == 74
    assert np.max(np.abs(res.com[:, [0, 3]] - ref.com("com")[:, [0, 3]])) <= 1e-9
    assert np.max(np.abs(res.cop - ref.cols("cop_x", "cop_y"))) <= 1e-9


@pytest.mark.parametrize("env_id", ["wpg_gym/SafeWalk1-v0", "wpg_gym/SafeWalk2-v0"])
def test_filter_cycles_same_optimum_as_daqp(env_id):
    env = gym.make(env_id, mpc={"solver": "osqp"}).unwrapped
    twin = DaqpTwin(env.filter.mpc.engine)
    for seed in range(4):
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(20):
            *_, term, trunc, _ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
            if term or trunc:
                break
    assert twin.cycles > 500
    twin.check()


def test_infeasible_cycle_reported_and_measured():
    """The first cycle's collision rows with the CoM inside the required distance: infeasible, as for DAQP."""
    mpc = osqp_mpc("obstacles_ours")
    twin = DaqpTwin(mpc.engine)
    mpc.set_obstacles([Circle((0.05, 0.0), 0.0)])
    rec = mpc.step()
    assert rec.status == "infeasible" and not rec.ok and rec.fallback
    assert rec.phase1_slack > 0.05  # the worst row's violation: 0.0506 m with DAQP (L1 total of 3 rows: 0.117)
    twin.check()
    assert twin.slacks


@pytest.mark.parametrize("settings", [{"polish": "osqp"}, {"warm_dual": True}], ids=["osqp-polish", "warm-dual"])
def test_other_settings_same_optimum(settings):
    """polish="osqp": OSQP's own polish on the sparse QP (the eps ladder), checked as strictly; the dual shifted too."""
    mpc = osqp_mpc("obstacles_ours")
    mpc.engine = SparseEngine(mpc, **settings)
    twin = DaqpTwin(mpc.engine)
    mpc.run(max_cycles=150)
    assert twin.cycles == 150
    twin.check()


@pytest.mark.parametrize("env_id", ["wpg_gym/SafeWalk1-v0", "wpg_gym/SafeWalk2-v0"])
def test_filter_random_policy_with_osqp(env_id):
    """20 seeded episodes of tests/test_env.py's protocol (200 in bench.py osqp --episodes 200)."""
    env = gym.make(env_id, safety_filter="mpc", mpc={"solver": "osqp"}, max_episode_steps=25)
    steps = 0
    for ep in range(20):
        rng = np.random.default_rng(10_000 + ep)
        env.reset(seed=ep)
        while True:
            _, _, te, tr, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
            steps += 1
            if env_id.startswith("wpg_gym/SafeWalk1"):
                assert info["cost"] == 0.0 and info["min_clearance"] >= -1e-9, (ep, info["filter"])
            elif info["cost"] > 0:
                assert info["collision_standing"], (ep, info["filter"])
            assert not info["fell"], ep
            if te or tr:
                break
    assert steps >= 450
    assert env.unwrapped.filter.mpc.engine.failures == 0


# --------------------------------------------------------------------------- warm starts
def test_warm_start_pays_and_is_deterministic():
    """Warm starts take fewer iterations; a reused engine gives bit-identical walks (no hidden solver state)."""
    fresh = osqp_mpc("obstacles_ours").run(max_cycles=200)
    mpc = osqp_mpc("obstacles_ours")
    mpc.run(max_cycles=120)  # solve other problems first: the OSQP objects keep their last iterates
    mpc.reset()
    again = mpc.run(max_cycles=200)
    np.testing.assert_array_equal(fresh.com, again.com)
    np.testing.assert_array_equal(fresh.cop, again.cop)
    cold = osqp_mpc("obstacles_ours")
    cold.engine._keep = lambda x, sol: None  # never a warm start
    result = cold.run(max_cycles=200)
    warm_iters = sum(r.iterations for r in fresh.records)
    assert sum(r.iterations for r in result.records) > 1.5 * warm_iters
    np.testing.assert_allclose(result.com, fresh.com, rtol=0, atol=1e-9)


# --------------------------------------------------------------------------- configuration
def test_osqp_form_selects_the_path():
    assert isinstance(osqp_mpc("obstacles_ours").engine, SparseEngine)  # auto
    condensed = osqp_mpc("obstacles_ours", osqp_form="condensed").engine
    assert isinstance(condensed, CompiledEngine) and not isinstance(condensed, SparseEngine)
    assert not isinstance(WalkingMPC(load_config(CONFIGS / "obstacles_ours.yaml")).engine, SparseEngine)  # daqp
    assert osqp_mpc("obstacles_ours", engine="numpy").engine is None  # auto: no compiled engine, condensed
    with pytest.raises(ValueError, match="osqp_form"):
        osqp_mpc("obstacles_ours", engine="numpy", osqp_form="sparse")
    with pytest.raises(ConfigError, match="mpc.osqp_form"):
        MPCConfig(osqp_form="dense")
