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

import numpy as np

from deniednav.denial.pointcloud_reference import check_arguments
from deniednav.jit import kernel
from deniednav.sensors.lidar import fast_atan2
from deniednav.sensors.velodyne import VELODYNE, VelodyneConfig, cast_ranges, gap_edges, scan_tables
from deniednav.sensors.velodyne import sectors_from_ranges
from deniednav.sim.geometry import Geometry
from deniednav.sim.rng import normal, uniform

__all__ = ["perturb_lidar_gaussian"]

THIN_BELOW = 0.25
"""Points are thinned once the candidate probability ``m`` is below this (else drawn one by one) [-]."""

_ORDER_STRIDE = 1213
"""The points are visited in the order ``k * stride mod P`` (a prime not dividing P = 5760): early points spread
over every azimuth, so the readings of all sectors fall together."""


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
    edges = gap_edges(config.n_sectors, config.gap_margin)
    noisy = np.empty((rows.size, config.n_sectors), dtype=np.float64)
    bins = (edges, config.drop_z_below, config.sector_max)
    _noisy_rows(poses, rows, stds, stream, geometry.boxes, geometry.circles, rays, mount, bins, noisy)
    out[rows] = noisy
    return out


@kernel()
def _noisy_rows(poses, rows, stds, stream, boxes, circles, rays, mount, bins, out):
    edges, drop_z, sector_max = bins
    n_az, n_el = rays.azimuth.shape[0], rays.tan_elevation.shape[0]
    best = np.empty((n_az, n_el))
    dir_x = np.empty(n_az)
    dir_y = np.empty(n_az)
    d2 = np.empty(edges.shape[0] - 1)
    vol = np.empty(edges.shape[0] - 1)
    for r in range(rows.shape[0]):
        i = rows[r]
        cast_ranges(poses[i], boxes, circles, rays, mount, best, dir_x, dir_y)
        if stds[r] > 0.0:
            _noisy_row(best, rays, stream, i, stds[r], bins, d2, vol, out[r])
        else:
            sectors_from_ranges(best, rays, edges, drop_z, sector_max, out[r])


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


@kernel()
def _noisy_row(best, rays, stream, i, s, bins, d2, vol, row):
    edges, drop_z, sector_max = bins
    n = d2.shape[0]
    n_el = best.shape[1]
    n_points = best.shape[0] * n_el
    peak = (2.0 * math.pi * s * s) ** -1.5  # phi(0), the density's maximum
    for j in range(n):
        _set_sector(j, sector_max * sector_max, edges, drop_z, d2, vol)
    k = 0
    while k < n_points:
        m = peak * vol.sum()
        ray = (k * _ORDER_STRIDE) % n_points
        a, e = ray // n_el, ray % n_el
        if m >= THIN_BELOW:
            if best[a, e] < np.inf:
                _direct(best[a, e], a, e, rays, stream, i, s, edges, drop_z, d2, vol)
            k += 1
            continue
        # Skip the points that are not candidates: each is one with probability m, independently.
        gap = math.floor(math.log1p(-uniform(stream, i, 0.0, 1.0)) / math.log1p(-m))
        if gap >= n_points - k:
            break
        k += gap
        ray = (k * _ORDER_STRIDE) % n_points
        a, e = ray // n_el, ray % n_el
        k += 1
        if best[a, e] < np.inf:
            _thinned(best[a, e], a, e, rays, stream, i, s, m / peak, edges, drop_z, d2, vol)
    for j in range(n):
        row[j] = math.sqrt(d2[j])


@kernel(inline=True)
def _direct(sh, a, e, rays, stream, i, s, edges, drop_z, d2, vol):
    """Point (a, e) at horizontal distance sh, noise drawn axis by axis: a partial sum that already reaches the
    largest reading stops the draws (the axes are independent, so skipping them keeps the law)."""
    n = d2.shape[0]
    z = sh * rays.tan_elevation[e] + s * normal(stream, i)
    if not z > drop_z:
        return
    bound = d2.max()
    x = sh * rays.cos_azimuth[a] + s * normal(stream, i)
    if x * x + z * z >= bound:
        return
    y = sh * rays.sin_azimuth[a] + s * normal(stream, i)
    dist2 = x * x + y * y + z * z
    if dist2 >= bound:
        return
    # The reference's binning (beta = acos(x / |(x, y)|) sign(y) = atan2(y, x)), as in its kernel.
    beta = fast_atan2(y, x) if y != 0.0 else 0.0
    if not (edges[0] <= beta < edges[n]):
        return
    j = min(n - 1, max(0, int(math.floor((beta - edges[1]) / (edges[2] - edges[1]))) + 1))
    j = j - 1 if beta < edges[j] else j
    j = min(j + 1, n - 1) if beta >= edges[j + 1] else j
    if dist2 < d2[j]:
        _set_sector(j, dist2, edges, drop_z, d2, vol)


@kernel(inline=True)
def _thinned(sh, a, e, rays, stream, i, s, total, edges, drop_z, d2, vol):
    """A candidate for point (a, e): a position uniform in D (``total`` its volume), kept with probability
    phi(y - p) / phi(0)."""
    n = d2.shape[0]
    pick = uniform(stream, i, 0.0, total)
    j = 0
    while j < n - 1 and pick >= vol[j]:
        pick -= vol[j]
        j += 1
    radius = math.sqrt(d2[j])
    while True:  # uniform in sector j's wedge of the ball, above the z cut
        rho = radius * uniform(stream, i, 0.0, 1.0) ** (1.0 / 3.0)
        cos_polar = uniform(stream, i, -1.0, 1.0)
        z = rho * cos_polar
        if z > drop_z:
            break
    beta = uniform(stream, i, edges[j], edges[j + 1])
    h = rho * math.sqrt(max(0.0, 1.0 - cos_polar * cos_polar))
    x, y = h * math.cos(beta), h * math.sin(beta)
    dx = x - sh * rays.cos_azimuth[a]
    dy = y - sh * rays.sin_azimuth[a]
    dz = z - sh * rays.tan_elevation[e]
    if uniform(stream, i, 0.0, 1.0) < math.exp(-(dx * dx + dy * dy + dz * dz) / (2.0 * s * s)):
        _set_sector(j, x * x + y * y + z * z, edges, drop_z, d2, vol)
