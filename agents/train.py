"""Train a stable-baselines3 agent on a SafeWalk environment.

    wpg-gym train ppo_safewalk1                               # a shipped config, by name
    wpg-gym train my.yaml --timesteps 20000 --out runs/try    # a file; flags override it
    wpg-gym train --resume runs/try                           # go on from the run's latest checkpoint

(``python -m agents.train`` takes the same arguments.) The config (:mod:`agents.config`) is checked
whole before any env worker starts. A run folder (:mod:`agents.runs`) gets the resolved config, SB3's
logs and TensorBoard events with the env's metrics (``tensorboard --logdir runs``), periodic
evaluations on held-out seeded layouts (``evals.csv``, the best model kept), checkpoints, the final
model with its VecNormalize statistics, and ``summary.json``. Ctrl-C saves a checkpoint to resume from.

Seeds: the model and its action sampling from ``seed``; training env ``i`` resets first with seed
``seed + i`` (after a resume at step N, ``seed + N + i``); evaluations use layouts ``eval_seed``,
``eval_seed + 1``, ... (10000 on: never a training reset). A resumed run goes on from the checkpoint's
weights, optimiser, statistics and step count, with fresh episodes: it is not bit-identical to a run
that was never stopped.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

from wpg_gym.config import ConfigError
from wpg_gym.extras import require, require_rl

from .config import OFF_POLICY, TrainConfig, load_train_config, model_kwargs
from .runs import RunFiles, companion, resolve_model, run_config_path

__all__ = ["TrainConfig", "TrainResult", "load_train_config", "train", "main", "add_arguments", "config_from_args"]


@dataclass(frozen=True)
class TrainResult:
    out: str
    model: str
    best_model: str | None
    timesteps: int
    train_seconds: float
    steps_per_second: float
    resumed_from: str | None
    tally: dict[str, int]
    final: dict[str, Any] | None
    config: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _require(cfg: TrainConfig) -> None:
    """Fail before any worker starts when an optional package the config asks for is missing."""
    require_rl("train.algo")
    if cfg.tensorboard:
        require("tensorboard", "rl", "train.tensorboard (or set it false, or --no-tensorboard)")
    if cfg.progress_bar:
        require("tqdm", "rl", "train.progress_bar (or --no-progress)")


def init_source(cfg: TrainConfig) -> Path | None:
    """The model a warm-started run (``init_from``) begins with, checked against the config.

    A run folder gives its final model (``model.zip``); ``{seed}`` in the path is this run's seed (a curriculum over
    seeds: ``init_from: results/runs/ppo_safewalk0/seed{seed}``). Its run's algorithm must be this config's,
    and so must its prior and prior scale (a residual policy's weights mean a correction of that prior's
    action); the spaces are the same on every SafeWalk level. A bare model file without its run's
    ``config.yaml`` (beside it or one folder up) is taken as it is, unchecked. The VecNormalize statistics
    saved beside it are loaded whatever this config's ``normalize`` says (their clipping and gamma too).
    Raises ConfigError naming ``train.init_from``.
    """
    if cfg.init_from is None:
        return None
    try:
        model = resolve_model(cfg.init_from.replace("{seed}", str(cfg.seed)))
    except ConfigError as exc:
        raise ConfigError(f"train.init_from: {exc}") from None
    found = run_config_path(model)
    if found is not None:
        source = yaml.safe_load(found.read_text()) or {}
        pairs = [("algo", source.get("algo", cfg.algo), cfg.algo), ("prior", source.get("prior"), cfg.prior)]
        if cfg.prior is not None:  # the scale matters with a prior only
            pairs.append(("prior_scale", float(source.get("prior_scale", 0.5)), cfg.prior_scale))
        for name, theirs, ours in pairs:
            if theirs != ours:
                raise ConfigError(
                    f"train.init_from: {model} was trained with {name}={theirs!r}, this config has {name}={ours!r}"
                )
    return model


def make_env(cfg: TrainConfig, seed: int, vec_normalize: Path | None = None):
    """The training VecEnv: ``n_envs`` Monitor-wrapped SafeWalk envs, with VecNormalize if configured."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    vec_cls = SubprocVecEnv if cfg.vec_env == "subproc" and cfg.n_envs > 1 else DummyVecEnv
    env_kwargs: dict[str, Any] = {"safety_filter": cfg.safety_filter, "max_episode_steps": cfg.max_episode_steps}
    if cfg.measure_infeasible is not None:
        env_kwargs["mpc"] = {"measure_infeasible": bool(cfg.measure_infeasible)}
    if cfg.env_config:
        env_kwargs["config"] = dict(cfg.env_config)
    if cfg.crowd:  # a crowd level's people (evaluation keeps the registered level's)
        env_kwargs["crowd"] = dict(cfg.crowd)
    if cfg.vec_env == "native":  # the envs in one object, sharded over a worker process per core
        from .vec import make_native

        env = make_native(cfg.env_id, cfg.n_envs, seed, **env_kwargs)
        return _normalized(cfg, env, vec_normalize)
    # "wpg_gym:" makes every worker import wpg_gym (which registers the ids), whatever its start method
    wrapper: dict[str, Any] = {}
    if cfg.prior is not None:  # a residual policy: each worker's env composes the prior's action
        from .residual import ResidualAction

        wrapper = {"wrapper_class": ResidualAction, "wrapper_kwargs": {"prior": cfg.prior, "scale": cfg.prior_scale}}
    env = make_vec_env(
        "wpg_gym:" + cfg.env_id, n_envs=cfg.n_envs, seed=seed, vec_env_cls=vec_cls, env_kwargs=env_kwargs, **wrapper
    )
    return _normalized(cfg, env, vec_normalize)


