"""The single ``gymnasium.Env``: a view of the batched implementation with ``num_envs=1``."""

from __future__ import annotations

import numbers
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import EnvSpec
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode

from deniednav.envs.docs import ENV_DOC
from deniednav.envs.task import Outcome
from deniednav.envs.time_limit import conflict, with_limit, wrapping_time_limit
from deniednav.envs.vector_env import INFO_KEYS, DeniedNavVectorEnv


class DeniedNavEnv(gym.Env):
    __doc__ = ENV_DOC

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}
    _spec: EnvSpec | None = None

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        self.vector = DeniedNavVectorEnv(
            num_envs=1, render_mode=render_mode, autoreset_mode=AutoresetMode.DISABLED, **kwargs
        )
        self._limit_given = "max_steps" in kwargs or kwargs.get("max_episode_steps") is not None
        """Whether the episode limit was given (else a ``TimeLimit`` around the env sets it)."""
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
        self._follow_time_limit()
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
        """The map from above (RGB, 480 x 480), beside the camera's image for the camera and fusion modalities."""
        frames = self.vector.render()
        return None if frames is None else frames[0]

    @property
    def spec(self) -> EnvSpec | None:
        """gymnasium's spec (``gymnasium.make`` sets it), its ``max_episode_steps`` the episode limit ``max_steps``."""
        return with_limit(self._spec, self.config.max_steps)

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        self._spec = value

    def _follow_time_limit(self) -> None:
        """Take the limit of a ``gymnasium.wrappers.TimeLimit`` resetting the env (``gymnasium.make(id,
        max_episode_steps=N)`` adds one) for ``max_steps``, so that its truncation is the env's own TIMEOUT; a
        ``ValueError`` when ``max_steps`` was given and differs."""
        limit = wrapping_time_limit(self)
        if limit is None or limit == self.config.max_steps:
            return
        if self._limit_given:
            raise ValueError(conflict(limit, self.config.max_steps) + f" (a TimeLimit of {limit} wraps the env)")
        self.vector.set_max_steps(limit)
        self.config = self.vector.config


def _first(obs: Any) -> Any:
    if isinstance(obs, dict):
        return {k: v[0] for k, v in obs.items()}
    return obs[0]


def _first_info(info: dict[str, Any]) -> dict[str, Any]:
    """The batch's info of its one environment: each scalar a Python ``bool``, ``int``, ``float`` or ``str`` (never
    a numpy scalar), ``outcome`` an :class:`Outcome`, ``position`` and ``goal`` arrays; ``is_success`` at an
    episode's end only."""
    out = {key: _plain(info[key][0]) for key in INFO_KEYS}
    out["outcome"] = Outcome(out["outcome"])
    if "is_success" in info and info["_is_success"][0]:
        out["is_success"] = bool(info["is_success"][0])
    return out


def _plain(value: Any) -> Any:
    """A numpy scalar as the Python scalar it holds; an array (a position, a row of a fresh copy) as it is."""
    return value.item() if isinstance(value, np.generic) else value
