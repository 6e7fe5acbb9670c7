"""Saved agents: the one place that loads a model together with the `config.yaml` beside it.

A saved agent is a folder written by `sketch2pose train` (or shipped from one): `model.zip`
(SB3's zip) and `config.yaml` (the recipe it was trained with: algorithm, environment, network).
The network is rebuilt from the config (`build_policy`) and only its weights are read from the
zip (`sketch2pose.agents.model_zip`), so loading never unpickles anything: a crafted zip cannot
run code, and a model keeps loading after the code that defined its class moved. Loading builds
the policy alone (no optimiser, no rollout buffer): what inference needs.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sketch2pose import schema
from sketch2pose.agents.model_zip import load_state, read_model_zip
from sketch2pose.agents.shipped import DEFAULT_MODEL as DEFAULT_MODEL  # re-exported: where callers look for it
from sketch2pose.agents.shipped import FINE_MODEL as FINE_MODEL
from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.spaces import action_space, observation_space
from sketch2pose.errors import ModelError, Sketch2PoseError, choices_message

ALGOS = ("recurrent_ppo", "ppo", "dqn")
POLICY_KEYS = (
    "features_width",
    "features_dim",
    "fuse_after",
    "net_arch",
    "lstm_hidden_size",
    "enable_critic_lstm",
    "log_std_init",
)


def algo_class(algo: str) -> tuple[type, str]:
    """The SB3 algorithm class of `algo` and the name of its policy for dict observations."""
    if algo == "recurrent_ppo":
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO, "MultiInputLstmPolicy"
    if algo == "ppo":
        from stable_baselines3 import PPO

        return PPO, "MultiInputPolicy"
    if algo == "dqn":
        from stable_baselines3 import DQN

        return DQN, "MultiInputPolicy"
    raise Sketch2PoseError(choices_message("algo", algo, ALGOS))


def _policy_value(key: object, value: Any) -> Any:
    where = f"policy.{key}"
    if key in ("features_width", "features_dim", "lstm_hidden_size"):
        return schema.integer(value, where, Sketch2PoseError, lo=1, hi=4096)
    if key == "fuse_after":
        return schema.integer(value, where, Sketch2PoseError, lo=0, hi=8)
    if key == "log_std_init":
        return schema.number(value, where, Sketch2PoseError, lo=-20.0, hi=5.0)
    if key == "enable_critic_lstm" and not isinstance(value, bool):
        raise Sketch2PoseError(f"{where} must be true or false, got {value!r}"[:200])
    if key == "net_arch":
        layers = schema.sequence(value, where, Sketch2PoseError, what="layer widths", min_len=0, max_len=16)
        return [schema.integer(x, f"{where}[{i}]", Sketch2PoseError, lo=1, hi=4096) for i, x in enumerate(layers)]
    return value


def policy_kwargs(algo: str, policy: dict, action_type: str) -> dict:
    """SB3 `policy_kwargs` of a config's `policy` settings (see POLICY_KEYS) for `algo`."""
    import torch

    from sketch2pose.agents.policies import SiameseCnn

    if not isinstance(policy, dict):
        raise Sketch2PoseError(f"policy settings must be a mapping of setting: value, got {policy!r}"[:200])
    p = {k: _policy_value(k, v) for k, v in policy.items()}
    kwargs: dict[str, Any] = {
        "features_extractor_class": SiameseCnn,
        "features_extractor_kwargs": {
            "width": p.pop("features_width", 32),
            "features_dim": p.pop("features_dim", 256),
            "fuse_after": p.pop("fuse_after", 3),
        },
        "activation_fn": torch.nn.Tanh,
        "net_arch": p.pop("net_arch", [256]),
        "normalize_images": True,
    }
    if algo == "recurrent_ppo":
        kwargs["lstm_hidden_size"] = p.pop("lstm_hidden_size", 256)
        kwargs["enable_critic_lstm"] = p.pop("enable_critic_lstm", True)
    log_std = p.pop("log_std_init", 0.0)
    if algo != "dqn" and action_type == "continuous":
        kwargs["log_std_init"] = log_std
    if p:
        raise Sketch2PoseError(f"unknown policy settings {sorted(p)}; valid: {', '.join(POLICY_KEYS)}")
    return kwargs


