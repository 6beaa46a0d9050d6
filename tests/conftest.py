"""Shared fixtures: the reference runs of HuMoTo's wpg04 in ``tests/data/humoto``.

The runs are part of the repository (provenance: ``tests/data/humoto/README.md``);
a missing file is an error, never a skip.
"""

from __future__ import annotations

import csv
import json
import math
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
REFERENCE = REPO / "tests" / "data" / "humoto"
CONFIGS = REPO / "configs"

#: the two reference runs: name -> file prefix
REFERENCE_RUNS = {"default": "wpg04_default", "terminal": "wpg04_terminal"}

#: CSV columns that hold text, not numbers
_TEXT_COLUMNS = {"stance", "stance_next", "var_step_intervals"}


class Reference:
    """One reference run: its per-cycle CSV, its QP solutions and its final JSON.

    ``rows`` is a list of dicts (numbers as float, empty cells NaN);
    ``col(name)`` is a column as a numpy array; ``solutions`` is a list of
    the QP solution vectors X (length nvar each); ``final`` the parsed JSON.
    """

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self.rows = _read_csv(REFERENCE / f"{prefix}.csv")
        sol_rows = _read_csv(REFERENCE / f"{prefix}_qp_solution.csv")
        self.solutions = []
        for r in sol_rows:
            n = int(r["nvar"])
            self.solutions.append(np.array([r[f"x{i}"] for i in range(n)], dtype=float))
        self.final = json.loads((REFERENCE / f"{prefix}_final.json").read_text())

    def col(self, name: str) -> np.ndarray:
        vals = [r[name] for r in self.rows]
        if name in _TEXT_COLUMNS:
            return np.array(vals, dtype=object)
        return np.array(vals, dtype=float)

    def cols(self, *names: str) -> np.ndarray:
        """Several numeric columns side by side, shape (cycles, len(names))."""
        return np.column_stack([self.col(n) for n in names])

    @property
    def n_cycles(self) -> int:
        return len(self.rows)

    def com(self, prefix: str = "com") -> np.ndarray:
        """The CoM 6-state [x, ẋ, ẍ, y, ẏ, ÿ] per cycle."""
        return self.cols(*(f"{prefix}_{s}" for s in ("x", "dx", "ddx", "y", "dy", "ddy")))

    def var_step_intervals(self) -> list[list[int]]:
        return [[int(t) for t in str(r["var_step_intervals"]).split()] for r in self.rows]


def _read_csv(path: Path) -> list[dict[str, Any]]:
    with open(path, newline="") as f:
        out = []
        for raw in csv.DictReader(f):
            row: dict[str, Any] = {}
            for k, v in raw.items():
                if k in _TEXT_COLUMNS:
                    row[k] = v
                elif v is None or v == "":
                    row[k] = math.nan
                else:
                    row[k] = float(v)
            out.append(row)
    return out


@cache
def _load_reference(name: str) -> Reference:
    return Reference(REFERENCE_RUNS[name])


@pytest.fixture(scope="session")
def load_reference():
    """A loader: ``load_reference("default")`` or ``load_reference("terminal")`` -> :class:`Reference`."""
    return _load_reference


@pytest.fixture(scope="session")
def ref_default(load_reference) -> Reference:
    return load_reference("default")


@pytest.fixture(scope="session")
def ref_terminal(load_reference) -> Reference:
    return load_reference("terminal")


# --------------------------------------------------------------------------- configs

#: HuMoTo's "v2": v0 plus the terminal constraint on the hard level
V2_HIERARCHY = [
    ["FootstepBounds", "CoPBounds", "TerminalConstraint"],
    ["CoMVelocity", "CoPVelocity", "CoPPosition"],
]


def build_config(run: str = "default", backend: str = "daqp", **sections: dict[str, Any]):
    """The config of a reference run ("default" = v0 preset, "terminal" = v2), on a backend.

    ``sections`` are merged into the dict given to ``from_dict`` (e.g.
    ``walk={"com_velocity": [0.2, 0.0]}``).
    """
    from wpg_gym.config import from_dict

    data: dict[str, Any] = {"mpc": {"solver": backend}}
    if run == "terminal":
        data["hierarchy"] = V2_HIERARCHY
    elif run != "default":
        raise ValueError(run)
    for k, v in sections.items():
        if isinstance(v, dict) and isinstance(data.get(k), dict):
            data[k] = {**data[k], **v}
        else:
            data[k] = v
    return from_dict(data)


@pytest.fixture(scope="session")
def make_config():
    """``make_config(run, backend, **sections)``: see :func:`build_config`."""
    return build_config


def random_rollouts(env, seeds, steps: int) -> None:
    """Seeded episodes of random actions (reset with the seed, its action space seeded too), each up to
    ``steps`` steps or until it ends: what the engine-comparison tests watch."""
    for seed in seeds:
        env.reset(seed=seed)
        env.action_space.seed(seed)
        for _ in range(steps):
            *_, term, trunc, _ = env.step(env.action_space.sample())
            if term or trunc:
                break


@pytest.fixture(autouse=True)
def _library_logging_restored():
    """A test that runs the CLI's main() leaves the library's stderr handler and level as they were."""
    import logging

    logger = logging.getLogger("wpg_gym")
    handlers, level = list(logger.handlers), logger.level
    yield
    logger.handlers[:] = handlers
    logger.setLevel(level)


def interrupt_training_at(monkeypatch, steps: int, inside_numba: bool = False) -> None:
    """Make agents.train's next run raise KeyboardInterrupt (Ctrl-C) once it has taken ``steps`` env steps;
    inside_numba: as a Ctrl-C inside a numba call comes out of it (a SystemError caused by the interrupt)."""
    from agents import callbacks

    step = callbacks.SafeWalkMetrics._on_step

    def interrupted(self):
        if self.num_timesteps >= steps:
            if not inside_numba:
                raise KeyboardInterrupt
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt as ki:
                raise SystemError("robot 0: CPUDispatcher(...) returned a result with an exception set") from ki
        return step(self)

    monkeypatch.setattr(callbacks.SafeWalkMetrics, "_on_step", interrupted)
