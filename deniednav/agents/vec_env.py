"""Stable-Baselines3's ``VecEnv`` over deniednav's batched environment, in one process.

deniednav's environment is already batched, so SB3's ``DummyVecEnv`` or ``SubprocVecEnv`` (one Python env per
slot, or one process per slot) would only add cost. This adapter runs the batched env with gymnasium's
same-step autoreset and translates to SB3's conventions:

* ``done = terminated or truncated``; ``info["TimeLimit.truncated"]`` is true only for a timeout, so SB3
  bootstraps the value of a timed-out state and not of a collision or a success;
* ``info["terminal_observation"]`` holds the last observation of a finished episode (the returned observation
  is already the first of the next one);
* ``info["episode"] = {"r", "l", "t"}`` and ``info["is_success"]`` when an episode ends, as SB3's ``Monitor``
  would write them, plus ``info["outcome"]`` (an :class:`~deniednav.envs.task.Outcome` value) on every step;
* images go to SB3 channels-first, ``(3, H, W)`` uint8, the layout its ``CnnPolicy`` expects, so SB3 does not
  wrap the env in ``VecTransposeImage``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from deniednav.envs.config import EnvConfig
from deniednav.envs.layout import channels_first, one_to_sb3_obs, to_sb3_obs
from deniednav.envs.task import Outcome
from deniednav.envs.vector_env import DeniedNavVectorEnv


class DeniedNavSB3VecEnv(VecEnv):
    """SB3's ``VecEnv`` interface over one :class:`DeniedNavVectorEnv` of ``num_envs`` robots."""

    def __init__(self, config: EnvConfig, num_envs: int = 1) -> None:
        self.config = config
        self.env = DeniedNavVectorEnv(num_envs, autoreset_mode="SameStep", **config.kwargs())
        super().__init__(num_envs, channels_first(self.env.single_observation_space), self.env.single_action_space)
        self._actions: np.ndarray | None = None
        self._returns = np.zeros(num_envs)
        self._lengths = np.zeros(num_envs, dtype=np.int64)
        self._start = time.perf_counter()

    # --------------------------------------------------------------- VecEnv API

    def reset(self) -> VecEnvObs:
        seeds = self._seeds
        seed: int | list[int | None] | None = None if all(s is None for s in seeds) else list(seeds)
        obs, _ = self.env.reset(seed=seed)
        self._reset_seeds()
        self._reset_options()
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return to_sb3_obs(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_async() must be called before step_wait()")
        obs, reward, terminated, truncated, info = self.env.step(self._actions)
        self._actions = None
        self._returns += reward
        self._lengths += 1
        done = terminated | truncated
        outcome = info["final_info"]["outcome"] if done.any() else info["outcome"]
        infos: list[dict[str, Any]] = [{"outcome": int(o)} for o in outcome]
        elapsed = round(time.perf_counter() - self._start, 6)
        for i in np.flatnonzero(done):
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i]["terminal_observation"] = one_to_sb3_obs(info["final_obs"][i])
            infos[i]["episode"] = {"r": float(self._returns[i]), "l": int(self._lengths[i]), "t": elapsed}
            infos[i]["is_success"] = bool(outcome[i] == Outcome.SUCCESS)
            self._returns[i] = 0.0
            self._lengths[i] = 0
        return to_sb3_obs(obs), reward.astype(np.float32), done, infos

    def close(self) -> None:
        self.env.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.env, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(f"{type(self).__name__} does not set attributes of its batched environment")

    BATCH_METHODS = ("set_zone_scale",)
    """Methods of the batched environment that act on every environment at once."""

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        """Only the batch methods (``set_zone_scale``), on every environment at once (``indices`` must be None)."""
        if method_name not in self.BATCH_METHODS or indices is not None:
            raise AttributeError(
                f"{type(self).__name__} has no per-environment method {method_name!r}; it calls "
                f"{list(self.BATCH_METHODS)} on all its environments at once"
            )
        result = getattr(self.env, method_name)(*method_args, **method_kwargs)
        return [result] * self.num_envs

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]
