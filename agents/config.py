"""Training configs: one YAML file per run, checked whole before any worker starts.

    env_id: wpg_gym/SafeWalk1-v0        # what to learn
    algo: PPO
    zoo: zoo/ppo.yml                    # take n_envs, n_timesteps, normalize, ... from this rl-zoo3 entry
    seed: 0
    eval_freq: 10000                    # env steps between evaluations on held-out seeded layouts
    hyperparameters: {ent_coef: 0.01}   # overrides, as the algorithm's constructor spells them

Every key, every ``env_config`` field (:class:`wpg_gym.envs.safe_walk.EnvConfig`) and every hyperparameter
(against the algorithm's ``__init__``; ``policy_kwargs`` against its policy's) is checked when the config
is built: a typo raises :class:`~wpg_gym.config.ConfigError` naming the key and listing the accepted ones.

``zoo`` names an rl-zoo3 hyperparameter file (shipped: ``zoo/ppo.yml``, ``zoo/sac.yml``, ``zoo/td3.yml``);
its entry for ``env_id`` is read as rl-zoo3 reads it (``n_timesteps``, ``n_envs``, ``policy``,
``normalize``, ``env_kwargs``, ``noise_type``/``noise_std``, the rest constructor arguments), so
``wpg-gym train`` and ``python -m rl_zoo3.train`` use the same tuned settings. Keys of the training
config itself take precedence, and its ``hyperparameters`` update the entry's.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

import wpg_gym
from wpg_gym import checks
from wpg_gym.config import ConfigError, find_config, shipped_configs
from wpg_gym.filter import FILTER_NAMES

__all__ = [
    "ALGOS",
    "EVAL_SEED",
    "TEST_SEED",
    "NormalizeConfig",
    "TrainConfig",
    "load_train_config",
    "load_zoo_entry",
    "model_kwargs",
    "accepted_hyperparameters",
    "CONFIG_KINDS",
    "find_shipped",
]

ALGOS = ("PPO", "SAC", "TD3", "A2C")
#: the layouts of the periodic evaluations (best-model selection): seeds EVAL_SEED, EVAL_SEED + 1, ...
EVAL_SEED = 10_000
#: the layouts of the final results (wpg-gym eval, agents.results): never seen in training or selection
TEST_SEED = 20_000
#: off-policy algorithms (a replay buffer; action noise for TD3)
OFF_POLICY = ("SAC", "TD3")
#: constructor arguments that ``train`` sets itself
_RESERVED = {
    "policy": "train.policy",
    "env": "train.env_id",
    "seed": "train.seed",
    "device": "(always cpu)",
    "verbose": "(the progress bar and the logs)",
    "tensorboard_log": "train.tensorboard",
    "_init_setup_model": "(internal)",
}
#: rl-zoo3's action-noise keys (turned into an ``action_noise`` object): off-policy algorithms only
NOISE_KEYS = ("noise_type", "noise_std")
NOISE_TYPES = ("normal", "ornstein-uhlenbeck")
#: the ``env_kwargs`` an rl-zoo3 entry may give, and the training-config field each sets
_ZOO_ENV_KWARGS = {"safety_filter": "safety_filter", "config": "env_config", "max_episode_steps": "max_episode_steps"}
#: rl-zoo3 entry keys that are not constructor arguments, and the training-config field each sets
_ZOO_FIELDS = {"n_timesteps": "total_timesteps", "n_envs": "n_envs", "policy": "policy", "normalize": "normalize"}
#: activation functions by name (YAML cannot hold a class)
ACTIVATIONS = ("relu", "tanh", "elu", "leaky_relu", "gelu")


@dataclass(frozen=True)
class NormalizeConfig:
    """:class:`~stable_baselines3.common.vec_env.VecNormalize` settings (its discount is the algorithm's gamma)."""

    norm_obs: bool = True
    norm_reward: bool = True
    clip_obs: float = 10.0
    clip_reward: float = 10.0

    def __post_init__(self) -> None:
        checks.flag("train.normalize.norm_obs", self.norm_obs, err=ConfigError)
        checks.flag("train.normalize.norm_reward", self.norm_reward, err=ConfigError)
        checks.number("train.normalize.clip_obs", self.clip_obs, 0.0, lo_open=True, err=ConfigError)
        checks.number("train.normalize.clip_reward", self.clip_reward, 0.0, lo_open=True, err=ConfigError)

    @classmethod
    def parse(cls, value: Any) -> NormalizeConfig | None:
        """``false``/``null`` (none), ``true`` (the defaults), or a mapping of the fields."""
        if value is None or value is False:
            return None
        if value is True:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, str):  # rl-zoo3 also allows a Python expression: refuse it with the YAML form
            raise ConfigError(
                f"train.normalize: write a mapping ({{norm_obs: true, norm_reward: false}}), "
                f"not a string; got {value!r}"
            )
        if not isinstance(value, Mapping):
            raise ConfigError(f"train.normalize: expected true, false or a mapping, got {checks.got(value)}")
        _refuse_unknown("train.normalize", value, [f.name for f in fields(cls)])
        return cls(**value)


