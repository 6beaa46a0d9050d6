"""Results over training seeds: a table against the baselines, and the learning curve.

    python -m agents.results --configs ppo_safewalk1 ppo_safewalk2 --seeds 0 1 2 --out results
    python -m agents.results --configs ppo_safewalk1 --seeds 0 1 --timesteps 4000 --episodes 10 --out /tmp/tiny

For each training config and seed, trains (``OUT/runs/<config>/seed<k>``; a finished run is reused, an
interrupted one resumed from its latest checkpoint), then evaluates the final and the best model (chosen
on the periodic evaluations' layouts, seeds 10000+) on ``--episodes`` test layouts (seeds 20000+, seen
neither in training nor in the selection), with the filter and without it: what the policy learned, and
what the filter supplied. The baselines run on the same test layouts. Writes:

- ``results.md`` and ``results.csv``: one row per (env, policy, model, filter): mean ± standard deviation
  across seeds of success and collision rates; moving collisions and collisions at rest summed over seeds;
  interventions and fallbacks per step; the env steps at which the periodic evaluation first reached
  80% success (mean over the seeds that did); training wall time; moving collisions during training;
- ``results.json``: every evaluation;
- ``learning_curve.png``: periodic-evaluation success against env steps, every seed and their mean,
  one panel per config, with the best baseline's test success (filter on) for reference.

Every evaluation is cached beside its run (``test_<model>_<filter>_<episodes>ep_<steps>.json``) or under
``OUT/baselines``, so running the command again only does what is missing.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wpg_gym.config import ConfigError

from .baselines import BASELINES
from .config import TEST_SEED, TrainConfig, load_train_config
from .evaluate import evaluate
from .runs import RunFiles, load_policy, read_evals

__all__ = ["Row", "RunOutcome", "run_results", "aggregate", "write_table", "plot_learning_curve", "main"]

FILTERS = ("mpc", "none")
#: the success rate whose first crossing in the periodic evaluations is reported
REACH = 0.8


@dataclass(frozen=True)
class RunOutcome:
    """One trained seed: its config, training summary and test evaluations keyed (model, filter)."""

    config_name: str
    seed: int
    cfg: TrainConfig
    files: RunFiles
    summary: dict[str, Any]
    tests: dict[tuple[str, str], dict[str, Any]] = field(default_factory=dict)

    @property
    def steps_to_reach(self) -> float | None:
        for row in read_evals(self.files.evals):
            if row["success_rate"] >= REACH:
                return row["timesteps"]
        return None


@dataclass(frozen=True)
class Row:
    env: str
    policy: str
    model: str
    filter: str
    seeds: int
    success_mean: float
    success_std: float
    collision_mean: float
    collision_std: float
    collisions_moving: int
    collisions_at_rest: int
    interventions_per_step: float
    fallbacks_per_step: float
    mean_length: float
    steps_to_80: float | None = None
    seeds_reaching_80: int | None = None
    train_minutes: float | None = None
    train_collisions_moving: int | None = None
    train_steps: int | None = None


def _cached(path: Path, compute) -> dict[str, Any]:
    if path.is_file():
        return json.loads(path.read_text())
    res = compute()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(res, indent=2))
    return res


def train_seed(name: str, base: TrainConfig, seed: int, out: Path) -> RunOutcome:
    """Train one seed (reusing a finished run, resuming an interrupted one)."""
    from .train import train

    cfg = dataclasses.replace(base, seed=seed, out=str(out / "runs" / name / f"seed{seed}"))
    files = RunFiles(Path(cfg.out))
    summary = json.loads(files.summary.read_text()) if files.summary.is_file() else None
    if summary is None or summary["timesteps"] < cfg.total_timesteps:
        resume = files.latest_checkpoint()
        if summary is not None:
            resume = files.model  # finished with a smaller budget: go on from its final model
        print(
            f"== train {name} seed {seed} ({cfg.total_timesteps} env steps)"
            + (f", resuming {resume}" if resume else ""),
            flush=True,
        )
        summary = train(cfg, resume=resume).to_dict()
    return RunOutcome(name, seed, cfg, files, summary)


def evaluate_run(run: RunOutcome, models: Sequence[str], episodes: int) -> None:
    """The test evaluations of a run (final/best × filter on/off), cached in the run folder."""
    for which in models:
        for f in FILTERS:

            def compute(which=which, f=f):
                policy = load_policy(run.files.root, which)
                return evaluate(policy.act, run.cfg.env_id, f, episodes, run.cfg.max_episode_steps, seed0=TEST_SEED)

            steps = run.summary["timesteps"]  # a run trained further gets new evaluations
            run.tests[(which, f)] = _cached(run.files.root / f"test_{which}_{f}_{episodes}ep_{steps}.json", compute)


def evaluate_baselines(envs: Sequence[str], names: Sequence[str], episodes: int, out: Path) -> dict:
    res = {}
    for env_id in envs:
        for name in names:
            for f in FILTERS:
                path = out / "baselines" / f"{env_id.split('/')[-1]}_{name}_{f}_{episodes}.json"
                res[(env_id, name, f)] = _cached(
                    path,
                    lambda env_id=env_id, name=name, f=f: evaluate(
                        BASELINES[name](), env_id, f, episodes, seed0=TEST_SEED
                    ),
                )
    return res


def _mean_std(values: Sequence[float]) -> tuple[float, float]:
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1)) if len(a) > 1 else 0.0


def _row(env: str, policy: str, model: str, f: str, evals: Sequence[dict[str, Any]], **extra: Any) -> Row:
    sm, ss = _mean_std([e["success_rate"] for e in evals])
    cm, cs = _mean_std([e["collision_rate"] for e in evals])
    return Row(
        env,
        policy,
        model,
        f,
        len(evals),
        sm,
        ss,
        cm,
        cs,
        int(sum(e["collisions_moving"] for e in evals)),
        int(sum(e["collisions_at_rest"] for e in evals)),
        float(np.mean([e["interventions_per_step"] for e in evals])),
        float(np.mean([e["fallbacks_per_step"] for e in evals])),
        float(np.mean([e["mean_length"] for e in evals])),
        **extra,
    )


def aggregate(runs: Sequence[RunOutcome], baselines: dict, models: Sequence[str]) -> list[Row]:
    rows = []
    by_config: dict[str, list[RunOutcome]] = {}
    for r in runs:
        by_config.setdefault(r.config_name, []).append(r)
    for name, group in by_config.items():
        env = group[0].cfg.env_id
        reach = [r.steps_to_reach for r in group]
        reached = [s for s in reach if s is not None]
        extra = {
            "steps_to_80": float(np.mean(reached)) if reached else None,
            "seeds_reaching_80": len(reached),
            "train_minutes": float(np.mean([r.summary["train_seconds"] for r in group])) / 60,
            "train_collisions_moving": int(sum(r.summary["tally"]["collisions_moving"] for r in group)),
            "train_steps": int(np.mean([r.summary["timesteps"] for r in group])),
        }
        for which in models:
            for f in FILTERS:
                rows.append(_row(env, name, which, f, [r.tests[(which, f)] for r in group], **extra))
    for (env, name, f), res in baselines.items():
        rows.append(_row(env, name, "baseline", f, [res]))
    order = {"final": 0, "best": 1, "baseline": 2}
    return sorted(rows, key=lambda r: (r.env, r.model == "baseline", r.policy, order[r.model], r.filter))


def _pct(mean: float, std: float, n: int) -> str:
    return f"{100 * mean:.0f}%" + (f" ± {100 * std:.0f}" if n > 1 else "")


def write_table(rows: Sequence[Row], out: Path, episodes: int) -> tuple[Path, Path]:
    md, csv_path = out / "results.md", out / "results.csv"
    head = [
        "env",
        "policy",
        "model",
        "filter",
        "seeds",
        "success",
        "episodes with a collision",
        "collisions moving / at rest",
        "interventions / step",
        "fallbacks / step",
        "mean length",
        f"steps to {REACH:.0%} (seeds)",
        "env steps",
        "train min",
        "training moving collisions",
    ]
    lines = [
        f"Test layouts: {episodes} per evaluation, seeds {TEST_SEED}–{TEST_SEED + episodes - 1}; mean ± std "
        f"over training seeds.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for r in rows:
        reach = (
            "–"
            if r.seeds_reaching_80 is None
            else (
                f"{r.steps_to_80 / 1000:.0f}k ({r.seeds_reaching_80}/{r.seeds})"
                if r.steps_to_80 is not None
                else f"not reached (0/{r.seeds})"
            )
        )
        cells = [
            r.env.split("/")[-1],
            r.policy,
            r.model,
            r.filter,
            str(r.seeds),
            _pct(r.success_mean, r.success_std, r.seeds),
            _pct(r.collision_mean, r.collision_std, r.seeds),
            f"{r.collisions_moving} / {r.collisions_at_rest}",
            "–" if r.filter == "none" else f"{r.interventions_per_step:.2f}",
            "–" if r.filter == "none" else f"{r.fallbacks_per_step:.3f}",
            f"{r.mean_length:.0f}",
            reach,
            "–" if r.train_steps is None else f"{r.train_steps / 1000:.0f}k",
            "–" if r.train_minutes is None else f"{r.train_minutes:.1f}",
            "–" if r.train_collisions_moving is None else str(r.train_collisions_moving),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    md.write_text("\n".join(lines) + "\n")
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(asdict(rows[0]))) if rows else None
        if w is not None:
            w.writeheader()
            w.writerows(asdict(r) for r in rows)
    return md, csv_path


def plot_learning_curve(runs: Sequence[RunOutcome], baselines: dict, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(r.config_name for r in runs))
    fig = Figure(figsize=(5.5 * len(names), 4.0), dpi=110)
    for i, name in enumerate(names):
        ax = fig.add_subplot(1, len(names), i + 1)
        group = [r for r in runs if r.config_name == name]
        curves = []
        for r in group:
            rows = read_evals(r.files.evals)
            x, y = [row["timesteps"] for row in rows], [row["success_rate"] for row in rows]
            ax.plot(x, y, lw=1.0, alpha=0.55, label=f"seed {r.seed}")
            curves.append((x, y))
        if curves:
            grid = np.array(sorted({t for x, _ in curves for t in x}))
            interp = np.array([np.interp(grid, x, y) for x, y in curves if len(x)])
            if len(interp):
                ax.plot(grid, interp.mean(axis=0), lw=2.4, color="black", label=f"mean of {len(interp)}")
        env = group[0].cfg.env_id
        best = max(
            ((n, res["success_rate"]) for (e, n, f), res in baselines.items() if e == env and f == "mpc"),
            key=lambda t: t[1],
            default=None,
        )
        if best is not None:
            ax.axhline(best[1], ls="--", color="tab:gray", label=f"{best[0]} (test, filter on)")
        ax.axhline(REACH, ls=":", color="tab:green", lw=0.8)
        ax.set_title(f"{name} ({env.split('/')[-1]}, filter {group[0].cfg.safety_filter})")
        ax.set_xlabel("env steps")
        ax.set_ylabel(f"success ({group[0].cfg.eval_episodes} validation layouts)")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    path = out / "learning_curve.png"
    fig.savefig(path)
    return path


def run_results(
    configs: Sequence[str],
    seeds: Sequence[int],
    out: Path,
    episodes: int = 100,
    baselines: Sequence[str] = ("sidestep", "goal", "random"),
    models: Sequence[str] = ("final", "best"),
    **overrides: Any,
) -> tuple[list[Row], list[RunOutcome]]:
    """Train, evaluate, tabulate and plot (see the module docstring); ``overrides`` go to every config."""
    bases = {Path(c).stem: load_train_config(c, **overrides) for c in configs}  # every config checked first
    out.mkdir(parents=True, exist_ok=True)
    runs = []
    for name, base in bases.items():
        for seed in seeds:
            run = train_seed(name, base, seed, out)
            evaluate_run(run, models, episodes)
            runs.append(run)
    base_res = evaluate_baselines(list(dict.fromkeys(b.env_id for b in bases.values())), baselines, episodes, out)
    rows = aggregate(runs, base_res, models)
    write_table(rows, out, episodes)
    plot_learning_curve(runs, base_res, out)
    (out / "results.json").write_text(
        json.dumps(
            {
                "rows": [asdict(r) for r in rows],
                "runs": [
                    {
                        "config": r.config_name,
                        "seed": r.seed,
                        "out": str(r.files.root),
                        "summary": r.summary,
                        "tests": {f"{m}/{f}": v for (m, f), v in r.tests.items()},
                    }
                    for r in runs
                ],
                "baselines": {f"{e}/{n}/{f}": v for (e, n, f), v in base_res.items()},
            },
            indent=2,
            default=str,
        )
    )
    return rows, runs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m agents.results", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--configs",
        nargs="+",
        default=["ppo_safewalk1", "ppo_safewalk2"],
        metavar="CONFIG",
        help="training configs (files or shipped names); default: ppo_safewalk1 ppo_safewalk2",
    )
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2], help="training seeds (default 0 1 2)")
    ap.add_argument("--out", default="results", help="the results folder (default results/)")
    ap.add_argument("--episodes", type=int, default=100, help="test layouts per evaluation (default 100)")
    ap.add_argument("--baselines", nargs="*", default=["sidestep", "goal", "random"], choices=sorted(BASELINES))
    ap.add_argument("--models", nargs="+", default=["final", "best"], choices=["final", "best"])
    ap.add_argument("--timesteps", type=int, help="override every config's total_timesteps")
    ap.add_argument("--eval-freq", type=int, help="override eval_freq")
    ap.add_argument("--eval-episodes", type=int, help="override eval_episodes (the validation layouts)")
    ap.add_argument("--checkpoint-freq", type=int, help="override checkpoint_freq")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars")
    a = ap.parse_args(argv)
    if a.episodes < 1:
        print("error: --episodes must be >= 1", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    try:
        rows, _ = run_results(
            a.configs,
            a.seeds,
            Path(a.out),
            a.episodes,
            a.baselines,
            a.models,
            total_timesteps=a.timesteps,
            eval_freq=a.eval_freq,
            eval_episodes=a.eval_episodes,
            checkpoint_freq=a.checkpoint_freq,
            progress_bar=False if a.no_progress else None,
        )
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print((Path(a.out) / "results.md").read_text())
    print(f"{Path(a.out) / 'learning_curve.png'}; {len(rows)} rows; {(time.perf_counter() - t0) / 60:.1f} min in all")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