def read_config(model_path: str | Path) -> dict:
    """The `config.yaml` beside a saved model (a mapping with at least `algo`)."""
    cfg_file = Path(model_path).parent / "config.yaml"
    if not cfg_file.is_file():
        raise ModelError(
            f"no config.yaml beside {model_path}: a saved agent is a folder with model.zip "
            "and the config.yaml it was trained with"
        )
    cfg = schema.parse(schema.read_text(cfg_file, "model config", ModelError), cfg_file, "model config", ModelError)
    if not isinstance(cfg, dict) or cfg.get("algo") not in ALGOS:
        raise ModelError(f"{cfg_file} must be a mapping whose algo is one of {', '.join(ALGOS)}")
    return cfg


def model_file(path: str | Path) -> Path:
    """`path` itself, or `path/model.zip` for a folder; an error if it does not exist."""
    p = Path(path)
    if p.is_dir():
        p = p / "model.zip"
    if not p.is_file():
        raise ModelError(f"model not found: {p} (expected a model.zip written by sketch2pose train, or its folder)")
    return p


def sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _no_optimizer(params: Any, **kwargs: Any) -> None:
    """The optimiser of an inference-only policy: none (and none of torch.optim's imports)."""
    return None


def build_policy(config: dict, inference: bool = True) -> Any:
    """The SB3 policy network `config` describes (algorithm, env spaces, `policy` settings), freshly initialised.

    `inference`: built without an optimiser (a policy that only predicts).
    """
    cls, policy_name = algo_class(config["algo"])
    env = EnvConfig.from_dict(_env_spec(config))
    kwargs = policy_kwargs(config["algo"], config.get("policy") or {}, env.action_type)
    if config["algo"] != "dqn":
        kwargs["use_sde"] = bool((config.get("hyperparams") or {}).get("use_sde", False))
    if inference:
        kwargs["optimizer_class"] = _no_optimizer
    policy_cls = cls.policy_aliases[policy_name]
    return policy_cls(observation_space(env), action_space(env), lambda _: 0.0, **kwargs)


def _env_spec(config: dict) -> dict:
    spec = dict(config.get("env") or {})
    if config["algo"] == "dqn":
        spec["action_type"] = "discrete"
    return spec


@dataclass(frozen=True, eq=False)
class PolicyModel:
    """A trained policy for inference: SB3's `predict` without the algorithm around it.

    Attributes:
        policy: the SB3 policy (an `ActorCriticPolicy`, `RecurrentActorCriticPolicy` or `DQNPolicy`).
        algo: the algorithm it was trained with (one of ALGOS).
        num_timesteps: reinforcement-learning steps it was trained for.
    """

    policy: Any
    algo: str
    num_timesteps: int = 0

    @property
    def observation_space(self) -> Any:
        return self.policy.observation_space

    @property
    def action_space(self) -> Any:
        return self.policy.action_space

    @property
    def recurrent(self) -> bool:
        return self.algo == "recurrent_ppo"

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False) -> Any:
        """(action, next LSTM state) as SB3's `model.predict`."""
        return self.policy.predict(observation, state, episode_start, deterministic)


@dataclass(frozen=True)
class SavedAgent:
    """A loaded agent: its policy, its file and the config it was trained with."""

    model: PolicyModel
    path: Path
    config: dict = field(repr=False)

    @property
    def algo(self) -> str:
        return self.config["algo"]

    def env_config(self, **overrides: Any) -> EnvConfig:
        """The environment the agent was trained on (`env` of its config), with overrides; DQN's discrete actions kept."""
        spec = {**_env_spec(self.config), **overrides}
        if self.algo == "dqn":
            spec["action_type"] = "discrete"
        return EnvConfig.from_dict(spec)


def load_agent(path: str | Path) -> SavedAgent:
    """Load the agent saved at `path` (a model.zip or its folder) with its config, on the CPU, for inference.

    Nothing in the zip is unpickled (see `sketch2pose.agents.model_zip`): the network is built
    from config.yaml and its weights are read with `weights_only=True`.
    """
    p = model_file(path)
    config = read_config(p)
    saved = read_model_zip(p)
    try:
        policy = build_policy(config)
    except Sketch2PoseError as exc:
        raise ModelError(f"{p.parent / 'config.yaml'}: {exc}") from None
    except (TypeError, ValueError, RuntimeError) as exc:  # a setting of the wrong type reaching torch
        raise ModelError(f"{p.parent / 'config.yaml'}: its policy/env settings do not build a network: {exc}") from None
    load_state(policy, saved.policy, p)
    policy.set_training_mode(False)
    return SavedAgent(PolicyModel(policy, config["algo"], saved.num_timesteps), p, config)


def load_model(path: str | Path) -> PolicyModel:
    """The policy of `load_agent(path)`."""
    return load_agent(path).model
