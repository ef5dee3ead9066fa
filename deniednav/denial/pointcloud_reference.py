"""The reference Lidar's `gaussian` denial, kernel as written first: N(0, std) on every point of the cloud (SPEC 4.3).

Inside a Lidar denial zone CNG (``mazqtpopx/cranfield-navigation-gym``) adds N(0, 3 m) to x, y and z of every
point of the VLP-16 cloud before ``velodyne_callback`` turns it into sectors.
:func:`perturb_lidar_gaussian_reference` does exactly that from the simulated cloud of
:mod:`deniednav.sensors.velodyne`: three normal draws per returned point, in cloud order, and the binning of every
noisy point. It is kept as the reference the fast kernel of :mod:`deniednav.denial.pointcloud` (same
distribution, a fraction of the cost) is tested and benchmarked against.
"""

from __future__ import annotations

import math

import numpy as np

from deniednav.jit import kernel
from deniednav.sensors.lidar import fast_atan2
from deniednav.sensors.velodyne import VELODYNE, VelodyneConfig, gap_edges, velodyne_points
from deniednav.sim.geometry import Geometry
from deniednav.sim.rng import normal

__all__ = ["check_arguments", "perturb_lidar_gaussian_reference"]


def perturb_lidar_gaussian_reference(
    sectors: np.ndarray,
    poses: np.ndarray,
    inside: np.ndarray,
    stream: np.ndarray,
    geometry: Geometry,
    std: float = 3.0,
    config: VelodyneConfig = VELODYNE,
    severity: np.ndarray | None = None,
) -> np.ndarray:
    """The reference `gaussian` effect, a pure function: returns a NEW (N, n_sectors) array in metres.

    It equals ``sectors`` except for rows where ``inside[i]`` is True, which are replaced by sectors computed from
    the velodyne point cloud of ``poses[i]`` with independent N(0, std) noise on x, y, z of every returned point,
    drawn from ``stream[i]`` (env i's sensor stream of :mod:`deniednav.sim.rng`; never global state): the normals
    :func:`deniednav.sim.rng.fill_normal` would give, three per returned point in cloud order. The point cloud is
    computed only for the rows inside a zone, and only their streams advance. The dtype of ``sectors`` is kept.
    With ``severity`` (N,), row i's noise is N(0, std x severity[i]) (a zone that falls off from its centre).
    """
    sectors, poses, inside = check_arguments(sectors, poses, inside, stream, std, config)
    out = np.array(sectors, copy=True)
    rows = np.flatnonzero(inside)
    if rows.size == 0:
        return out
    points = velodyne_points(geometry, poses[rows], config)
    edges = gap_edges(config.n_sectors, config.gap_margin)
    noisy = np.empty((rows.size, config.n_sectors), dtype=np.float64)
    stds = [float(std)] * rows.size if severity is None else (std * np.asarray(severity)[rows]).tolist()
    for r, i in enumerate(rows.tolist()):
        _noisy_sector_row(points[r], stream, i, stds[r], edges, config.drop_z_below, config.sector_max, noisy[r])
    out[rows] = noisy
    return out


def check_arguments(
    sectors: np.ndarray, poses: np.ndarray, inside: np.ndarray, stream: np.ndarray, std: float, config: VelodyneConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The checks of the `gaussian` effect's arguments (a ``ValueError`` naming the bad one): ``sectors``, ``poses``
    (float64) and ``inside`` as arrays."""
    sectors = np.asarray(sectors)
    poses = np.asarray(poses, dtype=np.float64)
    inside = np.asarray(inside)
    n = sectors.shape[0] if sectors.ndim == 2 else -1
    if sectors.ndim != 2 or sectors.shape[1] != config.n_sectors or not np.issubdtype(sectors.dtype, np.floating):
        raise ValueError(f"sectors must be a float array of shape (N, {config.n_sectors}), got {sectors.shape}")
    if poses.shape != (n, 3):
        raise ValueError(f"poses must have shape ({n}, 3) to match sectors, got {poses.shape}")
    if inside.shape != (n,) or inside.dtype != np.bool_:
        raise ValueError(f"inside must be a bool array of shape ({n},), got {inside.dtype} {inside.shape}")
    if not isinstance(stream, np.ndarray) or stream.shape != (n,) or stream.dtype != np.uint64:
        raise ValueError(f"stream must be a uint64 array of shape ({n},) (one sensor stream per row), got {stream!r}")
    if not (math.isfinite(std) and std >= 0.0):
        raise ValueError(f"std={std!r}: must be a finite standard deviation >= 0 [m]")
    return sectors, poses, inside


@kernel()
def _noisy_sector_row(points, stream, i, std, edges, drop_z, sector_max, row):
    # The normals fill_normal(stream, i, ...) would give, three per returned point in cloud order. Binning uses
    # squared distances (one square root per sector, at the end) and the polynomial atan2 of the Lidar caster
    # for beta = acos(x / |(x, y)|) sign(y) = atan2(y, x): a point within 2e-6 rad of a gap edge may fall in
    # the neighbouring gap, which no statistic of a 3 m noise can see.
    n = edges.shape[0] - 1
    width = edges[2] - edges[1] if n > 1 else 1.0
    d2_row = np.full(n, sector_max * sector_max)
    for p in range(points.shape[0]):
        if math.isnan(points[p, 0]):  # no return: no point, no draw
            continue
        x = points[p, 0] + std * normal(stream, i)
        y = points[p, 1] + std * normal(stream, i)
        z = points[p, 2] + std * normal(stream, i)
        # Branch-free from here on: the noisy points are random, so branches would mostly mispredict.
        beta = fast_atan2(y, x) if y != 0.0 else 0.0
        keep = (z > drop_z) and (edges[0] <= beta) and (beta < edges[n])
        j = min(n - 1, max(0, int(math.floor((beta - edges[1]) / width)) + 1))
        j = j - 1 if beta < edges[j] else j
        j = min(j + 1, n - 1) if beta >= edges[j + 1] else j
        d2 = x * x + y * y + z * z if keep else np.inf
        d2_row[j] = min(d2_row[j], d2)
    for j in range(n):
        row[j] = math.sqrt(d2_row[j])