def _with_classes(kwargs: dict[str, Any]) -> dict[str, Any]:
    """The model's arguments with a features extractor's name (agents.sets.EXTRACTORS) made its class."""
    pk = kwargs.get("policy_kwargs")
    if pk and isinstance(pk.get("features_extractor_class"), str):
        from .sets import EXTRACTORS

        kwargs = {
            **kwargs,
            "policy_kwargs": {**pk, "features_extractor_class": EXTRACTORS[pk["features_extractor_class"]]},
        }
    return kwargs


def _normalized(cfg: TrainConfig, env, vec_normalize: Path | None):
    """env under VecNormalize: the saved statistics when given, else the config's settings (or env as it is)."""
    from stable_baselines3.common.vec_env import VecNormalize

    if vec_normalize is not None and vec_normalize.is_file():
        env = VecNormalize.load(str(vec_normalize), env)
        env.training = True
    elif cfg.normalize is not None:
        n = cfg.normalize
        env = VecNormalize(
            env,
            norm_obs=n.norm_obs,
            norm_reward=n.norm_reward,
            clip_obs=n.clip_obs,
            clip_reward=n.clip_reward,
            gamma=float(cfg.hyperparameters.get("gamma", 0.99)),
        )
    return env


def _steps_of(checkpoint: Path) -> int:
    from stable_baselines3.common.save_util import load_from_zip_file

    data, _, _ = load_from_zip_file(checkpoint, device="cpu", load_data=True)
    return int(data["num_timesteps"])


def _load(cfg: TrainConfig, checkpoint: Path, steps: int):
    import stable_baselines3 as sb3

    from .callbacks import TrainTally

    env = make_env(cfg, cfg.seed + steps, companion(checkpoint, "vecnormalize", ".pkl"))
    model = getattr(sb3, cfg.algo).load(checkpoint, env=env, device="cpu")
    model.set_random_seed(cfg.seed + steps)
    buffer = companion(checkpoint, "replay_buffer", ".pkl")
    if cfg.algo in OFF_POLICY:
        if buffer.is_file():
            model.load_replay_buffer(buffer)
        else:
            print(f"warning: {buffer.name} not found: {cfg.algo} goes on with an empty replay buffer", file=sys.stderr)
    return model, env, TrainTally.load(companion(checkpoint, "tally", ".json"))