#: policy_kwargs.features_extractor_class's names (agents.sets.EXTRACTORS, which needs torch)
EXTRACTOR_NAMES = ("sets",)
#: the set extractor's settings (agents.sets.SetExtractor) and its poolings
SET_KWARGS = ("pooling", "hidden", "features_dim")
SET_POOLINGS = ("attention", "mean")
#: train.vec_env's choices
VEC_ENVS = ("dummy", "subproc", "native")


@dataclass(frozen=True)
class TrainConfig:
    """One training run. Env steps count over all ``n_envs`` (as SB3's ``num_timesteps``)."""

    env_id: str = "wpg_gym/SafeWalk1-v0"
    safety_filter: str = "mpc"
    algo: str = "PPO"
    policy: str = "MlpPolicy"
    total_timesteps: int = 200_000
    n_envs: int = 2
    #: "subproc" (SB3's, a process per env), "dummy" (one process), "native" (wpg_gym's vector env: the envs
    #: in one object, sharded over one worker process per core; agents.vec)
    vec_env: str = "subproc"
    seed: int = 0
    max_episode_steps: int = wpg_gym.MAX_EPISODE_STEPS
    #: EnvConfig fields for the training envs (reward weights, layout ranges); evaluation uses the registered env
    env_config: Mapping[str, Any] = field(default_factory=dict)
    #: CrowdConfig fields for the training envs of a crowd level (a sparser room, a curriculum's density)
    crowd: Mapping[str, Any] = field(default_factory=dict)
    #: the training envs' mpc.measure_infeasible (None: the level's): the phase-1 measure of an infeasible
    #: cycle is reported, never acted on, so false gives the same rollouts with DAQP, faster; evaluations keep
    #: the level's
    measure_infeasible: bool | None = None
    normalize: NormalizeConfig | None = None
    hyperparameters: Mapping[str, Any] = field(default_factory=dict)
    #: evaluate every eval_freq env steps (0: never) on eval_episodes layouts seeded eval_seed, eval_seed + 1, ...
    eval_freq: int = 10_000
    eval_episodes: int = 20
    eval_seed: int = EVAL_SEED
    #: save a checkpoint every checkpoint_freq env steps (0: never)
    checkpoint_freq: int = 50_000
    tensorboard: bool = True
    progress_bar: bool = True
    torch_threads: int = 1
    out: str = "runs/ppo_safewalk1"
    #: the rl-zoo3 file the hyperparameters came from (provenance; read by load_train_config)
    zoo: str | None = None
    #: a residual policy (:mod:`agents.residual`): the action corrects this baseline's, scaled by prior_scale
    prior: str | None = None
    prior_scale: float = 0.5
    #: start from a trained model (a run folder's final model, or a .zip) and its VecNormalize statistics: a
    #: warm start, e.g. a curriculum across levels; checked when training starts (agents.train.init_source)
    init_from: str | None = None

    def __post_init__(self) -> None:
        checks.choice("train.env_id", self.env_id, (*wpg_gym.ENV_IDS, *wpg_gym.CROWD_ENV_IDS), err=ConfigError)
        checks.choice("train.safety_filter", self.safety_filter, FILTER_NAMES, err=ConfigError)
        checks.choice("train.algo", self.algo, ALGOS, err=ConfigError)
        checks.choice("train.vec_env", self.vec_env, VEC_ENVS, err=ConfigError)
        if self.vec_env == "native" and self.prior is not None:
            raise ConfigError(
                f"train.vec_env: 'native' does not compose a prior's action (train.prior={self.prior!r}); "
                "use 'subproc' or 'dummy'"
            )
        for name, lo in (
            ("total_timesteps", 1),
            ("n_envs", 1),
            ("max_episode_steps", 1),
            ("eval_freq", 0),
            ("eval_episodes", 0),
            ("eval_seed", 0),
            ("checkpoint_freq", 0),
            ("seed", 0),
            ("torch_threads", 1),
        ):
            object.__setattr__(self, name, checks.integer(f"train.{name}", getattr(self, name), lo, err=ConfigError))
        for name in ("tensorboard", "progress_bar"):
            checks.flag(f"train.{name}", getattr(self, name), err=ConfigError)
        if self.prior is not None:
            from .residual import PRIORS

            checks.choice("train.prior", self.prior, PRIORS, err=ConfigError)
        object.__setattr__(
            self,
            "prior_scale",
            checks.number("train.prior_scale", self.prior_scale, 0.0, 2.0, lo_open=True, err=ConfigError),
        )
        if self.init_from is not None and (not isinstance(self.init_from, str) or not self.init_from):
            raise ConfigError(
                f"train.init_from: expected a run folder or a model file, got {checks.got(self.init_from)}"
            )
        if not isinstance(self.out, str) or not self.out:
            raise ConfigError(f"train.out: expected a folder name, got {checks.got(self.out)}")
        object.__setattr__(self, "normalize", NormalizeConfig.parse(self.normalize))
        object.__setattr__(self, "env_config", dict(_mapping("train.env_config", self.env_config)))
        object.__setattr__(self, "hyperparameters", dict(_mapping("train.hyperparameters", self.hyperparameters)))
        if "n_obs_obstacles" in self.env_config:
            raise ConfigError(
                "train.env_config.n_obs_obstacles: the observation must stay the registered env's "
                "(evaluation runs on it)"
            )
        object.__setattr__(self, "crowd", dict(_mapping("train.crowd", self.crowd)))
        if self.measure_infeasible is not None:
            checks.flag("train.measure_infeasible", self.measure_infeasible, err=ConfigError)
        self.env_settings()  # EnvConfig checks every field, naming it
        self.crowd_settings()
        check_hyperparameters(self.algo, self.policy, self.hyperparameters)

    @property
    def scene(self) -> str:
        import gymnasium as gym

        return gym.spec(self.env_id).kwargs["scene"]

    def env_settings(self):
        """The training envs' :class:`~wpg_gym.envs.safe_walk.EnvConfig` (the scene's, updated by env_config)."""
        from wpg_gym.config import section
        from wpg_gym.envs.crowd_walk import CROWD_ENV_FIELDS
        from wpg_gym.envs.safe_walk import SCENES, EnvConfig

        # a crowd level walks SafeWalk's "empty" scene with its own fields; its people come from its crowd config
        base = SCENES[self.scene] if self.scene in SCENES else {**SCENES["empty"], **CROWD_ENV_FIELDS}
        try:
            return section(EnvConfig, "train.env_config", {**base, **self.env_config})
        except ConfigError as exc:  # EnvConfig names its fields env.<field>: here they are train.env_config.<field>
            msg = str(exc)
            raise ConfigError("train.env_config." + msg[4:] if msg.startswith("env.") else msg) from None

    def crowd_settings(self):
        """The training envs' CrowdConfig on a crowd level (its registered fields, then ``crowd``), else None;
        ``crowd`` on another level is refused."""
        import gymnasium as gym

        if self.env_id not in wpg_gym.CROWD_ENV_IDS:
            if self.crowd:
                raise ConfigError(f"train.crowd: only the crowd levels {list(wpg_gym.CROWD_ENV_IDS)} take it")
            return None
        from wpg_gym.envs.crowd_walk import check_env_config, crowd_config

        check_env_config(self.env_config, "train.env_config")
        if "n_obs_people" in self.crowd:
            raise ConfigError(
                "train.crowd.n_obs_people: the observation must stay the registered env's (evaluation runs on it)"
            )
        kw = gym.spec(self.env_id).kwargs
        try:
            return crowd_config(kw.get("scene"), {**kw.get("level", {}), **kw.get("crowd", {}), **self.crowd})
        except ConfigError as exc:  # CrowdConfig names its fields crowd.<field>
            raise ConfigError(f"train.{exc}") from None

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["normalize"] = False if self.normalize is None else dataclasses.asdict(self.normalize)
        return d


