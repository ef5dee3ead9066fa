import numpy as np
import pytest

from deniednav import DeniedNavEnv, DeniedNavVectorEnv
from deniednav.denial import zones
from deniednav.denial.context import Context
from deniednav.denial.effect_params import RangeGaussian
from deniednav.denial.lidar_effects import range_gaussian

INSIDE = (1.0, 1.0, 0.3)
OUTSIDE = (-3.0, -0.5, 0.3)


def first_obs(spawn, **kwargs):
    env = DeniedNavEnv(
        modality="fusion",
        map="td3",
        goal="static",
        spawn_pose=spawn,
        zone_placement="static",
        zone_center=(1.5, 1.0),
        image_size=32,
        **kwargs,
    )
    obs, info = env.reset(seed=0)
    return obs, info


@pytest.mark.parametrize("effect", ["gaussian", "range_gaussian"])
def test_lidar_readings_change_only_inside_the_zone(effect):
    clean_in, _ = first_obs(INSIDE)
    noisy_in, info = first_obs(INSIDE, lidar_zone=3, lidar_effect=effect)
    assert info["in_lidar_zone"] and not info["in_camera_zone"]
    assert not np.array_equal(clean_in["vector"][4:], noisy_in["vector"][4:])
    assert np.array_equal(clean_in["vector"][:4], noisy_in["vector"][:4])  # the goal vector is not denied
    assert np.array_equal(clean_in["image"], noisy_in["image"])
    clean_out, _ = first_obs(OUTSIDE)
    noisy_out, info = first_obs(OUTSIDE, lidar_zone=3, lidar_effect=effect)
    assert not info["in_lidar_zone"]
    assert np.array_equal(clean_out["vector"], noisy_out["vector"])


def test_gaussian_zone_reads_obstacles_close_everywhere():
    env = DeniedNavVectorEnv(
        num_envs=200,
        map="empty",
        goal="static",
        goal_position=(3.0, 3.0),
        spawn_pose=(0.0, 0.0, 0.0),
        lidar_zone=3,
        zone_placement="static",
    )
    obs, _ = env.reset(seed=0)
    sectors = obs[:, 4:] * 10
    assert np.all(sectors.mean(axis=0) < 2.5)  # the clean reading is 4.8 m or more everywhere
    assert sectors.std(axis=0).min() > 0.1  # and independent per environment


def test_camera_blackout_inside_identical_outside():
    clean_in, _ = first_obs(INSIDE)
    dark_in, info = first_obs(INSIDE, camera_zone=3)
    assert info["in_camera_zone"] and np.all(dark_in["image"] == 0) and clean_in["image"].max() > 0
    assert np.array_equal(clean_in["vector"], dark_in["vector"])
    clean_out, _ = first_obs(OUTSIDE)
    dark_out, _ = first_obs(OUTSIDE, camera_zone=3)
    assert np.array_equal(clean_out["image"], dark_out["image"])


def test_edge_of_a_zone_is_inside():
    centers = np.zeros((3, 2))
    positions = np.array([[1.5, 0.0], [1.5, -1.5], [1.5001, 0.0]])
    assert zones.inside(positions, centers, 3.0).tolist() == [True, True, False]
    assert not zones.inside(positions, centers, 0.0).any()


def test_zone_spec_validation():
    bounds = np.array([-5.0, 5.0, -5.0, 5.0])
    zones.check_side("lidar", 10.0, bounds)
    with pytest.raises(ValueError, match=r"lidar_zone=10\.5"):
        zones.check_side("lidar", 10.5, bounds)


def test_random_zone_centres_stay_inside_the_map():
    mask = np.ones(5000, dtype=np.bool_)
    stream = np.arange(5000, dtype=np.uint64)
    out = np.zeros((5000, 2))
    zones.sample_centers(mask, stream, 7.0, np.array([-5.0, 5.0, -5.0, 5.0]), out)
    assert np.all(np.abs(out) <= 1.5) and out.std() > 0.5


def test_effects_are_pure():
    readings = np.full((2, 20), 5.0)
    before = readings.copy()
    out = readings.copy()  # effects work in place on the readings the environment has just made
    context = Context(np.array([1, 2], dtype=np.uint64), np.arange(2), max_range=10.0)
    range_gaussian(RangeGaussian(3.0), out, np.array([True, False]), context)
    assert np.array_equal(readings, before) and not np.array_equal(out[0], before[0])
    assert np.array_equal(out[1], before[1]) and np.all((out >= 0) & (out <= 10))
