"""DAQP's C entry point called from numba (wpg_gym.qp.daqp_c, wpg_gym.compiled.fused) against daqp.solve.

The structs are laid out by hand for one DAQP release; these tests are what
proves the layout: the same solution bit for bit, the same objective, exit
flag and iterations, on random QPs with equalities, general rows or none, and
infeasible ones; and the fused MPC cycle gives the two-call path's answer.
"""

from __future__ import annotations

import importlib.metadata

import gymnasium as gym
import numpy as np
import pytest

import wpg_gym  # noqa: F401
from tests.conftest import CONFIGS, random_rollouts
from wpg_gym.compiled.engine import TAIL_STATUS
from wpg_gym.config import load_config
from wpg_gym.mpc import PendingCycle, WalkingMPC
from wpg_gym.qp import DaqpBackend, daqp_c

needs_c = pytest.mark.skipif(
    not daqp_c.available(), reason=f"DAQP {daqp_c.LAYOUT_VERSION} is not installed: the C call is off"
)

SETTINGS = DaqpBackend().settings


def test_the_installed_release_is_the_laid_out_one():
    """The test extra pins the release the layout was read from, so the fused cycle is tested here, not
    skipped (with another release installed the engine keeps the Python call, and this test says why)."""
    assert importlib.metadata.version("daqp") == daqp_c.LAYOUT_VERSION
    assert daqp_c.available()


def _random_qp(rng, n, mA, eq, infeasible=False):
    B = rng.standard_normal((n, n))
    H = B @ B.T + 0.1 * np.eye(n)
    f = rng.standard_normal(n)
    A = rng.standard_normal((mA, n))
    m = n + mA
    bu = rng.uniform(0.1, 1.0, m)
    bl = -rng.uniform(0.1, 1.0, m)
    sense = np.zeros(m, dtype=np.intc)
    for i in rng.choice(m, size=eq, replace=False):
        bl[i] = bu[i]
        sense[i] = 5
    if infeasible:  # x_0 in [-1, 1] by its bound and in [5, 6] by the first row
        A[0] = 0.0
        A[0, 0] = 1.0
        bl[0], bu[0], bl[n], bu[n], sense[0], sense[n] = -1.0, 1.0, 5.0, 6.0, 0, 0
    return H, f, A, bu, bl, sense


@needs_c
def test_c_call_is_daqp_solve_bit_for_bit():
    import daqp

    from wpg_gym.compiled.fused import _daqp

    buf = daqp_c.settings_buffer(SETTINGS)
    rng = np.random.default_rng(0)
    flags = set()
    for t in range(400):
        n = int(rng.integers(1, 50))
        mA = int(rng.integers(0, 25))
        infeasible = t % 17 == 0
        mA = max(mA, 1) if infeasible else mA
        qp = _random_qp(rng, n, mA, eq=int(rng.integers(0, min(3, n + mA) + 1)), infeasible=infeasible)
        H, f, A, bu, bl, sense = qp
        x_ref, fval, flag_ref, info = daqp.solve(H, f, A, bu, bl, sense, **SETTINGS)
        x, lam = np.empty(n), np.empty(len(bu))
        flag, iters, _setup, _solve, _ = _daqp(H, f, A, bu, bl, sense, buf, x, lam)
        flags.add(int(flag))
        assert flag == flag_ref and iters == info["iterations"], (t, flag, flag_ref)
        if flag in (1, 2):
            assert np.array_equal(x, x_ref), t
            np.testing.assert_array_equal(lam, info["lam"])
    assert 1 in flags and -1 in flags  # optimal and infeasible problems both met


@needs_c
def test_settings_follow_daqp_solve_and_unknown_ones_are_refused():
    buf = daqp_c.settings_buffer({"primal_tol": 1e-9, "iter_limit": 77})
    assert buf.view(np.float64)[0] == 1e-9 and buf.view(np.int32)[11] == 77
    assert buf.view(np.float64)[1] == 1e-12  # dual_tol: daqp.solve's default
    with pytest.raises(ValueError, match="primal_tolerance"):
        daqp_c.settings_buffer({"primal_tolerance": 1e-9})


