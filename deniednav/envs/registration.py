"""Registration of the environment ids with gymnasium (each with a natively batched vector entry point)."""

from __future__ import annotations

import gymnasium as gym

ENV_IDS: dict[str, dict[str, object]] = {
    "deniednav/Lidar-v0": {"modality": "lidar", "goal": "random"},
    "deniednav/Camera-v0": {"modality": "camera", "goal": "static"},
    "deniednav/Fusion-v0": {"modality": "fusion", "goal": "random"},
}


def register_envs() -> None:
    """Register every id once (importing :mod:`deniednav` does this)."""
    for env_id, kwargs in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="deniednav.envs.env:DeniedNavEnv",
            vector_entry_point="deniednav.envs.vector_env:DeniedNavVectorEnv",
            kwargs=dict(kwargs),
            disable_env_checker=False,
        )
