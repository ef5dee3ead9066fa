"""The paper's settings give the same observations, rewards and outcomes as before the effect library existed.

The digests below were taken before the denial effects were generalised (commit 'effect library, first part'):
a change to the defaults' behaviour, however small, changes them.
"""

import hashlib

import numpy as np
import pytest

from deniednav.envs.vector_env import DeniedNavVectorEnv

DIGESTS = {
    "lidar": "af23fcd9561c33c6",
    "camera": "0a2df5999d7564c5",
    "fusion": "b50d392ce2990770",
}


def rollout_digest(modality: str) -> str:
    env = DeniedNavVectorEnv(num_envs=6, modality=modality, lidar_zone=5.0, camera_zone=5.0, image_size=32)
    digest = hashlib.sha256()
    obs, _ = env.reset(seed=7)
    actions = np.random.default_rng(3).uniform([0.0, -1.0], [1.0, 1.0], (60, 6, 2))
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        for part in (obs.values() if isinstance(obs, dict) else [obs]):
            digest.update(np.ascontiguousarray(part).tobytes())
        digest.update(reward.tobytes() + terminated.tobytes() + truncated.tobytes())
        digest.update(info["in_lidar_zone"].tobytes() + info["in_camera_zone"].tobytes())
        digest.update(np.asarray([int(o) for o in info["outcome"]]).tobytes())
    env.close()
    return digest.hexdigest()[:16]


@pytest.mark.parametrize("modality", sorted(DIGESTS))
def test_paper_defaults_give_the_same_episodes_as_before(modality):
    assert rollout_digest(modality) == DIGESTS[modality]
