"""``wpg-gym bench``: policies × filters × levels on a fixed, seeded set of layouts.

    wpg-gym bench                                   # the default run (about 1.5 min on 2 cores)
    wpg-gym bench --levels 3 4 --policies goal,gap,orca --filters none,mpc
                                                    # the crowd levels (a layout is a reset seed)
    wpg-gym bench --levels 3 --crowd '{"a_max": 0.1}'
                                                    # the crowd levels with CrowdConfig fields over theirs
    wpg-gym bench --full                            # 1000 layouts per level (hours)
    wpg-gym bench --checkpoint runs/ppo             # a trained policy too (a run folder or a model.zip; also
                                                    # run with the filter off)
    wpg-gym bench --ray-address auto                # on a Ray cluster (pip install 'wpg-gym[ray]')

Writes results.md, results.csv, episodes.csv, success_vs_collisions.png and gallery.png to ``--out``.
Exit codes: 0 the run finished, 2 the command line is invalid (the message names the option).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..config import ConfigError
from ..extras import MissingExtra, require, require_rl
from ..filter import FILTER_NAMES
from .episodes import CROWD_LEVELS, ENV_IDS_BY_LEVEL, PolicySpec
from .runner import DEFAULT_FILTERS, DEFAULT_POLICIES, BenchConfig

__all__ = ["add_bench_command", "cmd_bench", "config_from_args", "crowd_fields", "DEFAULT_EPISODES", "FULL_EPISODES"]

#: layouts per level of the default run (sized to finish in under 5 minutes on 2 cores)
DEFAULT_EPISODES = 10
#: layouts per level of ``--full``
FULL_EPISODES = 1000
#: the baselines a run may name (agents.baselines)
BASELINE_NAMES = ("random", "forward", "goal", "sidestep", "gap", "hostile", "orca", "social_force", "hl")
#: the levels a run may name, and the default run's (the README's figures)
LEVEL_NAMES = tuple(map(str, ENV_IDS_BY_LEVEL))
DEFAULT_LEVELS = (0, 1, 2)


def _int_at_least(lo: int, hi: int = 10**9) -> Callable[[str], int]:
    def parse(s: str) -> int:
        try:
            v = int(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer in [{lo}, {hi}], got {s!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"must be in [{lo}, {hi}], got {v}")
        return v

    return parse


def _names(allowed: tuple[str, ...], what: str) -> Callable[[str], tuple[str, ...]]:
    def parse(s: str) -> tuple[str, ...]:
        items = tuple(dict.fromkeys(x.strip() for x in s.split(",") if x.strip()))
        bad = [x for x in items if x not in allowed]
        if bad or not items:
            got = ", ".join(map(repr, bad)) if bad else "nothing"
            raise argparse.ArgumentTypeError(f"unknown {what} {got}; allowed (comma-separated): {', '.join(allowed)}")
        return items

    return parse


def _levels(s: str) -> tuple[int, ...]:
    items = [x.strip() for x in s.split(",") if x.strip()]
    bad = [x for x in items if x not in LEVEL_NAMES]
    if bad or not items:
        got = ", ".join(map(repr, bad)) if bad else "nothing"
        raise argparse.ArgumentTypeError(
            f"unknown level {got}; allowed: {', '.join(LEVEL_NAMES)} (SafeWalk0–2; the crowd levels "
            f"{', '.join(map(str, CROWD_LEVELS))}), space- or comma-separated"
        )
    return tuple(int(x) for x in items)


def _flat_levels(value: object) -> tuple[int, ...]:
    """``--levels 3 4`` and ``--levels 3,4`` alike: the levels in the order given, each once."""
    if isinstance(value, tuple) and all(isinstance(v, int) for v in value):
        return value
    return tuple(dict.fromkeys(lv for part in value for lv in part))  # type: ignore[union-attr]


def _checkpoint(s: str) -> PolicySpec:
    """``[NAME=]PATH``: a run folder (its final model) or a model file, as ``wpg-gym eval`` and ``render`` take them."""
    from agents.runs import resolve_model

    name, sep, path = s.partition("=")
    if not sep:
        name, path = "", s
    try:
        p = resolve_model(path)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(f"{exc} (a run folder, a stable-baselines3 model.zip, or NAME=PATH)") from None
    if not name:  # a run's name: its folder's
        name = p.parent.name if p.stem == "model" and p.parent.name else p.stem
        if Path(path).is_dir():
            name = Path(path).resolve().name
    return PolicySpec(f"ckpt:{name}", str(p))


def add_bench_command(sub: Any) -> argparse.ArgumentParser:
    """Register ``bench`` on the ``wpg-gym`` subparsers."""
    b = sub.add_parser(
        "bench",
        help="benchmark the safety filters: policies × filters × levels",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    b.add_argument("--out", default="bench_results", metavar="DIR", help="output folder (default: bench_results)")
    b.add_argument(
        "--episodes",
        type=_int_at_least(1),
        metavar="N",
        help=f"seeded layouts per level (default {DEFAULT_EPISODES}; --full: {FULL_EPISODES})",
    )
    b.add_argument("--full", action="store_true", help=f"{FULL_EPISODES} layouts per level")
    b.add_argument(
        "--levels",
        type=_levels,
        nargs="+",
        default=DEFAULT_LEVELS,
        metavar="L",
        help=f"of {', '.join(LEVEL_NAMES)} (default 0 1 2; 3, 4: the crowd levels, a layout is a reset seed)",
    )
    b.add_argument(
        "--policies",
        type=_names(BASELINE_NAMES, "policy"),
        default=DEFAULT_POLICIES,
        metavar="P,..",
        help=f"baselines of {', '.join(BASELINE_NAMES)} (default {','.join(DEFAULT_POLICIES)})",
    )
    b.add_argument(
        "--checkpoint",
        type=_checkpoint,
        action="append",
        default=[],
        metavar="[NAME=]RUN|MODEL.zip",
        help="a trained policy (repeatable): a run folder (its final model) or a stable-baselines3 model file; "
        "its VecNormalize statistics beside it are used when present",
    )
    b.add_argument("--algo", help="the checkpoints' SB3 algorithm class (default: each run's config, else PPO)")
    b.add_argument(
        "--filters",
        type=_names(FILTER_NAMES, "filter"),
        default=DEFAULT_FILTERS,
        metavar="F,..",
        help=f"of {', '.join(FILTER_NAMES)} (default all)",
    )
    b.add_argument(
        "--max-steps",
        type=_int_at_least(1, 100000),
        default=None,
        metavar="N",
        help="policy steps per episode (default: the envs' time limit, 120; 200 on the crowd levels)",
    )
    b.add_argument(
        "--crowd",
        type=crowd_fields,
        default=None,
        metavar="JSON",
        help="CrowdConfig fields over the crowd levels' own, e.g. '{\"a_max\": 0.1}' (needs level 3 or 4)",
    )
    b.add_argument("--seed", type=_int_at_least(0, 2**31), default=0, help="layout i uses reset(seed=SEED + i)")
    b.add_argument(
        "--workers",
        type=_int_at_least(1, 4096),
        default=os.cpu_count() or 1,
        help="local processes (default: the cores); with --ray-address, CPUs of a local Ray",
    )
    b.add_argument(
        "--ray-address",
        metavar="ADDR",
        help="run the episodes on Ray: a cluster address, 'auto', or 'local' (a local instance)",
    )
    b.add_argument(
        "--gallery-policy",
        default=None,
        metavar="P",
        help="the policy the gallery shows (default goal, else the run's first policy)",
    )
    b.add_argument("--no-progress", action="store_true", help="no progress bar")
    b.add_argument("--no-plots", action="store_true", help="tables only")
    b.set_defaults(func=cmd_bench)
    return b


class _UsageError(ValueError):
    pass


def crowd_fields(s: str) -> dict[str, Any]:
    """An argparse type: a JSON mapping of CrowdConfig fields (``--crowd``; checked against a level later)."""
    try:
        value = json.loads(s)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"a JSON mapping of CrowdConfig fields, got {s!r} ({exc.msg})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"a JSON mapping of CrowdConfig fields, got {s!r}")
    return value


def _hashable(v: Any) -> Any:
    return tuple(_hashable(x) for x in v) if isinstance(v, list | tuple) else v


def _crowd(crowd: dict[str, Any] | None, levels: tuple[int, ...]) -> tuple[tuple[str, Any], ...]:
    """``--crowd``'s fields as sorted pairs, checked against every crowd level of the run (over its own)."""
    if not crowd:
        return ()
    crowd_levels = [lv for lv in levels if lv in CROWD_LEVELS]
    if not crowd_levels:
        raise _UsageError(
            f"--crowd: only the crowd levels {sorted(CROWD_LEVELS)} take it; the run's levels are {list(levels)}"
        )
    import gymnasium as gym

    import wpg_gym  # noqa: F401  (registers the environments)

    from ..envs.crowd_walk import crowd_config

    for lv in crowd_levels:
        kw = gym.spec(ENV_IDS_BY_LEVEL[lv]).kwargs
        try:
            crowd_config(kw.get("scene"), {**kw.get("level", {}), **kw.get("crowd", {}), **crowd})
        except ConfigError as exc:
            raise _UsageError(f"--crowd: {exc}") from None
    return tuple(sorted((k, _hashable(v)) for k, v in crowd.items()))