def train(cfg: TrainConfig, resume: str | Path | None = None) -> TrainResult:
    """Train (or go on from the checkpoint ``resume``: a model file, or a run folder's latest checkpoint)."""
    _require(cfg)
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.logger import configure

    from .callbacks import Checkpoints, PeriodicEvaluation, ProgressBar, SafeWalkMetrics, TrainTally, save_model

    files = RunFiles(Path(cfg.out))
    checkpoint = _checkpoint_to_resume(resume) if resume is not None else None
    source = init_source(cfg) if checkpoint is None else None  # checked before the run folder is touched
    files.root.mkdir(parents=True, exist_ok=True)
    files.config.write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    torch.set_num_threads(cfg.torch_threads)

    start_steps = 0 if checkpoint is None else _steps_of(checkpoint)
    remaining = cfg.total_timesteps - start_steps
    if remaining <= 0:
        raise ConfigError(
            f"train.total_timesteps: {cfg.total_timesteps} env steps, but the checkpoint is at "
            f"{start_steps}: ask for more (--timesteps)"
        )
    _load_kernels(cfg)
    if checkpoint is not None:
        model, env, tally = _load(cfg, checkpoint, start_steps)
    else:
        env = make_env(cfg, cfg.seed, None if source is None else companion(source, "vecnormalize", ".pkl"))
        model = getattr(sb3, cfg.algo)(
            cfg.policy, env, seed=cfg.seed, device="cpu", verbose=0, **_with_classes(model_kwargs(cfg))
        )
        if source is not None:  # the weights (and optimiser state) of the source; this config's settings
            model.set_parameters(str(source), exact_match=True, device="cpu")
        tally = TrainTally()
    segment = "run" if checkpoint is None else f"resume_{start_steps}"
    model.set_logger(configure(str(files.logs / segment), ["csv"] + (["tensorboard"] if cfg.tensorboard else [])))

    end_steps = _steps_run(model, start_steps, cfg.total_timesteps)
    if end_steps != cfg.total_timesteps:
        _say(overshoot_note(cfg, model, start_steps, end_steps))
    t0 = time.perf_counter()
    metrics = SafeWalkMetrics(tally)
    evaluation = PeriodicEvaluation(cfg, files, t0)
    checkpoints = Checkpoints(cfg, files, tally)
    callbacks = [metrics, checkpoints, evaluation]
    if cfg.progress_bar:

        def describe() -> dict[str, str]:
            shown = {"moving collisions": str(tally.collisions_moving)}
            if metrics.recent_success is not None:
                shown["success"] = f"{metrics.recent_success:.2f}"
            if evaluation.last_success is not None:
                shown["eval success"] = f"{evaluation.last_success:.2f}"
            return shown

        callbacks.append(ProgressBar(end_steps, describe, label=Path(cfg.out).name))
    try:
        model.learn(total_timesteps=remaining, callback=CallbackList(callbacks), reset_num_timesteps=checkpoint is None)
    except BaseException as exc:
        if not interrupted(exc):
            raise
        saved = checkpoints.save(model)
        model.logger.close()
        _close(env)  # the subprocess workers got the Ctrl-C too
        print(
            f"\ninterrupted at {model.num_timesteps} env steps; saved {saved}\n"
            f"go on with: wpg-gym train --resume {files.root}",
            file=sys.stderr,
        )
        if isinstance(exc, KeyboardInterrupt):
            raise
        raise KeyboardInterrupt from exc
    wall = time.perf_counter() - t0
    save_model(model, files.model)
    tally.save(companion(files.model, "tally", ".json"))  # so that going on from model.zip keeps counting
    final = evaluation.run(model) if cfg.eval_episodes else None
    if cfg.eval_episodes and not files.best_model.is_file():
        save_model(model, files.best_model)
    env.close()
    model.logger.close()  # its CSV (and TensorBoard) files
    result = TrainResult(
        out=str(files.root),
        model=str(files.model),
        best_model=str(files.best_model) if files.best_model.is_file() else None,
        timesteps=int(model.num_timesteps),
        train_seconds=wall,
        steps_per_second=(model.num_timesteps - start_steps) / max(wall, 1e-9),
        resumed_from=None if checkpoint is None else str(checkpoint),
        tally=asdict(tally),
        final=final,
        config=cfg.to_dict(),
    )
    files.summary.write_text(json.dumps(result.to_dict(), indent=2, default=str))
    return result


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _load_kernels(cfg: TrainConfig) -> None:
    """One env step in this process before any worker starts, so that a first compile of the MPC kernels is
    announced here (the ``wpg_gym`` logger) instead of stalling silently in the workers; cached: under a second.
    """
    import gymnasium as gym

    import wpg_gym  # noqa: F401  (registers the environments)

    env = gym.make(cfg.env_id, safety_filter=cfg.safety_filter)
    try:
        env.reset(seed=cfg.seed)
        env.step(env.action_space.sample() * 0.0)
    finally:
        env.close()


