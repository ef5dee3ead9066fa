"""Lidar denial effects (SPEC 4.3): each changes, in place, the rows of a batch of sector ranges inside a zone.

``readings`` are sector ranges in metres, (N, n_sectors), owned by the caller (the environment's fresh cast);
only the rows inside change. Each effect takes ``(params, readings, inside, context)``
(:class:`~deniednav.denial.context.Context`) and draws from ``context.stream`` only for the rows inside. The
graded effects (``gaussian``, ``range_gaussian``, ``dropout``) scale their strength by ``context.severity``.
"""

from __future__ import annotations

import numpy as np

from deniednav.denial.context import Context
from deniednav.denial.effect_params import Dropout, LidarGaussian, RangeGaussian, Spoof
from deniednav.denial.pointcloud import perturb_lidar_gaussian
from deniednav.denial.zones import full_severity
from deniednav.jit import kernel
from deniednav.sensors.lidar import add_range_noise
from deniednav.sensors.velodyne import VELODYNE
from deniednav.sim.rng import uniform


def gaussian(params: LidarGaussian, readings: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """The reference effect: N(0, std x severity) on x, y and z of every point of the 16-beam point cloud, then
    sectors.

    The point cloud of the reference Velodyne is simulated for each pose inside a zone (floor and obstacle
    hits, beams that pass over a wall give no point); the noisy points are binned as the reference does.
    See :func:`deniednav.denial.pointcloud.perturb_lidar_gaussian`.
    """
    if context.poses is None or context.geometry is None:
        raise ValueError("the Lidar gaussian effect needs the robots' poses and the map's geometry in its context")
    stream, severity = context.stream, context.severity
    readings[...] = perturb_lidar_gaussian(
        readings, context.poses, inside, stream, context.geometry, params.std, VELODYNE, severity
    )


def range_gaussian(params: RangeGaussian, readings: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """N(0, std x severity) on each sector value, clipped to [0, max range]: one normal draw per sector of the rows
    inside."""
    std = params.std * full_severity(context.severity, len(readings))
    add_range_noise(readings, inside, context.stream, std, context.max_range)


def dropout(params: Dropout, readings: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """Each sector of the rows inside reads the maximum range with probability ``probability`` x severity (one
    uniform draw per sector of those rows)."""
    p = params.probability * full_severity(context.severity, len(readings))
    _dropout(readings, inside, context.stream, p, context.max_range)


@kernel()
def _dropout(readings: np.ndarray, inside: np.ndarray, stream: np.ndarray, p: np.ndarray, max_range: float) -> None:
    for i in range(readings.shape[0]):
        if inside[i]:
            for j in range(readings.shape[1]):
                if uniform(stream, i, 0.0, 1.0) < p[i]:
                    readings[i, j] = max_range


def spoof(params: Spoof, readings: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """The sectors ``first..last`` of the rows inside read ``min(reading, distance)``: a phantom obstacle."""
    rows = np.flatnonzero(inside)
    block = readings[rows, params.first : params.last + 1]
    readings[rows, params.first : params.last + 1] = np.minimum(block, params.distance)