class _Twin:
    """Before each cycle: the two-call path (form, then DAQP through Python, cold) on the same state."""

    def __init__(self, mpc: WalkingMPC) -> None:
        self.mpc, self.prepare = mpc, mpc.prepare
        self.fused = self.tails = self.bound = 0
        self.tail_gap = 0.0  # the largest difference between a taken tail and DAQP's solve of its QP
        mpc.prepare = self

    def __call__(self, force_fallback: bool = False):
        m, eng = self.mpc, self.mpc.engine
        h = m.horizon()
        if h is None or force_fallback:
            return self.prepare(force_fallback)
        p0 = m.support_position(m.index + h.owner0)
        got_problem, got_data, got, _ = eng.cycle(m, h, p0, m.backend)
        accepted = eng._accepted
        if got.ok and got.raw_status != TAIL_STATUS and eng._tail is None:
            self.bound += 1  # a solve with an avoidance row in its active set: the next cycle must solve
        if got_problem is None:  # the fused call served it: the same QP formed again, DAQP through Python
            problem, _ = eng.form(m, h, p0)
            bl, bu, sense = eng._prepared[:3]
            ref = m.backend.solve_prepared(problem.H, problem.g, problem.A, bl, bu, sense, lambda x: 0.0)
            eng._accepted = accepted
            assert got.ok and ref.ok
            if got.raw_status == TAIL_STATUS:  # the last solution's tail: this QP's optimum, up to rounding
                self.tails += 1
                self.tail_gap = max(self.tail_gap, float(np.abs(got.x - ref.x).max()))
                assert got.iterations == 0
            else:
                self.fused += 1
                assert np.array_equal(got.x, ref.x) and got.iterations == ref.iterations
            plan = eng.plan(h, got_data, m.cycle, got.x)
            eng._accepted = None
            again = eng.plan(h, got_data, m.cycle, got.x)  # computed afresh by plan_of
            for name in ("com", "cop", "steps"):
                assert np.array_equal(getattr(plan, name), getattr(again, name)), name
            eng._accepted = (got.x, plan.com, plan.cop, plan.steps)
        return PendingCycle(h, p0, got_problem, got, 0.0, got_data)


@needs_c
@pytest.mark.parametrize("name", ["humoto_default", "obstacles_ours", "crossing_person", "walk_turning"])
def test_fused_cycle_is_the_two_call_path_on_walks(name):
    mpc = WalkingMPC(load_config(CONFIGS / f"{name}.yaml"))
    twin = _Twin(mpc)
    mpc.run(max_cycles=150)
    assert twin.fused >= 20


@needs_c
def test_fused_cycle_is_the_two_call_path_in_the_filter():
    env = gym.make("wpg_gym/SafeWalk2-v0").unwrapped
    twin = _Twin(env.filter.mpc)
    random_rollouts(env, range(3), 25)
    assert twin.fused > 100
    # most cycles within a step take the last cycle's tail (CompiledEngine._tail_of), and DAQP solving
    # each of their QPs finds the same point
    assert twin.tails > 2 * twin.fused and twin.tail_gap < 1e-10, (twin.tails, twin.tail_gap)


@needs_c
def test_a_tail_is_taken_only_where_it_is_the_optimum_among_binding_obstacles():
    """SafeWalk1 with the hostile policy (the longest step at the nearest obstacle): the avoidance rows bind
    on many cycles; after each such solve the next cycle solves, and every tail taken is DAQP's answer."""
    from agents.baselines import hostile_policy

    env = gym.make("wpg_gym/SafeWalk1-v0").unwrapped
    twin = _Twin(env.filter.mpc)
    policy = hostile_policy()
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        for _ in range(25):
            obs, _, term, trunc, _ = env.step(policy(obs))
            if term or trunc:
                break
    assert twin.bound > 20 and twin.tails > 50, (twin.bound, twin.tails)
    assert twin.tail_gap < 1e-10, twin.tail_gap


