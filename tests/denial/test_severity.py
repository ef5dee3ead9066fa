"""Severity: the graded effects scale their strength by how deep inside a falling-off zone each robot is, and the
zones fall off only when asked."""

import numpy as np
import pytest

from deniednav.denial.context import Context
from deniednav.denial.effect_params import (
    Blur,
    BrightnessContrast,
    CameraGaussian,
    Dropout,
    GoalNoise,
    Jpeg,
    LidarGaussian,
    RandomErase,
    RangeGaussian,
)
from deniednav.denial.registry import EFFECTS, apply_effect, is_graded, names
from deniednav.denial.shapes import Zone
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.sim.geometry import compile_map
from deniednav.sim.maps import load_map
from deniednav.sim.rng import seed_streams

N = 4
SEVERITY = np.array([1.0, 0.5, 0.25, 0.0])


def streams(n=N):
    return np.array([seed_streams(i)["sensor"] for i in range(n)], dtype=np.uint64)


def applied(sensor, name, params, readings, sev=None, **context):
    """The effect on every row of a copy of ``readings``, in place as the environment applies it."""
    out, n = readings.copy(), len(readings)
    apply_effect(sensor, name, params, out, np.ones(n, bool), Context(streams(n), np.arange(n), sev, **context))
    return out


def graded(sensor):
    return {name for name in names(sensor) if is_graded(sensor, name)}


def test_every_graded_effect_exists():
    assert graded("lidar") == {"gaussian", "range_gaussian", "dropout"}
    assert graded("goal") == {"goal_noise"}
    assert {e.name for e in EFFECTS if not e.graded} == {"blackout", "spoof", "freeze", "delay", "goal_freeze"}


def test_lidar_range_noise_and_dropout_scale_with_severity():
    n = 2000
    sev = np.repeat(SEVERITY, n // 4)
    readings = np.full((n, 20), 5.0)
    noisy = applied("lidar", "range_gaussian", RangeGaussian(1.0), readings, sev, max_range=10.0)
    stds = (noisy - 5.0).reshape(4, -1).std(axis=1)
    np.testing.assert_allclose(stds, SEVERITY, atol=0.02)
    dropped = applied("lidar", "dropout", Dropout(0.8), readings, sev, max_range=10.0)
    shares = (dropped == 10.0).reshape(4, -1).mean(axis=1)
    np.testing.assert_allclose(shares, 0.8 * SEVERITY, atol=0.02)


def test_the_reference_lidar_gaussian_scales_its_point_noise():
    geometry = compile_map(load_map("empty"))
    poses = np.zeros((2, 3))
    readings = np.full((2, 20), 5.0)
    out = applied(
        "lidar", "gaussian", LidarGaussian(3.0), readings, np.array([1.0, 0.0]), poses=poses, geometry=geometry
    )
    clean = applied("lidar", "gaussian", LidarGaussian(0.0), readings, poses=poses, geometry=geometry)
    np.testing.assert_array_equal(out[1], clean[1])  # severity 0: the noiseless point cloud
    assert not np.array_equal(out[0], clean[0])


def test_goal_noise_scales_with_severity():
    n = 4000
    sev = np.repeat(SEVERITY, n // 4)
    goal = np.stack([np.full(n, 5.0), np.zeros(n)], axis=1)
    d, a = applied("goal", "goal_noise", GoalNoise(1.0, 0.2), goal, sev).T
    np.testing.assert_allclose((d - 5.0).reshape(4, -1).std(axis=1), SEVERITY, atol=0.04)
    np.testing.assert_allclose(a.reshape(4, -1).std(axis=1), 0.2 * SEVERITY, atol=0.01)


CAMERA = {
    "gaussian": CameraGaussian(40.0),
    "random_erase": RandomErase(0.5, 0),
    "brightness_contrast": BrightnessContrast(0.4, 0.2),
    "blur": Blur(2.0),
    "jpeg": Jpeg(5),
}


@pytest.mark.parametrize("name", sorted(CAMERA))
def test_graded_camera_effects_grow_with_severity(name):
    assert set(CAMERA) == graded("camera")
    images = np.random.default_rng(3).integers(0, 256, (N, 32, 32, 3), dtype=np.uint8)
    out = applied("camera", name, CAMERA[name], images, SEVERITY)
    change = np.abs(out.astype(int) - images).reshape(N, -1).mean(axis=1)
    np.testing.assert_array_equal(out[3], images[3])  # severity 0: untouched
    assert change[0] > change[1] > change[2] > 0, change


def test_brightness_contrast_at_full_severity_is_its_formula():
    images = np.random.default_rng(4).integers(0, 256, (N, 8, 8, 3), dtype=np.uint8)
    params = BrightnessContrast(0.1, 0.5)
    full = applied("camera", "brightness_contrast", params, images, np.ones(N))
    np.testing.assert_array_equal(full, applied("camera", "brightness_contrast", params, images))
    half = applied("camera", "brightness_contrast", params, images, np.full(N, 0.5))
    x = images.astype(np.float64) / 255  # brightness 0.05, contrast 0.75
    np.testing.assert_allclose(half, np.floor(np.clip((x - 0.5) * 0.75 + 0.55, 0, 1) * 255 + 0.5), atol=1)


def dropped_sectors(**kwargs):
    """How many of the 20 sectors read the maximum range with dropout(probability=1), for robots at the centre of a
    static 6 m zone and 1.5 m from it (half way to the edge), on the empty map."""
    counts = []
    for x in (0.0, 1.5):
        env = DeniedNavVectorEnv(
            num_envs=64,
            map="empty",
            spawn_pose=(x, 0.0, 0.0),
            zone_placement="static",
            lidar_effect="dropout(probability=1)",
            **kwargs,
        )
        obs, info = env.reset(seed=0)
        assert info["in_lidar_zone"].all()
        counts.append((obs[:, 4:] == 1.0).sum(axis=1).mean())
    return counts


def test_square_zones_fall_off_only_with_zone_falloff():
    assert dropped_sectors(lidar_zone=6.0) == [20.0, 20.0]
    centre, half_way = dropped_sectors(lidar_zone=6.0, zone_falloff=True)
    assert centre == 20.0 and 7.0 < half_way < 13.0  # severity 0.5: each sector with probability 0.5


def test_further_zones_fall_off_when_they_say_so():
    zone = {"sensor": "lidar", "width": 6.0, "placement": "static"}
    assert dropped_sectors(zones=(Zone.from_dict(zone),)) == [20.0, 20.0]
    centre, half_way = dropped_sectors(zones=(Zone.from_dict({**zone, "falloff": True}),))
    assert centre == 20.0 and 7.0 < half_way < 13.0


def test_zone_falloff_must_be_a_bool():
    with pytest.raises(ValueError, match="zone_falloff must be true or false, got 'yes'"):
        DeniedNavVectorEnv(zone_falloff="yes")
