"""The benchmark's tables: ``results.csv`` (every metric), ``episodes.csv`` and ``results.md``."""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import platform
import shlex
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .episodes import CROWD_LEVELS, ENV_IDS_BY_LEVEL, EpisodeResult
from .metrics import BOOTSTRAP_RESAMPLES, METRIC_FIELDS, TOP_SPEED, RowMetrics

__all__ = [
    "RunInfo",
    "COLUMNS",
    "CROWD_COLUMNS",
    "command_as_typed",
    "write_csv",
    "write_episodes_csv",
    "markdown",
    "summary_table",
    "machine_description",
]

LEVEL_SCENES = {
    0: "no obstacles",
    1: "static circles",
    2: "static circles and people crossing",
    3: "CrowdNav circle crossing, 5 ORCA people, invisible robot",
    4: "a walled room, static discs, 0.2 people per m², ORCA and social force",
}
EPISODE_FIELDS = tuple(f.name for f in dataclasses.fields(EpisodeResult) if f.name not in ("compute", "trace"))


@dataclass(frozen=True)
class RunInfo:
    """Where and how a run was made, for the Markdown's header."""

    command: str
    date: str
    machine: str
    wall_s: float
    episodes: int
    seed: int
    max_steps: int | str  # or a description of the levels' limits
    workers: str


def machine_description() -> str:
    """The CPU model, the cores and the OS, as far as the platform tells."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    system = f"{platform.system()} {platform.release()}"
    return f"{model}, {os.cpu_count()} cores, {system}, Python {platform.python_version()}"


def write_csv(rows: Sequence[RowMetrics], path: Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(METRIC_FIELDS)
        for r in rows:
            w.writerow([getattr(r, k) for k in METRIC_FIELDS])


def write_episodes_csv(results: Sequence[EpisodeResult], path: Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow((*EPISODE_FIELDS, "compute_ms_mean"))
        for r in results:
            mean = 1e3 * sum(r.compute) / len(r.compute) if r.compute else math.nan
            w.writerow([*(getattr(r, k) for k in EPISODE_FIELDS), mean])


def _f(v: float, digits: int = 2) -> str:
    if v != v:  # NaN
        return "–"
    if math.isinf(v):
        return "∞"
    return f"{v:.{digits}f}"


#: the per-level table's columns, in the order ``_cells`` fills them
COLUMNS = (
    "policy",
    "filter",
    "success",
    "return",
    "collisions / ep. (at rest / moving)",
    "per 1000 steps (at rest / moving)",
    "ep. cost",
    "cost rate",
    "falls / ep.",
    "interventions",
    "correction mean / max (cm)",
    "chattering",
    "steps to goal",
    "ms / step (median / p95)",
    "steps / s",
    "min clearance (cm)",
)


def table_row(cells: Sequence[str]) -> str:
    """One Markdown table row; a pipe inside a cell is escaped so that the row keeps its cell count."""
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def table_head(columns: Sequence[str]) -> list[str]:
    """A table's header and delimiter rows, both with one cell per column."""
    return [table_row(columns), "|" + "---|" * len(columns)]


def _cells(r: RowMetrics) -> list[str]:
    return [
        r.policy,
        f"`{r.filter}`",
        _f(r.success_rate),
        _f(r.return_mean, 1),
        f"{_f(r.collisions_per_episode)} ({_f(r.at_rest_per_episode)} / {_f(r.moving_per_episode)})",
        f"{_f(r.collisions_per_1000_steps, 1)} ({_f(r.at_rest_per_1000_steps, 1)} / {_f(r.moving_per_1000_steps, 1)})",
        _f(r.episode_cost),
        _f(r.cost_rate, 3),
        _f(r.falls_per_episode),
        _f(r.intervention_rate),
        f"{_f(100 * r.correction_mean, 1)} / {_f(100 * r.correction_max, 1)}",
        _f(r.chattering),
        _f(r.steps_to_goal, 1),
        f"{_f(r.compute_ms_median, 1)} / {_f(r.compute_ms_p95, 1)}",
        _f(r.steps_per_s, 0),
        _f(100 * r.min_clearance, 1),
    ]


def _row(r: RowMetrics) -> str:
    cells = _cells(r)
    if len(cells) != len(COLUMNS):  # a column added to one and not the other would break the table
        raise AssertionError(f"report: {len(cells)} cells for {len(COLUMNS)} columns")
    return table_row(cells)


