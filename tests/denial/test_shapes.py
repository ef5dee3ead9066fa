"""Zones beyond the square: shapes, placements, schedules and severity, alone and inside the environment."""

import re

import numpy as np
import pytest

from deniednav.denial.shapes import Zone, draw_centers, zone_state
from deniednav.envs.config import EnvConfig
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.sim.rng import seed_streams
from deniednav.training.config import TrainConfig, make_train_config

BOUNDS = np.array([-5.0, 5.0, -5.0, 5.0])


def state(zone, positions, time_s=0.0, starts=None):
    n = len(positions)
    starts = np.tile(zone.center, (n, 1)) if starts is None else starts
    return zone_state(zone, starts, np.full(n, time_s), np.asarray(positions, float), BOUNDS)


def test_rectangles_and_circles_cover_what_they_should():
    rect = Zone("lidar", width=4.0, height=2.0, placement="static", center=(1.0, 0.0))
    _, inside, _ = state(rect, [[2.9, 0.9], [3.1, 0.0], [1.0, 1.1], [-1.0, -1.0]])
    np.testing.assert_array_equal(inside, [True, False, False, True])
    circle = Zone("camera", shape="circle", radius=1.0, placement="static")
    _, inside, _ = state(circle, [[0.7, 0.7], [0.8, 0.8], [0.0, -1.0]])
    np.testing.assert_array_equal(inside, [True, False, True])


def test_severity_falls_off_from_the_centre_only_when_asked():
    positions = [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [2.0, 0.0]]
    _, _, flat = state(Zone("camera", shape="circle", radius=1.0, placement="static"), positions)
    np.testing.assert_allclose(flat, [1.0, 1.0, 1.0, 0.0])
    _, _, falling = state(Zone("camera", shape="circle", radius=1.0, placement="static", falloff=True), positions)
    np.testing.assert_allclose(falling, [1.0, 0.5, 0.0, 0.0])


def test_intermittent_zones_follow_their_cycle_in_simulated_time():
    zone = Zone("lidar", placement="static", schedule="intermittent", on_s=1.0, off_s=2.0, phase_s=0.5)
    on = [bool(state(zone, [[0.0, 0.0]], t)[1][0]) for t in np.arange(0.0, 6.0, 0.5)]
    # (t + 0.5) mod 3 < 1: on at 0, off from 0.5 to 2, on again at 2.5 and 3, off from 3.5 to 5, on at 5.5
    assert on == [True, False, False, False, False, True, True, False, False, False, False, True]


def test_moving_zones_travel_and_bounce_off_the_edges():
    zone = Zone("lidar", width=2.0, placement="static", center=(3.0, 0.0), schedule="moving", velocity=(1.0, 0.0))
    centers = [state(zone, [[0.0, 0.0]], t)[0][0] for t in (0.0, 0.5, 1.0, 2.0, 9.0)]
    np.testing.assert_allclose([c[0] for c in centers], [3.0, 3.5, 4.0, 3.0, -4.0])  # 4 = 5 - half width
    assert all(c[1] == 0.0 for c in centers)


def test_placements_draw_where_they_should():
    n = 400
    stream = np.array([seed_streams(i)["episode"] for i in range(n)], dtype=np.uint64)
    out = np.zeros((n, 2))
    listed = Zone("goal", placement="list", centers=((1.0, 2.0), (-3.0, 0.0)))
    draw_centers(listed, np.ones(n, bool), stream, BOUNDS, out)
    assert {tuple(c) for c in out} == {(1.0, 2.0), (-3.0, 0.0)}
    wide = Zone("lidar", width=6.0, height=2.0)
    draw_centers(wide, np.ones(n, bool), stream, BOUNDS, out)
    assert np.abs(out[:, 0]).max() <= 2.0 and np.abs(out[:, 1]).max() <= 4.0 and out[:, 0].std() > 1.0


@pytest.mark.parametrize(
    "values, message",
    [
        ({"sensor": "sonar"}, "zone sensor='sonar' is not allowed"),
        ({"sensor": "lidar", "shape": "hexagon"}, "zone shape='hexagon' is not allowed"),
        ({"sensor": "lidar", "width": -1}, "width must be a number > 0, got -1"),
        ({"sensor": "lidar", "placement": "list"}, "a zone placed from a list needs centers"),
        ({"sensor": "lidar", "speed": 2}, "unknown zone field(s) ['speed']"),
        ({"sensor": "lidar", "velocity": [1]}, "velocity must be a pair of numbers"),
    ],
)
def test_bad_zones_are_named(values, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        Zone.from_dict(values)


def test_a_zone_larger_than_the_map_or_outside_it_is_refused():
    with pytest.raises(ValueError, match="does not fit the map"):
        DeniedNavVectorEnv(zones=[{"sensor": "lidar", "width": 12.0}])
    with pytest.raises(ValueError, match="lies outside the map"):
        DeniedNavVectorEnv(zones=[{"sensor": "lidar", "placement": "static", "center": [9.0, 0.0]}])
    with pytest.raises(ValueError, match="a goal zone needs a goal vector"):
        DeniedNavVectorEnv(modality="camera", zones=[{"sensor": "goal"}])


def test_the_environment_denies_inside_its_further_zones():
    circle = {"sensor": "lidar", "shape": "circle", "radius": 2.0, "placement": "static", "center": [0.0, 0.0]}
    blink = {
        "sensor": "camera",
        "width": 10.0,
        "placement": "static",
        "schedule": "intermittent",
        "on_s": 0.4,
        "off_s": 0.4,
    }
    env = DeniedNavVectorEnv(num_envs=32, modality="fusion", image_size=16, zones=[circle, blink], dt=0.2)
    env.reset(seed=3)
    actions = np.tile([0.5, 0.3], (32, 1))
    for _ in range(12):
        _, _, _, _, info = env.step(actions)
        near = np.hypot(*info["position"].T) <= 2.0
        np.testing.assert_array_equal(info["in_lidar_zone"], near)
        on = info["steps"] % 4 < 2  # 0.4 s on, 0.4 s off: two steps of 0.2 s each
        on &= (np.abs(info["position"]) <= 5.0).all(axis=1)  # the robot can drive a little past the map's bounds
        np.testing.assert_array_equal(info["in_camera_zone"], on)
        np.testing.assert_array_equal(info["camera_denied_by"], np.where(on, "blackout", ""))


def test_zones_travel_through_configs_and_records():
    config = make_train_config(
        "ppo",
        "lidar",
        steps=100,
        preset="smoke",
        env={"zones": [{"sensor": "lidar", "shape": "circle", "radius": 1.0}]},
    )
    again = TrainConfig.from_dict(config.to_dict())
    assert again.env.zones == config.env.zones == (Zone("lidar", shape="circle", radius=1.0),)
    assert EnvConfig().zones == ()
