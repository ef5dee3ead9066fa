"""The batch as World + BatchState: ``subset`` copies rows, ``assign`` writes them back, and the world is built
once and replaced (not changed) by the curriculum."""

import numpy as np
import pytest

from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.sensors.kinds import SENSORS, Sensor

ZONES = [{"sensor": "camera", "shape": "circle", "radius": 1.0}]


def test_subset_copies_rows_and_assign_writes_them_back():
    env = DeniedNavVectorEnv(5, lidar_zone=3.0, zones=ZONES)
    env.reset(seed=4)
    s = env.state
    rows = np.array([1, 3])
    part = s.subset(rows)
    assert part.num_envs == 2 and part.zone_starts.shape == (1, 2, 2)
    np.testing.assert_array_equal(part.poses, s.poses[rows])
    np.testing.assert_array_equal(part.centers[Sensor.LIDAR], s.centers[Sensor.LIDAR][rows])
    before = s.subset(np.arange(5))
    part.poses[:] = 0.0
    part.sensor_stream[:] = 7
    part.zone_starts[:] = 1.0
    np.testing.assert_array_equal(s.poses, before.poses)  # a copy: the batch is untouched
    s.assign(rows, part)
    assert (s.poses[rows] == 0).all() and (s.sensor_stream[rows] == 7).all() and (s.zone_starts[:, rows] == 1).all()
    others = np.array([0, 2, 4])
    np.testing.assert_array_equal(s.poses[others], before.poses[others])
    np.testing.assert_array_equal(s.sensor_stream[others], before.sensor_stream[others])


def test_the_world_is_frozen_and_the_curriculum_replaces_it():
    env = DeniedNavVectorEnv(2, lidar_zone=6.0, goal_zone=2.0)
    world = env.world
    with pytest.raises(AttributeError):
        world.map = None  # type: ignore[misc]
    env.set_zone_scale(0.5)
    assert env.world is not world and world.square_side(Sensor.LIDAR) == 6.0
    assert [env.world.square_side(s) for s in SENSORS] == [3.0, 0.0, 1.0]
    assert env.world.zones[Sensor.CAMERA].square is None and env.world.map is world.map