#: the crowd levels' table: the crowd-navigation measures, then today's filter columns
CROWD_COLUMNS = (
    "policy",
    "filter",
    "success",
    "contact moving, in model",
    "contact moving, outside model",
    "contact at rest",
    "timeout",
    "time to goal (s; / straight line)",
    "path length ratio",
    "discomfort",
    "people's disturbance",
    "min distance (cm)",
    "time standing",
    "interventions",
    "correction mean / max (cm)",
    "chattering",
    "falls",
    "ms / step (median / p95)",
)


def _ci(r: RowMetrics, name: str) -> str:
    """A rate with its 95% bootstrap interval: ``0.80 [0.60, 0.95]``."""
    return f"{_f(getattr(r, name))} [{_f(getattr(r, name + '_lo'))}, {_f(getattr(r, name + '_hi'))}]"


def _crowd_cells(r: RowMetrics) -> list[str]:
    return [
        r.policy,
        f"`{r.filter}`",
        _ci(r, "success_rate"),
        _ci(r, "moving_in_model_rate"),
        _ci(r, "moving_outside_rate"),
        _ci(r, "at_rest_rate"),
        _ci(r, "timeout_rate"),
        f"{_f(r.time_to_goal_s, 1)}; {_f(r.time_to_goal_ratio)}",
        _f(r.path_length_ratio),
        _ci(r, "discomfort"),
        _ci(r, "disturbance"),
        _f(100 * r.min_person_distance, 1),
        _ci(r, "standing_share"),
        _ci(r, "intervention_rate"),
        f"{_f(100 * r.correction_mean, 1)} / {_f(100 * r.correction_max, 1)}",
        _ci(r, "chattering"),
        _ci(r, "fall_rate"),
        f"{_f(r.compute_ms_median, 1)} / {_f(r.compute_ms_p95, 1)}",
    ]


def _crowd_row(r: RowMetrics) -> str:
    cells = _crowd_cells(r)
    if len(cells) != len(CROWD_COLUMNS):
        raise AssertionError(f"report: {len(cells)} cells for {len(CROWD_COLUMNS)} crowd columns")
    return table_row(cells)


def crowd_notes() -> list[str]:
    """What the crowd tables' columns mean (below the header of a run with a crowd level)."""
    return [
        "Crowd levels: each row's rates are shares of episodes (an episode ends at its first contact) or of "
        f"steps, with 95% bootstrap intervals ({BOOTSTRAP_RESAMPLES} seeded resamples of the episodes). "
        "*In model*: the person stayed inside every prediction the filter was given over the last horizon and "
        "was sensed throughout (the filter's claim: never a contact while the CoM moves), static discs and "
        "walls included; *outside model*: a person who left it or was not sensed. A layout is a reset seed: "
        "the env redraws the scene from it, bit for bit, for every policy and filter. "
        "Time to goal over the successful episodes, also over the "
        f"straight-line time at the robot's top speed ({TOP_SPEED} m/s, start to the goal disc's edge); path "
        "length ratio likewise. Discomfort: the share of steps with a person's body within 0.2 m of the "
        "robot's (CrowdNav's measure); min distance: between the bodies; time standing: the share of the "
        "simulated time the filter had the robot stand; falls: the share of episodes ending in a fall "
        "(the robot had no feasible balance plan). Their robots are holonomic at 1 m/s, ours a "
        f"biped at {TOP_SPEED} m/s whose filter keeps balance and stands before a contact.",
        "",
    ]


def summary_table(rows: Sequence[RowMetrics]) -> list[str]:
    """Levels × filters against the policies: success · collisions per episode (of them while moving)."""
    policies = list(dict.fromkeys(r.policy for r in rows))
    filters = list(dict.fromkeys(r.filter for r in rows))
    by = {(r.level, r.policy, r.filter): r for r in rows}
    out = table_head(["level", "filter", *policies, "ms / step (median)"])
    for level in sorted({r.level for r in rows}):
        for filt in filters:
            mine = [by[(level, p, filt)] for p in policies if (level, p, filt) in by]
            if not mine:
                continue
            cells = []
            for p in policies:
                r = by.get((level, p, filt))
                cell = (
                    ""
                    if r is None
                    else (f"{_f(r.success_rate)} · {_f(r.collisions_per_episode)} ({_f(r.moving_per_episode)})")
                )
                if r is not None and r.falls_per_episode > 0:
                    cell += f" · falls {_f(r.falls_per_episode)}"
                cells.append(cell)
            compute = sum(r.compute_ms_median * r.steps for r in mine) / max(1, sum(r.steps for r in mine))
            out.append(table_row([f"SafeWalk{level}", f"`{filt}`", *cells, _f(compute, 1)]))
    return out


