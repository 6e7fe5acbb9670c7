"""Training configs: the YAML recipe of a run (`TrainConfig`), validated where it is read.

The YAML config names the algorithm ("recurrent_ppo", "ppo", "dqn"), the environment settings
(`EnvConfig`), the network, the algorithm's hyperparameters, an optional warm start (`BCConfig`),
checkpoints and evaluation. Bundled configs live in `configs/` (the shipped recipes, the Table 1
baselines, the Fig. 8 sweep).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from sketch2pose import schema
from sketch2pose.agents.models import ALGOS, algo_class, policy_kwargs
from sketch2pose.envs.config import EnvConfig
from sketch2pose.errors import Sketch2PoseError, choices_message
from sketch2pose.training.warm_start import BCConfig

DEVICES = ("auto", "cpu", "cuda")
CONFIG_DIR = Path(__file__).resolve().parent / "configs"


def bundled_configs() -> dict[str, Path]:
    """The bundled configs by name (their path under CONFIG_DIR without .yaml, e.g. "baselines/dqn")."""
    return {f.relative_to(CONFIG_DIR).with_suffix("").as_posix(): f for f in sorted(CONFIG_DIR.rglob("*.yaml"))}


def bundled_config(name: str) -> Path:
    """A bundled config by its name ("agent_stage1", "baselines/dqn") or by its file's stem ("dqn")."""
    known = bundled_configs()
    if name in known:
        return known[name]
    by_stem = [f for f in known.values() if f.stem == name]
    if len(by_stem) == 1:
        return by_stem[0]
    raise Sketch2PoseError(f"config {name} is neither a file nor a bundled config; bundled configs: {', '.join(known)}")


RUN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")


def check_run_name(name: object) -> str:
    """A run name: letters, digits, "_", "-", "." (not leading), at most 100 characters; it names
    a folder under runs/, so no path separators and no "..": a run never lands outside it."""
    if not isinstance(name, str) or not RUN_NAME.fullmatch(name) or ".." in name:
        raise Sketch2PoseError(
            f"config name {name!r} is not a run name; expected letters, digits, '_', '-' or '.' (no '/', no '..'), "
            "at most 100 characters"
        )
    return name


# Hyperparameters read from YAML and checked by name (SB3 asserts few of them, and only when learning).
UNIT_INTERVAL = ("gamma", "gae_lambda", "tau", "exploration_fraction", "exploration_initial_eps", "exploration_final_eps")
POSITIVE = ("learning_rate", "clip_range", "max_grad_norm", "target_kl")
AT_LEAST_ONE = ("n_steps", "batch_size", "n_epochs", "buffer_size", "gradient_steps", "target_update_interval")


def check_hyperparams(algo: str, hyperparams: dict) -> None:
    """Hyperparameter names must be keyword arguments of the algorithm's constructor (listed when not);
    those the config sets elsewhere (policy, env, seed, device, policy_kwargs) are refused."""
    import inspect

    cls, _ = algo_class(algo)
    reserved = {"policy", "env", "seed", "device", "policy_kwargs", "tensorboard_log", "_init_setup_model"}
    valid = sorted(set(inspect.signature(cls.__init__).parameters) - reserved - {"self", "args", "kwargs"})
    unknown = sorted(set(hyperparams) - set(valid))
    if unknown:
        raise Sketch2PoseError(f"unknown hyperparams {unknown} for {algo}; valid: {', '.join(valid)}")
    defaults = {k: p.default for k, p in inspect.signature(cls.__init__).parameters.items()}
    for key, value in hyperparams.items():
        where, default = f"hyperparams.{key}", defaults.get(key)
        if key in UNIT_INTERVAL:
            schema.number(value, where, Sketch2PoseError, lo=0.0, hi=1.0)
        elif key in POSITIVE:
            if not (value is None and key == "target_kl"):
                schema.number(value, where, Sketch2PoseError, lo=0.0, lo_open=True)
        elif isinstance(default, bool):
            if not isinstance(value, bool):
                raise Sketch2PoseError(f"{where} must be true or false, got {value!r}"[:200])
        elif isinstance(default, int) and key not in ("train_freq",):
            schema.integer(
                value, where, Sketch2PoseError, lo=1 if key in AT_LEAST_ONE else (-1 if key == "sde_sample_freq" else 0)
            )
        elif isinstance(default, float):
            schema.number(value, where, Sketch2PoseError, lo=0.0)


