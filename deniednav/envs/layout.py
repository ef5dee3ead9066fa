"""Image layout: deniednav's observations hold images ``(H, W, 3)``; PyTorch networks (SB3's ``CnnPolicy``,
sheeprl's encoders) take them channels first, ``(3, H, W)``. Only numpy and gymnasium's spaces, so evaluating a
policy does not load SB3 or PyTorch."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces


def to_sb3_obs(obs: Any) -> Any:
    """A batched deniednav observation in SB3's layout: images ``(N, H, W, 3)`` become ``(N, 3, H, W)``."""
    if isinstance(obs, dict):
        return {k: to_sb3_obs(v) for k, v in obs.items()}
    return np.ascontiguousarray(obs.transpose(0, 3, 1, 2)) if obs.ndim == 4 else obs


def one_to_sb3_obs(obs: Any) -> Any:
    """One robot's observation in SB3's layout: an image ``(H, W, 3)`` becomes ``(3, H, W)``."""
    if isinstance(obs, dict):
        return {k: one_to_sb3_obs(v) for k, v in obs.items()}
    return np.ascontiguousarray(obs.transpose(2, 0, 1)) if obs.ndim == 3 else obs


def channels_first(space: spaces.Space) -> spaces.Space:
    """The observation space with every ``(H, W, 3)`` image box turned into ``(3, H, W)``."""
    if isinstance(space, spaces.Dict):
        return spaces.Dict({k: channels_first(v) for k, v in space.spaces.items()})
    if isinstance(space, spaces.Box) and len(space.shape) == 3:
        h, w, c = space.shape
        return spaces.Box(0, 255, (c, h, w), dtype=np.uint8)
    return space
