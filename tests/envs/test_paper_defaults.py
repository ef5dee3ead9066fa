"""The default settings give the same observations, rewards and outcomes as when their digests were pinned.

``strict`` is the task before the ``reference`` profile: its digests were taken before the denial effects were
generalised (commit 'effect library, first part') and still hold. ``reference`` (the defaults since the fidelity
issue: a 0.4 s step, goals 4 m from the previous episode's final pose) was pinned when it became the default.
A change to either's behaviour, however small, changes them. The Lidar and fusion digests (both profiles) were
re-pinned when the `gaussian` Lidar zone got its fast kernel (issue 18: same distribution, other draws); the
camera's did not change.
"""

import hashlib

import numpy as np
import pytest

from deniednav.envs.vector_env import DeniedNavVectorEnv

STRICT_DIGESTS = {
    "lidar": "fe59fa1dff0b32b9",
    "camera": "0a2df5999d7564c5",
    "fusion": "c0b87395e0a67b42",
}
DIGESTS = {
    "lidar": "dfeecb67dfa3aaf8",
    "camera": "f35f528c55e87881",
    "fusion": "154623dbc72f22a1",
}


def rollout_digest(modality: str, **kwargs: object) -> str:
    env = DeniedNavVectorEnv(num_envs=6, modality=modality, lidar_zone=5.0, camera_zone=5.0, image_size=32, **kwargs)
    digest = hashlib.sha256()
    obs, _ = env.reset(seed=7)
    actions = np.random.default_rng(3).uniform([0.0, -1.0], [1.0, 1.0], (60, 6, 2))
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        for part in obs.values() if isinstance(obs, dict) else [obs]:
            digest.update(np.ascontiguousarray(part).tobytes())
        digest.update(reward.tobytes() + terminated.tobytes() + truncated.tobytes())
        digest.update(info["in_lidar_zone"].tobytes() + info["in_camera_zone"].tobytes())
        digest.update(np.asarray([int(o) for o in info["outcome"]]).tobytes())
    env.close()
    return digest.hexdigest()[:16]


@pytest.mark.parametrize("modality", sorted(DIGESTS))
def test_the_defaults_give_the_same_episodes_as_before(modality):
    assert rollout_digest(modality) == DIGESTS[modality]


@pytest.mark.parametrize("modality", sorted(STRICT_DIGESTS))
def test_the_strict_profile_gives_the_episodes_of_the_task_before_the_reference_profile(modality):
    assert rollout_digest(modality, profile="strict") == STRICT_DIGESTS[modality]
