"""Lidar denial effects: pure functions of (readings, poses, zone mask, rng stream) -> new readings (SPEC 4.3).

``readings`` are sector ranges in metres, (N, n_sectors). Only rows inside a zone change; the input is never
modified. ``stream`` is the environments' sensor-noise stream (:mod:`deniednav.sim.rng`), advanced only for
the rows inside a zone.
"""

from __future__ import annotations

import numba
import numpy as np

from deniednav.denial.pointcloud import VelodyneConfig, sectors_from_points, velodyne_points
from deniednav.sensors.lidar import add_range_noise
from deniednav.sim.geometry import Geometry
from deniednav.sim.rng import fill_normal

VELODYNE = VelodyneConfig()


def gaussian(
    readings: np.ndarray, poses: np.ndarray, inside: np.ndarray, stream: np.ndarray, std: float, geometry: Geometry
) -> np.ndarray:
    """The reference effect: N(0, std) on x, y and z of every point of the 16-beam point cloud, then sectors.

    The point cloud of the reference Velodyne is simulated for each pose inside a zone (floor and obstacle
    hits, beams that pass over a wall give no point); the noisy points are binned as the reference does.
    """
    out = readings.copy()
    rows = np.flatnonzero(inside)
    points = velodyne_points(geometry, poses[rows], VELODYNE)
    _add_point_noise(points, rows, stream, std)
    out[rows] = sectors_from_points(points, VELODYNE)
    return out


@numba.njit(cache=True, error_model="numpy")
def _add_point_noise(points: np.ndarray, rows: np.ndarray, stream: np.ndarray, std: float) -> None:
    noise = np.empty(points.shape[1] * 3)
    for k in range(rows.shape[0]):
        fill_normal(stream, rows[k], noise)
        for p in range(points.shape[1]):
            for a in range(3):
                points[k, p, a] += std * noise[3 * p + a]


def range_gaussian(
    readings: np.ndarray, inside: np.ndarray, stream: np.ndarray, std: float, max_range: float
) -> np.ndarray:
    """N(0, std) on each sector value, clipped to [0, max_range]."""
    out = readings.copy()
    add_range_noise(out, inside, stream, std, max_range)
    return out


def perturb_lidar(
    effect: str, readings: np.ndarray, poses: np.ndarray, inside: np.ndarray, stream: np.ndarray, std: float,
    geometry: Geometry, max_range: float,
) -> np.ndarray:  # fmt: skip
    """Apply the named effect to the rows inside a Lidar zone."""
    if effect == "gaussian":
        return gaussian(readings, poses, inside, stream, std, geometry)
    if effect == "range_gaussian":
        return range_gaussian(readings, inside, stream, std, max_range)
    raise ValueError(f"lidar_effect={effect!r} is not allowed; choose one of ['gaussian', 'range_gaussian']")