def _mapping(path: str, value: Any) -> Mapping[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ConfigError(f"{path}: expected a mapping, got {checks.got(value)}")
    for k in value:
        if not isinstance(k, str):
            raise ConfigError(f"{path}: keys must be strings, got {k!r}")
    return value


def _refuse_unknown(path: str, data: Mapping[str, Any], accepted: list[str] | tuple[str, ...], why: str = "") -> None:
    unknown = [k for k in data if k not in accepted]
    if unknown:
        keys = ", ".join(repr(k) for k in unknown)
        raise ConfigError(f"{path}: unknown key(s) {keys}{why}; accepted: {', '.join(sorted(accepted))}")


# --------------------------------------------------------------------------- hyperparameters


def _algo_class(algo: str):
    import stable_baselines3 as sb3

    return getattr(sb3, algo)


def accepted_hyperparameters(algo: str) -> list[str]:
    """The constructor arguments of ``algo`` that a config may set (plus the action-noise keys off-policy)."""
    params = inspect.signature(_algo_class(algo).__init__).parameters
    names = [n for n in params if n != "self" and n not in _RESERVED]
    return names + list(NOISE_KEYS) if algo in OFF_POLICY else names


def check_hyperparameters(algo: str, policy: str, hp: Mapping[str, Any]) -> None:
    """Refuse keys that ``algo`` (or its policy, for ``policy_kwargs``) does not take, naming them."""
    try:
        cls = _algo_class(algo)
    except ImportError:  # no stable-baselines3: train() says so; nothing to check against
        return
    path = f"train.hyperparameters ({algo})"
    for k, where in _RESERVED.items():
        if k in hp:
            raise ConfigError(f"train.hyperparameters.{k}: set by wpg-gym train, not here: use {where}")
    _refuse_unknown(path, hp, accepted_hyperparameters(algo))
    if policy not in cls.policy_aliases:
        raise ConfigError(f"train.policy: {algo} has no policy {policy!r}; accepted: {sorted(cls.policy_aliases)}")
    pk = _mapping("train.hyperparameters.policy_kwargs", hp.get("policy_kwargs"))
    policy_cls = cls.policy_aliases[policy]
    accepted = [
        n
        for n in inspect.signature(policy_cls.__init__).parameters
        if n not in ("self", "observation_space", "action_space", "lr_schedule")
    ]
    _refuse_unknown(f"train.hyperparameters.policy_kwargs ({algo}'s {policy}, {policy_cls.__name__})", pk, accepted)
    fx = pk.get("features_extractor_class")
    if fx is not None and fx not in EXTRACTOR_NAMES:
        raise ConfigError(
            f"train.hyperparameters.policy_kwargs.features_extractor_class: one of {list(EXTRACTOR_NAMES)}, got {fx!r}"
        )
    fk = _mapping("train.hyperparameters.policy_kwargs.features_extractor_kwargs", pk.get("features_extractor_kwargs"))
    if fk:
        if fx is None:
            raise ConfigError(
                "train.hyperparameters.policy_kwargs.features_extractor_kwargs: given without features_extractor_class"
            )
        _refuse_unknown("train.hyperparameters.policy_kwargs.features_extractor_kwargs", fk, list(SET_KWARGS))
        if "pooling" in fk:
            checks.choice("features_extractor_kwargs.pooling", fk["pooling"], SET_POOLINGS, err=ConfigError)
        for k in ("hidden", "features_dim"):
            if k in fk:
                checks.integer(f"features_extractor_kwargs.{k}", fk[k], 4, 4096, err=ConfigError)
    act = pk.get("activation_fn")
    if act is not None and act not in ACTIVATIONS:
        raise ConfigError(f"train.hyperparameters.policy_kwargs.activation_fn: one of {list(ACTIVATIONS)}, got {act!r}")
    if "noise_type" in hp:
        checks.choice("train.hyperparameters.noise_type", hp["noise_type"], NOISE_TYPES, err=ConfigError)
    if "noise_std" in hp:
        checks.number("train.hyperparameters.noise_std", hp["noise_std"], 0.0, err=ConfigError)
    for key in ("learning_rate", "clip_range"):
        if isinstance(hp.get(key), str):
            _schedule(f"train.hyperparameters.{key}", hp[key])


def _schedule(path: str, spec: str):
    """rl-zoo3's ``lin_<initial>``: linear from ``initial`` down to 0 over the run."""
    kind, _, value = spec.partition("_")
    try:
        start = float(value)
    except ValueError:
        start = None
    if kind != "lin" or start is None:
        raise ConfigError(f"{path}: a number or 'lin_<initial value>' (linear decay to 0), got {spec!r}")
    return lambda progress_remaining: progress_remaining * start


def model_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    """The algorithm's constructor arguments from ``cfg.hyperparameters``, with YAML's spellings made objects."""
    import numpy as np
    import torch.nn as nn
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    hp = dict(cfg.hyperparameters)
    for key in ("learning_rate", "clip_range"):
        if isinstance(hp.get(key), str):
            hp[key] = _schedule(f"train.hyperparameters.{key}", hp[key])
    if isinstance(hp.get("train_freq"), list):
        hp["train_freq"] = tuple(hp["train_freq"])
    if "policy_kwargs" in hp:
        pk = dict(hp["policy_kwargs"])
        names = {"relu": nn.ReLU, "tanh": nn.Tanh, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU, "gelu": nn.GELU}
        if "activation_fn" in pk:
            pk["activation_fn"] = names[pk["activation_fn"]]
        hp["policy_kwargs"] = pk
    noise_type, noise_std = hp.pop("noise_type", None), float(hp.pop("noise_std", 0.1))
    if noise_type is not None:
        n = 3  # the action: Box(-1, 1, (3,))
        noise_cls = NormalActionNoise if noise_type == "normal" else OrnsteinUhlenbeckActionNoise
        hp["action_noise"] = noise_cls(mean=np.zeros(n), sigma=noise_std * np.ones(n))
    return hp


# --------------------------------------------------------------------------- loading

#: the shipped configs' folders (wpg_gym.config.CONFIG_DIR) and what each holds
CONFIG_KINDS = {"": "walk and scenario configs", "train": "training configs", "zoo": "rl-zoo3 hyperparameter files"}


def shipped_names(folder: str) -> list[str]:
    """The shipped configs of a folder, named as the command that takes them does (``ppo_safewalk1``, ``zoo/ppo``)."""
    names = shipped_configs(folder)
    return [n.removeprefix("train/") for n in names] if folder == "train" else names


def find_shipped(spec: str | Path, folder: str) -> Path:
    """:func:`~wpg_gym.config.find_config` in ``folder``; a name not found lists that folder's configs only."""
    try:
        return find_config(spec, folder)
    except ConfigError:
        if Path(spec).exists():  # a folder, not a file: find_config's sentence says so
            raise
    kind = CONFIG_KINDS[folder]
    raise ConfigError(
        f"{spec}: no such file, and not one of the shipped {kind} ({', '.join(shipped_names(folder))}; "
        f"see `wpg-gym configs`)"
    )


def load_zoo_entry(spec: str, env_id: str) -> dict[str, Any]:
    """The training-config fields that an rl-zoo3 file's entry for ``env_id`` sets (see the module docstring)."""
    try:
        path = find_shipped(spec, "zoo")
    except ConfigError as exc:
        raise ConfigError(f"train.zoo: {exc}") from None
    data = _read_yaml(path)
    if env_id not in data:
        raise ConfigError(f"train.zoo: {path.name} has no entry for {env_id!r}; entries: {sorted(data)}")
    entry = dict(_mapping(f"{path.name}[{env_id}]", data[env_id]))
    out: dict[str, Any] = {"zoo": str(spec)}
    for zoo_key, ours in _ZOO_FIELDS.items():
        if zoo_key in entry:
            out[ours] = entry.pop(zoo_key)
    if isinstance(out.get("total_timesteps"), float) and out["total_timesteps"].is_integer():
        out["total_timesteps"] = int(out["total_timesteps"])  # rl-zoo3 files write !!float 2e5
    env_kwargs = _mapping(f"{path.name}[{env_id}].env_kwargs", entry.pop("env_kwargs", None))
    _refuse_unknown(f"{path.name}[{env_id}].env_kwargs", env_kwargs, list(_ZOO_ENV_KWARGS))
    out.update({_ZOO_ENV_KWARGS[k]: v for k, v in env_kwargs.items()})
    out["hyperparameters"] = entry
    return out


def _read_yaml(path: Path) -> dict[str, Any]:
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping")
    return data


def load_train_config(spec: str | Path | None, **overrides: Any) -> TrainConfig:
    """A training config from a file or a shipped name (``ppo_safewalk1``); ``overrides`` (not None) win.

    Precedence, lowest first: the defaults, the ``zoo`` entry, the file, the overrides; ``hyperparameters``
    are merged key by key.
    """
    data = _read_yaml(find_shipped(spec, "train")) if spec else {}
    allowed = [f.name for f in fields(TrainConfig)]
    _refuse_unknown("train", data, allowed)
    overrides = {k: v for k, v in overrides.items() if v is not None}
    _refuse_unknown("train (overrides)", overrides, allowed)
    merged: dict[str, Any] = {}
    zoo = overrides.get("zoo", data.get("zoo"))
    if zoo:
        env_id = overrides.get("env_id", data.get("env_id", TrainConfig.env_id))
        # the env first: an unknown id is this config's mistake, not the zoo file's missing entry
        checks.choice("train.env_id", env_id, (*wpg_gym.ENV_IDS, *wpg_gym.CROWD_ENV_IDS), err=ConfigError)
        merged = load_zoo_entry(zoo, env_id)
    for layer in (data, overrides):
        for k, v in layer.items():
            if k == "hyperparameters":
                v = {**merged.get(k, {}), **_mapping("train.hyperparameters", v)}
            merged[k] = v
    return TrainConfig(**merged)
