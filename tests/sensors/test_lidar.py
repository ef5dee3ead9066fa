import math

import numpy as np
import pytest

from deniednav.sensors.lidar import LidarConfig, add_range_noise, cast_lidar, fast_atan2
from deniednav.sim.geometry import compile_map, free_points
from deniednav.sim.maps import load_map

CONFIG = LidarConfig()
HALF_RAY = math.radians(0.25)  # the rays nearest a sector edge sit half a ray spacing from it


def lidar_geometry(name):
    return compile_map(load_map(name)).at_height(CONFIG.height)


def read(name, pose):
    return cast_lidar(lidar_geometry(name), np.array([pose], dtype=float), CONFIG)[0]


def test_empty_map_by_hand():
    s = read("empty", [0.0, 0.0, 0.0])
    ahead = (4.95 - 0.125) / math.cos(HALF_RAY)
    side = 4.95 / math.cos(HALF_RAY)
    assert s[9] == pytest.approx(ahead, abs=1e-4) and s[10] == pytest.approx(ahead, abs=1e-4)
    assert s[0] == pytest.approx(side, abs=1e-4) and s[19] == pytest.approx(side, abs=1e-4)
    assert np.all(s <= 10.0) and np.all(s > 4.8)


def test_sector_zero_is_the_right():
    s = read("empty", [0.0, 3.0, 0.0])  # the north wall is 1.95 m to the robot's left
    assert s[19] == pytest.approx(1.95 / math.cos(HALF_RAY), abs=1e-4)
    assert s[0] > 7.0


def test_hydrant_is_hit():
    hx, hy, r = -4.572, 4.551, 0.21
    s = read("td3", [hx + 1.5, hy, math.pi])
    assert min(s[9], s[10]) == pytest.approx(1.5 - 0.125 - r, abs=2e-3)


def test_table_top_is_not_hit_at_lidar_height():
    # Rays west pass between the table legs (all >= 12 deg off the heading) and under the top (z 0.985 m),
    # whose east edge is 0.27 m away, to the west wall.
    s = read("td3", [-3.2, -0.533, math.pi])
    wall = -5.424 + 0.075
    assert min(s[9], s[10]) == pytest.approx(-3.325 - wall, abs=2e-3)


def test_bookshelf_bottom_is_not_hit_but_its_back_is():
    s = read("td3", [4.784, -5.0, math.pi / 2])
    back = -3.733 - 0.005
    assert min(s[9], s[10]) == pytest.approx(back - (-4.875), abs=2e-3)


def brute_force(geometry, pose):
    """Every ray against every segment and circle, no culling."""
    sx, sy = pose[0] + 0.125 * math.cos(pose[2]), pose[1] + 0.125 * math.sin(pose[2])
    rays = np.full(CONFIG.n_rays, CONFIG.max_range)
    for r, a in enumerate(CONFIG.ray_angles()):
        dx, dy = math.cos(pose[2] + a), math.sin(pose[2] + a)
        for ax, ay, bx, by, *_ in geometry.segments:
            ex, ey = bx - ax, by - ay
            den = dx * ey - dy * ex
            if den != 0:
                t = ((ax - sx) * ey - (ay - sy) * ex) / den
                u = ((ax - sx) * dy - (ay - sy) * dx) / den
                if t > 0 and 0 <= u <= 1:
                    rays[r] = min(rays[r], t)
        for cx, cy, rad, *_ in geometry.circles:
            px, py = cx - sx, cy - sy
            b = dx * px + dy * py
            disc = b * b - (px * px + py * py - rad * rad)
            if disc >= 0 and b - math.sqrt(disc) > 0:
                rays[r] = min(rays[r], b - math.sqrt(disc))
    return rays.reshape(CONFIG.n_sectors, -1).min(axis=1)


def test_matches_brute_force_on_random_poses():
    g = lidar_geometry("td3")
    rng = np.random.default_rng(0)
    xy = rng.uniform(-4.5, 4.5, (400, 2))
    xy = xy[free_points(load_map("td3"), xy[:, 0], xy[:, 1])][:25]
    poses = np.c_[xy, rng.uniform(-math.pi, math.pi, len(xy))]
    fast = cast_lidar(g, poses, CONFIG)
    for pose, row in zip(poses, fast, strict=True):
        assert np.allclose(row, brute_force(g, pose), atol=1e-3)


def test_fast_atan2():
    angles = np.linspace(-math.pi + 1e-9, math.pi - 1e-9, 20001)
    err = max(abs(fast_atan2(math.sin(a) * 3, math.cos(a) * 3) - a) for a in angles)
    assert err < 2e-6


def test_range_noise_only_on_masked_rows_and_clipped():
    readings = np.full((3, 20), 9.99)
    stream = np.array([1, 2, 3], dtype=np.uint64)
    add_range_noise(readings, np.array([True, False, True]), stream, 1.0, 10.0)
    assert np.all(readings[1] == 9.99) and np.all(readings <= 10.0)
    assert not np.all(readings[0] == 9.99)
    assert stream[1] == 2  # an unmasked stream is not advanced


def test_config_validation():
    with pytest.raises(ValueError, match="multiple of n_sectors"):
        LidarConfig(n_rays=350)
