"""The simulated Velodyne cloud, the reference sectoring, and the reference kernel of the `gaussian` Lidar denial.

The expected values come from hand geometry or from an independent plain-numpy model: for the ``empty`` map the
clean cloud is analytic (floor plane and four wall planes), and the reference callback is rewritten here from
CNG ``ROSInterface.velodyne_callback`` (vectorised, same formulas and gaps).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from deniednav.denial.pointcloud_reference import perturb_lidar_gaussian_reference
from deniednav.sensors.velodyne import VelodyneConfig, sectors_from_points, velodyne_points
from deniednav.sim.geometry import compile_map
from deniednav.sim.maps import load_map, parse_map
from deniednav.sim.rng import fill_normal, seed_streams

CFG = VelodyneConfig()
EMPTY = compile_map(load_map("empty"))
TD3 = compile_map(load_map("td3"))
ELEVATIONS_DEG = np.arange(-15, 16, 2)  # the 16 beams
FORWARD = 180  # azimuth index closest to straight ahead
A_FORWARD = -1.57 + 180 * 3.14 / 359  # its azimuth, +0.0044 rad [rad]


# ---- independent models ---------------------------------------------------------------------------------------


def empty_map_cloud(pose: tuple[float, float, float]) -> np.ndarray:
    """The clean cloud in the ``empty`` map, analytically: (P, 3) sensor-frame points, NaN where nothing is hit."""
    x, y, yaw = pose
    az = np.linspace(-1.57, 1.57, 360)
    el = np.radians(ELEVATIONS_DEG.astype(float))
    a, e = (g.ravel() for g in np.meshgrid(az, el, indexing="ij"))  # azimuth-major, like the Gazebo plugin
    ox, oy, h = x + 0.125 * math.cos(yaw), y + 0.125 * math.sin(yaw), 0.288
    dx, dy, dz = np.cos(e) * np.cos(yaw + a), np.cos(e) * np.sin(yaw + a), np.sin(e)
    with np.errstate(divide="ignore"):
        t_x = (np.sign(dx) * 4.95 - ox) / dx  # the inner faces |x| = 4.95, |y| = 4.95
        t_y = (np.sign(dy) * 4.95 - oy) / dy
        t_floor = np.where(dz < 0, -h / dz, np.inf)
    t_wall = np.minimum(np.abs(t_x), np.abs(t_y))
    z_wall = h + t_wall * dz
    t = np.where(t_floor < t_wall, t_floor, np.where((z_wall >= 0) & (z_wall <= 2.0), t_wall, np.nan))
    t = np.where((t > 0.3) & (t < 130.0), t, np.nan)
    return np.column_stack([t * np.cos(e) * np.cos(a), t * np.cos(e) * np.sin(a), t * np.sin(e)])


def reference_gaps(n: int = 20) -> list[list[float]]:
    gaps = [[-np.pi / 2 - 0.03, -np.pi / 2 + np.pi / n]]
    for m in range(n - 1):
        gaps.append([gaps[m][1], gaps[m][1] + np.pi / n])
    gaps[-1][-1] += 0.03
    return gaps


def reference_sectors(points: np.ndarray) -> np.ndarray:
    """CNG ``velodyne_callback`` on (D, P, 3) clouds -> (D, 20): z > -0.2, acos-beta gaps, min from 10."""
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    with np.errstate(invalid="ignore", divide="ignore"):
        keep = z > -0.2
        beta = np.arccos(x / np.sqrt(x**2 + y**2)) * np.sign(y)
        dist = np.sqrt(x**2 + y**2 + z**2)
        out = np.full((points.shape[0], 20), 10.0)
        for j, (lo, hi) in enumerate(reference_gaps()):
            in_gap = keep & (lo <= beta) & (beta < hi)
            out[:, j] = np.minimum(out[:, j], np.where(in_gap, dist, np.inf).min(axis=1))
    return out


def ray_march(geometry, pose, rays: np.ndarray, step: float = 0.002, far: float = 20.0) -> np.ndarray:
    """First distance along each ray (index into the cloud) where the ray is inside an obstacle or under the floor."""
    x, y, yaw = pose
    az = np.linspace(-1.57, 1.57, 360)[rays // 16]
    el = np.radians(ELEVATIONS_DEG[rays % 16].astype(float))
    t = np.arange(0.3 + step, far, step)
    o = np.array([x + 0.125 * math.cos(yaw), y + 0.125 * math.sin(yaw), 0.288])
    d = np.column_stack([np.cos(el) * np.cos(yaw + az), np.cos(el) * np.sin(yaw + az), np.sin(el)])
    p = o + t[None, :, None] * d[:, None, :]  # (R, T, 3)
    hit = p[..., 2] <= 0.0
    for cx, cy, c, s, hl, ht, z0, z1 in geometry.boxes:
        lx = (p[..., 0] - cx) * c + (p[..., 1] - cy) * s
        ly = -(p[..., 0] - cx) * s + (p[..., 1] - cy) * c
        hit |= (np.abs(lx) <= hl) & (np.abs(ly) <= ht) & (p[..., 2] >= z0) & (p[..., 2] <= z1)
    for cx, cy, r, z0, z1 in geometry.circles:
        hit |= ((p[..., 0] - cx) ** 2 + (p[..., 1] - cy) ** 2 <= r * r) & (p[..., 2] >= z0) & (p[..., 2] <= z1)
    first = np.where(hit.any(axis=1), t[np.argmax(hit, axis=1)], np.nan)
    return first


def beam(points: np.ndarray, elevation_deg: int, azimuth: int = FORWARD) -> np.ndarray:
    """The point of one ray of a (P, 3) cloud."""
    return points[azimuth * 16 + int(np.flatnonzero(elevation_deg == ELEVATIONS_DEG)[0])]


def to_world(points: np.ndarray, pose: tuple[float, float, float]) -> np.ndarray:
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    wx = x + 0.125 * c + c * points[:, 0] - s * points[:, 1]
    wy = y + 0.125 * s + s * points[:, 0] + c * points[:, 1]
    return np.column_stack([wx, wy, points[:, 2] + 0.288])


def custom_map(boxes: list[dict], circles: list[dict] | None = None):
    data = {"name": "test", "spawn_bounds": [-10.0, 10.0, -10.0, 10.0], "box": boxes, "circle": circles or []}
    return compile_map(parse_map(data))


def wall(name: str, cx: float, cy: float, length_x: float, width_y: float, z: tuple[float, float]) -> dict:
    return {
        "name": name,
        "center": [cx, cy],
        "yaw_deg": 0.0,
        "size": [length_x, width_y],
        "z": list(z),
        "material": "wood",
    }


# ---- configuration ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("n_beams", 0),
        ("n_azimuth", 2.5),
        ("max_range", 0.1),
        ("mount_height", -0.1),
        ("min_elevation", -2.0),
        ("sector_max", float("nan")),
        ("gap_margin", -0.01),
        ("n_sectors", True),
    ],
)
def test_invalid_config_is_rejected_naming_the_field(field: str, value: Any) -> None:
    with pytest.raises(ValueError, match=field):
        VelodyneConfig(**{field: value})


def test_reference_ray_layout() -> None:
    assert CFG.n_points == 16 * 360
    points = velodyne_points(EMPTY, np.zeros((1, 3)), CFG)
    assert points.shape == (1, 5760, 3) and points.dtype == np.float64


# ---- clean cloud geometry -----------------------------------------------------------------------------------------


def test_forward_beams_hit_the_empty_map_wall_and_the_lowest_beam_the_floor() -> None:
    points = velodyne_points(EMPTY, np.array([[0.0, 0.0, 0.0]]), CFG)[0]
    for el in (-3, -1, 1, 7, 15):  # the wall face x = 4.95 is 4.825 m ahead of the sensor
        assert beam(points, el)[0] == pytest.approx(4.825, abs=1e-9)
        assert beam(points, el)[2] == pytest.approx(4.825 / math.cos(A_FORWARD) * math.tan(math.radians(el)), abs=1e-9)
    floor = beam(points, -15)  # hits the floor 0.288 / tan(15 deg) = 1.0748 m ahead, 0.288 m below the sensor
    assert math.hypot(floor[0], floor[1]) == pytest.approx(0.288 / math.tan(math.radians(15)), abs=1e-9)
    assert floor[2] == pytest.approx(-0.288, abs=1e-12)
    assert beam(points, -5)[0] == pytest.approx(0.288 / math.tan(math.radians(5)) * math.cos(A_FORWARD), abs=1e-9)
    # The floor point is dropped by the z filter: alone, it leaves every sector at 10 m.
    np.testing.assert_array_equal(sectors_from_points(floor[None, None, :], CFG), np.full((1, 20), 10.0))


def test_beam_passing_over_the_wall_returns_nothing() -> None:
    # Facing +y from (1, -2): the wall is 6.825 m ahead; the 15 deg beam is at 2.117 m there, over the 2 m wall.
    points = velodyne_points(EMPTY, np.array([[1.0, -2.0, math.pi / 2]]), CFG)[0]
    assert np.all(np.isnan(beam(points, 15)))
    assert beam(points, 13)[0] == pytest.approx(6.825, abs=1e-9)


@pytest.mark.parametrize(
    "pose",
    # The last two run along a wall whose angular shadow, seen from the sensor, wraps through +-pi.
    [
        (0.0, 0.0, 0.0),
        (1.0, -2.0, math.pi / 2),
        (-3.2, 2.7, 2.5),
        (4.0, 4.1, -0.4),
        (0.3, -4.4, 0.3),
        (-0.2, 4.4, -0.3),
    ],
)
def test_clean_cloud_and_sectors_match_the_analytic_empty_map(pose: tuple[float, float, float]) -> None:
    points = velodyne_points(EMPTY, np.array([pose]), CFG)[0]
    expected = empty_map_cloud(pose)
    np.testing.assert_array_equal(np.isnan(points), np.isnan(expected))
    np.testing.assert_allclose(points, expected, atol=1e-9)
    np.testing.assert_allclose(sectors_from_points(points[None], CFG), reference_sectors(expected[None]), atol=1e-9)


def test_clean_forward_sectors_read_the_wall_by_hand() -> None:
    sectors = sectors_from_points(velodyne_points(EMPTY, np.array([[0.0, 0.0, 0.0]]), CFG), CFG)[0]
    # The nearest kept points ahead: the +-1 deg beams at azimuth +-0.0044 rad on the face 4.825 m ahead.
    ahead = 4.825 / (math.cos(A_FORWARD) * math.cos(math.radians(1)))
    assert sectors[9] == pytest.approx(ahead, abs=1e-6) and sectors[10] == pytest.approx(ahead, abs=1e-6)
    # Sideways, sector 0 (rightmost) sees the face y = -4.95 at its 4.95 m perpendicular distance, via +-1 deg.
    assert sectors[0] == pytest.approx(4.95 / (math.cos(math.radians(1)) * math.sin(1.57)), abs=1e-6)
    assert np.all(sectors > 4.8)  # never the 1.07 m floor hit of the lowest beam


def test_upward_beams_pass_over_a_1m_wall_and_hit_the_2m_wall_behind() -> None:
    g = custom_map([wall("low", 3.5, 0.0, 0.1, 4.0, (0.0, 1.0)), wall("high", 6.05, 0.0, 0.1, 8.0, (0.0, 2.0))])
    points = velodyne_points(g, np.zeros((1, 3)), CFG)[0]
    # Low face at x = 3.45 (3.325 m from the sensor): beams rise above 1 m there when tan(el) > 0.712 / 3.325.
    for el in (1, 5, 9, 11):
        assert beam(points, el)[0] == pytest.approx(3.325, abs=1e-9)
    for el in (13, 15):
        assert beam(points, el)[0] == pytest.approx(5.875, abs=1e-9)


def test_down_beams_hit_side_and_top_of_a_6cm_slab() -> None:
    g = custom_map([wall("slab", 1.5, 0.0, 1.0, 1.0, (0.0, 0.06)), wall("far", 8.05, 0.0, 0.1, 20.0, (0.0, 2.0))])
    points = velodyne_points(g, np.zeros((1, 3)), CFG)[0]
    side = beam(points, -15)  # reaches the slab edge x = 1.0 (0.875 m) at z = 0.054 < 0.06: the side face
    assert side[0] == pytest.approx(0.875, abs=1e-9)
    assert side[2] == pytest.approx(-0.875 / math.cos(A_FORWARD) * math.tan(math.radians(15)), abs=1e-9)
    top = beam(points, -13)  # at the edge it is at 0.086 m, above the slab: it lands on the top face
    assert top[2] == pytest.approx(0.06 - 0.288, abs=1e-9)
    assert top[0] == pytest.approx(0.228 / math.tan(math.radians(13)) * math.cos(A_FORWARD), abs=1e-9)


def test_cylinder_hit_and_pass_over() -> None:
    g = custom_map([], [{"name": "post", "center": [3.0, 0.0], "radius": 0.5, "z": [0.0, 0.5], "material": "red"}])
    points = velodyne_points(g, np.zeros((1, 3)), CFG)[0]
    assert beam(points, 1)[0] == pytest.approx(2.375, abs=2e-4)  # the front of the post, 3 - 0.5 - 0.125 ahead
    assert np.all(np.isnan(beam(points, 7)))  # 0.288 + 2.375 tan(7 deg) = 0.58 m: over the 0.5 m post, then sky


def test_table_top_is_seen_only_by_upper_beams_from_beyond_2_6m() -> None:
    table_x, table_y = (-5.092, -3.592), (-0.933, -0.133)
    far, near = (-1.5, -0.533, math.pi), (-3.0, -0.533, math.pi)  # facing the table along its axis
    clouds = velodyne_points(TD3, np.array([far, near]), CFG)
    counts = []
    for pose, points in zip((far, near), clouds, strict=True):
        w = to_world(points, pose)
        on_top = (
            (w[:, 0] >= table_x[0])
            & (w[:, 0] <= table_x[1])
            & (w[:, 1] >= table_y[0])
            & (w[:, 1] <= table_y[1])
            & (w[:, 2] >= 0.985 - 1e-9)
            & (w[:, 2] <= 1.015 + 1e-9)
        )
        reach = (0.985 - 0.288) / math.tan(math.radians(15))  # where the highest beam rises to the underside
        assert np.all(np.hypot(points[on_top, 0], points[on_top, 1]) >= reach - 1e-9)
        counts.append(int(on_top.sum()))
    assert counts[0] > 0 and counts[1] == 0
    # From far, the 15 and 13 deg beams reach the underside 2.601 and 3.019 m away; the 11 deg beam misses it.
    assert math.hypot(*beam(clouds[0], 15)[:2]) == pytest.approx(0.697 / math.tan(math.radians(15)), abs=1e-9)
    assert math.hypot(*beam(clouds[0], 13)[:2]) == pytest.approx(0.697 / math.tan(math.radians(13)), abs=1e-9)
    # Close to the table the horizontal beams pass under it to wall_w (inner face x = -5.349, 2.224 m ahead).
    for el in (-1, 1):
        assert beam(clouds[1], el)[0] == pytest.approx(2.224, abs=1e-9)


def test_td3_cloud_agrees_with_a_brute_force_ray_march() -> None:
    rng = np.random.default_rng(7)
    for pose in [(0.5, -1.0, 0.3), (3.0, -3.0, -0.5), (-3.2, -0.2, 2.9), (2.7, 1.0, 1.7)]:
        rays = rng.choice(CFG.n_points, size=60, replace=False)
        t = np.linalg.norm(velodyne_points(TD3, np.array([pose]), CFG)[0, rays], axis=1)
        march = ray_march(TD3, pose, rays)
        np.testing.assert_array_equal(np.isnan(t), np.isnan(march))
        ok = ~np.isnan(t)
        assert np.all(t[ok] <= march[ok] + 1e-9) and np.all(t[ok] > march[ok] - 0.002 - 1e-9)


# ---- the gaussian effect ------------------------------------------------------------------------------------------

ZONE_POSE = (0.5, -1.0, 0.3)


def streams(*seeds: int) -> np.ndarray:
    return np.array([seed_streams(s)["sensor"] for s in seeds], dtype=np.uint64)


def _denied_draws(n_draws: int, seed: int) -> np.ndarray:
    out = []
    for start in range(0, n_draws, 250):  # chunks keep the (rows, 5760, 3) cloud small
        rows = min(250, n_draws - start)
        out.append(
            perturb_lidar_gaussian_reference(
                np.full((rows, 20), 10.0),
                np.tile(ZONE_POSE, (rows, 1)),
                np.ones(rows, dtype=bool),
                streams(*range(seed * n_draws + start, seed * n_draws + start + rows)),
                EMPTY,
            )
        )
    return np.concatenate(out)


def _reference_draws(n_draws: int, seed: int) -> np.ndarray:
    clean = empty_map_cloud(ZONE_POSE)
    clean = clean[~np.isnan(clean[:, 0])]  # the reference cloud holds only returned points
    rng = np.random.default_rng(seed)
    return np.concatenate(
        [reference_sectors(clean + rng.normal(0.0, 3.0, (250, *clean.shape))) for _ in range(n_draws // 250)]
    )


def test_denied_sector_statistics_match_a_numpy_monte_carlo_of_the_reference() -> None:
    ours, ref = _denied_draws(2000, seed=1), _reference_draws(2000, seed=2)
    # Per-sector means: 5 % is about 4 standard errors of the difference of two 2000-draw estimates.
    np.testing.assert_allclose(ours.mean(axis=0), ref.mean(axis=0), rtol=0.05)
    # A per-sector std from 2000 draws is only good to about 2.3 % (two independent runs differ by up to ~5 %),
    # so 5 % applies to the std averaged over sectors, and each sector's std gets about 4 standard errors (12 %).
    assert ours.std(axis=0).mean() == pytest.approx(ref.std(axis=0).mean(), rel=0.05)
    np.testing.assert_allclose(ours.std(axis=0), ref.std(axis=0), rtol=0.12)
    clean = reference_sectors(empty_map_cloud(ZONE_POSE)[None])[0]
    assert np.all(ours.mean(axis=0) < 0.5 * clean)  # "obstacles close everywhere"
    assert np.all(ours.mean(axis=0) < 2.5)


def test_same_draws_give_the_reference_callback_exactly() -> None:
    # Three draws per returned point, in cloud order, from the env's stream: what fill_normal gives.
    clean = empty_map_cloud(ZONE_POSE)
    clean = clean[~np.isnan(clean[:, 0])]
    ours = perturb_lidar_gaussian_reference(
        np.full((1, 20), 10.0), np.array([ZONE_POSE]), np.array([True]), streams(42), EMPTY
    )
    noise = np.empty(clean.size)
    fill_normal(streams(42), 0, noise)
    noisy = clean + 3.0 * noise.reshape(clean.shape)
    np.testing.assert_allclose(ours, reference_sectors(noisy[None]), rtol=1e-12)  # no point this near an edge


def test_rows_outside_are_unchanged_and_input_is_not_modified() -> None:
    sectors = np.random.default_rng(0).uniform(0.5, 10.0, (4, 20))
    before = sectors.copy()
    inside = np.array([True, False, True, False])
    stream = streams(0, 1, 2, 3)
    states = stream.copy()
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [-2.0, 1.0, 3.0], [2.0, -3.0, -1.0]])
    out = perturb_lidar_gaussian_reference(sectors, poses, inside, stream, EMPTY)
    np.testing.assert_array_equal(sectors, before)
    assert not np.shares_memory(out, sectors)
    np.testing.assert_array_equal(out[~inside], sectors[~inside])
    assert np.all(out[inside] != sectors[inside])
    assert stream[1] == states[1] and stream[3] == states[3]
    assert stream[0] != states[0]


def test_same_seed_same_result_and_each_row_uses_its_own_generator() -> None:
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    inside = np.ones(2, dtype=bool)
    sectors = np.full((2, 20), 10.0)

    def run(seeds: list[int]) -> np.ndarray:
        return perturb_lidar_gaussian_reference(sectors, poses, inside, streams(*seeds), EMPTY)

    np.testing.assert_array_equal(run([3, 4]), run([3, 4]))
    assert not np.array_equal(run([3, 4])[0], run([5, 4])[0])
    np.testing.assert_array_equal(run([3, 4])[1], run([5, 4])[1])  # row 1 does not depend on row 0's generator
    alone = perturb_lidar_gaussian_reference(sectors[:1], poses[:1], inside[:1], streams(3), EMPTY)
    np.testing.assert_array_equal(alone[0], run([3, 4])[0])


def test_no_noise_inside_gives_the_clean_reading() -> None:
    poses = np.array([[0.0, 0.0, 0.0]])
    clean = sectors_from_points(velodyne_points(EMPTY, poses, CFG), CFG)
    out = perturb_lidar_gaussian_reference(np.zeros((1, 20)), poses, np.array([True]), streams(0), EMPTY, 0.0)
    np.testing.assert_array_equal(out, clean)


def test_bad_arguments_are_rejected() -> None:
    stream = streams(0)
    with pytest.raises(ValueError, match="inside"):
        perturb_lidar_gaussian_reference(np.zeros((1, 20)), np.zeros((1, 3)), np.array([1]), stream, EMPTY)
    with pytest.raises(ValueError, match="stream"):
        perturb_lidar_gaussian_reference(np.zeros((1, 20)), np.zeros((1, 3)), np.array([True]), streams(0, 1), EMPTY)
    with pytest.raises(ValueError, match="sectors"):
        perturb_lidar_gaussian_reference(np.zeros((1, 19)), np.zeros((1, 3)), np.array([True]), stream, EMPTY)
    legacy: Any = [np.random.default_rng(0)]
    with pytest.raises(ValueError, match="stream"):
        perturb_lidar_gaussian_reference(np.zeros((1, 20)), np.zeros((1, 3)), np.array([True]), legacy, EMPTY)