@dataclass(frozen=True)
class TrainConfig:
    """A training run.

    Attributes:
        name: run name (the run folder's default name).
        algo: "recurrent_ppo", "ppo" or "dqn".
        seed: seed of everything (environments, network initialisation, warm start).
        total_timesteps: reinforcement-learning steps (after the warm start).
        n_envs: environments collecting in parallel.
        vec_env: "subproc" (one process each) or "dummy" (in this process).
        env: EnvConfig settings of the training environments.
        policy: network settings (features_width, features_dim, fuse_after, net_arch, lstm_hidden_size).
        hyperparams: keyword arguments of the SB3 algorithm.
        warm_start: BCConfig settings, or None for none.
        checkpoint_every: steps between checkpoints.
        eval_every: steps between evaluations.
        eval_episodes: episodes per evaluation.
        eval_env: EnvConfig settings of the evaluation environment (over `env`).
        init_from: a saved model (zip; absolute, or relative to the working directory or the
            repository) whose weights start the network instead of a random initialisation
            (fine-tuning; the network settings must match), or None.
        device: where the network trains: "cpu", "cuda", or "auto" (cuda when torch sees a GPU).
            The drawings render on the GL backend MUJOCO_GL names (osmesa on CPU, egl on a GPU).
    """

    name: str
    algo: str
    seed: int = 0
    total_timesteps: int = 100_000
    n_envs: int = 2
    vec_env: str = "subproc"
    env: dict = field(default_factory=dict)
    policy: dict = field(default_factory=dict)
    hyperparams: dict = field(default_factory=dict)
    warm_start: dict | None = None
    checkpoint_every: int = 10_000
    eval_every: int = 10_000
    eval_episodes: int = 20
    eval_env: dict = field(default_factory=dict)
    init_from: str | None = None
    device: str = "auto"

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise Sketch2PoseError(choices_message("algo", self.algo, ALGOS))
        if self.device not in DEVICES:
            raise Sketch2PoseError(choices_message("device", self.device, DEVICES))
        if self.vec_env not in ("subproc", "dummy"):
            raise Sketch2PoseError(choices_message("vec_env", self.vec_env, ("subproc", "dummy")))
        check_run_name(self.name)
        schema.integer(self.seed, "seed", Sketch2PoseError, lo=0, hi=2**32 - 1)
        schema.integer(self.total_timesteps, "total_timesteps", Sketch2PoseError, lo=0, hi=10**10)
        schema.integer(self.n_envs, "n_envs", Sketch2PoseError, lo=1, hi=256)
        schema.integer(self.checkpoint_every, "checkpoint_every", Sketch2PoseError, lo=1, hi=10**10)
        schema.integer(self.eval_every, "eval_every", Sketch2PoseError, lo=1, hi=10**10)
        schema.integer(self.eval_episodes, "eval_episodes", Sketch2PoseError, lo=1, hi=10**6)
        for key in ("env", "policy", "hyperparams", "eval_env"):
            if not isinstance(getattr(self, key), dict):
                raise Sketch2PoseError(f"config '{key}' must be a mapping of setting: value, got {getattr(self, key)!r}"[:200])
        if self.init_from is not None:
            schema.string(self.init_from, "init_from", Sketch2PoseError)
        EnvConfig.from_dict(self.env)  # fail early on bad env settings
        EnvConfig.from_dict({**self.env, **self.eval_env})
        if self.warm_start is not None:
            BCConfig.from_dict(self.warm_start)
        check_hyperparams(self.algo, self.hyperparams)
        self.policy_kwargs()

    @classmethod
    def load(cls, path: str | Path) -> TrainConfig:
        p = Path(path)
        if not p.is_file():
            p = bundled_config(str(path))
        data = schema.read_mapping(p, "config", Sketch2PoseError)
        if "algo" not in data:
            raise Sketch2PoseError(f"config {p} must be a mapping with at least 'algo'; valid algos: {', '.join(ALGOS)}")
        names = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - names)
        if unknown:
            raise Sketch2PoseError(f"unknown config keys {unknown} in {p}; valid keys: {', '.join(sorted(names))}")
        data.setdefault("name", p.stem)
        try:
            return cls(**data)
        except Sketch2PoseError as exc:
            raise Sketch2PoseError(f"config {p}: {exc}") from None

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    @property
    def env_config(self) -> EnvConfig:
        env = dict(self.env)
        if self.algo == "dqn":
            env["action_type"] = "discrete"
        return EnvConfig.from_dict(env)

    def policy_kwargs(self) -> dict:
        """SB3 policy_kwargs of this config's network."""
        return policy_kwargs(self.algo, self.policy, self.env_config.action_type)

    @property
    def eval_config(self) -> EnvConfig:
        return EnvConfig.from_dict({**self.env_config.to_dict(), **self.eval_env})


def resolve_device(name: str) -> str:
    """ "cpu" or "cuda" for a config's device ("auto": cuda when torch sees a GPU)."""
    import torch

    if name not in DEVICES:
        raise Sketch2PoseError(choices_message("device", name, DEVICES))
    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda" and not torch.cuda.is_available():
        raise Sketch2PoseError(
            "device cuda was asked for but torch sees no GPU (torch.cuda.is_available() is False; a CPU "
            "build of torch or no driver); use device: cpu or auto"
        )
    return name
