"""The reference Lidar's `gaussian` denial: N(0, std) noise on every point of the Velodyne cloud (SPEC 4.3), fast.

Inside a Lidar denial zone CNG (``mazqtpopx/cranfield-navigation-gym``) adds N(0, 3 m) to x, y and z of every
point of the VLP-16 cloud before ``velodyne_callback`` turns it into sectors: each sector reads the smallest
distance of the noisy points that fall in it (at most ``sector_max``). :func:`perturb_lidar_gaussian` gives
readings with exactly that distribution without drawing the noise of every point, which is what made the effect
cost 30 clean env-steps (:mod:`deniednav.denial.pointcloud_reference` is the kernel that draws all of it).

The method. A noisy point ``y = p + e`` (``e`` ~ N(0, s^2 I)) changes the readings only if it lands in the region
``D`` of the points that would lower a sector: in sector j's wedge of directions, above the z cut, nearer than
sector j's current reading ``r_j``. ``D`` shrinks as the readings fall, and the points can be taken in any order
(the readings are minima). While ``D`` is large every point is drawn (``_direct``); once the noise density's
peak ``phi(0) = (2 pi s^2)^(-3/2)`` times ``|D|`` is small, each point is *thinned* (``_thinned``): it is a
candidate with probability ``m = phi(0) |D|`` (the gaps between candidates are geometric, so the points between
cost nothing), a candidate's noisy position is drawn uniform in ``D``, and it is kept with probability
``phi(y - p) / phi(0)``. A kept candidate then has exactly the law of ``y`` restricted to ``D``, for every point:
the readings have the reference's distribution, from different draws of the same stream.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from deniednav.denial.pointcloud_reference import check_arguments
from deniednav.jit import kernel
from deniednav.sensors.lidar import fast_atan2
from deniednav.sensors.velodyne import (
    VELODYNE,
    Mount,
    RayTables,
    VelodyneConfig,
    gap_edges,
    scan_tables,
    sectors_from_ranges,
)
from deniednav.sensors.velodyne_azimuths import Beams, beam_tables, begin_scan, cast_azimuth
from deniednav.sim.geometry import Geometry
from deniednav.sim.rng import normal_inlined as normal
from deniednav.sim.rng import uniform_inlined as uniform

__all__ = ["perturb_lidar_gaussian"]

THIN_BELOW = 0.5
"""Points are thinned once the candidate probability ``m`` is below this (else drawn one by one) [-]."""

_AZIMUTH_STRIDE = 97
"""The azimuths are visited in the order ``k * stride mod A`` (a prime not dividing A = 360): early points spread
over every direction, so the readings of all sectors fall together."""


def perturb_lidar_gaussian(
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
    the velodyne point cloud of ``poses[i]`` with independent N(0, std) noise on x, y, z of every returned point:
    the distribution of :func:`~deniednav.denial.pointcloud_reference.perturb_lidar_gaussian_reference`, drawn
    from ``stream[i]`` alone (env i's sensor stream of :mod:`deniednav.sim.rng`; never global state) but not the
    same draws (see the module's docstring). The point cloud is computed only for the rows inside a zone, and
    only their streams advance. The dtype of ``sectors`` is kept. With ``severity`` (N,), row i's noise is
    N(0, std x severity[i]) (a zone that falls off from its centre); a zero std gives the clean sectors and draws
    nothing.
    """
    sectors, poses, inside = check_arguments(sectors, poses, inside, stream, std, config)
    out = np.array(sectors, copy=True)
    rows = np.flatnonzero(inside)
    if rows.size == 0:
        return out
    stds = np.full(rows.size, float(std)) if severity is None else std * np.asarray(severity, np.float64)[rows]
    rays, mount = scan_tables(config)
    noisy = np.empty((rows.size, config.n_sectors), dtype=np.float64)
    bins = (gap_edges(config.n_sectors, config.gap_margin), config.drop_z_below, config.sector_max)
    geo = (geometry.boxes, geometry.circles)
    _noisy_rows(
        poses,
        rows,
        stds,
        stream,
        geo,
        rays,
        mount,
        bins,
        _wedges(config.n_sectors, config.gap_margin),
        _order(config),
        noisy,
    )
    out[rows] = noisy
    return out


