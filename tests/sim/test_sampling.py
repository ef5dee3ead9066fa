import numpy as np
import pytest

from deniednav.sim.geometry import free_points
from deniednav.sim.maps import load_map, parse_map
from deniednav.sim.sampling import SamplingRegion, is_free, sample_free_point

ROOM = {
    "spawn_bounds": [-2.0, 2.0, -2.0, 2.0],
    "box": [{"center": [0.0, 1.9], "size": [4.0, 0.1], "z": [0.0, 1.0], "material": "wood"}],
    "circle": [{"center": [0.5, -0.5], "radius": 0.3, "z": [0.0, 1.0], "material": "grey"}],
}


@pytest.mark.parametrize("m", [load_map("td3"), load_map("empty"), parse_map(ROOM)], ids=["td3", "empty", "room"])
def test_numba_test_agrees_with_the_reference_free_points(m):
    r = SamplingRegion.from_map(m)
    xs, ys = np.meshgrid(np.linspace(-5.2, 5.2, 105), np.linspace(-5.2, 5.2, 105))
    xs, ys = xs.ravel(), ys.ravel()
    fast = np.array([is_free(x, y, r.region()) for x, y in zip(xs, ys, strict=True)])
    expected = free_points(m, xs, ys)
    assert 0 < expected.sum() < len(xs)
    assert np.array_equal(fast, expected)


def test_sampled_point_keeps_its_distance():
    r = SamplingRegion.from_map(load_map("td3"))
    stream = np.arange(200, dtype=np.uint64)
    for i in range(200):
        x, y = sample_free_point(stream, i, r.region(), 1.0, 1.0, 4.0)
        assert np.hypot(x - 1.0, y - 1.0) >= 4.0 and free_points(load_map("td3"), np.array([x]), np.array([y]))[0]
