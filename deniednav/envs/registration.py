"""Registration of the environment ids with gymnasium (each with a natively batched vector entry point).

The ids register no ``max_episode_steps``: the episode limit is the environment's own ``max_steps`` (50), which
``env.spec.max_episode_steps`` reports, and ``gymnasium.make(id, max_episode_steps=N)`` or ``make_vec(id,
max_episode_steps=N)`` sets (:mod:`deniednav.envs.time_limit`). A registered limit would make ``make`` wrap every
env in a ``TimeLimit`` of 50 and ``make_vec`` pass ``max_episode_steps=50``, so that ``max_steps=100`` alone would
conflict with a limit the user never gave."""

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
