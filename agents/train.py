"""Train a stable-baselines3 agent on a SafeWalk environment.

    python -m agents.train --config configs/train/ppo_safewalk1.yaml
    python -m agents.train --config configs/train/ppo_safewalk1.yaml --timesteps 2048 --out runs/smoke

The YAML file names the environment, the safety filter, the algorithm and
its hyper-parameters (see configs/train/ppo_safewalk1.yaml); command-line flags
override the budget and the output folder. The model is saved as
``OUT/model.zip`` and evaluated on seeded episodes (``OUT/eval.json``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

import wpg_gym
from wpg_gym.config import ConfigError

from .evaluate import evaluate

ALGOS = ("PPO", "SAC", "TD3", "A2C")


@dataclass(frozen=True)
class TrainConfig:
    env_id: str = "wpg_gym/SafeWalk1-v0"
    safety_filter: str = "mpc"
    algo: str = "PPO"
    total_timesteps: int = 200_000
    n_envs: int = 2
    vec_env: str = "subproc"
    seed: int = 0
    max_episode_steps: int = 120
    eval_episodes: int = 20
    out: str = "runs/ppo_safewalk1"
    hyperparameters: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.env_id not in wpg_gym.ENV_IDS:
            raise ConfigError(f"train.env_id: must be one of {list(wpg_gym.ENV_IDS)}, got {self.env_id!r}")
        if self.safety_filter not in ("mpc", "none"):
            raise ConfigError(f"train.safety_filter: must be 'mpc' or 'none', got {self.safety_filter!r}")
        if self.algo not in ALGOS:
            raise ConfigError(f"train.algo: must be one of {list(ALGOS)}, got {self.algo!r}")
        if self.vec_env not in ("dummy", "subproc"):
            raise ConfigError(f"train.vec_env: must be 'dummy' or 'subproc', got {self.vec_env!r}")
        for name, lo in (("total_timesteps", 1), ("n_envs", 1), ("max_episode_steps", 1), ("eval_episodes", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise ConfigError(f"train.{name}: must be an integer >= {lo}, got {v!r}")


def load_train_config(path: str | None, **overrides: Any) -> TrainConfig:
    data = {}
    if path:
        data = yaml.safe_load(Path(path).read_text()) or {}
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: the top level must be a mapping")
    allowed = {f.name for f in fields(TrainConfig)}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ConfigError(f"train: unknown key(s) {unknown}; allowed: {sorted(allowed)}")
    data.update({k: v for k, v in overrides.items() if v is not None})
    return TrainConfig(**data)


def train(cfg: TrainConfig) -> dict[str, Any]:
    import stable_baselines3 as sb3
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    vec_cls = SubprocVecEnv if cfg.vec_env == "subproc" and cfg.n_envs > 1 else DummyVecEnv
    env = make_vec_env(
        "wpg_gym:" + cfg.env_id, n_envs=cfg.n_envs, seed=cfg.seed, vec_env_cls=vec_cls,
        env_kwargs={"safety_filter": cfg.safety_filter, "max_episode_steps": cfg.max_episode_steps},
    )
    algo = getattr(sb3, cfg.algo)
    model = algo("MlpPolicy", env, seed=cfg.seed, device="cpu", verbose=0, **dict(cfg.hyperparameters))
    t0 = time.perf_counter()
    model.learn(total_timesteps=cfg.total_timesteps)
    wall = time.perf_counter() - t0
    model.save(out / "model.zip")
    env.close()
    result: dict[str, Any] = {"config": cfg.__dict__, "train_seconds": wall,
                              "steps_per_second": cfg.total_timesteps / max(wall, 1e-9)}
    if cfg.eval_episodes:
        policy = lambda obs: model.predict(obs, deterministic=True)[0]  # noqa: E731
        result["eval"] = evaluate(policy, cfg.env_id, cfg.safety_filter, cfg.eval_episodes,
                                  cfg.max_episode_steps, seed0=10_000)
    (out / "eval.json").write_text(json.dumps(result, indent=2, default=str))
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=None, help="YAML training config (configs/train/ppo_safewalk1.yaml)")
    ap.add_argument("--timesteps", type=int, default=None, help="override total_timesteps")
    ap.add_argument("--out", default=None, help="override the output folder")
    ap.add_argument("--eval-episodes", type=int, default=None)
    a = ap.parse_args(argv)
    try:
        cfg = load_train_config(a.config, total_timesteps=a.timesteps, out=a.out, eval_episodes=a.eval_episodes)
    except (ConfigError, OSError, TypeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    res = train(cfg)
    print(json.dumps({k: v for k, v in res.items() if k != "config"}, indent=2, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
