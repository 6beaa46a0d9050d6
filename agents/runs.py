"""The files of a training run, and loading a trained policy back.

A run folder (``train.out``) holds::

    config.yaml                the training config, resolved (zoo entry and overrides applied)
    model.zip                  the final model        vecnormalize.pkl       its VecNormalize statistics
    best_model.zip             the best evaluated     best_vecnormalize.pkl
    checkpoints/model_<N>_steps.zip, vecnormalize_<N>_steps.pkl, tally_<N>_steps.json
                               (off-policy: replay_buffer_<N>_steps.pkl, the latest only)
    evals.csv                  one row per periodic evaluation (the learning curve)
    logs/<segment>/            SB3's progress.csv and TensorBoard events (one segment per start or resume)
    tally.json                 the training tally at the end (beside model.zip, as checkpoints have theirs)
    summary.json               the result: timings, the training tally, the final evaluation

A model's companions share its name with ``model`` replaced (``best_model.zip`` →
``best_vecnormalize.pkl``), so any model file finds its statistics.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from wpg_gym.config import ConfigError
from wpg_gym.extras import require_rl

__all__ = ["RunFiles", "companion", "LoadedPolicy", "load_policy", "predictor", "read_evals", "EVAL_COLUMNS"]

Policy = Callable[[np.ndarray], np.ndarray]
#: the evaluate() results kept per periodic evaluation, after ``timesteps`` and ``wall_seconds``
EVAL_COLUMNS = (
    "success_rate",
    "collision_rate",
    "collisions_moving",
    "collisions_at_rest",
    "falls",
    "mean_return",
    "mean_length",
    "interventions_per_step",
    "fallbacks_per_step",
    "mean_correction",
)
_CHECKPOINT = re.compile(r"model_(\d+)_steps\.zip$")


def companion(model: Path, kind: str, suffix: str) -> Path:
    """The file beside ``model`` holding its ``kind`` (vecnormalize, tally, replay_buffer)."""
    return model.with_name(model.stem.replace("model", kind) + suffix)


@dataclass(frozen=True)
class RunFiles:
    root: Path

    @property
    def config(self) -> Path:
        return self.root / "config.yaml"

    @property
    def model(self) -> Path:
        return self.root / "model.zip"

    @property
    def best_model(self) -> Path:
        return self.root / "best_model.zip"

    @property
    def checkpoints(self) -> Path:
        return self.root / "checkpoints"

    @property
    def evals(self) -> Path:
        return self.root / "evals.csv"

    @property
    def logs(self) -> Path:
        return self.root / "logs"

    @property
    def summary(self) -> Path:
        return self.root / "summary.json"

    def checkpoint(self, steps: int) -> Path:
        return self.checkpoints / f"model_{steps}_steps.zip"

    def checkpoint_list(self) -> list[tuple[int, Path]]:
        """(steps, path) of every checkpoint, oldest first."""
        found = []
        for p in self.checkpoints.glob("model_*_steps.zip"):
            m = _CHECKPOINT.search(p.name)
            if m:
                found.append((int(m.group(1)), p))
        return sorted(found)

    def latest_checkpoint(self) -> Path | None:
        found = self.checkpoint_list()
        return found[-1][1] if found else None


def run_config_path(model: Path) -> Path | None:
    """The config.yaml of the run a model file belongs to (beside it, or one folder up for a checkpoint)."""
    for folder in (model.parent, model.parent.parent):
        if (folder / "config.yaml").is_file():
            return folder / "config.yaml"
    return None


def resolve_model(spec: str | Path, which: str = "final") -> Path:
    """A model file from a .zip path or a run folder (its ``model.zip``, ``best_model.zip`` or latest checkpoint)."""
    path = Path(spec)
    if path.is_dir():
        files = RunFiles(path)
        choice = {"final": files.model, "best": files.best_model, "latest": files.latest_checkpoint()}
        if which not in choice:
            raise ConfigError(f"model: which must be one of {list(choice)}, got {which!r}")
        found = choice[which]
        if found is None or not found.is_file():
            others = [k for k, f in choice.items() if k != which and f is not None and f.is_file()]
            hint = f"; it has: {', '.join(others)} (--which {others[0]})" if others else ""
            raise ConfigError(f"{spec}: a run folder without a {which} model ({found or 'no checkpoints'}){hint}")
        return found
    if path.is_file():
        return path
    raise ConfigError(f"{spec}: no such model file or run folder")


@dataclass(frozen=True)
class LoadedPolicy:
    """A trained policy: ``act(obs)`` (deterministic), and what it was trained on (from the run's config)."""

    act: Policy
    path: Path
    algo: str
    env_id: str | None
    safety_filter: str | None
    normalized: bool


def predictor(model: Any, vec_normalize: Any = None) -> Policy:
    """obs -> the model's deterministic action, through VecNormalize's observation statistics if given."""

    def act(obs: np.ndarray) -> np.ndarray:
        if vec_normalize is not None:
            obs = vec_normalize.normalize_obs(obs)
        return model.predict(obs, deterministic=True)[0]

    return act


def load_policy(spec: str | Path, which: str = "final", algo: str | None = None) -> LoadedPolicy:
    """Load a model (a .zip or a run folder) with its VecNormalize statistics if it has them.

    The algorithm is the run config's unless ``algo`` is given (a bare .zip without a run: PPO).
    """
    path = resolve_model(spec, which)
    require_rl(f"{spec}: a trained model")
    import stable_baselines3 as sb3
    from stable_baselines3.common.vec_env import VecNormalize

    cfg: Mapping[str, Any] = {}
    cfg_path = run_config_path(path)
    if cfg_path is not None:
        cfg = yaml.safe_load(cfg_path.read_text()) or {}
    algo = algo or cfg.get("algo", "PPO")
    if not hasattr(sb3, str(algo)):
        raise ConfigError(f"algo: stable-baselines3 has no algorithm {algo!r}")
    model = getattr(sb3, algo).load(path, device="cpu")
    stats = companion(path, "vecnormalize", ".pkl")
    vec_normalize = None
    if stats.is_file():
        vec_normalize = VecNormalize.load(str(stats), _ObservationOnly(model.observation_space, model.action_space))
        vec_normalize.training = False
    from .residual import with_run_prior

    return LoadedPolicy(
        with_run_prior(predictor(model, vec_normalize), cfg),  # a residual policy: on its prior
        path,
        algo,
        cfg.get("env_id"),
        cfg.get("safety_filter"),
        vec_normalize is not None,
    )


class _ObservationOnly:
    """The least VecNormalize.load needs to restore statistics for normalize_obs (no env is stepped)."""

    num_envs = 1
    render_mode = None

    def __init__(self, observation_space: Any, action_space: Any) -> None:
        self.observation_space = observation_space
        self.action_space = action_space


def read_evals(path: Path) -> list[dict[str, float]]:
    """The rows of an evals.csv, as numbers."""
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def append_eval(path: Path, timesteps: int, wall_seconds: float, metrics: Mapping[str, Any]) -> None:
    new = not path.is_file()
    with open(path, "a", newline="") as f:
        w = csv.writer(f)
        if new:
            w.writerow(("timesteps", "wall_seconds", *EVAL_COLUMNS))
        w.writerow((timesteps, f"{wall_seconds:.3f}", *(metrics[k] for k in EVAL_COLUMNS)))
