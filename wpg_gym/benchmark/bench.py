"""One benchmark run, end to end: layouts, episodes, tables and figures in an output folder."""

from __future__ import annotations

import datetime
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from .episodes import EpisodeResult
from .journal import Journal, run_identity
from .metrics import RowMetrics, aggregate
from .report import RunInfo, machine_description, markdown, write_csv, write_episodes_csv
from .runner import BenchConfig, draw_layouts, make_tasks, run_tasks

__all__ = ["BenchOutput", "run_benchmark", "OUTPUT_FILES"]

#: what a run writes (the figures unless plots are off)
OUTPUT_FILES = ("results.md", "results.csv", "episodes.csv", "success_vs_collisions.png", "gallery.png")


@dataclass(frozen=True)
class BenchOutput:
    rows: list[RowMetrics]
    results: list[EpisodeResult]
    files: list[Path]
    wall_s: float
    resumed: int = 0  # episodes taken from an interrupted run's journal (not run, nor timed, here)


def run_benchmark(
    cfg: BenchConfig, out: Path, command: str = "wpg-gym bench", progress: bool = True, plots: bool = True
) -> BenchOutput:
    """Run every (level, policy, filter) on the same seeded layouts and write the tables and figures to ``out``."""
    t0 = time.perf_counter()
    journal = Journal(out, run_identity(cfg))  # what an interrupted run of this command made (see journal.py)
    layouts = {level: draw_layouts(level, cfg.episodes, cfg.seed, cfg.crowd) for level in cfg.levels}
    tasks = make_tasks(cfg, layouts)
    todo = journal.missing(tasks)
    if len(todo) < len(tasks):
        print(f"resuming from {journal.path}: {len(tasks) - len(todo)} of {len(tasks)} episodes done", file=sys.stderr)
    run_tasks(todo, cfg.workers, cfg.ray_address, progress, on_result=journal.add)
    results = journal.results(tasks)
    rows = aggregate(results, cfg.filters if "none" in cfg.filters else ("none", *cfg.filters))
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "results.csv", out / "episodes.csv"]
    write_csv(rows, files[0])
    write_episodes_csv(results, files[1])
    where = f"Ray at {cfg.ray_address}" if cfg.ray_address else f"{cfg.workers} local worker process(es)"
    trained = [p.name for p in cfg.policies if p.trained]

    def write_markdown(figures: list[str]) -> None:
        info = RunInfo(
            command,
            datetime.date.today().isoformat(),
            machine_description(),
            time.perf_counter() - t0,
            cfg.episodes,
            cfg.seed,
            cfg.steps_description(),
            where,
        )
        (out / "results.md").write_text(markdown(rows, info, trained, figures))

    write_markdown([])  # the tables are kept even if a figure fails
    figures: list[str] = []
    if plots:
        from .plots import plot_gallery, plot_success_vs_collisions

        plot_success_vs_collisions(rows, out / "success_vs_collisions.png")
        figures.append("success_vs_collisions.png")
        if plot_gallery(results, out / "gallery.png", cfg.gallery_policy, [r.filter for r in rows]):
            figures.append("gallery.png")
        write_markdown(figures)
    files = [out / "results.md", *files, *(out / f for f in figures)]
    journal.close()  # the run is whole: its tables are written, the journal is not needed to resume
    return BenchOutput(rows, results, files, time.perf_counter() - t0, len(tasks) - len(todo))
