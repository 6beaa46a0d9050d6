"""SB3 callbacks that make a run watchable: the env's metrics, evaluations, checkpoints, a progress bar.

- :class:`SafeWalkMetrics` records the env's own metrics next to SB3's (``safewalk/...`` in TensorBoard
  and ``progress.csv``): per episode success, collisions (at rest, moving), falls; per step interventions,
  corrections, fallbacks, standing. Each is a mean since the last dump (a PPO rollout; an off-policy
  ``log_interval``). It also keeps a :class:`TrainTally` over the whole run.
- :class:`PeriodicEvaluation` evaluates the policy every ``eval_freq`` env steps on held-out seeded
  layouts (the same ones every time), logs ``eval/...``, appends to ``evals.csv`` and keeps the best model.
- :class:`Checkpoints` saves the model, its VecNormalize statistics and the tally every ``checkpoint_freq``.
- :class:`ProgressBar`: tqdm, with the latest training and evaluation success rates.

Frequencies count env steps over all envs (SB3's ``num_timesteps``), which grows by ``n_envs`` per call:
an event fires at the first call at or past each multiple of its frequency.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from .config import OFF_POLICY, TrainConfig
from .evaluate import evaluate
from .residual import compose
from .runs import RunFiles, append_eval, companion, predictor, read_evals

__all__ = ["TrainTally", "SafeWalkMetrics", "PeriodicEvaluation", "Checkpoints", "ProgressBar", "save_model"]


@dataclass
class TrainTally:
    """Totals over the training episodes (what the policy met while learning, through the filter)."""

    steps: int = 0
    episodes: int = 0
    successes: int = 0
    collisions: int = 0
    collisions_moving: int = 0
    #: of them, with an obstacle or a person inside the filter's declared model (the crowd levels count the
    #: others apart; on SafeWalk0–2 every moving contact is inside it): the claim is that this stays 0
    collisions_moving_in_model: int = 0
    collisions_at_rest: int = 0
    falls: int = 0
    interventions: int = 0
    fallbacks: int = 0

    @classmethod
    def load(cls, path: Path) -> TrainTally:
        if not path.is_file():
            return cls()
        data = json.loads(path.read_text())
        return cls(**{f.name: int(data.get(f.name, 0)) for f in fields(cls)})

    def save(self, path: Path) -> None:
        path.write_text(json.dumps(asdict(self), indent=2))


class _Every:
    """Fires once at or past each multiple of ``freq`` (0: never), starting after ``start``."""

    def __init__(self, freq: int, start: int) -> None:
        self.freq = freq
        self.next = (start // freq + 1) * freq if freq else None

    def due(self, n: int) -> bool:
        if self.next is None or n < self.next:
            return False
        self.next = (n // self.freq + 1) * self.freq
        return True


class SafeWalkMetrics(BaseCallback):
    """The env's metrics in the SB3 logger, and the run's :class:`TrainTally`."""

    def __init__(self, tally: TrainTally) -> None:
        super().__init__()
        self.tally = tally
        self.recent_success: float | None = None

    def _on_step(self) -> bool:
        t, log = self.tally, self.logger
        for info, done in zip(self.locals["infos"], self.locals["dones"]):
            f = info.get("filter")
            if f is None:
                continue
            t.steps += 1
            t.interventions += bool(f["intervened"])
            t.fallbacks += bool(f["fallback"])
            log.record_mean("safewalk/interventions_per_step", float(f["intervened"]))
            log.record_mean("safewalk/fallbacks_per_step", float(f["fallback"]))
            log.record_mean("safewalk/standing_per_step", float(f["standing"]))
            log.record_mean("safewalk/correction_m", float(f["correction"]))
            if not done:
                continue
            success, collided = bool(info["is_success"]), bool(info["collision"])
            moving, at_rest, fell = bool(info["collision_moving"]), bool(info["collision_standing"]), bool(info["fell"])
            t.episodes += 1
            t.successes += success
            t.collisions += collided
            t.collisions_moving += moving
            t.collisions_moving_in_model += bool(info.get("collision_moving_in_model", moving))
            t.collisions_at_rest += at_rest
            t.falls += fell
            for key, value in (
                ("success_rate", success),
                ("collision_rate", collided),
                ("collisions_moving", moving),
                ("collisions_at_rest", at_rest),
                ("falls", fell),
            ):
                log.record_mean(f"safewalk/{key}", float(value))
            stats = info.get("episode_stats") or {}
            if stats.get("length"):
                log.record_mean("safewalk/episode_interventions_per_step", stats["interventions"] / stats["length"])
            prev = self.recent_success
            self.recent_success = float(success) if prev is None else 0.95 * prev + 0.05 * success
        log.record("safewalk/total_collisions_moving", t.collisions_moving)
        return True


def save_model(model: Any, path: Path) -> None:
    """The model, and beside it its VecNormalize statistics when it trains with them."""
    model.save(path)
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None:
        vec_normalize.save(str(companion(path, "vecnormalize", ".pkl")))


class PeriodicEvaluation(BaseCallback):
    """Evaluate on the held-out layouts every ``eval_freq`` env steps; keep the best model (success, then return)."""

    def __init__(self, cfg: TrainConfig, files: RunFiles, started: float) -> None:
        super().__init__()
        self.cfg, self.files, self.started = cfg, files, started
        rows = read_evals(files.evals)
        self.best: tuple[float, float] | None = max(((r["success_rate"], r["mean_return"]) for r in rows), default=None)
        self.last_success: float | None = rows[-1]["success_rate"] if rows else None
        self._every: _Every | None = None
        self._done_at: int | None = int(rows[-1]["timesteps"]) if rows else None
        self._wall0 = rows[-1]["wall_seconds"] if rows else 0.0  # a resumed run's clock goes on

    def _on_training_start(self) -> None:
        self._every = _Every(self.cfg.eval_freq, self.num_timesteps)
        if self.cfg.eval_freq and self.num_timesteps == 0 and self._done_at is None:
            self.run(self.model)  # the curve starts at the untrained policy

    def _on_step(self) -> bool:
        if self._every is not None and self._every.due(self.num_timesteps):
            self.run(self.model)
        return True

    def run(self, model: Any) -> dict[str, Any]:
        """Evaluate ``model`` now (at its num_timesteps); log, append to evals.csv, keep it if best."""
        cfg, steps = self.cfg, int(model.num_timesteps)
        act = predictor(model, model.get_vec_normalize_env())
        if cfg.prior is not None:
            act = compose(act, cfg.prior, cfg.prior_scale)
        res = evaluate(
            act,
            cfg.env_id,
            cfg.safety_filter,
            cfg.eval_episodes,
            cfg.max_episode_steps,
            seed0=cfg.eval_seed,
            batched=cfg.prior is None,  # the layouts side by side, one predict per step (a prior acts row by row)
        )
        if self._done_at == steps:  # already evaluated at this step (a resume at the final step)
            return res
        self._done_at = steps
        for key in (
            "success_rate",
            "collision_rate",
            "collisions_moving",
            "mean_return",
            "mean_length",
            "interventions_per_step",
            "fallbacks_per_step",
            "mean_correction",
        ):
            model.logger.record(f"eval/{key}", res[key])
        append_eval(self.files.evals, steps, self._wall0 + time.perf_counter() - self.started, res)
        self.last_success = res["success_rate"]
        score = (res["success_rate"], res["mean_return"])
        if self.best is None or score > self.best:
            self.best = score
            save_model(model, self.files.best_model)
        return res


class Checkpoints(BaseCallback):
    """Every ``checkpoint_freq`` env steps: checkpoints/model_<N>_steps.zip and its companions."""

    def __init__(self, cfg: TrainConfig, files: RunFiles, tally: TrainTally) -> None:
        super().__init__()
        self.cfg, self.files, self.tally = cfg, files, tally
        self._every: _Every | None = None

    def _on_training_start(self) -> None:
        self._every = _Every(self.cfg.checkpoint_freq, self.num_timesteps)

    def _on_step(self) -> bool:
        if self._every is not None and self._every.due(self.num_timesteps):
            self.save(self.model)
        return True

    def save(self, model: Any) -> Path:
        path = self.files.checkpoint(int(model.num_timesteps))
        path.parent.mkdir(parents=True, exist_ok=True)
        save_model(model, path)
        self.tally.save(companion(path, "tally", ".json"))
        if self.cfg.algo in OFF_POLICY:  # the latest replay buffer only: they are large
            for old in path.parent.glob("replay_buffer_*_steps.pkl"):
                old.unlink()
            model.save_replay_buffer(companion(path, "replay_buffer", ".pkl"))
        return path


class ProgressBar(BaseCallback):
    """A tqdm bar over the run's env steps, with the recent training success and the last evaluation's."""

    def __init__(self, total: int, describe: Callable[[], dict[str, str]], label: str = "") -> None:
        super().__init__()
        self.total, self.describe, self.label = total, describe, label
        self.bar = None

    def _on_training_start(self) -> None:
        from tqdm import tqdm

        self.bar = tqdm(
            total=self.total,
            initial=self.num_timesteps,
            unit="step",
            dynamic_ncols=True,
            desc=self.label,
            smoothing=0.05,
        )
        self._shown = self.num_timesteps

    def _on_step(self) -> bool:
        n = self.num_timesteps
        self.bar.update(n - self._shown)
        self._shown = n
        if n % 256 < self.training_env.num_envs:
            self.bar.set_postfix(self.describe(), refresh=False)
        return True

    def _on_training_end(self) -> None:
        self.bar.set_postfix(self.describe())
        self.bar.close()
