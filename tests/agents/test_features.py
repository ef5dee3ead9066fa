"""The paper's camera CNN (SPEC 5) as SB3 features extractors."""

import numpy as np
import pytest
import torch
from gymnasium import spaces

from deniednav.agents.features import FusionExtractor, PaperCNN


def image_space(h, w):
    return spaces.Box(0, 255, (3, h, w), dtype=np.uint8)


def test_layers_are_spec_5():
    cnn = PaperCNN(image_space(64, 64))
    conv1, conv2 = cnn.cnn[0], cnn.cnn[2]
    assert (conv1.in_channels, conv1.out_channels, conv1.kernel_size, conv1.stride) == (3, 32, (8, 8), (4, 4))
    assert (conv2.in_channels, conv2.out_channels, conv2.kernel_size, conv2.stride) == (32, 64, (4, 4), (2, 2))
    assert isinstance(cnn.cnn[1], torch.nn.ReLU) and isinstance(cnn.cnn[3], torch.nn.ReLU)
    linear = cnn.linear[0]
    assert (linear.in_features, linear.out_features) == (64 * 6 * 6, 256)  # 64 -> 15 -> 6 pixels
    assert isinstance(cnn.linear[1], torch.nn.ReLU) and cnn.features_dim == 256
    out = cnn(torch.rand(5, 3, 64, 64))
    assert out.shape == (5, 256) and (out >= 0).all()


def test_160_pixel_images_and_the_smallest_size():
    assert PaperCNN(image_space(160, 160)).linear[0].in_features == 64 * 18 * 18
    assert PaperCNN(image_space(20, 20)).linear[0].in_features == 64
    with pytest.raises(ValueError, match="at least 20 x 20"):
        PaperCNN(image_space(19, 40))


def test_fusion_concatenates_the_vector():
    space = spaces.Dict({"image": image_space(32, 32), "vector": spaces.Box(0, 1, (24,), dtype=np.float32)})
    fusion = FusionExtractor(space)
    out = fusion({"image": torch.rand(2, 3, 32, 32), "vector": torch.full((2, 24), 0.5)})
    assert fusion.features_dim == 256 + 24 and out.shape == (2, 280)
    assert torch.all(out[:, 256:] == 0.5)
    with pytest.raises(ValueError, match="keys 'image' and 'vector'"):
        FusionExtractor(spaces.Dict({"image": image_space(32, 32)}))
