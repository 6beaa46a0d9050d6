"""Whole walks against HuMoTo's C++ reference runs (tests/data/humoto).

Runs: "default" = hierarchy v0 (the ``humoto_hrp2`` preset), "terminal" = v2
(v0 plus TerminalConstraint on level 0); each on the DAQP and OSQP backends,
from the config built in code and from ``configs/humoto_*.yaml``. Every walk
runs once per module (module-scoped fixture).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import CONFIGS, build_config
from wpg_gym.config import humoto_hrp2, load_config
from wpg_gym.mpc import WalkingMPC

#: a cap on the cycles, so that a regression (a robot standing for ever) fails instead of hanging
MAX_CYCLES = 200


def run_walk(cfg):
    return WalkingMPC(cfg).run(max_cycles=MAX_CYCLES)


BACKENDS = ["daqp", "osqp"]
RUNS = ["default", "terminal"]
YAML = {"default": CONFIGS / "humoto_default.yaml", "terminal": CONFIGS / "humoto_terminal.yaml"}

#: tolerances of the contract (formulation §4); DAQP matches to ~1e-11 and is held to 1e-9
TOL = {"pos": 1e-6, "vel": 1e-6, "acc": 1e-5, "cop": 1e-6, "feet": 1e-6}
TOL_DAQP = 1e-9


def _config(run: str, backend: str, source: str):
    if source == "yaml":
        cfg = load_config(YAML[run])
        return dataclasses.replace(cfg, mpc=dataclasses.replace(cfg.mpc, solver=backend))
    if run == "default":
        cfg = humoto_hrp2()
        return dataclasses.replace(cfg, mpc=dataclasses.replace(cfg.mpc, solver=backend))
    return build_config(run, backend)


CASES = [(r, b, s) for s in ("code", "yaml") for r in RUNS for b in BACKENDS]


@pytest.fixture(scope="module", params=CASES, ids=[f"{r}-{b}-{s}" for r, b, s in CASES])
def case(request, load_reference):
    run, backend, source = request.param
    cfg = _config(run, backend, source)
    result = run_walk(cfg)
    return run, backend, result, load_reference(run)


def _tols(backend: str) -> dict[str, float]:
    if backend == "daqp":
        return {k: TOL_DAQP for k in TOL}
    return TOL


def test_cycles_and_stances(case):
    run, backend, res, ref = case
    assert res.n_cycles == ref.n_cycles == 74
    assert ref.final["mpc_iterations"] == 74
    assert list(res.stance) == list(ref.col("stance"))
    assert list(res.stance_next) == list(ref.col("stance_next"))
    assert res.final_stance == ref.final["final_stance"] == "DS"
    np.testing.assert_allclose(res.time, ref.col("time_s"), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(res.nvar, ref.col("nvar"))


def test_every_cycle_solved(case):
    run, backend, res, ref = case
    bad = [(r.iteration, r.status) for r in res.records if not r.ok or r.fallback]
    assert bad == []
    assert np.max(res.max_bound_violation) <= 1e-9


@pytest.mark.parametrize(
    "field,cols",
    [
        ("pos", (0, 3)),
        ("vel", (1, 4)),
        ("acc", (2, 5)),
    ],
)
def test_com_every_cycle(case, field, cols):
    run, backend, res, ref = case
    tol = _tols(backend)[field]
    for mine, theirs in ((res.com, ref.com("com")), (res.com_next, ref.com("com_next"))):
        err = np.max(np.abs(mine[:, cols] - theirs[:, cols]))
        assert err <= tol, f"CoM {field}: max error {err:.3g} > {tol:g}"


def test_applied_cop_every_cycle(case):
    run, backend, res, ref = case
    tol = _tols(backend)["cop"]
    err = np.max(np.abs(res.cop - ref.cols("cop_x", "cop_y")))
    assert err <= tol, f"applied CoP: max error {err:.3g}"
    err = np.max(np.abs(res.cop_local - ref.cols("cop_local_x", "cop_local_y")))
    assert err <= tol, f"local CoP Z_1: max error {err:.3g}"


def test_support_and_feet_every_cycle(case):
    run, backend, res, ref = case
    tol = _tols(backend)["feet"]
    np.testing.assert_allclose(res.p0, ref.cols("p0_x", "p0_y"), rtol=0, atol=tol)
    np.testing.assert_allclose(res.lfoot, ref.cols("lfoot_x", "lfoot_y", "lfoot_yaw"), rtol=0, atol=tol)
    np.testing.assert_allclose(res.rfoot, ref.cols("rfoot_x", "rfoot_y", "rfoot_yaw"), rtol=0, atol=tol)
    np.testing.assert_allclose(
        res.lfoot_next, ref.cols("lfoot_next_x", "lfoot_next_y", "lfoot_next_yaw"), rtol=0, atol=tol
    )
    np.testing.assert_allclose(
        res.rfoot_next, ref.cols("rfoot_next_x", "rfoot_next_y", "rfoot_next_yaw"), rtol=0, atol=tol
    )


def test_planned_steps_every_cycle(case):
    run, backend, res, ref = case
    tol = _tols(backend)["feet"]
    for mine, cols in ((res.step1, ("step1_x", "step1_y")), (res.step2, ("step2_x", "step2_y"))):
        theirs = ref.cols(*cols)
        np.testing.assert_array_equal(np.isnan(mine), np.isnan(theirs))
        m = ~np.isnan(theirs)
        assert np.max(np.abs(mine[m] - theirs[m])) <= tol


def test_landings(case):
    run, backend, res, ref = case
    tol = _tols(backend)["feet"]
    want = ref.final["landings"]
    assert len(res.landings) == len(want) == 7
    for k, ((foot, pose), w) in enumerate(zip(res.landings, want)):
        assert foot == w["foot"], k
        np.testing.assert_allclose(pose, [w["x"], w["y"], w["yaw"]], rtol=0, atol=tol, err_msg=f"landing {k}")


def test_final_state(case):
    run, backend, res, ref = case
    tols = _tols(backend)
    fc = ref.final["final_com"]
    np.testing.assert_allclose(res.final_com[[0, 3]], [fc["x"], fc["y"]], rtol=0, atol=tols["pos"])
    np.testing.assert_allclose(res.final_com[[1, 4]], [fc["dx"], fc["dy"]], rtol=0, atol=tols["vel"])
    np.testing.assert_allclose(res.final_com[[2, 5]], [fc["ddx"], fc["ddy"]], rtol=0, atol=tols["acc"])
    for mine, key in ((res.final_feet.left, "final_left_foot"), (res.final_feet.right, "final_right_foot")):
        f = ref.final[key]
        np.testing.assert_allclose(mine, [f["x"], f["y"], f["yaw"]], rtol=0, atol=tols["feet"])
    # the key numbers of the reference README
    expected_x = {"default": 0.262999, "terminal": 0.273650}[run]
    assert res.final_com[0] == pytest.approx(expected_x, abs=1e-6)


def test_yaml_configs_equal_code_configs():
    """configs/humoto_*.yaml describe the same walk as the configs built in code."""
    for run, path in YAML.items():
        loaded = load_config(path)
        built = build_config(run, loaded.mpc.solver)
        assert dataclasses.replace(loaded, name="x") == dataclasses.replace(built, name="x"), run
        assert loaded.name == path.stem
