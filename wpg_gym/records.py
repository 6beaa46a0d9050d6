"""What a walk did, cycle by cycle: the records, the whole-walk arrays, the CSV.

:class:`CycleRecord` is one MPC cycle (what it saw, decided and did);
:class:`WalkResult` is a whole walk as numpy arrays, one row per cycle,
built from the records alone (no MPC object needed), with the clearance to
every obstacle at the samples and between them; :meth:`WalkResult.to_csv`
writes the reference runs' column names.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .audit import trajectory_clearance
from .gait import Feet
from .obstacles import Obstacle
from .plan import Plan

__all__ = ["CycleRecord", "WalkResult", "CSV_COLUMNS"]


@dataclass(slots=True)
class CycleRecord:
    """What one MPC cycle saw, decided and did."""

    iteration: int
    time: float
    stance: str
    stance_elapsed_ms: int
    stance_duration_ms: int
    nvar: int
    n_var_steps: int
    var_step_intervals: list[int]
    com: np.ndarray
    cop: np.ndarray
    cop_local: np.ndarray
    step1: np.ndarray
    step1_rel: np.ndarray
    step2: np.ndarray
    p0: np.ndarray
    lfoot: np.ndarray
    rfoot: np.ndarray
    com_next: np.ndarray | None = None
    stance_next: str = ""
    p0_next: np.ndarray | None = None
    lfoot_next: np.ndarray | None = None
    rfoot_next: np.ndarray | None = None
    # the solve: its status, iterations and the worst violation of a hard row at its solution
    status: str = "solved"
    ok: bool = True
    iterations: int = 0
    max_bound_violation: float = 0.0
    # wall-clock seconds forming and solving
    form_time: float = 0.0
    solve_time: float = 0.0
    # the committed plan followed (no new plan), and by how much the hard rows failed (the worst row, m; None
    # when not measured, phase1_status saying why: see QPResult)
    fallback: bool = False
    phase1_slack: float | None = 0.0
    phase1_status: str = ""
    # what happened
    landed: str | None = None
    standing: bool = False
    fallen: bool = False
    plan: Plan | None = None


CSV_COLUMNS = [
    "iteration",
    "time_s",
    "stance",
    "stance_elapsed_ms",
    "stance_duration_ms",
    "nvar",
    "n_var_steps",
    "var_step_intervals",
    "com_x",
    "com_dx",
    "com_ddx",
    "com_y",
    "com_dy",
    "com_ddy",
    "cop_x",
    "cop_y",
    "cop_local_x",
    "cop_local_y",
    "step1_x",
    "step1_y",
    "step1_rel_x",
    "step1_rel_y",
    "step2_x",
    "step2_y",
    "p0_x",
    "p0_y",
    "lfoot_x",
    "lfoot_y",
    "lfoot_yaw",
    "rfoot_x",
    "rfoot_y",
    "rfoot_yaw",
    "com_next_x",
    "com_next_dx",
    "com_next_ddx",
    "com_next_y",
    "com_next_dy",
    "com_next_ddy",
    "stance_next",
    "p0_next_x",
    "p0_next_y",
    "lfoot_next_x",
    "lfoot_next_y",
    "lfoot_next_yaw",
    "rfoot_next_x",
    "rfoot_next_y",
    "rfoot_next_yaw",
    "qp_status",
    "qp_iterations",
    "max_bound_violation",
    "solver_status",
    "fallback",
    "form_time_us",
    "solve_time_us",
]


@dataclass
class WalkResult:
    """A whole walk as numpy arrays, one row per MPC cycle."""

    time: np.ndarray
    stance: np.ndarray
    stance_next: np.ndarray
    com: np.ndarray
    com_next: np.ndarray
    cop: np.ndarray
    cop_local: np.ndarray
    p0: np.ndarray
    lfoot: np.ndarray
    rfoot: np.ndarray
    lfoot_next: np.ndarray
    rfoot_next: np.ndarray
    step1: np.ndarray
    step1_rel: np.ndarray
    step2: np.ndarray
    nvar: np.ndarray
    status: np.ndarray
    ok: np.ndarray
    fallback: np.ndarray
    iterations: np.ndarray
    max_bound_violation: np.ndarray
    form_time: np.ndarray
    solve_time: np.ndarray
    records: list[CycleRecord]
    final_com: np.ndarray
    final_feet: Feet | None
    final_stance: str
    landings: list[tuple[str, np.ndarray]]
    obstacles: tuple = ()
    required: np.ndarray = field(default_factory=lambda: np.zeros(0))
    clearance: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    clearance_between: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def min_clearance(self) -> np.ndarray:
        """Minimum clearance to each obstacle over the run, between samples included (K,)."""
        if self.clearance_between.size == 0:
            return np.full(len(self.obstacles), np.inf)
        return self.clearance_between.min(axis=0)

    @property
    def n_cycles(self) -> int:
        return len(self.time)

    @classmethod
    def from_records(
        cls,
        records: list[CycleRecord],
        *,
        T: float,
        omega: float,
        obstacles: Sequence[Obstacle] = (),
        required: Sequence[float] = (),
        final_com: np.ndarray | None = None,
        final_feet: Feet | None = None,
        final_stance: str = "",
    ) -> WalkResult:
        """A walk from its cycle records; T and ω rebuild the path between samples for the clearance.

        The final state defaults to the last record's next state.
        """

        def arr(name: str, width: int | None = None) -> np.ndarray:
            if not records:
                return np.zeros((0,) if width is None else (0, width))
            return np.array([getattr(r, name) for r in records])

        landings: list[tuple[str, np.ndarray]] = []
        for r in records:
            if r.landed == "left":
                landings.append(("left", r.lfoot_next))
            elif r.landed == "right":
                landings.append(("right", r.rfoot_next))
        last = records[-1] if records else None
        if final_com is None:
            final_com = last.com_next.copy() if last is not None else np.zeros(6)
        if final_feet is None and last is not None:
            final_feet = Feet(np.array(last.lfoot_next, dtype=float), np.array(last.rfoot_next, dtype=float))
        obstacles = tuple(obstacles)
        required = np.array(required, dtype=float)
        times, com, cop = arr("time"), arr("com", 6), arr("cop", 2)
        at, between = trajectory_clearance(obstacles, required, times, com, cop, T, omega)
        return cls(
            obstacles=obstacles,
            required=required,
            clearance=at,
            clearance_between=between,
            time=arr("time"),
            stance=arr("stance"),
            stance_next=arr("stance_next"),
            com=arr("com", 6),
            com_next=arr("com_next", 6),
            cop=arr("cop", 2),
            cop_local=arr("cop_local", 2),
            p0=arr("p0", 2),
            lfoot=arr("lfoot", 3),
            rfoot=arr("rfoot", 3),
            lfoot_next=arr("lfoot_next", 3),
            rfoot_next=arr("rfoot_next", 3),
            step1=arr("step1", 2),
            step1_rel=arr("step1_rel", 2),
            step2=arr("step2", 2),
            nvar=arr("nvar"),
            status=arr("status"),
            ok=arr("ok"),
            fallback=arr("fallback"),
            iterations=arr("iterations"),
            max_bound_violation=arr("max_bound_violation"),
            form_time=arr("form_time"),
            solve_time=arr("solve_time"),
            records=records,
            final_com=final_com,
            final_feet=final_feet,
            final_stance=final_stance,
            landings=landings,
        )

    def rows(self) -> list[dict[str, Any]]:
        out = []
        for r in self.records:
            d: dict[str, Any] = {
                "iteration": r.iteration,
                "time_s": round(r.time, 10),
                "stance": r.stance,
                "stance_elapsed_ms": r.stance_elapsed_ms,
                "stance_duration_ms": r.stance_duration_ms,
                "nvar": r.nvar,
                "n_var_steps": r.n_var_steps,
                "var_step_intervals": " ".join(str(k) for k in r.var_step_intervals),
            }
            for pre, v in (("com", r.com), ("com_next", r.com_next)):
                for i, s in enumerate(("x", "dx", "ddx", "y", "dy", "ddy")):
                    d[f"{pre}_{s}"] = v[i]
            for pre, v in (
                ("cop", r.cop),
                ("cop_local", r.cop_local),
                ("step1", r.step1),
                ("step1_rel", r.step1_rel),
                ("step2", r.step2),
                ("p0", r.p0),
                ("p0_next", r.p0_next),
            ):
                d[f"{pre}_x"], d[f"{pre}_y"] = v[0], v[1]
            for pre, v in (
                ("lfoot", r.lfoot),
                ("rfoot", r.rfoot),
                ("lfoot_next", r.lfoot_next),
                ("rfoot_next", r.rfoot_next),
            ):
                d[f"{pre}_x"], d[f"{pre}_y"], d[f"{pre}_yaw"] = v[0], v[1], v[2]
            d["stance_next"] = r.stance_next
            d["qp_status"] = 1 if r.ok else 0
            d["qp_iterations"] = r.iterations
            d["max_bound_violation"] = r.max_bound_violation
            d["solver_status"] = r.status
            d["fallback"] = int(r.fallback)
            d["form_time_us"] = r.form_time * 1e6
            d["solve_time_us"] = r.solve_time * 1e6
            d["standing"] = int(r.standing)
            out.append(d)
        for i in range(len(self.obstacles)):
            for d, a, b in zip(out, self.clearance[:, i], self.clearance_between[:, i]):
                d[f"clearance_{i}"] = a
                d[f"clearance_between_{i}"] = b
        return out

    def to_csv(self, path: str | Path, extra_columns: Sequence[str] = ()) -> None:
        """Write one row per cycle with the reference CSV's column names (NaN cells empty)."""
        cols = CSV_COLUMNS + ["standing"]
        for i in range(len(self.obstacles)):
            cols += [f"clearance_{i}", f"clearance_between_{i}"]
        cols += [c for c in extra_columns if c not in cols]
        with open(path, "w", newline="") as f:
            wr = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
            wr.writeheader()
            for d in self.rows():
                wr.writerow(
                    {
                        k: (
                            ""
                            if isinstance(v, float) and math.isnan(v)
                            else (repr(float(v)) if isinstance(v, (float, np.floating)) else v)
                        )
                        for k, v in d.items()
                    }
                )

    def summary(self) -> dict[str, Any]:
        ok = self.ok.astype(bool)
        # the reference README's window: from the end of the first DS to the final DS
        final = np.array([r.stance == "DS" and t > 0.35 for r, t in zip(self.records, self.time)], dtype=bool)
        first_final = int(np.argmax(final)) if final.any() else self.n_cycles
        walking = (self.time > 0.25) & (np.arange(self.n_cycles) < first_final)
        return {
            "cycles": self.n_cycles,
            "final_time_s": float(self.time[-1] + (self.time[1] - self.time[0])) if self.n_cycles > 1 else 0.0,
            "final_stance": self.final_stance,
            "final_com": self.final_com.tolist(),
            "steps_landed": len(self.landings),
            "mean_vx": float(np.mean(self.com[walking, 1])) if walking.any() else 0.0,
            "failed_cycles": int((~ok).sum()),
            "max_bound_violation": float(np.max(self.max_bound_violation)) if self.n_cycles else 0.0,
            "form_us_median": float(np.median(self.form_time) * 1e6) if self.n_cycles else 0.0,
            "solve_us_median": float(np.median(self.solve_time) * 1e6) if self.n_cycles else 0.0,
            "fallback_cycles": int(np.sum(self.fallback)) if self.n_cycles else 0,
            "fallen": bool(self.records[-1].fallen) if self.n_cycles else False,
            "min_clearance": [float(v) for v in self.min_clearance],
        }
