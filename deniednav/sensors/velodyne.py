"""The reference Lidar's sensor: a simulated 16-beam Velodyne point cloud and its 20 gap sectors.

The reference (CIM ``reiniscimurs/DRL-robot-navigation``, CNG ``mazqtpopx/cranfield-navigation-gym``) mounts a
Gazebo VLP-16 (``velodyne_description/urdf/VLP-16.urdf.xacro``, instantiated in
``multi_robot_scenario/xacro/p3dx/pioneer3dx.xacro`` with ``samples=360 min_angle=-1.57 max_angle=1.57
min_range=0.1`` at ``xyz="0.125 0 0.25"`` plus the 0.0377 m scan joint) and turns its cloud into 20 sectors in
``velodyne_callback``. This module reproduces the chain from simulated points; the `gaussian` denial that adds
noise to the cloud inside a Lidar zone is :mod:`deniednav.denial.pointcloud`.

* :func:`velodyne_points`: the cloud of one scan per pose, in the sensor frame, one row per ray.
* :func:`sectors_from_points`: the reference callback.

Rays follow the Gazebo ray sensor: ``n_azimuth`` yaw samples from ``min_azimuth`` to ``max_azimuth`` inclusive,
``n_beams`` elevations from ``min_elevation`` to ``max_elevation`` inclusive; a ray returns the first surface it
enters (floor plane, side / top / bottom face of an extruded box or cylinder) strictly between ``min_range`` and
``max_range`` (the plugin's band filter), and nothing otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from deniednav.jit import kernel
from deniednav.sim.geometry import Geometry
from deniednav.validation import is_number

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class VelodyneConfig:
    """The simulated VLP-16 and the reference sectoring of its cloud (defaults: the reference values)."""

    n_beams: int = 16
    """Number of vertical beams (lasers), evenly spaced over the elevation range [-]."""
    min_elevation: float = math.radians(-15.0)
    """Elevation of the lowest beam, positive up [rad]."""
    max_elevation: float = math.radians(15.0)
    """Elevation of the highest beam [rad]."""
    n_azimuth: int = 360
    """Horizontal samples per beam, evenly spaced over the azimuth range, both ends included [-]."""
    min_azimuth: float = -1.57
    """Azimuth of the rightmost sample, positive left (the reference xacro's ``min_angle``) [rad]."""
    max_azimuth: float = 1.57
    """Azimuth of the leftmost sample (the reference xacro's ``max_angle``) [rad]."""
    min_range: float = 0.3
    """A ray sees only surfaces farther than this (Gazebo ray start 0.3 m; plugin ``min_range`` 0.1) [m]."""
    max_range: float = 130.0
    """A ray that hits nothing nearer than this returns no point (plugin ``max_range``) [m]."""
    mount_offset: float = 0.125
    """Sensor origin ahead of the robot reference point (SPEC 3.1) [m]."""
    mount_height: float = 0.288
    """Sensor origin above the floor (SPEC 3.1) [m]."""
    drop_z_below: float = -0.2
    """Points with z at or below this in the sensor frame are ignored by the sectoring [m]."""
    n_sectors: int = 20
    """Gap sectors over the front 180 deg, index 0 rightmost [-]."""
    sector_max: float = 10.0
    """Every sector starts at this reading and takes the minimum point distance [m]."""
    gap_margin: float = 0.03
    """Widening of the first gap to the right and of the last gap to the left [rad]."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type == "int" and not _is_integer(value):
                raise ValueError(f"VelodyneConfig.{f.name}={value!r}: must be an integer")
            if not is_number(value):
                raise ValueError(f"VelodyneConfig.{f.name}={value!r}: must be a finite number")
        for name in ("n_beams", "n_azimuth", "n_sectors"):
            if getattr(self, name) < 1:
                raise ValueError(f"VelodyneConfig.{name}={getattr(self, name)!r}: must be >= 1")
        half = math.pi / 2
        if not (-half < self.min_elevation <= self.max_elevation < half):
            raise ValueError(
                f"VelodyneConfig.min_elevation={self.min_elevation!r}, max_elevation={self.max_elevation!r}: "
                "need -pi/2 < min_elevation <= max_elevation < pi/2 [rad]"
            )
        if not (-math.pi <= self.min_azimuth <= self.max_azimuth <= math.pi):
            raise ValueError(
                f"VelodyneConfig.min_azimuth={self.min_azimuth!r}, max_azimuth={self.max_azimuth!r}: "
                "need -pi <= min_azimuth <= max_azimuth <= pi [rad]"
            )
        if not (0.0 <= self.min_range < self.max_range):
            raise ValueError(
                f"VelodyneConfig.min_range={self.min_range!r}, max_range={self.max_range!r}: "
                "need 0 <= min_range < max_range [m]"
            )
        if self.mount_height <= 0.0:
            raise ValueError(f"VelodyneConfig.mount_height={self.mount_height!r}: must be > 0 (above the floor) [m]")
        if self.sector_max <= 0.0:
            raise ValueError(f"VelodyneConfig.sector_max={self.sector_max!r}: must be > 0 [m]")
        if self.gap_margin < 0.0:
            raise ValueError(f"VelodyneConfig.gap_margin={self.gap_margin!r}: must be >= 0 [rad]")

    @property
    def n_points(self) -> int:
        """Rays per scan, ``n_beams * n_azimuth`` (the P of the point arrays)."""
        return self.n_beams * self.n_azimuth


def _is_integer(value: object) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


VELODYNE = VelodyneConfig()
"""The reference sensor."""


class RayTables(NamedTuple):
    """The rays of one scan, as the Gazebo sensor spaces them (read-only arrays)."""

    azimuth: np.ndarray
    """Azimuths (A,) [rad]."""
    cos_azimuth: np.ndarray
    sin_azimuth: np.ndarray
    tan_elevation: np.ndarray
    """tan of the beam elevations (E,)."""
    cos_elevation: np.ndarray


class Scan(NamedTuple):
    """One scan in progress, as the per-obstacle kernels update it."""

    x: float
    """Sensor origin, world frame [m]."""
    y: float
    yaw: float
    """Heading [rad]."""
    height: float
    """Sensor height above the floor [m]."""
    azimuth: np.ndarray
    """Azimuths relative to the heading (A,) [rad]."""
    dir_x: np.ndarray
    """World-frame unit direction of each azimuth (A,)."""
    dir_y: np.ndarray
    tan_elevation: np.ndarray
    """tan of the beam elevations (E,)."""
    s_lo: np.ndarray
    """Per beam, the nearest horizontal distance a return may have (E,) [m]."""
    best: np.ndarray
    """Nearest horizontal distance hit so far per azimuth and beam (A, E) [m]."""


class Mount(NamedTuple):
    """Where the sensor sits and the band of ranges it returns [m]."""

    offset: float
    height: float
    min_range: float
    max_range: float


@lru_cache(maxsize=16)
def _ray_tables(config: VelodyneConfig) -> RayTables:
    az = _spaced(config.min_azimuth, config.max_azimuth, config.n_azimuth)
    el = _spaced(config.min_elevation, config.max_elevation, config.n_beams)
    tables = RayTables(az, np.cos(az), np.sin(az), np.tan(el), np.cos(el))
    for t in tables:
        t.flags.writeable = False
    return tables


def _spaced(lo: float, hi: float, n: int) -> np.ndarray:
    # Gazebo: angle_i = i * (hi - lo) / (n - 1) + lo, or lo alone when n == 1.
    if n == 1:
        return np.array([lo])
    return np.arange(n) * (hi - lo) / (n - 1) + lo


@lru_cache(maxsize=16)
def gap_edges(n_sectors: int = 20, margin: float = 0.03) -> np.ndarray:
    """The reference sector edges (n_sectors + 1,) [rad]: sector j is ``edges[j] <= beta < edges[j + 1]``.

    Built exactly as CNG ``ROSInterface.__init_lidar``: ``[-pi/2 - margin, -pi/2 + pi/n]``, then steps of ``pi/n``
    accumulated from the previous edge, the last edge widened by ``margin``.
    """
    gaps = [[-np.pi / 2 - margin, -np.pi / 2 + np.pi / n_sectors]]
    for m in range(n_sectors - 1):
        gaps.append([gaps[m][1], gaps[m][1] + np.pi / n_sectors])
    gaps[-1][-1] += margin
    edges = np.array([gaps[0][0]] + [g[1] for g in gaps], dtype=np.float64)
    edges.flags.writeable = False
    return edges


def scan_tables(config: VelodyneConfig) -> tuple[RayTables, Mount]:
    """The ray tables and the mount of ``config``, as :func:`cast_ranges` takes them."""
    return _ray_tables(config), Mount(config.mount_offset, config.mount_height, config.min_range, config.max_range)


def velodyne_points(geometry: Geometry, poses: np.ndarray, config: VelodyneConfig) -> np.ndarray:
    """One scan per pose, as the Gazebo VLP-16 plugin would return it.

    ``poses`` (K, 3) float64 ``x, y, yaw`` of the robot reference point [m, m, rad] -> (K, P, 3) float64 points in
    the SENSOR frame (x forward, y left, z up) [m], ``P = n_beams * n_azimuth``, ordered like the plugin's cloud
    (row ``azimuth_index * n_beams + beam_index``). A ray that returns nothing gives a row of NaN.
    """
    poses = np.ascontiguousarray(poses, dtype=np.float64)
    if poses.ndim != 2 or poses.shape[1] != 3:
        raise ValueError(f"poses must have shape (K, 3) (x, y, yaw), got {poses.shape}")
    out = np.empty((poses.shape[0], config.n_points, 3), dtype=np.float64)
    rays, mount = scan_tables(config)
    _cast_scans(poses, geometry.boxes, geometry.circles, rays, mount, out)
    return out


def sectors_from_points(points: np.ndarray, config: VelodyneConfig) -> np.ndarray:
    """The reference ``velodyne_callback``: (K, P, 3) sensor-frame points -> (K, n_sectors) float64 sectors [m].

    Points with ``z <= drop_z_below`` are dropped; ``beta = acos(x / sqrt(x^2 + y^2)) * sign(y)`` picks the gap,
    ``sqrt(x^2 + y^2 + z^2)`` is the distance; each sector starts at ``sector_max`` and keeps the minimum. Points
    outside every gap and NaN rows are ignored.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    if points.ndim != 3 or points.shape[2] != 3:
        raise ValueError(f"points must have shape (K, P, 3), got {points.shape}")
    out = np.empty((points.shape[0], config.n_sectors), dtype=np.float64)
    edges = gap_edges(config.n_sectors, config.gap_margin)
    for k in range(points.shape[0]):
        _sector_row(points[k], edges, config.drop_z_below, config.sector_max, out[k])
    return out


# ---------------------------------------------------------------------------------------------------------------
# Kernels. Per pose: obstacles outer, the azimuths inside each obstacle's angular shadow next, beams inner; the
# horizontal (2-D) entry / exit along an azimuth is shared by all beams, each beam only intersects the height range.
# Distances along a ray are kept as horizontal distances s (3-D distance t = s / cos(elevation)).


@kernel()
def _cast_scans(poses, boxes, circles, rays, mount, out):
    cos_az, sin_az, tan_el = rays.cos_azimuth, rays.sin_azimuth, rays.tan_elevation
    n_az, n_el = cos_az.shape[0], tan_el.shape[0]
    best = np.empty((n_az, n_el))
    dir_x = np.empty(n_az)
    dir_y = np.empty(n_az)
    for k in range(poses.shape[0]):
        cast_ranges(poses[k], boxes, circles, rays, mount, best, dir_x, dir_y)
        for a in range(n_az):
            for e in range(n_el):
                p = a * n_el + e
                s = best[a, e]
                if s < np.inf:
                    out[k, p, 0] = s * cos_az[a]
                    out[k, p, 1] = s * sin_az[a]
                    out[k, p, 2] = s * tan_el[e]
                else:
                    out[k, p, 0] = np.nan
                    out[k, p, 1] = np.nan
                    out[k, p, 2] = np.nan


@kernel()
def cast_ranges(pose, boxes, circles, rays, mount, best, dir_x, dir_y):
    """One scan from ``pose`` (x, y, yaw): ``best[a, e]`` (A, E) the horizontal distance of the return of azimuth a,
    beam e [m], inf where the ray returns nothing (its point is ``best * (cos_az, sin_az, tan_el)``). ``dir_x``,
    ``dir_y`` (A,) are scratch."""
    az, tan_el, cos_el = rays.azimuth, rays.tan_elevation, rays.cos_elevation
    offset, height, rmin, rmax = mount.offset, mount.height, mount.min_range, mount.max_range
    n_az, n_el = az.shape[0], tan_el.shape[0]
    s_lo = rmin * cos_el
    s_hi = rmax * cos_el
    x, y, yaw = pose[0], pose[1], pose[2]
    cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
    ox, oy = x + offset * cos_yaw, y + offset * sin_yaw
    floor = floor_ranges(tan_el, s_lo, height)  # the same for every azimuth
    for a in range(n_az):  # cos and sin of yaw + azimuth by the angle-sum formulas
        dir_x[a] = cos_yaw * rays.cos_azimuth[a] - sin_yaw * rays.sin_azimuth[a]
        dir_y[a] = sin_yaw * rays.cos_azimuth[a] + cos_yaw * rays.sin_azimuth[a]
        for e in range(n_el):
            best[a, e] = floor[e]
    scan = Scan(ox, oy, yaw, height, az, dir_x, dir_y, tan_el, s_lo, best)
    for b in range(boxes.shape[0]):
        _box_hits(boxes[b], scan)
    for c in range(circles.shape[0]):
        _circle_hits(circles[c], scan)
    for a in range(n_az):
        for e in range(n_el):
            if not best[a, e] < s_hi[e]:
                best[a, e] = np.inf


@kernel()
def floor_ranges(tan_el, s_lo, height):
    """Per beam, the horizontal distance of the floor's return [m], inf where the beam does not reach the floor
    beyond its nearest range ``s_lo``."""
    floor = np.empty(tan_el.shape[0])
    for e in range(tan_el.shape[0]):
        s_floor = height / -tan_el[e] if tan_el[e] < 0.0 else np.inf
        floor[e] = s_floor if s_floor > s_lo[e] else np.inf
    return floor


@kernel()
def _height_window(z0, z1, height, tan_el):
    """Per beam, the horizontal distances [lo, hi] over which the ray is inside the height range [z0, z1]."""
    n_el = tan_el.shape[0]
    lo = np.empty(n_el)
    hi = np.empty(n_el)
    for e in range(n_el):
        t = tan_el[e]
        if t > 0.0:
            lo[e], hi[e] = (z0 - height) / t, (z1 - height) / t
        elif t < 0.0:
            lo[e], hi[e] = (z1 - height) / t, (z0 - height) / t
        elif z0 <= height <= z1:
            lo[e], hi[e] = -np.inf, np.inf
        else:
            lo[e], hi[e] = np.inf, -np.inf
    return lo, hi


@kernel(inline=True)
def _azimuth_range(lo, width, az, full):
    """Index range [i0, i1) of the azimuths (plus one either side) inside [lo, lo + width] [rad]."""
    n_az = az.shape[0]
    if full or n_az == 1:
        return 0, n_az
    step = (az[n_az - 1] - az[0]) / (n_az - 1)
    i0 = max(0, math.floor((lo - az[0]) / step))
    i1 = min(n_az, math.floor((lo + width - az[0]) / step) + 2)
    return i0, max(i0, i1)


@kernel(inline=True)
def _wrap(angle):
    return angle - _TWO_PI * math.floor((angle + math.pi) / _TWO_PI)


@kernel(inline=True)
def _update_beams(s_in, s_out, a, z_lo, z_hi, s_lo, best):
    for e in range(best.shape[1]):  # branch-free: the beams' tests do not predict
        enter = max(s_in, z_lo[e])
        ok = (enter <= min(s_out, z_hi[e])) & (enter > s_lo[e])
        best[a, e] = min(best[a, e], enter if ok else np.inf)


@kernel()
def _box_hits(box, scan):
    ox, oy, yaw, height, az, dir_x, dir_y = scan.x, scan.y, scan.yaw, scan.height, scan.azimuth, scan.dir_x, scan.dir_y
    tan_el, s_lo, best = scan.tan_elevation, scan.s_lo, scan.best
    cx, cy, c, s, hl, ht, z0, z1 = box[0], box[1], box[2], box[3], box[4], box[5], box[6], box[7]
    z_lo, z_hi = _height_window(z0, z1, height, tan_el)
    lx, ly = (ox - cx) * c + (oy - cy) * s, -(ox - cx) * s + (oy - cy) * c  # origin in the box frame
    full = abs(lx) <= hl and abs(ly) <= ht
    phi_c = math.atan2(cy - oy, cx - ox)
    d_min, d_max = 0.0, 0.0  # the footprint's angular shadow, spanned by its corners (it holds the centre)
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            px, py = cx + c * hl * sx - s * ht * sy, cy + s * hl * sx + c * ht * sy
            d = _wrap(math.atan2(py - oy, px - ox) - phi_c)
            d_min, d_max = min(d_min, d), max(d_max, d)
    lo = _wrap(phi_c + d_min - yaw)
    for shift in (0.0, -_TWO_PI):  # lo is in [-pi, pi): the shadow, or its copy one turn lower, meets the grid
        i0, i1 = _azimuth_range(lo + shift, d_max - d_min, az, full)
        for a in range(i0, i1):
            dx, dy = dir_x[a] * c + dir_y[a] * s, -dir_x[a] * s + dir_y[a] * c
            s_in, s_out = _slab(lx, dx, hl, -np.inf, np.inf)
            s_in, s_out = _slab(ly, dy, ht, s_in, s_out)
            if s_in <= s_out:
                _update_beams(s_in, s_out, a, z_lo, z_hi, s_lo, best)
        if full:
            break


@kernel(inline=True)
def _slab(p0, d, half, s_in, s_out):
    """Narrow [s_in, s_out] to where p0 + s * d lies in [-half, half]."""
    if d == 0.0:
        return (s_in, s_out) if abs(p0) <= half else (np.inf, -np.inf)
    t1, t2 = (-half - p0) / d, (half - p0) / d
    return max(s_in, min(t1, t2)), min(s_out, max(t1, t2))


@kernel()
def _circle_hits(circle, scan):
    ox, oy, yaw, height, az, dir_x, dir_y = scan.x, scan.y, scan.yaw, scan.height, scan.azimuth, scan.dir_x, scan.dir_y
    tan_el, s_lo, best = scan.tan_elevation, scan.s_lo, scan.best
    cx, cy, r, z0, z1 = circle[0], circle[1], circle[2], circle[3], circle[4]
    z_lo, z_hi = _height_window(z0, z1, height, tan_el)
    qx, qy = ox - cx, oy - cy
    q2 = qx * qx + qy * qy
    full = q2 <= r * r
    half = 0.0 if full else math.asin(r / math.sqrt(q2))
    lo = _wrap(math.atan2(-qy, -qx) - half - yaw)
    for shift in (0.0, -_TWO_PI):
        i0, i1 = _azimuth_range(lo + shift, 2.0 * half, az, full)
        for a in range(i0, i1):
            b = dir_x[a] * qx + dir_y[a] * qy
            disc = b * b - (q2 - r * r)
            if disc >= 0.0:
                root = math.sqrt(disc)
                _update_beams(-b - root, -b + root, a, z_lo, z_hi, s_lo, best)
        if full:
            break


@kernel(inline=True)
def _sector_of(beta, edges):
    """Index j with edges[j] <= beta < edges[j + 1], or -1 (the reference's linear scan, as a guess + fix-up)."""
    n = edges.shape[0] - 1
    width = edges[2] - edges[1] if n > 1 else 1.0
    guess = (beta - edges[1]) / width + 1.0
    j = min(n - 1, math.floor(guess)) if guess >= 0.0 else 0  # NaN -> 0, then fails the final test
    while j > 0 and beta < edges[j]:
        j -= 1
    while j < n - 1 and beta >= edges[j + 1]:
        j += 1
    if edges[j] <= beta < edges[j + 1]:
        return j
    return -1


@kernel(inline=True)
def _add_point(x, y, z, edges, drop_z, c_min, d2_max, row):
    """The reference's per-point step; cheap tests first skip points that cannot change the row (same result)."""
    if not (z > drop_z):
        return
    rho2 = x * x + y * y
    d2 = rho2 + z * z
    if d2 > d2_max:  # farther than sector_max: min() would keep the row as is
        return
    c = x / math.sqrt(rho2)
    if not (c >= c_min or y == 0.0):  # |beta| beyond every gap (y == 0 gives beta = 0 in the reference); or NaN
        return
    sign = 1.0 if y > 0.0 else (-1.0 if y < 0.0 else 0.0)
    j = _sector_of(math.acos(c) * sign, edges)
    if j >= 0:
        row[j] = min(row[j], math.sqrt(d2))


@kernel()
def _skip_bounds(edges, sector_max):
    # Conservative by a hair, so the skipped points are exactly those the full test would ignore.
    widest = max(-edges[0], edges[-1])
    c_min = math.cos(widest) - 1e-9 if widest < math.pi else -2.0
    return c_min, sector_max * sector_max * (1.0 + 1e-12)


@kernel()
def _sector_row(points, edges, drop_z, sector_max, row):
    c_min, d2_max = _skip_bounds(edges, sector_max)
    row[:] = sector_max
    for p in range(points.shape[0]):
        _add_point(points[p, 0], points[p, 1], points[p, 2], edges, drop_z, c_min, d2_max, row)


@kernel()
def sectors_from_ranges(best, rays, edges, drop_z, sector_max, row):
    """The reference callback on one scan of :func:`cast_ranges` (``best`` (A, E)), into ``row`` (n_sectors,): the
    same numbers as :func:`sectors_from_points` on the scan's points."""
    cos_az, sin_az, tan_el = rays.cos_azimuth, rays.sin_azimuth, rays.tan_elevation
    c_min, d2_max = _skip_bounds(edges, sector_max)
    row[:] = sector_max
    for a in range(best.shape[0]):
        for e in range(best.shape[1]):
            s = best[a, e]
            if s < np.inf:
                _add_point(s * cos_az[a], s * sin_az[a], s * tan_el[e], edges, drop_z, c_min, d2_max, row)
