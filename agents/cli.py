"""The ``wpg-gym`` subcommands for learning: train, eval, render, configs.

:func:`add_commands` registers them on the main parser's subparsers (``wpg_gym.cli.build_parser``);
stable-baselines3 and torch are imported only when a command needs them.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import textwrap
from pathlib import Path
from typing import Any

import wpg_gym
from wpg_gym.benchmark.cli import crowd_fields
from wpg_gym.config import CONFIG_DIR, ConfigError, find_config, shipped_configs
from wpg_gym.filter import FILTER_NAMES

from . import render as render_mod
from . import train as train_mod
from .baselines import BASELINES
from .config import CONFIG_KINDS, TEST_SEED, find_shipped, shipped_names

__all__ = ["add_commands"]

_RAW = argparse.RawDescriptionHelpFormatter
_FILTERS = (*FILTER_NAMES, "both")


def _error(msg: str) -> int:
    print(f"error: {msg}", file=sys.stderr)
    return 2


# --------------------------------------------------------------------------- the policy to run


def _policy_arguments(p: argparse.ArgumentParser, episodes: int) -> None:
    p.add_argument(
        "model",
        nargs="?",
        metavar="RUN|MODEL.zip",
        help="a run folder (its final model, or --which) or a model file; or use --policy",
    )
    p.add_argument("--policy", choices=sorted(BASELINES), help="a baseline policy instead of a trained model")
    p.add_argument(
        "--which",
        choices=("final", "best", "latest"),
        default="final",
        help="which model of a run folder: final (model.zip), best (best_model.zip), latest checkpoint",
    )
    p.add_argument("--algo", help="the model's SB3 algorithm (default: the run's config, else PPO)")
    p.add_argument(
        "--env", choices=[*wpg_gym.ENV_IDS, *wpg_gym.CROWD_ENV_IDS], help="default: the env the model was trained on"
    )
    p.add_argument("--episodes", type=int, default=episodes, help=f"seeded episodes (default {episodes})")
    p.add_argument(
        "--seed0",
        type=int,
        default=TEST_SEED,
        help=f"the first episode's seed (default {TEST_SEED}: held out from training and from the "
        f"periodic evaluations)",
    )
    p.add_argument(
        "--max-steps",
        type=int,
        help="policy steps before truncation (default: the env's: 120, 200 on the crowd levels)",
    )
    p.add_argument(
        "--crowd",
        type=crowd_fields,
        metavar="JSON",
        help="a crowd level's CrowdConfig fields over the level's, e.g. '{\"density\": 0.05}'",
    )


def _policy(a: argparse.Namespace) -> tuple[Any, str, str | None, str]:
    """(act, env_id, trained safety filter or None, a label) from --policy or RUN|MODEL."""
    if (a.model is None) == (a.policy is None):
        raise ConfigError("name a trained model (RUN or MODEL.zip) or a --policy, one of the two")
    if a.policy is not None:
        return BASELINES[a.policy](), a.env or "wpg_gym/SafeWalk1-v0", None, a.policy
    from .runs import load_policy

    loaded = load_policy(a.model, a.which, a.algo)
    return loaded.act, a.env or loaded.env_id or "wpg_gym/SafeWalk1-v0", loaded.safety_filter, str(loaded.path)


def _check_count(name: str, value: int | None, lo: int) -> None:
    if value is not None and value < lo:
        raise ConfigError(f"--{name}: must be an integer >= {lo}, got {value}")


# --------------------------------------------------------------------------- eval


def cmd_eval(a: argparse.Namespace) -> int:
    from .evaluate import evaluate

    try:
        _check_count("episodes", a.episodes, 1)
        _check_count("max-steps", a.max_steps, 1)
        act, env_id, trained_filter, label = _policy(a)
        crowd = getattr(a, "crowd", None)
        if crowd and env_id not in wpg_gym.CROWD_ENV_IDS:
            raise ConfigError(f"--crowd: only the crowd levels {list(wpg_gym.CROWD_ENV_IDS)} take it, not {env_id}")
        if crowd and "n_obs_people" in crowd and a.model is not None:
            raise ConfigError("--crowd: n_obs_people changes the observation a trained model reads; leave it out")
    except ConfigError as exc:
        return _error(str(exc))
    filters = ("mpc", "none") if a.filter == "both" else (a.filter or trained_filter or "mpc",)
    results = []
    for f in filters:
        # the header first: a hundred episodes take a while, and the figures follow it
        print(f"== {label} on {env_id}, filter {f}, seeds {a.seed0}..{a.seed0 + a.episodes - 1}", flush=True)
        try:
            res = evaluate(act, env_id, f, a.episodes, a.max_steps, seed0=a.seed0, crowd=crowd)
        except ConfigError as exc:  # a CrowdConfig field or value, named
            return _error(str(exc))
        res["policy"] = label
        res["seed0"] = a.seed0
        results.append(res)
        for k, v in res.items():
            if k not in ("policy", "env", "filter"):
                print(f"  {k:24s} {v:.4g}" if isinstance(v, float) else f"  {k:24s} {v}")
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(results if len(results) > 1 else results[0], indent=2))
    return 0


# --------------------------------------------------------------------------- render


def cmd_render(a: argparse.Namespace) -> int:
    try:
        _check_count("episodes", a.episodes, 1)
        _check_count("max-steps", a.max_steps, 1)
        _check_count("strip-frames", a.strip_frames, 1)
        if a.fps <= 0:
            raise ConfigError(f"--fps: must be > 0, got {a.fps}")
        act, env_id, trained_filter, label = _policy(a)
        res = render_mod.render_policy(
            act,
            env_id,
            a.out,
            a.filter or trained_filter or "mpc",
            a.episodes,
            a.seed0,
            a.max_steps,
            a.fps,
            a.width,
            None if a.no_strip else (a.strip or "auto"),
            a.strip_frames,
        )
    except ConfigError as exc:
        return _error(str(exc))
    for e in res.episodes:
        outcome = "success" if e.success else ("collision" if e.collided else "no goal")
        print(f"episode seed {e.seed}: {e.length} steps, {outcome}")
    print(f"video  {res.video}  ({res.frames} frames)")
    if res.strip is not None:
        print(f"strip  {res.strip}")
    return 0


# --------------------------------------------------------------------------- configs


def description(path: Path) -> str:
    """A config's first sentence, from the comment block it opens with.

    A sentence may span lines; it ends at a full stop before a space (not inside ``0.6`` or a module path),
    or at the end of a line when the next one starts a new sentence (a capital letter).
    """
    lines = []
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            break
        text = line.lstrip("#").strip()
        if not text:  # a blank comment line ends the paragraph
            if lines:
                break
            continue
        lines.append(text)
    words: list[str] = []
    for i, text in enumerate(lines):
        words.append(text)
        sentence = " ".join(words)
        end = re.search(r"[.!?][)\]\"'`]*(?=\s|$)", sentence)
        if end:
            return sentence[: end.end()]
        if i + 1 < len(lines) and lines[i + 1][:1].isupper() and not text.endswith((",", "(", ":", ";")):
            return sentence
    return " ".join(words)


_USAGE = {
    "": "walks and scenarios (wpg-gym walk NAME)",
    "train": "training (wpg-gym train NAME)",
    "zoo": 'rl-zoo3 hyperparameters (--conf-file "$(wpg-gym configs zoo/NAME)")',
}


def _find_any(name: str) -> Path:
    """A shipped config of any kind by name; not found: every kind's names, or the named kind's (``zoo/...``)."""
    head = Path(name).parts[0] if Path(name).parts else ""
    if head in ("train", "zoo"):
        return find_shipped(name, head)
    for folder in ("", "train", "zoo"):
        try:
            return find_shipped(name, folder)
        except ConfigError:
            if Path(name).exists():
                raise
    kinds = "; ".join(f"{CONFIG_KINDS[f]}: {', '.join(shipped_names(f))}" for f in ("", "train", "zoo"))
    raise ConfigError(f"{name}: no such file, and not a shipped config ({kinds})")


def cmd_configs(a: argparse.Namespace) -> int:
    if a.name:
        try:
            print(_find_any(a.name))
        except ConfigError as exc:
            return _error(str(exc))
        return 0
    width = max(60, shutil.get_terminal_size((100, 24)).columns)
    indent = " " * 31
    for folder, what in _USAGE.items():
        print(f"{what}:")
        for name, shown in zip(shipped_configs(folder), shipped_names(folder)):
            head = f"  {shown:28s} "
            text = description(find_config(name))
            print(
                "\n".join(
                    textwrap.wrap(text, width, initial_indent=head, subsequent_indent=indent, break_on_hyphens=False)
                )
            )
    print(f"(in {CONFIG_DIR})")
    return 0


# --------------------------------------------------------------------------- registration


def add_commands(sub: Any) -> None:
    """Add train, eval, render and configs to the ``wpg-gym`` subparsers ``sub``."""
    t = sub.add_parser(
        "train", help="train an agent (SB3) from a training config", formatter_class=_RAW, description=train_mod.__doc__
    )
    train_mod.add_arguments(t)
    t.set_defaults(func=train_mod.run)

    e = sub.add_parser(
        "eval",
        help="evaluate a trained model or a baseline on seeded held-out layouts",
        formatter_class=_RAW,
        description=(
            "Evaluate on seeded episodes: success, collisions (at rest, moving, checked between "
            "samples), falls, in-step QP failures, return, length, interventions, fallbacks, "
            "standing, correction.\n\n"
            "    wpg-gym eval runs/ppo_safewalk1 --filter both\n"
            "    wpg-gym eval --policy sidestep --env wpg_gym/SafeWalk2-v0 --episodes 100"
        ),
    )
    _policy_arguments(e, episodes=100)
    e.add_argument(
        "--filter",
        choices=_FILTERS,
        help="the safety filter (footstep and humoto: the benchmark's), or both: mpc and none, one "
        "evaluation each; default: the training one",
    )
    e.add_argument("--json", metavar="OUT.json", help="write the results here")
    e.set_defaults(func=cmd_eval)

    r = sub.add_parser(
        "render",
        help="a GIF or MP4 of evaluated episodes, and a PNG strip",
        formatter_class=_RAW,
        description=render_mod.__doc__,
    )
    _policy_arguments(r, episodes=1)
    r.add_argument("--filter", choices=FILTER_NAMES, help="the safety filter (default: the training one)")
    r.add_argument("--out", default="episodes.gif", metavar="OUT.gif|OUT.mp4", help="the video (default episodes.gif)")
    r.add_argument("--fps", type=float, default=4.0, help="frames (policy steps) per second (default 4)")
    r.add_argument("--width", type=int, default=480, help="frame width in pixels (default 480)")
    r.add_argument("--strip", metavar="OUT.png", help="the strip (default: OUT_strip.png beside the video)")
    r.add_argument("--strip-frames", type=int, default=6, help="frames in the strip (default 6)")
    r.add_argument("--no-strip", action="store_true", help="no strip")
    r.set_defaults(func=cmd_render)

    c = sub.add_parser(
        "configs",
        help="list the shipped configs, or print the path of one",
        description="List the shipped configs (walks, training, rl-zoo3), or print one's path: "
        'python -m rl_zoo3.train ... --conf-file "$(wpg-gym configs zoo/ppo)"',
    )
    c.add_argument("name", nargs="?", help="a shipped config's name (humoto_default, train/ppo_safewalk1, zoo/ppo)")
    c.set_defaults(func=cmd_configs)
