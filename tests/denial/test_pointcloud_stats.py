"""The fast `gaussian` Lidar kernel against the reference kernel that draws every point's noise.

The two use different draws of the same streams, so they are compared in distribution: per sector, readings from
many independent streams, a two-sample Kolmogorov-Smirnov test (the 10,000-draw version is
``benchmarks/ks_pointcloud.py``); and the minimum over sectors. Where they must agree exactly (no noise, rows
outside a zone, which streams advance) they are compared exactly.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import ks_2samp

from deniednav.denial.pointcloud import perturb_lidar_gaussian
from deniednav.denial.pointcloud_reference import perturb_lidar_gaussian_reference
from deniednav.sensors.velodyne import VelodyneConfig, cast_ranges, scan_tables, sectors_from_points, velodyne_points
from deniednav.sensors.velodyne_azimuths import beam_tables, begin_scan, cast_azimuth
from deniednav.sim.geometry import compile_map
from deniednav.sim.maps import load_map
from deniednav.sim.rng import normal, normal_inlined, seed_streams, uniform, uniform_inlined

CFG = VelodyneConfig()
TD3 = compile_map(load_map("td3"))
POSES = [(0.5, -1.0, 0.3), (-3.0, 3.5, -1.2), (3.5, 0.5, 2.8)]  # open floor, near a corner, facing a wall


def streams(first: int, n: int) -> np.ndarray:
    return np.array([seed_streams(s)["sensor"] for s in range(first, first + n)], dtype=np.uint64)


def readings(kernel, pose, n: int, first: int, std: float = 3.0, severity=None) -> np.ndarray:
    return kernel(np.full((n, 20), 10.0), np.tile(pose, (n, 1)), np.ones(n, bool), streams(first, n), TD3, std,
                  CFG, severity)  # fmt: skip


@pytest.mark.parametrize("pose", POSES)
def test_per_sector_readings_and_their_minimum_have_the_references_distribution(pose) -> None:
    n = 600
    fast, ref = readings(perturb_lidar_gaussian, pose, n, 0), readings(perturb_lidar_gaussian_reference, pose, n, n)
    # 0.001 for the 20 sectors together (Bonferroni): a per-sector 0.001 over 3 poses would fail about one seed
    # choice in 16 with the same distributions. benchmarks/ks_pointcloud.py holds each sector to 0.001 at 10,000.
    p = [ks_2samp(fast[:, j], ref[:, j]).pvalue for j in range(20)]
    assert min(p) >= 0.001 / 20, f"sector {int(np.argmin(p))} differs: p = {min(p):.2g}"
    low_fast, low_ref = fast.min(axis=1), ref.min(axis=1)
    assert ks_2samp(low_fast, low_ref).pvalue >= 0.001
    # The minimum over sectors: its mean to 4 standard errors of the difference, its quartiles to 0.1 m.
    se = np.hypot(low_fast.std(), low_ref.std()) / np.sqrt(n)
    assert abs(low_fast.mean() - low_ref.mean()) < 4 * se
    np.testing.assert_allclose(np.quantile(low_fast, [0.25, 0.5, 0.75]), np.quantile(low_ref, [0.25, 0.5, 0.75]),
                               atol=0.1)  # fmt: skip


def test_severity_scales_the_std_like_the_reference() -> None:
    # std 3 x severity 0.3 = 0.9 m, as the reference gives it; and the distribution differs from full severity's.
    n, pose = 400, POSES[0]
    sev = np.full(n, 0.3)
    fast = readings(perturb_lidar_gaussian, pose, n, 0, 3.0, sev)
    ref = readings(perturb_lidar_gaussian_reference, pose, n, n, 3.0, sev)
    assert min(ks_2samp(fast[:, j], ref[:, j]).pvalue for j in range(20)) >= 0.001 / 20
    full = readings(perturb_lidar_gaussian, pose, n, 2 * n)
    assert ks_2samp(fast.min(axis=1), full.min(axis=1)).pvalue < 1e-6


def test_zero_std_or_severity_gives_the_clean_sectors_and_draws_nothing() -> None:
    poses = np.array([POSES[0], POSES[1], POSES[2]])
    clean = sectors_from_points(velodyne_points(TD3, poses, CFG), CFG)
    stream = streams(0, 3)
    before = stream.copy()
    out = perturb_lidar_gaussian(np.zeros((3, 20)), poses, np.ones(3, bool), stream, TD3, 0.0)
    np.testing.assert_array_equal(out, clean)
    np.testing.assert_array_equal(stream, before)
    out = perturb_lidar_gaussian(np.zeros((3, 20)), poses, np.ones(3, bool), stream, TD3, 3.0, CFG, np.zeros(3))
    np.testing.assert_array_equal(out, clean)


def test_rows_outside_are_untouched_their_streams_do_not_advance_and_rows_use_their_own_stream() -> None:
    sectors = np.random.default_rng(0).uniform(0.5, 10.0, (4, 20)).astype(np.float32)
    before = sectors.copy()
    inside = np.array([True, False, True, False])
    poses = np.array([POSES[0], POSES[1], POSES[2], POSES[0]])
    stream = streams(10, 4)
    states = stream.copy()
    out = perturb_lidar_gaussian(sectors, poses, inside, stream, TD3)
    assert out.dtype == np.float32 and not np.shares_memory(out, sectors)
    np.testing.assert_array_equal(sectors, before)
    np.testing.assert_array_equal(out[~inside], sectors[~inside])
    assert np.all(out[inside] < 10.0) and np.all(out[inside] != sectors[inside])
    assert stream[1] == states[1] and stream[3] == states[3] and stream[0] != states[0] and stream[2] != states[2]
    # Row 2 alone, from the same state, gives the same reading: it used stream[2] only.
    alone = perturb_lidar_gaussian(sectors[2:3], poses[2:3], inside[2:3], states[2:3].copy(), TD3)
    np.testing.assert_array_equal(alone[0], out[2])
    again = perturb_lidar_gaussian(sectors, poses, inside, states.copy(), TD3)
    np.testing.assert_array_equal(again, out)


def test_the_on_demand_caster_gives_the_full_casters_ranges() -> None:
    rays, mount = scan_tables(CFG)
    beams = beam_tables(TD3.boxes, TD3.circles, rays, mount)
    n_obstacles = len(TD3.boxes) + len(TD3.circles)
    frames, spans = np.zeros((n_obstacles, 3)), np.zeros((n_obstacles, 4), dtype=np.int64)
    full, lazy = np.empty((360, 16)), np.empty((360, 16))
    poses = np.random.default_rng(1).uniform([-4.5, -4.5, -np.pi], [4.5, 4.5, np.pi], (20, 3))
    for pose in [*POSES, *poses]:
        cast_ranges(np.asarray(pose), TD3.boxes, TD3.circles, rays, mount, full, np.empty(360), np.empty(360))
        heading = begin_scan(np.asarray(pose), TD3.boxes, TD3.circles, rays, mount, frames, spans)
        for a in range(360):
            cast_azimuth(a, heading, TD3.boxes, TD3.circles, rays, beams, frames, spans, lazy)
        np.testing.assert_array_equal(lazy, full)


def test_inlined_draws_are_the_same_numbers() -> None:
    a, b = streams(5, 1), streams(5, 1)
    for _ in range(2000):  # enough normals to reach the ziggurat's rejection path
        assert normal(a, 0) == normal_inlined(b, 0)
    assert uniform(a, 0, -2.0, 3.0) == uniform_inlined(b, 0, -2.0, 3.0)
    assert a[0] == b[0]
