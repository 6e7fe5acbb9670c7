"""The observation and action spaces of an environment config, without building the environment.

The safe model loader (`sketch2pose.agents.models`) rebuilds a saved policy from its config and
these spaces instead of unpickling the spaces stored in SB3's zip.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from sketch2pose.envs.config import EnvConfig

N_DISCRETE_ACTIONS = 12  # +-1 unit on each of the six pose axes (sketch2pose.envs.actions)


def observation_space(cfg: EnvConfig) -> spaces.Dict:
    """{"goal", "current"[, "diff"]}: (2, n, n) uint8 images (visible, hidden lines; n = image_size [px])."""
    n = cfg.image_size
    img = spaces.Box(0, 255, (2, n, n), np.uint8)
    obs = {"goal": img, "current": img}
    if cfg.diff:
        obs["diff"] = img
    return spaces.Dict(obs)


def action_space(cfg: EnvConfig) -> spaces.Space:
    """Box(-1, 1, (6,)) for continuous actions, Discrete(12) for discrete ones."""
    if cfg.action_type == "continuous":
        return spaces.Box(-1.0, 1.0, (6,), np.float32)
    return spaces.Discrete(N_DISCRETE_ACTIONS)
