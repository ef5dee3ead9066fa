"""The single ``gymnasium.Env``: a view of the batched implementation with ``num_envs=1``."""

from __future__ import annotations

import numbers
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode

from deniednav.envs.docs import ENV_DOC
from deniednav.envs.task import Outcome
from deniednav.envs.vector_env import INFO_KEYS, DeniedNavVectorEnv


class DeniedNavEnv(gym.Env):
    __doc__ = ENV_DOC

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        self.vector = DeniedNavVectorEnv(
            num_envs=1, render_mode=render_mode, autoreset_mode=AutoresetMode.DISABLED, **kwargs
        )
        self.config = self.vector.config
        self.render_mode = render_mode
        self.observation_space = self.vector.single_observation_space
        self.action_space = self.vector.single_action_space
        self._needs_reset = True
        """Before the first reset and after an episode ended: :meth:`step` raises ``ResetNeeded``."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        if isinstance(seed, numbers.Integral) and not isinstance(seed, (bool, np.bool_)):
            seed = int(seed)  # numpy integers as gymnasium's seeding takes them (a Python int)
        super().reset(seed=seed)
        obs, info = self.vector.reset(seed=seed, options=options)
        self._needs_reset = False
        return _first(obs), _first_info(info)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Advance one control step. Stepping before the first :meth:`reset`, or after a step that terminated or
        truncated the episode, raises ``gymnasium.error.ResetNeeded``."""
        if self._needs_reset:
            ended = "call reset() before step(): the episode has ended"
            raise ResetNeeded(ended if self.vector.seeded else "call reset() before the first step()")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"action must have shape (2,) = [v, w], got {a.shape}")
        obs, reward, terminated, truncated, info = self.vector.step(a[None])
        self._needs_reset = bool(terminated[0] or truncated[0])
        return _first(obs), float(reward[0]), bool(terminated[0]), bool(truncated[0]), _first_info(info)

    def render(self) -> np.ndarray | None:
        frames = self.vector.render()
        return None if frames is None else frames[0]


def _first(obs: Any) -> Any:
    if isinstance(obs, dict):
        return {k: v[0] for k, v in obs.items()}
    return obs[0]


def _first_info(info: dict[str, Any]) -> dict[str, Any]:
    out = {key: info[key][0] for key in INFO_KEYS}
    out["outcome"] = Outcome(int(out["outcome"]))
    out["in_lidar_zone"] = bool(out["in_lidar_zone"])
    out["in_camera_zone"] = bool(out["in_camera_zone"])
    out["steps"] = int(out["steps"])
    out["yaw"] = float(out["yaw"])
    out["dist_to_goal"] = float(out["dist_to_goal"])
    out["angle_to_goal"] = float(out["angle_to_goal"])
    return out
