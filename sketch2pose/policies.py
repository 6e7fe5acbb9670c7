"""The thesis's network: both drawings through one shared-weight CNN, features concatenated.

Goal and current drawing (each (C, H, W), 255 = line) pass through the same convolutional trunk;
the two feature maps are concatenated along channels with their difference, fused by two more
convolutions (so corresponding places of the two drawings meet while still in register), then
flattened into a dense tanh layer. The policy's dense tanh layers, LSTM and heads come after this
extractor (see the configs).
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from sketch2pose.errors import Sketch2PoseError


def _trunk(in_channels: int, width: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(in_channels, width, 5, stride=2, padding=2),
        nn.ReLU(),
        nn.Conv2d(width, 2 * width, 3, stride=2, padding=1),
        nn.ReLU(),
        nn.Conv2d(2 * width, 2 * width, 3, stride=2, padding=1),
        nn.ReLU(),
    )


class SiameseCnn(BaseFeaturesExtractor):
    """Shared-weight CNN over observation["goal"] and observation["current"] (and "diff").

    Args:
        observation_space: Dict with "goal" and "current" uint8 boxes (C, H, W).
        width: channels of the first convolution (doubles later).
        features_dim: size of the output features.
    """

    def __init__(self, observation_space: gym.spaces.Dict, width: int = 32, features_dim: int = 256) -> None:
        if not isinstance(observation_space, gym.spaces.Dict) or not {"goal", "current"} <= set(observation_space.spaces):
            raise Sketch2PoseError("SiameseCnn needs a Dict observation with 'goal' and 'current' images")
        super().__init__(observation_space, features_dim)
        c, h, w = observation_space["goal"].shape
        self.trunk = _trunk(c, width)
        self.has_diff = "diff" in observation_space.spaces
        fuse_in = 2 * width * (4 if self.has_diff else 3)
        self.fuse = nn.Sequential(
            nn.Conv2d(fuse_in, 4 * width, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Conv2d(4 * width, 4 * width, 3, stride=1, padding=1),
            nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            n = self._fused(torch.zeros(1, c, h, w), torch.zeros(1, c, h, w), torch.zeros(1, c, h, w)).shape[1]
        self.head = nn.Sequential(nn.Linear(n, features_dim), nn.Tanh())

    def _fused(self, goal: torch.Tensor, current: torch.Tensor, diff: torch.Tensor | None) -> torch.Tensor:
        fg, fc = self.trunk(goal), self.trunk(current)
        maps = [fg, fc, fg - fc]
        if self.has_diff:
            maps.append(self.trunk(diff))
        return self.fuse(torch.cat(maps, dim=1))

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        # SB3 has already scaled uint8 images to [0, 1].
        return self.head(self._fused(observations["goal"], observations["current"], observations.get("diff")))