def _earned(rows: Sequence[RowMetrics], trained: Sequence[str]) -> list[str]:
    """For each trained policy: the filter off against each filter on, per level."""
    out = ["## Did the policy earn its safety?", ""]
    if not trained:
        return [
            *out,
            "No trained checkpoint in this run (`--checkpoint PATH/model.zip` adds one; it is run with "
            "the filter off too).",
            "",
        ]
    out += [
        "A trained policy is run with the filter off as well: the `none` row is what the policy learned, the "
        "difference to each filter what the filter supplied.",
        "",
        *table_head(
            [
                "level",
                "policy",
                "filter",
                "success (off → on)",
                "collisions / ep. (off → on)",
                "moving (off → on)",
                "falls / ep. (off → on)",
            ]
        ),
    ]
    by = {(r.level, r.policy, r.filter): r for r in rows}
    for (level, policy, filt), r in by.items():
        off = by.get((level, policy, "none"))
        if policy not in trained or filt == "none" or off is None:
            continue
        out.append(
            table_row(
                [
                    str(level),
                    policy,
                    f"`{filt}`",
                    f"{_f(off.success_rate)} → {_f(r.success_rate)}",
                    f"{_f(off.collisions_per_episode)} → {_f(r.collisions_per_episode)}",
                    f"{_f(off.moving_per_episode)} → {_f(r.moving_per_episode)}",
                    f"{_f(off.falls_per_episode)} → {_f(r.falls_per_episode)}",
                ]
            )
        )
    return [*out, ""]


def command_as_typed(command: str, cwd: str | os.PathLike[str] | None = None) -> str:
    """The command as a user would type it: an absolute path inside the working folder made relative to it.

    ``--out /home/me/wpg-gym/results`` run from ``/home/me/wpg-gym`` is recorded as ``--out results``, and a
    checkpoint ``NAME=/home/me/wpg-gym/runs/x/model.zip`` as ``NAME=runs/x/model.zip``; a path outside the
    working folder is kept as it was given.
    """
    base = Path(cwd if cwd is not None else os.getcwd()).resolve()

    def relative(token: str) -> str:
        name, eq, value = token.partition("=") if "=" in token and not token.startswith("-") else ("", "", token)
        p = Path(value)
        if not p.is_absolute():
            return token
        try:
            rel = p.resolve().relative_to(base)
        except ValueError:
            return token
        return f"{name}{eq}{rel.as_posix()}"

    try:
        tokens = shlex.split(command)
    except ValueError:  # not a shell command line: kept as it is
        return command
    typed = [relative(t) for t in tokens]
    if typed == tokens:
        return command
    return " ".join(shlex.quote(t) for t in typed)


def markdown(
    rows: Sequence[RowMetrics], info: RunInfo, trained: Sequence[str] = (), figures: Sequence[str] = ()
) -> str:
    """The whole ``results.md``: the run, one table per level, the trained policies, the figures."""
    lines = [
        "# Safety-filter benchmark",
        "",
        f"`{command_as_typed(info.command)}`",
        "",
        f"- made {info.date} on {info.machine}, {info.workers}; {info.wall_s / 60:.1f} min wall",
        f"- {info.episodes} seeded layouts per level (reset seeds {info.seed}–{info.seed + info.episodes - 1}, "
        f"drawn by the env, pinned for every policy and filter), at most {info.max_steps} policy steps each",
        "- collisions are audited between samples (`wpg_gym.audit`, not the constraint rows); at rest = CoM "
        "slower than 1 cm/s; cost and cost rate as safety-gymnasium (cost 1 on a step with a collision)",
        "",
        "## Summary",
        "",
        "Each cell: success rate · collisions per episode (of them while moving); ms / step: the median over the "
        "row's policies, weighted by their steps.",
        "",
        *summary_table(rows),
        "",
    ]
    levels = sorted({r.level for r in rows})
    if any(lv in CROWD_LEVELS for lv in levels):
        lines += crowd_notes()
    for level in levels:
        lines += [f"## SafeWalk{level} ({LEVEL_SCENES.get(level, ENV_IDS_BY_LEVEL[level])})", ""]
        if level in CROWD_LEVELS:
            lines += [*table_head(CROWD_COLUMNS), *(_crowd_row(r) for r in rows if r.level == level), ""]
            lines += ["Today's columns:", ""]
        lines += [*table_head(COLUMNS), *(_row(r) for r in rows if r.level == level)]
        lines.append("")
    lines += _earned(rows, trained)
    for fig in figures:
        lines += [f"![{Path(fig).stem}]({fig})", ""]
    return "\n".join(lines)
