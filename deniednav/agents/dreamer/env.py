"""deniednav's environment as sheeprl plays it: one robot per environment, observations in a ``Dict``."""

from __future__ import annotations

import base64
import dataclasses
import json
from typing import Any

import gymnasium as gym
from gymnasium import spaces

from deniednav.envs.config import EnvConfig
from deniednav.envs.env import DeniedNavEnv
from deniednav.envs.layout import channels_first
from deniednav.envs.observations import IMAGE_KEY, VECTOR_KEY, observation_space


class DictObservation(gym.ObservationWrapper):
    """The camera image under :data:`IMAGE_KEY`, the 24-vector under :data:`VECTOR_KEY` (fusion has both already)."""

    def __init__(self, env: gym.Env, modality: str) -> None:
        super().__init__(env)
        self.key = self.key_of(modality)
        space = env.observation_space
        self.observation_space = space if self.key is None else spaces.Dict({self.key: space})

    @staticmethod
    def key_of(modality: str) -> str | None:
        """The key of a single-sensor modality's observation; ``None`` for fusion, already a ``Dict``."""
        return None if modality == "fusion" else IMAGE_KEY if modality == "camera" else VECTOR_KEY

    def observation(self, observation: Any) -> Any:
        return observation if self.key is None else {self.key: observation}


def make_env(config: EnvConfig) -> gym.Env:
    """One robot of ``config`` with a ``Dict`` observation (images stay ``(H, W, 3)``; sheeprl transposes them)."""
    return DictObservation(DeniedNavEnv(**config.kwargs()), config.modality)


def sheeprl_observation_space(config: EnvConfig) -> spaces.Dict:
    """The observation space sheeprl's networks see for ``config``: images channels first, ``(3, H, W)``."""
    space = channels_first(observation_space(config))
    if isinstance(space, spaces.Dict):
        return space
    key = DictObservation.key_of(config.modality)
    assert key is not None
    return spaces.Dict({key: space})


def encode_env(config: EnvConfig) -> str:
    """``config`` as base64 of its JSON, for sheeprl's configuration: OmegaConf interpolates any ``${...}`` in a
    string it holds (and its resolvers can build objects), so the environment's values, a map path among them,
    travel as text with no ``$`` or ``{`` in it. :func:`decode_env` is the inverse."""
    text = json.dumps(dataclasses.asdict(config), sort_keys=True, allow_nan=False)
    return base64.b64encode(text.encode()).decode()


def decode_env(text: str) -> EnvConfig:
    """The :class:`EnvConfig` that :func:`encode_env` encoded (checked as any config is)."""
    return EnvConfig.from_kwargs(**json.loads(base64.b64decode(text, validate=True)))
