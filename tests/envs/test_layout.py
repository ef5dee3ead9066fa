"""The image layout helpers, and that evaluating loads neither SB3 nor PyTorch."""

import subprocess
import sys

import numpy as np
import pytest
from gymnasium import spaces

from deniednav.envs.layout import channels_first, one_to_sb3_obs, to_sb3_obs


def test_batched_images_go_channels_first_and_vectors_stay():
    image = np.arange(2 * 4 * 5 * 3, dtype=np.uint8).reshape(2, 4, 5, 3)
    vector = np.ones((2, 24), dtype=np.float32)
    out = to_sb3_obs({"image": image, "vector": vector})
    assert out["image"].shape == (2, 3, 4, 5) and out["image"].flags.c_contiguous
    assert out["image"][1, 2, 3, 4] == image[1, 3, 4, 2]
    assert out["vector"] is vector


def test_one_observation_goes_channels_first():
    image = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)
    out = one_to_sb3_obs(image)
    assert out.shape == (3, 4, 5) and out[2, 3, 4] == image[3, 4, 2]
    assert one_to_sb3_obs(np.zeros(24)).shape == (24,)


def test_spaces_go_channels_first():
    space = spaces.Dict({"image": spaces.Box(0, 255, (8, 6, 3), dtype=np.uint8), "vector": spaces.Box(-1, 1, (24,))})
    out = channels_first(space)
    assert isinstance(out, spaces.Dict)
    assert out["image"].shape == (3, 8, 6) and out["image"].dtype == np.uint8
    assert out["vector"] == space["vector"]


@pytest.mark.parametrize("module", ["deniednav.evaluation.protocol", "deniednav.evaluation.rollout"])
def test_evaluation_does_not_load_torch_or_sb3(module):
    code = f"import sys, {module}; print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
