"""Saved agents: the one place that loads a model together with the `config.yaml` beside it.

A saved agent is a folder written by `sketch2pose train` (or shipped from one): `model.zip`
(SB3's zip) and `config.yaml` (the recipe it was trained with: algorithm, environment, network).
The network is rebuilt from the config (`policy_kwargs`), so loading never unpickles a class
reference stored in the zip: a model keeps loading after the code that defined its class moved.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from sketch2pose.cad.library import ASSETS_DIR
from sketch2pose.envs.config import EnvConfig
from sketch2pose.errors import Sketch2PoseError, choices_message

ALGOS = ("recurrent_ppo", "ppo", "dqn")
DEFAULT_MODEL = ASSETS_DIR / "models" / "ppo_lstm" / "model.zip"  # the shipped coarse agent
FINE_MODEL = ASSETS_DIR / "models" / "ppo_lstm_fine" / "model.zip"  # the shipped fine stage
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


def policy_kwargs(algo: str, policy: dict, action_type: str) -> dict:
    """SB3 `policy_kwargs` of a config's `policy` settings (see POLICY_KEYS) for `algo`."""
    import torch

    from sketch2pose.agents.policies import SiameseCnn

    p = dict(policy)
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
        raise Sketch2PoseError(
            f"no config.yaml beside {model_path}: a saved agent is a folder with model.zip "
            "and the config.yaml it was trained with"
        )
    try:
        cfg = yaml.safe_load(cfg_file.read_text())
    except yaml.YAMLError as exc:
        raise Sketch2PoseError(f"{cfg_file} is not valid YAML: {exc}") from None
    if not isinstance(cfg, dict) or cfg.get("algo") not in ALGOS:
        raise Sketch2PoseError(f"{cfg_file} must be a mapping whose algo is one of {', '.join(ALGOS)}")
    return cfg


def model_file(path: str | Path) -> Path:
    """`path` itself, or `path/model.zip` for a folder; an error if it does not exist."""
    p = Path(path)
    if p.is_dir():
        p = p / "model.zip"
    if not p.is_file():
        raise Sketch2PoseError(f"model not found: {p} (expected a model.zip written by sketch2pose train, or its folder)")
    return p


def sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def load_sb3(cls: type, path: Path, config: dict, **kwargs: Any) -> Any:
    """`cls.load(path)` with the network rebuilt from `config`, not unpickled from the zip."""
    action_type = "discrete" if config["algo"] == "dqn" else config.get("env", {}).get("action_type", "continuous")
    custom = {"policy_kwargs": policy_kwargs(config["algo"], config.get("policy", {}), action_type)}
    return cls.load(path, custom_objects=custom, **kwargs)


@dataclass(frozen=True)
class SavedAgent:
    """A loaded agent: the SB3 model, its file and the config it was trained with."""

    model: Any
    path: Path
    config: dict = field(repr=False)

    @property
    def algo(self) -> str:
        return self.config["algo"]

    def env_config(self, **overrides: Any) -> EnvConfig:
        """The environment the agent was trained on (`env` of its config), with overrides; DQN's discrete actions kept."""
        spec = {**self.config.get("env", {}), **overrides}
        if self.algo == "dqn":
            spec["action_type"] = "discrete"
        return EnvConfig.from_dict(spec)


def load_agent(path: str | Path, env: Any = None) -> SavedAgent:
    """Load the agent saved at `path` (a model.zip or its folder) with its config, on the CPU."""
    p = model_file(path)
    config = read_config(p)
    cls, _ = algo_class(config["algo"])
    return SavedAgent(load_sb3(cls, p, config, env=env, device="cpu"), p, config)


def load_model(path: str | Path, env: Any = None) -> Any:
    """The SB3 model of `load_agent(path)`."""
    return load_agent(path, env).model
