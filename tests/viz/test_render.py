"""``render()`` draws the env's frame: its pixels are pinned (the same before and after the env became World +
BatchState), and it reads no random stream. Both digests were re-pinned when the `gaussian` Lidar zone got its
fast kernel (issue 18: the frame draws the Lidar's readings, the same distribution from other draws); with the
reference kernel swapped in they are the old ones (e53778e2f19da311, 0a271c68b077cd6f)."""

import hashlib

import numpy as np

from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.sensors.kinds import Sensor

ZONES = [
    {"sensor": "lidar", "shape": "circle", "radius": 1.0, "schedule": "moving", "velocity": (0.5, 0.2)},
    {"sensor": "camera", "width": 2.0, "height": 1.0, "schedule": "intermittent", "on_s": 0.8, "off_s": 0.8},
    {"sensor": "goal", "placement": "static", "center": (1.0, 1.0)},
]
PINNED = {
    "squares": ({"lidar_zone": 5.0, "camera_zone": 3.0, "goal_zone": 2.0}, "6cf92d1900ec58ca"),
    "further zones": ({"lidar_zone": 3.0, "zones": ZONES}, "152a7c54433bb2d8"),
}


def _digest(kwargs: dict) -> str:
    env = DeniedNavVectorEnv(2, render_mode="rgb_array", image_size=16, **kwargs)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    h = hashlib.sha256()
    for _ in range(4):
        for image in env.render():
            h.update(image.tobytes())
        env.step(rng.uniform([0, -1], [1, 1], (2, 2)))
    return h.hexdigest()[:16]


def test_render_pixels_are_pinned():
    for name, (kwargs, digest) in PINNED.items():
        assert _digest(kwargs) == digest, name


def test_a_frame_is_a_value_drawn_from_no_stream():
    env = DeniedNavVectorEnv(2, lidar_zone=5.0, zones=ZONES, lidar_noise_std=0.05, image_size=16)
    env.reset(seed=1)
    streams = env.state.sensor_stream.copy()
    frame = env.frame(1)
    assert np.array_equal(env.state.sensor_stream, streams)
    assert np.array_equal(frame.pose, env.state.poses[1]) and frame.image is not None
    assert [z.square for z in frame.zones] == [True, False, False, False]
    assert [z.sensor for z in frame.zones] == [Sensor.LIDAR, Sensor.LIDAR, Sensor.CAMERA, Sensor.GOAL]
    assert frame.inside[Sensor.LIDAR] == bool(env.zone_flags()[0][1])
    frame.pose[0] += 1.0  # a copy: changing it leaves the env as it was
    assert not np.array_equal(frame.pose, env.state.poses[1])
