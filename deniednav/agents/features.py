"""The paper's camera CNN (SPEC 5) as SB3 features extractors, for images alone and for image + vector."""

from __future__ import annotations

import torch
from gymnasium import spaces
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

CNN_FEATURES = 256


def paper_cnn(in_channels: int) -> nn.Sequential:
    """Conv(c->32, 8, stride 4), ReLU, Conv(32->64, 4, stride 2), ReLU, flatten (the Linear comes after)."""
    return nn.Sequential(
        nn.Conv2d(in_channels, 32, kernel_size=8, stride=4),
        nn.ReLU(),
        nn.Conv2d(32, 64, kernel_size=4, stride=2),
        nn.ReLU(),
        nn.Flatten(),
    )


def _check_image(space: spaces.Space, name: str) -> spaces.Box:
    if not isinstance(space, spaces.Box) or not is_image_space(space, check_channels=True):
        raise ValueError(f"{name} must be a channels-first uint8 image space, got {space}")
    h, w = space.shape[1:]
    if h < 20 or w < 20:
        raise ValueError(f"the paper's CNN needs images of at least 20 x 20 pixels, got {h} x {w}")
    return space


class PaperCNN(BaseFeaturesExtractor):
    """SPEC 5's CNN: two convolutions, flatten, Linear(-> 256), ReLU. Pixels are scaled to [0, 1] by SB3."""

    def __init__(self, observation_space: spaces.Box, features_dim: int = CNN_FEATURES) -> None:
        space = _check_image(observation_space, "observation_space")
        super().__init__(space, features_dim)
        self.cnn = paper_cnn(space.shape[0])
        with torch.no_grad():
            n_flat = self.cnn(torch.zeros(1, *space.shape)).shape[1]
        self.linear = nn.Sequential(nn.Linear(n_flat, features_dim), nn.ReLU())

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.linear(self.cnn(observations))


class FusionExtractor(BaseFeaturesExtractor):
    """The fusion modality: :class:`PaperCNN` on ``image``, concatenated with the raw ``vector``."""

    def __init__(self, observation_space: spaces.Dict, features_dim: int = CNN_FEATURES) -> None:
        keys = set(observation_space.spaces)
        if keys != {"image", "vector"}:
            raise ValueError(f"FusionExtractor needs a Dict space with keys 'image' and 'vector', got {sorted(keys)}")
        vector = observation_space["vector"]
        if not isinstance(vector, spaces.Box) or len(vector.shape) != 1:
            raise ValueError(f"the 'vector' entry must be a 1-D Box, got {vector}")
        super().__init__(observation_space, features_dim + vector.shape[0])
        self.image = PaperCNN(_check_image(observation_space["image"], "observation_space['image']"), features_dim)

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        return torch.cat([self.image(observations["image"]), observations["vector"]], dim=1)
