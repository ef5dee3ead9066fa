"""The 2-D Lidar: rays cast at the sensor's height, binned into minimum-range sectors (SPEC 3.1).

The caster loops over obstacles (outer) and only the rays inside each obstacle's angular interval (inner),
after culling the box edges that face away from the sensor, so its cost grows with what is in view rather
than with rays x obstacles. It sees only the obstacles given to it: pass ``geometry.at_height(height)``.

What this 2-D cast leaves out, compared with the reference 16-beam Velodyne: the upper beams see the table
top (z 0.985 to 1.015 m) from about 2.7 m away, and the lower beams see the floor; neither appears in a cast
at the sensor's height. The reference's sectoring drops floor points, and the table top is seen in the
reference only from a distance, so clean readings agree except for sectors that would contain the table top.
Inside a Lidar denial zone the `gaussian` effect rebuilds the reading from the full 3-D point cloud.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from deniednav.jit import kernel
from deniednav.sim.geometry import Geometry
from deniednav.sim.rng import fill_normal


@dataclass(frozen=True)
class LidarConfig:
    """The Lidar's mounting and resolution."""

    n_rays: int = 360
    """Rays over the field of view, a multiple of ``n_sectors``."""
    n_sectors: int = 20
    """Minimum-range sectors the rays are binned into; index 0 is the rightmost."""
    fov: float = math.pi
    """Field of view, centred on the heading [rad]."""
    max_range: float = 10.0
    """Reading when nothing is hit [m]."""
    mount_offset: float = 0.125
    """Sensor origin ahead of the reference point [m]."""
    height: float = 0.288
    """Sensor height: only obstacles whose height range covers it are hit [m]."""

    def __post_init__(self) -> None:
        if self.n_sectors < 1 or self.n_rays < self.n_sectors or self.n_rays % self.n_sectors:
            raise ValueError(
                f"n_rays must be a positive multiple of n_sectors, got n_rays={self.n_rays}, n_sectors={self.n_sectors}"
            )
        if not (0 < self.fov <= 2 * math.pi):
            raise ValueError(f"fov must be in (0, 2*pi] rad, got {self.fov}")
        if not self.max_range > 0:
            raise ValueError(f"max_range must be > 0 m, got {self.max_range}")

    def ray_angles(self) -> np.ndarray:
        """Ray directions relative to the heading [rad], from right (negative) to left."""
        step = self.fov / self.n_rays
        return -self.fov / 2 + (np.arange(self.n_rays) + 0.5) * step


def cast_lidar(geometry: Geometry, poses: np.ndarray, config: LidarConfig, out: np.ndarray | None = None) -> np.ndarray:
    """Sector readings for each pose: (N, 3) ``x, y, yaw`` of the reference point -> (N, n_sectors) [m]."""
    if out is None:
        out = np.empty((len(poses), config.n_sectors), dtype=np.float64)
    ray_c, ray_s = _ray_directions(config)
    _cast(
        geometry.segments,
        geometry.circles,
        np.ascontiguousarray(poses, dtype=np.float64),
        ray_c,
        ray_s,
        config.fov,
        config.max_range,
        config.mount_offset,
        out,
    )
    return out


@lru_cache(maxsize=16)
def _ray_directions(config: LidarConfig) -> tuple[np.ndarray, np.ndarray]:
    angles = config.ray_angles()
    return np.cos(angles), np.sin(angles)


@kernel()
def _ray_interval(lo: float, hi: float, fov: float, n: int) -> tuple[int, int]:
    """Indices [i0, i1] of rays whose angle lies in [lo, hi] (angles relative to the heading)."""
    step = fov / n
    i0 = max(int(math.ceil((lo + 0.5 * fov) / step - 0.5)), 0)
    i1 = min(int(math.floor((hi + 0.5 * fov) / step - 0.5)), n - 1)
    return i0, i1


@kernel(fastmath=True)
def fast_atan2(y: float, x: float) -> float:
    """atan2 to within 2e-6 rad (a minimax polynomial), several times cheaper than ``math.atan2``."""
    ax, ay = abs(x), abs(y)
    mx = max(ax, ay)
    a = min(ax, ay) / mx if mx > 0.0 else 0.0
    s = a * a
    r = a * (0.99997726 + s * (-0.33262347 + s * (0.19354346 + s * (-0.11643287 + s * (0.05265332 - s * 0.01172120)))))
    r = 0.5 * math.pi - r if ay > ax else r  # selects, not branches: inputs are often random
    r = math.pi - r if x < 0.0 else r
    return -r if y < 0.0 else r


class Rays(NamedTuple):
    """The Lidar's rays, relative to its heading."""

    cos: np.ndarray
    """(R,) cosine of each ray's angle, right to left."""
    sin: np.ndarray
    """(R,) sine of each ray's angle."""
    fov: float
    """Field of view [rad]."""


class Eye(NamedTuple):
    """Where the Lidar is and where it looks, for one robot."""

    x: float
    y: float
    cos: float
    """Cosine of the heading."""
    sin: float
    """Sine of the heading."""


@kernel(fastmath=True)
def _cast(
    segs: np.ndarray,
    circles: np.ndarray,
    poses: np.ndarray,
    ray_c: np.ndarray,
    ray_s: np.ndarray,
    fov: float,
    max_range: float,
    mount: float,
    out: np.ndarray,
) -> None:
    """Sector ranges of each pose into ``out``: every ray's nearest hit on a segment or a circle, then the
    minimum per sector.

    Rays keep the inverse of their nearest hit (largest 1/t): one division per segment, not per ray.
    """
    rays = Rays(ray_c, ray_s, fov)
    inv = np.empty(ray_c.shape[0])
    for i in range(poses.shape[0]):
        c, s = math.cos(poses[i, 2]), math.sin(poses[i, 2])
        eye = Eye(poses[i, 0] + mount * c, poses[i, 1] + mount * s, c, s)
        inv[:] = 1.0 / max_range
        _segment_hits(segs, eye, rays, inv)
        _circle_hits(circles, eye, rays, inv)
        _sector_minima(inv, out[i])


