"""Lidar denial effects: pure functions of (readings, poses, zone mask, rng stream) -> new readings (SPEC 4.3).

``readings`` are sector ranges in metres, (N, n_sectors). Only rows inside a zone change; the input is never
modified. ``stream`` is the environments' sensor-noise stream (:mod:`deniednav.sim.rng`), advanced only for
the rows inside a zone. The graded effects (``gaussian``, ``range_gaussian``, ``dropout``) take a ``severity`` per
row, 0 to 1 (None: 1 everywhere), that scales their strength.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from deniednav.denial.effect_params import Dropout, Spoof
from deniednav.denial.history import History, remembered
from deniednav.denial.pointcloud import perturb_lidar_gaussian
from deniednav.denial.zones import full_severity
from deniednav.jit import kernel
from deniednav.sensors.lidar import add_range_noise
from deniednav.sensors.velodyne import VELODYNE
from deniednav.sim.geometry import Geometry
from deniednav.sim.rng import uniform


def gaussian(
    readings: np.ndarray, poses: np.ndarray, inside: np.ndarray, stream: np.ndarray, std: float, geometry: Geometry,
    severity: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """The reference effect: N(0, std x severity) on x, y and z of every point of the 16-beam point cloud, then
    sectors.

    The point cloud of the reference Velodyne is simulated for each pose inside a zone (floor and obstacle
    hits, beams that pass over a wall give no point); the noisy points are binned as the reference does.
    See :mod:`deniednav.denial.pointcloud`.
    """
    return perturb_lidar_gaussian(readings, poses, inside, stream, geometry, std, VELODYNE, severity)


def range_gaussian(
    readings: np.ndarray, inside: np.ndarray, stream: np.ndarray, std: float, max_range: float,
    severity: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """N(0, std x severity) on each sector value, clipped to [0, max_range]: one normal draw per sector of the rows
    inside."""
    out = readings.copy()
    add_range_noise(out, inside, stream, std * full_severity(severity, len(out)), max_range)
    return out


def dropout(
    readings: np.ndarray, inside: np.ndarray, stream: np.ndarray, params: Dropout, max_range: float,
    severity: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """Each sector of the rows inside reads ``max_range`` with probability ``params.probability`` x severity (one
    uniform draw per sector of those rows)."""
    out = readings.copy()
    _dropout(out, inside, stream, params.probability * full_severity(severity, len(out)), max_range)
    return out


@kernel()
def _dropout(readings: np.ndarray, inside: np.ndarray, stream: np.ndarray, p: np.ndarray, max_range: float) -> None:
    for i in range(readings.shape[0]):
        if inside[i]:
            for j in range(readings.shape[1]):
                if uniform(stream, i, 0.0, 1.0) < p[i]:
                    readings[i, j] = max_range


def spoof(readings: np.ndarray, inside: np.ndarray, params: Spoof) -> np.ndarray:
    """The sectors ``first..last`` of the rows inside read ``min(reading, distance)``: a phantom obstacle."""
    out = readings.copy()
    rows = np.flatnonzero(inside)
    block = out[rows, params.first : params.last + 1]
    out[rows, params.first : params.last + 1] = np.minimum(block, params.distance)
    return out


def perturb_lidar(
    name: str, params: Any, readings: np.ndarray, poses: np.ndarray, inside: np.ndarray, stream: np.ndarray,
    geometry: Geometry, max_range: float, history: History | None, index: np.ndarray,
    severity: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """Apply the Lidar effect ``name`` with its ``params`` to the rows inside a zone (``history`` and ``index``: the
    environments' recent readings and which environments the rows are, for ``freeze`` and ``delay``;
    ``severity``: per row, for the graded effects)."""
    if name == "gaussian":
        return gaussian(readings, poses, inside, stream, params.std, geometry, severity)
    if name == "range_gaussian":
        return range_gaussian(readings, inside, stream, params.std, max_range, severity)
    if name == "dropout":
        return dropout(readings, inside, stream, params, max_range, severity)
    if name == "spoof":
        return spoof(readings, inside, params)
    if name in ("freeze", "delay"):
        return remembered(name, params, readings, inside, history, index)
    raise ValueError(f"no Lidar effect {name!r}")
