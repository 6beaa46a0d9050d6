"""The safety-filter benchmark (``wpg-gym bench``): how much safety each filter buys, at what cost.

- :mod:`.episodes`: one episode (layout, policy, filter) and its per-step records and summary;
- :mod:`.metrics`: the table's metrics from the episodes;
- :mod:`.runner`: seeded layouts, the tasks, local processes or Ray, the progress bar;
- :mod:`.report`, :mod:`.plots`: results.md / results.csv / episodes.csv, and the figures;
- :mod:`.bench`: a whole run; :mod:`.cli`: the ``bench`` subcommand.
"""

from .bench import BenchOutput, run_benchmark
from .episodes import EpisodeResult, EpisodeTask, Layout, PolicySpec, StepRecord, run_episode, summarize_episode
from .metrics import RowMetrics, aggregate, row_metrics
from .runner import BenchConfig, draw_layouts, make_tasks, run_tasks

__all__ = [
    "BenchConfig",
    "BenchOutput",
    "EpisodeResult",
    "EpisodeTask",
    "Layout",
    "PolicySpec",
    "RowMetrics",
    "StepRecord",
    "aggregate",
    "draw_layouts",
    "make_tasks",
    "row_metrics",
    "run_benchmark",
    "run_episode",
    "run_tasks",
    "summarize_episode",
]