@kernel(fastmath=True, inline=True)
def _segment_hits(segs: np.ndarray, eye: Eye, rays: Rays, inv: np.ndarray) -> None:
    """Raise each ray's inverse range to that of its nearest hit on a box edge.

    Endpoint angles come from fast_atan2; a ray within 2e-6 rad of a segment's end may be counted in or out,
    which moves a reading by less than 0.1 mm at these ranges.
    """
    c, s, sx, sy = eye.cos, eye.sin, eye.x, eye.y
    fov, n = rays.fov, rays.cos.shape[0]
    half = 0.5 * fov
    for k in range(segs.shape[0]):
        # Back-face culling: an edge facing away is hidden behind its box's front edges.
        if (sx - segs[k, 0]) * segs[k, 4] + (sy - segs[k, 1]) * segs[k, 5] <= 0.0:
            continue
        # Endpoints in the sensor frame (x forward, y left).
        dax, day = segs[k, 0] - sx, segs[k, 1] - sy
        dbx, dby = segs[k, 2] - sx, segs[k, 3] - sy
        ax, ay = c * dax + s * day, -s * dax + c * day
        bx, by = c * dbx + s * dby, -s * dbx + c * dby
        if half <= 0.5 * math.pi and ax <= 0.0 and bx <= 0.0:
            continue  # entirely behind a field of view of at most 180 degrees
        ta, tb = fast_atan2(ay, ax), fast_atan2(by, bx)
        d = tb - ta
        if d > math.pi:
            d -= 2.0 * math.pi
        elif d < -math.pi:
            d += 2.0 * math.pi
        lo = ta if d >= 0 else tb
        hi = lo + abs(d)
        ex, ey = bx - ax, by - ay
        inv_num = 1.0 / (ax * ey - ay * ex)  # t = (a x e) / (dir x e)
        i0, i1 = _ray_interval(lo, hi, fov, n)
        for r in range(i0, i1 + 1):
            inv[r] = max(inv[r], (rays.cos[r] * ey - rays.sin[r] * ex) * inv_num)
        if hi > math.pi:  # the interval wraps past +pi
            i0, i1 = _ray_interval(lo - 2.0 * math.pi, hi - 2.0 * math.pi, fov, n)
            for r in range(i0, i1 + 1):
                inv[r] = max(inv[r], (rays.cos[r] * ey - rays.sin[r] * ex) * inv_num)


@kernel(fastmath=True, inline=True)
def _circle_hits(circles: np.ndarray, eye: Eye, rays: Rays, inv: np.ndarray) -> None:
    """Raise each ray's inverse range to that of its nearest hit on a cylinder (infinite inside one)."""
    c, s, sx, sy = eye.cos, eye.sin, eye.x, eye.y
    fov, n = rays.fov, rays.cos.shape[0]
    half = 0.5 * fov
    for k in range(circles.shape[0]):
        dcx, dcy = circles[k, 0] - sx, circles[k, 1] - sy
        px, py = c * dcx + s * dcy, -s * dcx + c * dcy
        rad = circles[k, 2]
        d2 = px * px + py * py
        if d2 <= rad * rad:
            inv[:] = np.inf  # sensor inside an obstacle: everything is at zero range
            continue
        if half <= 0.5 * math.pi and px <= -rad:
            continue
        centre, spread = math.atan2(py, px), math.asin(rad / math.sqrt(d2))
        for shift in (0.0, -2.0 * math.pi, 2.0 * math.pi):
            i0, i1 = _ray_interval(centre - spread + shift, centre + spread + shift, fov, n)
            for r in range(i0, i1 + 1):
                b = rays.cos[r] * px + rays.sin[r] * py
                disc = b * b - (d2 - rad * rad)
                if disc >= 0.0:
                    t = b - math.sqrt(disc)
                    if t > 0.0:
                        inv[r] = max(inv[r], 1.0 / t)


@kernel(fastmath=True, inline=True)
def _sector_minima(inv: np.ndarray, row: np.ndarray) -> None:
    """Each sector's range: the nearest of its rays (the largest inverse range)."""
    per = inv.shape[0] // row.shape[0]
    for j in range(row.shape[0]):
        m = 0.0
        for r in range(j * per, (j + 1) * per):
            m = max(m, inv[r])
        row[j] = 1.0 / m


def add_range_noise(
    readings: np.ndarray, mask: np.ndarray, stream: np.ndarray, std: float | np.ndarray, max_range: float
) -> None:
    """Add N(0, std) to every sector of the masked rows, in place, clipped to [0, max_range] [m]; ``std`` is one
    value or one per row."""
    stds = np.broadcast_to(np.asarray(std, dtype=np.float64), (len(readings),))
    _range_noise(readings, mask, stream, stds, max_range)


@kernel()
def _range_noise(
    readings: np.ndarray, mask: np.ndarray, stream: np.ndarray, stds: np.ndarray, max_range: float
) -> None:
    noise = np.empty(readings.shape[1])
    for i in range(readings.shape[0]):
        if mask[i]:
            fill_normal(stream, i, noise)
            for j in range(readings.shape[1]):
                readings[i, j] = min(max(readings[i, j] + stds[i] * noise[j], 0.0), max_range)