def overshoot_note(cfg: TrainConfig, model: Any, start: int, end: int) -> str:
    """Why a run ends past ``total_timesteps``: learn() runs whole rollouts (on-policy) or whole vector steps."""
    if hasattr(model, "rollout_buffer"):
        n, k = model.n_steps, model.n_envs
        unit = f"whole rollouts of {n * k} env steps (n_steps {n} x {k} envs)"
    else:
        unit = f"whole steps of the {model.n_envs} envs"
    frm = f"from {start:,} " if start else ""
    return (
        f"note: {cfg.algo} trains in {unit}: this run goes {frm}to {end:,} env steps, "
        f"{end - cfg.total_timesteps:,} past train.total_timesteps ({cfg.total_timesteps:,})"
    )


def _close(env) -> None:
    try:
        env.close()
    except (OSError, EOFError):  # workers already gone
        pass


def _steps_run(model, start: int, total: int) -> int:
    """The env steps learn() will have run: on-policy algorithms collect whole rollouts (n_steps × n_envs)."""
    rollout = model.n_steps * model.n_envs if hasattr(model, "rollout_buffer") else model.n_envs
    return start + -(-(total - start) // rollout) * rollout


def _checkpoint_to_resume(resume: str | Path) -> Path:
    path = Path(resume)
    if path.is_dir():
        return resolve_model(path, "latest")
    return resolve_model(path)


# --------------------------------------------------------------------------- command line


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument(
        "config",
        nargs="?",
        metavar="CONFIG",
        help="a training config: a YAML file or a shipped name (ppo_safewalk1, ppo_safewalk2, ppo_safewalk1_gap, "
        "ppo_safewalk2_gap, sac_safewalk1, td3_safewalk1, ppo_safewalk3_sets, ppo_safewalk4_sets; see "
        "`wpg-gym configs`); with --resume, default: the run's",
    )
    ap.add_argument("--timesteps", type=int, metavar="N", help="total env steps (overrides total_timesteps)")
    ap.add_argument("--out", metavar="DIR", help="the run folder (overrides out)")
    ap.add_argument("--seed", type=int, help="the training seed (overrides seed)")
    ap.add_argument("--n-envs", type=int, metavar="N", help="parallel envs (overrides n_envs)")
    ap.add_argument("--eval-freq", type=int, metavar="N", help="env steps between evaluations, 0: none")
    ap.add_argument("--eval-episodes", type=int, metavar="N", help="held-out layouts per evaluation")
    ap.add_argument("--checkpoint-freq", type=int, metavar="N", help="env steps between checkpoints, 0: none")
    ap.add_argument("--resume", metavar="RUN|CKPT", help="go on from a checkpoint (.zip) or a run folder's latest")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar (logs still written)")
    ap.add_argument("--no-tensorboard", action="store_true", help="no TensorBoard events (progress.csv only)")


def config_from_args(a: argparse.Namespace) -> TrainConfig:
    spec = a.config
    if spec is None and a.resume:
        found = run_config_path(resolve_model(a.resume, "latest") if Path(a.resume).is_dir() else Path(a.resume))
        if found is None:
            raise ConfigError(f"{a.resume}: no config.yaml in the run: name the CONFIG")
        spec = str(found)
    if spec is None:
        raise ConfigError("CONFIG: name a training config (or --resume a run)")
    return load_train_config(
        spec,
        total_timesteps=a.timesteps,
        out=a.out,
        seed=a.seed,
        n_envs=a.n_envs,
        eval_freq=a.eval_freq,
        eval_episodes=a.eval_episodes,
        checkpoint_freq=a.checkpoint_freq,
        progress_bar=False if a.no_progress else None,
        tensorboard=False if a.no_tensorboard else None,
    )


def run(a: argparse.Namespace) -> int:
    started = time.perf_counter()
    what = a.config or (f"the config of {a.resume}" if a.resume else "?")
    _say(f"wpg-gym train: reading {what} (stable-baselines3 and torch take a few seconds to import)")
    try:
        cfg = config_from_args(a)
        _say(describe_run(cfg, a.resume))
        res = train(cfg, resume=a.resume)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    print(summary_text(res, time.perf_counter() - started))
    return 0


def interrupted(exc: BaseException) -> bool:
    """A Ctrl-C: a KeyboardInterrupt, or an error it caused. A Ctrl-C that lands while numba's compiled code
    calls back into Python comes out of the call as a SystemError ("returned a result with an exception set")
    whose cause is the KeyboardInterrupt, named by the robot it stepped."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def describe_run(cfg: TrainConfig, resume: str | None = None) -> str:
    """The line ``wpg-gym train`` starts with: what it trains, on what, for how long, and where it writes."""
    evals = (
        f"evaluated every {cfg.eval_freq:,} steps on {cfg.eval_episodes} held-out layouts"
        if cfg.eval_freq and cfg.eval_episodes
        else "no periodic evaluation"
    )
    start = f"going on from {resume}, " if resume else ""
    crowd = ", crowd " + ", ".join(f"{k}={v}" for k, v in cfg.crowd.items()) if cfg.crowd else ""
    where = f"{cfg.n_envs} env(s)" + (" in the native vector env" if cfg.vec_env == "native" else "")
    return (
        f"training {cfg.algo} on {cfg.env_id} (safety filter {cfg.safety_filter}{crowd}): {start}"
        f"{cfg.total_timesteps:,} env steps on {where}, {evals}; run folder {cfg.out}"
    )


def summary_text(res: TrainResult, wall_s: float) -> str:
    """The end of ``wpg-gym train``: what came out, where it is, and what to run next."""
    budget = int(res.config.get("total_timesteps", res.timesteps))
    past = ""
    if res.timesteps > budget:
        past = f" ({res.timesteps - budget:,} past total_timesteps {budget:,}: whole rollouts)"
    lines = [
        f"done: {res.timesteps:,} env steps{past} in {res.train_seconds:.1f} s of training "
        f"({res.steps_per_second:.0f} steps/s), {wall_s:.1f} s in all",
    ]
    if res.final is not None:
        f = res.final
        lines.append(
            f"last evaluation ({f['episodes']} held-out layouts): success {f['success_rate']:.2f}, "
            f"return {f['mean_return']:.2f}, collision rate {f['collision_rate']:.2f} "
            f"({f['collisions_moving']} collisions while moving, {f.get('collisions_moving_in_model', 0)} of them "
            "inside the declared model), "
            f"{f['interventions_per_step']:.2f} interventions per step"
        )
    t = res.tally
    lines.append(
        f"training episodes: {t['episodes']}, {t['successes']} reached the goal, {t['collisions']} collisions "
        f"({t['collisions_moving']} while moving, {t.get('collisions_moving_in_model', 0)} of them inside the "
        "declared model)"
    )
    best = f", best: {res.best_model}" if res.best_model else ""
    run = shlex.quote(res.out)
    lines += [
        f"model: {res.model}{best}; summary.json and evals.csv in {res.out}",
        "next:",
        f"  wpg-gym eval {run} --filter both",
        f"  wpg-gym render {run} --out {shlex.quote(str(Path(res.out) / 'episodes.gif'))}",
        f"  tensorboard --logdir {run}",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m agents.train", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_arguments(ap)
    ap.add_argument("--config", dest="config_flag", metavar="CONFIG", help="the same as the positional CONFIG")
    a = ap.parse_args(argv)
    a.config = a.config or a.config_flag
    from wpg_gym.cli import show_library_messages

    show_library_messages()  # e.g. the first compile of the MPC kernels
    return run(a)


if __name__ == "__main__":
    raise SystemExit(main())