def test_the_offsets_are_the_c_layout_of_the_header_fields():
    """The word indices the kernels and settings_buffer use are where a C compiler puts the header's fields
    (ctypes lays the structs out by the platform's rules; field order copied from DAQP 0.11.0's types.h
    and api.h)."""
    import ctypes as C

    class Problem(C.Structure):
        _fields_ = [("n", C.c_int), ("m", C.c_int), ("ms", C.c_int)]
        _fields_ += [(k, C.c_void_p) for k in ("H", "f", "A", "bupper", "blower", "sense", "break_points")]
        _fields_ += [("nh", C.c_int), ("problem_type", C.c_int)]

    class Settings(C.Structure):
        _fields_ = [(k, C.c_double) for k in ("primal_tol", "dual_tol", "zero_tol", "pivot_tol", "progress_tol")]
        _fields_ += [("cycle_tol", C.c_int), ("iter_limit", C.c_int)]
        _fields_ += [
            (k, C.c_double)
            for k in (
                "fval_bound",
                "eps_prox",
                "eta_prox",
                "rho_soft",
                "rel_subopt",
                "abs_subopt",
                "sing_tol",
                "refactor_tol",
                "time_limit",
                "w_soft",
            )
        ]
        _fields_ += [("eq_reduction", C.c_int), ("presolve", C.c_int)]

    class Result(C.Structure):
        _fields_ = [("x", C.c_void_p), ("lam", C.c_void_p), ("fval", C.c_double), ("soft_slack", C.c_double)]
        _fields_ += [("exitflag", C.c_int), ("iter", C.c_int), ("nodes", C.c_int)]
        _fields_ += [("solve_time", C.c_double), ("setup_time", C.c_double)]

    # fused._daqp: int32 words n 0, m 1, ms 2; int64 words H 2 .. sense 7; 10 words in all
    assert [Problem.n.offset, Problem.m.offset, Problem.ms.offset] == [0, 4, 8]
    assert [getattr(Problem, k).offset // 8 for k in ("H", "f", "A", "bupper", "blower", "sense")] == [2, 3, 4, 5, 6, 7]
    assert C.sizeof(Problem) <= 10 * 8
    # fused._daqp reads exitflag, iter (int32 words 8, 9), setup_time, solve_time (float64 words 7, 6)
    assert (Result.x.offset, Result.lam.offset) == (0, 8) and C.sizeof(Result) <= 8 * 8
    assert (Result.exitflag.offset // 4, Result.iter.offset // 4) == (8, 9)
    assert (Result.setup_time.offset // 8, Result.solve_time.offset // 8) == (7, 6)
    # settings_buffer's indices
    for k, i in daqp_c._SETTINGS_DOUBLES.items():
        assert getattr(Settings, k).offset == 8 * i, k
    for k, i in daqp_c._SETTINGS_INTS.items():
        assert getattr(Settings, k).offset == 4 * i, k
    assert C.sizeof(Settings) == 8 * daqp_c._SETTINGS_WORDS


@needs_c
def test_inconsistent_shapes_never_reach_daqp():
    """DAQP trusts the sizes in its struct: a call whose arrays disagree is refused before it is made."""
    from wpg_gym.compiled.fused import SHAPE_ERROR, _daqp

    buf = daqp_c.settings_buffer(SETTINGS)
    rng = np.random.default_rng(1)
    H, f, A, bu, bl, sense = _random_qp(rng, 6, 3, eq=0)
    good = dict(H=H, f=f, A=A, bu=bu, bl=bl, sense=sense, x=np.empty(6), lam=np.empty(9))
    flag = _daqp(H, f, A, bu, bl, sense, buf, good["x"], good["lam"])[0]
    assert flag == 1
    bad = {
        "H": H[:5, :5].copy(),
        "f": f[:5].copy(),
        "A": A[:, :5].copy(),
        "bl": bl[:8].copy(),
        "sense": sense[:8].copy(),
        "x": np.empty(5),
        "lam": np.empty(8),
    }
    for name, value in bad.items():
        args = {**good, name: value}
        out = _daqp(args["H"], args["f"], args["A"], args["bu"], args["bl"], args["sense"], buf, args["x"], args["lam"])
        assert out[0] == SHAPE_ERROR, name
    assert _daqp(H, f, A, bu[:8].copy(), bl, sense, buf, good["x"], good["lam"])[0] == SHAPE_ERROR


@needs_c
def test_other_layouts_and_dtypes_never_reach_daqp():
    """Only C-contiguous float64 arrays and an int32 sense are handed to C: a strided, Fortran-order or
    other-dtype argument is refused by the kernel's signature (daqp.solve would copy; C would misread)."""
    from wpg_gym.compiled.fused import _daqp

    buf = daqp_c.settings_buffer(SETTINGS)
    H, f, A, bu, bl, sense = _random_qp(np.random.default_rng(2), 6, 3, eq=0)
    x, lam = np.empty(6), np.empty(9)
    wide = np.zeros((3, 12))
    wide[:, ::2] = A
    for args in (
        (H, f, np.asfortranarray(A), bu, bl, sense),
        (H, f, wide[:, ::2], bu, bl, sense),
        (H, f, A, bu[::-1], bl, sense),
        (H, f, A, bu, bl, sense.astype(np.int64)),
        (H.astype(np.float32), f, A, bu, bl, sense),
    ):
        with pytest.raises(TypeError):
            _daqp(*args, buf, x, lam)


@needs_c
def test_a_filter_on_the_fused_cycle_pickles_and_walks_on():
    """The engine pickles without its kernel module and finds it again (deepcopy too)."""
    import copy
    import pickle

    env = gym.make("wpg_gym/SafeWalk1-v0").unwrapped
    env.reset(seed=0)
    env.step(np.zeros(3))
    state = env.filter.state()
    for twin in (pickle.loads(pickle.dumps(env.filter)), copy.deepcopy(env.filter)):
        assert twin.mpc.engine._fused is not None
        env.filter.load(state)
        a, b = env.filter.step([0.1, 0.0, 0.0]), twin.step([0.1, 0.0, 0.0])
        assert a.report.status == b.report.status == "solved"
        np.testing.assert_array_equal(a.com, b.com)  # the same cycles, on the fused path both
