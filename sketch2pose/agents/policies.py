"""The thesis's network: both drawings through one shared-weight CNN, features concatenated.

Goal and current drawing (each (C, H, W), 255 = line) pass through the same convolutional trunk;
the two feature maps are concatenated along channels with their difference, fused by more
convolutions (so corresponding places of the two drawings meet while still in register), then
flattened into a dense tanh layer. The policy's dense tanh layers, LSTM and heads come after this
extractor (see the configs).

Where the streams meet is `fuse_after`: after all three shared convolutions (stride 8, the thesis's
late fusion) or after one or two of them, where a map cell covers 2 or 4 px and a line that moved
by a pixel or two is still a local difference between the two maps.
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from sketch2pose.errors import Sketch2PoseError

FUSE_AFTER = (1, 2, 3)


def _conv_specs(width: int) -> list[tuple[int, int, int, int]]:
    """(in, out, kernel, stride) of the three shared convolutions (in of the first set later)."""
    return [(0, width, 5, 2), (width, 2 * width, 3, 2), (2 * width, 2 * width, 3, 2)]


def _trunk(in_channels: int, width: int, n_convs: int = 3) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (c_in, c_out, k, s) in enumerate(_conv_specs(width)[:n_convs]):
        layers += [nn.Conv2d(in_channels if i == 0 else c_in, c_out, k, stride=s, padding=k // 2), nn.ReLU()]
    return nn.Sequential(*layers)


def _fuse(width: int, fuse_after: int, n_maps: int) -> nn.Sequential:
    """The convolutions over the concatenated maps: the shared convolutions not yet run, at twice
    their width (they now see both drawings), then the stride-2 and stride-1 fusion layers."""
    c_in = n_maps * _conv_specs(width)[fuse_after - 1][1]
    layers: list[nn.Module] = []
    for _, _, k, s in _conv_specs(width)[fuse_after:]:
        layers += [nn.Conv2d(c_in, 4 * width, k, stride=s, padding=k // 2), nn.ReLU()]
        c_in = 4 * width
    layers += [
        nn.Conv2d(c_in, 4 * width, 3, stride=2, padding=1),
        nn.ReLU(),
        nn.Conv2d(4 * width, 4 * width, 3, stride=1, padding=1),
        nn.ReLU(),
        nn.Flatten(),
    ]
    return nn.Sequential(*layers)


class SiameseCnn(BaseFeaturesExtractor):
    """Shared-weight CNN over observation["goal"] and observation["current"] (and "diff").

    Args:
        observation_space: Dict with "goal" and "current" uint8 boxes (C, H, W).
        width: channels of the first convolution (doubles later).
        features_dim: size of the output features.
        fuse_after: shared convolutions each drawing passes before the maps meet (1, 2 or 3).
    """

    def __init__(self, observation_space: gym.spaces.Dict, width: int = 32, features_dim: int = 256, fuse_after: int = 3) -> None:
        if not isinstance(observation_space, gym.spaces.Dict) or not {"goal", "current"} <= set(observation_space.spaces):
            raise Sketch2PoseError("SiameseCnn needs a Dict observation with 'goal' and 'current' images")
        if fuse_after not in FUSE_AFTER:
            raise Sketch2PoseError(
                f"fuse_after must be one of {FUSE_AFTER} (shared convolutions before the fusion), got {fuse_after!r}"
            )
        super().__init__(observation_space, features_dim)
        c, h, w = observation_space["goal"].shape
        self.trunk = _trunk(c, width, fuse_after)
        self.has_diff = "diff" in observation_space.spaces
        self.fuse = _fuse(width, fuse_after, 4 if self.has_diff else 3)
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