def config_from_args(a: argparse.Namespace) -> BenchConfig:
    """The run's config; a combination of options that does not fit raises _UsageError naming them."""
    if a.full and a.episodes is not None and a.episodes < FULL_EPISODES:
        raise _UsageError(f"--episodes: --full runs at least {FULL_EPISODES} layouts per level, got {a.episodes}")
    episodes = a.episodes or (FULL_EPISODES if a.full else DEFAULT_EPISODES)
    policies = tuple(PolicySpec(p) for p in a.policies) + tuple(
        PolicySpec(c.name, c.checkpoint, a.algo or _run_algo(c.checkpoint)) for c in a.checkpoint
    )
    names = [p.name for p in policies]
    if len(set(names)) != len(names):
        raise _UsageError(f"--checkpoint: two policies share a name ({names}); name them NAME=PATH")
    gallery = a.gallery_policy or ("goal" if "goal" in names else names[0])
    if gallery not in names:
        raise _UsageError(f"--gallery-policy: must be one of the run's policies {names}, got {gallery!r}")
    return BenchConfig(
        episodes=episodes,
        levels=_flat_levels(a.levels),
        policies=policies,
        filters=a.filters,
        max_steps=a.max_steps,
        seed=a.seed,
        workers=a.workers,
        ray_address=a.ray_address,
        gallery_policy=gallery,
        crowd=_crowd(a.crowd, _flat_levels(a.levels)),
    )