class Scan(NamedTuple):
    """A scan cast one azimuth at a time (:mod:`deniednav.sensors.velodyne_azimuths`), and its scratch arrays."""

    boxes: np.ndarray
    circles: np.ndarray
    rays: RayTables
    mount: Mount
    beams: Beams
    frames: np.ndarray
    """(O, 3) the obstacles' frames of :func:`begin_scan`."""
    spans: np.ndarray
    """(O, 4) their shadows' azimuth index spans."""
    ranges: np.ndarray
    """(A, E) horizontal range of each return, inf for none; valid where ``cast`` [m]."""
    cast: np.ndarray
    """(A,) whether the azimuth's ranges are cast for the current pose."""


@lru_cache(maxsize=8)
def _wedges(n_sectors: int, margin: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per sector: cos and sin of its bisector's direction, tan and sin of its half-angle."""
    edges = gap_edges(n_sectors, margin)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
    return np.cos(mid), np.sin(mid), np.tan(half), np.sin(half)


@lru_cache(maxsize=8)
def _order(config: VelodyneConfig) -> tuple[np.ndarray, np.ndarray]:
    """The order the points are visited in: point k is beam ``k % E`` of azimuth ``(k // E) * stride % A`` (early
    points spread over every direction, so all sectors fall together; a scan's beams are cast together)."""
    k = np.arange(config.n_points)
    azimuth = (k // config.n_beams) * _AZIMUTH_STRIDE % config.n_azimuth
    beam = k % config.n_beams
    for table in (azimuth, beam):
        table.flags.writeable = False
    return azimuth, beam


@kernel()
def _noisy_rows(poses, rows, stds, stream, geo, rays, mount, bins, wedges, order, out):
    edges, drop_z, sector_max = bins
    boxes, circles = geo
    n_obstacles, n_az, n_el = boxes.shape[0] + circles.shape[0], rays.azimuth.shape[0], rays.tan_elevation.shape[0]
    beams = beam_tables(boxes, circles, rays, mount)
    frames = np.zeros((n_obstacles, 3))
    spans = np.zeros((n_obstacles, 4), dtype=np.int64)
    scan = Scan(boxes, circles, rays, mount, beams, frames, spans, np.empty((n_az, n_el)), np.zeros(n_az, np.bool_))
    d2 = np.empty(edges.shape[0] - 1)
    vol = np.empty(edges.shape[0] - 1)
    for r in range(rows.shape[0]):
        i = rows[r]
        heading = begin_scan(poses[i], scan.boxes, scan.circles, scan.rays, scan.mount, scan.frames, scan.spans)
        scan.cast[:] = False
        if stds[r] > 0.0:
            _noisy_row(scan, heading, order, stream, i, stds[r], bins, wedges, d2, vol, out[r])
        else:
            for a in range(scan.cast.shape[0]):
                _range(scan, heading, a, 0)
            sectors_from_ranges(scan.ranges, scan.rays, edges, drop_z, sector_max, out[r])


@kernel(inline=True)
def _range(scan, heading, a, e):
    """The horizontal range of beam e of azimuth a, its azimuth cast on first use."""
    if not scan.cast[a]:
        cast_azimuth(a, heading, scan.boxes, scan.circles, scan.rays, scan.beams, scan.frames, scan.spans, scan.ranges)
        scan.cast[a] = True
    return scan.ranges[a, e]


@kernel(inline=True)
def _cap_volume(r, c):
    """Volume of the part of the ball of radius r (about the origin) above the plane z = c."""
    if c <= -r:
        return 4.0 / 3.0 * math.pi * r * r * r
    if c >= r:
        return 0.0
    h = r - c
    return math.pi * h * h * (3.0 * r - h) / 3.0


@kernel(inline=True)
def _set_sector(j, value2, edges, drop_z, d2, vol):
    """Sector j now reads sqrt(value2): its squared reading and the volume of its part of D."""
    d2[j] = value2
    vol[j] = (edges[j + 1] - edges[j]) / (2.0 * math.pi) * _cap_volume(math.sqrt(value2), drop_z)


@kernel(inline=True)
def _noisy_row(scan, heading, order, stream, i, s, bins, wedges, d2, vol, row):
    edges, drop_z, sector_max = bins
    rays = scan.rays
    n_points = order[0].shape[0]
    peak = (2.0 * math.pi * s * s) ** -1.5  # phi(0), the density's maximum
    for j in range(d2.shape[0]):
        _set_sector(j, sector_max * sector_max, edges, drop_z, d2, vol)
    total = vol.sum()
    k = 0
    while k < n_points and peak * total >= THIN_BELOW:  # drawn one by one
        a, e = order[0][k], order[1][k]
        sh = _range(scan, heading, a, e)
        k += 1
        if sh < np.inf and _direct(sh, a, e, rays, stream, i, s, edges, drop_z, d2, vol):
            total = vol.sum()
    log_q = math.log(1.0 - peak * total)
    while True:  # thinned: each point is a candidate with probability m, independently
        gap = math.floor(math.log(1.0 - uniform(stream, i, 0.0, 1.0)) / log_q)
        if gap >= n_points - k:
            break
        k += gap
        a, e = order[0][k], order[1][k]
        k += 1
        sh = _range(scan, heading, a, e)
        if sh < np.inf and _thinned(sh, a, e, rays, stream, i, s, total, bins, wedges, d2, vol):
            total = vol.sum()
            log_q = math.log(1.0 - peak * total)
    for j in range(d2.shape[0]):
        row[j] = math.sqrt(d2[j])


@kernel(inline=True)
def _direct(sh, a, e, rays, stream, i, s, edges, drop_z, d2, vol):
    """Point (a, e) at horizontal distance sh with its noise drawn, binned as the reference does. True if it lowered
    a sector."""
    n = d2.shape[0]
    x = sh * rays.cos_azimuth[a] + s * normal(stream, i)
    y = sh * rays.sin_azimuth[a] + s * normal(stream, i)
    z = sh * rays.tan_elevation[e] + s * normal(stream, i)
    # Branch-free binning (beta = acos(x / |(x, y)|) sign(y) = atan2(y, x), as in the reference's kernel): these
    # tests do not predict, and testing a partial sum to skip a draw costs more than the draw.
    beta = fast_atan2(y, x) if y != 0.0 else 0.0
    keep = (z > drop_z) & (edges[0] <= beta) & (beta < edges[n])
    j = min(n - 1, max(0, int(math.floor((beta - edges[1]) / (edges[2] - edges[1]))) + 1))
    j = j - 1 if beta < edges[j] else j
    j = min(j + 1, n - 1) if beta >= edges[j + 1] else j
    dist2 = x * x + y * y + z * z
    if keep & (dist2 < d2[j]):
        _set_sector(j, dist2, edges, drop_z, d2, vol)
        return True
    return False


@kernel(inline=True)
def _thinned(sh, a, e, rays, stream, i, s, total, bins, wedges, d2, vol):
    """A candidate for point (a, e): a position uniform in D (``total`` its volume), kept with probability
    phi(y - p) / phi(0). True if kept (it lowers a sector)."""
    edges, drop_z = bins[0], bins[1]
    n = d2.shape[0]
    pick = uniform(stream, i, 0.0, total)
    j = 0
    while j < n - 1 and pick >= vol[j]:
        pick -= vol[j]
        j += 1
    radius2 = d2[j]
    radius = math.sqrt(radius2)
    cos_mid, sin_mid, tan_half = wedges[0][j], wedges[1][j], wedges[2][j]
    v_max = radius * wedges[3][j]
    z_lo = max(drop_z, -radius)
    while True:  # uniform in sector j's wedge of the ball above the z cut, by rejection from its bounding box
        u = uniform(stream, i, 0.0, radius)  # along the wedge's bisector
        v = uniform(stream, i, -v_max, v_max)  # across it
        z = uniform(stream, i, z_lo, radius)
        if abs(v) <= u * tan_half and u * u + v * v + z * z < radius2 and z > drop_z:
            break
    x, y = u * cos_mid - v * sin_mid, u * sin_mid + v * cos_mid
    dx = x - sh * rays.cos_azimuth[a]
    dy = y - sh * rays.sin_azimuth[a]
    dz = z - sh * rays.tan_elevation[e]
    t = (dx * dx + dy * dy + dz * dz) / (2.0 * s * s)
    w = uniform(stream, i, 0.0, 1.0)
    # Kept with probability exp(-t): 1 - t <= exp(-t) <= 1 / (1 + t) decide most candidates without the exp.
    if w < 1.0 - t or (w * (1.0 + t) < 1.0 and w < math.exp(-t)):
        _set_sector(j, x * x + y * y + z * z, edges, drop_z, d2, vol)
        return True
    return False