def _run_algo(model: str) -> str:
    """The algorithm of the run a model file belongs to (its config.yaml), else PPO."""
    import yaml

    from agents.runs import run_config_path

    found = run_config_path(Path(model))
    data = (yaml.safe_load(found.read_text()) or {}) if found is not None else {}
    return str(data.get("algo", "PPO"))


def command_line(a: argparse.Namespace) -> str:
    """The run's command, with the options that differ from the defaults (for the results' header)."""
    parts = ["wpg-gym", "bench"]
    if a.full:
        parts.append("--full")
    if a.episodes is not None:
        parts += ["--episodes", str(a.episodes)]
    for opt, value, default in (
        ("--levels", _flat_levels(a.levels), DEFAULT_LEVELS),
        ("--policies", a.policies, DEFAULT_POLICIES),
        ("--filters", a.filters, DEFAULT_FILTERS),
    ):
        if tuple(value) != tuple(default):
            parts += [opt, ",".join(map(str, value))]
    if a.crowd:
        parts += ["--crowd", json.dumps(a.crowd, separators=(", ", ": "))]
    for c in a.checkpoint:
        parts += ["--checkpoint", f"{c.name.removeprefix('ckpt:')}={c.checkpoint}"]
    for opt, value, default in (
        ("--max-steps", a.max_steps, None),
        ("--seed", a.seed, 0),
        ("--ray-address", a.ray_address, None),
        ("--out", a.out, "bench_results"),
        ("--gallery-policy", a.gallery_policy, None),
    ):
        if value != default:
            parts += [opt, str(value)]
    return " ".join(shlex.quote(x) for x in parts)


def cmd_bench(a: argparse.Namespace) -> int:
    try:
        cfg = config_from_args(a)
        if a.checkpoint:
            require_rl("--checkpoint")
        if a.ray_address is not None:
            require("ray", "ray", "--ray-address")
    except (_UsageError, MissingExtra) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from .bench import run_benchmark
    from .journal import JOURNAL_NAME

    command = command_line(a)
    try:
        out = run_benchmark(cfg, Path(a.out), command, progress=not a.no_progress, plots=not a.no_plots)
    except ValueError as exc:  # the folder's journal is another run's
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"\ninterrupted: the finished episodes are kept in {Path(a.out) / JOURNAL_NAME}; "
            "the same command resumes the run",
            file=sys.stderr,
        )
        return 130
    resumed = (
        f" ({out.resumed} of them from the journal, {len(out.results) - out.resumed} run now)" if out.resumed else ""
    )
    print(f"{len(out.results)} episodes{resumed} in {out.wall_s / 60:.1f} min; wrote " + ", ".join(map(str, out.files)))
    return 0
