"""The simulated Velodyne scan of :mod:`deniednav.sensors.velodyne`, cast one azimuth at a time, on demand.

A consumer that needs the returns of only some azimuths of a scan (the thinned `gaussian` noise of
:mod:`deniednav.denial.pointcloud` reads about a third of them) prepares the pose once with :func:`begin_scan`
(each obstacle's angular shadow as azimuth index spans, its frame) and then casts an azimuth with
:func:`cast_azimuth`: the 16 beams' horizontal ranges of that azimuth, the same formulas as
:func:`~deniednav.sensors.velodyne.cast_ranges` (obstacles whose shadow holds the azimuth, the height window of
each beam, the band filter).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from deniednav.jit import kernel
from deniednav.sensors.velodyne import (
    _TWO_PI,
    _azimuth_range,
    _height_window,
    _slab,
    _wrap,
    floor_ranges,
)


class Beams(NamedTuple):
    """Per-beam constants of a sensor and a map, the same for every pose (read-only arrays)."""

    floor: np.ndarray
    """Horizontal distance of the floor's return per beam, inf if it has none (E,) [m]."""
    s_lo: np.ndarray
    """Nearest horizontal distance a return may have (E,) [m]."""
    s_hi: np.ndarray
    """A return at this horizontal distance or farther is none (E,) [m]."""
    z_lo: np.ndarray
    """Per obstacle (boxes, then circles) and beam, where the beam enters the obstacle's height range (O, E) [m]."""
    z_hi: np.ndarray
    """... and where it leaves it (O, E) [m]."""


@kernel()
def beam_tables(boxes, circles, rays, mount):
    """The per-beam constants of :func:`cast_azimuth` for a map's obstacles (a :class:`Beams`)."""
    tan_el, cos_el = rays.tan_elevation, rays.cos_elevation
    n_el = tan_el.shape[0]
    s_lo = mount.min_range * cos_el
    floor = floor_ranges(tan_el, s_lo, mount.height)
    z_lo = np.empty((boxes.shape[0] + circles.shape[0], n_el))
    z_hi = np.empty_like(z_lo)
    for b in range(boxes.shape[0]):
        z_lo[b], z_hi[b] = _height_window(boxes[b, 6], boxes[b, 7], mount.height, tan_el)
    for k in range(circles.shape[0]):
        o = boxes.shape[0] + k
        z_lo[o], z_hi[o] = _height_window(circles[k, 3], circles[k, 4], mount.height, tan_el)
    return Beams(floor, s_lo, mount.max_range * cos_el, z_lo, z_hi)


@kernel(inline=True)
def begin_scan(pose, boxes, circles, rays, mount, frames, spans):
    """Prepare a scan from ``pose`` (x, y, yaw): per obstacle (boxes, then circles) its frame ``frames[o]``
    (boxes: the sensor in the box frame; circles: the sensor relative to the centre, and its squared distance) and
    the azimuth index spans ``spans[o] = i0, i1, j0, j1`` its shadow covers. Returns the sensor's origin and
    heading as ``(x, y, cos yaw, sin yaw)``."""
    az = rays.azimuth
    x, y, yaw = pose[0], pose[1], pose[2]
    cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
    ox, oy = x + mount.offset * cos_yaw, y + mount.offset * sin_yaw
    for b in range(boxes.shape[0]):
        cx, cy, c, s, hl, ht = boxes[b, 0], boxes[b, 1], boxes[b, 2], boxes[b, 3], boxes[b, 4], boxes[b, 5]
        lx, ly = (ox - cx) * c + (oy - cy) * s, -(ox - cx) * s + (oy - cy) * c
        frames[b, 0], frames[b, 1] = lx, ly
        full = abs(lx) <= hl and abs(ly) <= ht
        phi_c = math.atan2(cy - oy, cx - ox)
        d_min, d_max = 0.0, 0.0
        for sx in (-1.0, 1.0):
            for sy in (-1.0, 1.0):
                px, py = cx + c * hl * sx - s * ht * sy, cy + s * hl * sx + c * ht * sy
                d = _wrap(math.atan2(py - oy, px - ox) - phi_c)
                d_min, d_max = min(d_min, d), max(d_max, d)
        _spans(_wrap(phi_c + d_min - yaw), d_max - d_min, az, full, spans[b])
    for k in range(circles.shape[0]):
        o = boxes.shape[0] + k
        qx, qy, r = ox - circles[k, 0], oy - circles[k, 1], circles[k, 2]
        q2 = qx * qx + qy * qy
        frames[o, 0], frames[o, 1], frames[o, 2] = qx, qy, q2
        full = q2 <= r * r
        half = 0.0 if full else math.asin(r / math.sqrt(q2))
        _spans(_wrap(math.atan2(-qy, -qx) - half - yaw), 2.0 * half, az, full, spans[o])
    return ox, oy, cos_yaw, sin_yaw


@kernel(inline=True)
def _spans(lo, width, az, full, span):
    span[0], span[1] = _azimuth_range(lo, width, az, full)
    if full:
        span[2], span[3] = 0, 0
    else:
        span[2], span[3] = _azimuth_range(lo - _TWO_PI, width, az, full)


@kernel(inline=True)
def cast_azimuth(a, heading, boxes, circles, rays, beams, frames, spans, out):
    """The horizontal ranges of azimuth ``a``'s beams into ``out[a]`` (out: (A, E)) [m], inf where a beam returns
    nothing; ``heading`` is :func:`begin_scan`'s ``(x, y, cos yaw, sin yaw)``. (Indexing ``out`` here, not taking a
    row view, and inlining it, keep numba's call overhead (about 2 us with these arguments) out of the callers'
    loops.)"""
    cos_yaw, sin_yaw = heading[2], heading[3]
    dir_x = cos_yaw * rays.cos_azimuth[a] - sin_yaw * rays.sin_azimuth[a]
    dir_y = sin_yaw * rays.cos_azimuth[a] + cos_yaw * rays.sin_azimuth[a]
    n_el = out.shape[1]
    for e in range(n_el):
        out[a, e] = beams.floor[e]
    for b in range(boxes.shape[0]):
        if (spans[b, 0] <= a < spans[b, 1]) or (spans[b, 2] <= a < spans[b, 3]):
            c, s = boxes[b, 2], boxes[b, 3]
            dx, dy = dir_x * c + dir_y * s, -dir_x * s + dir_y * c
            s_in, s_out = _slab(frames[b, 0], dx, boxes[b, 4], -np.inf, np.inf)
            s_in, s_out = _slab(frames[b, 1], dy, boxes[b, 5], s_in, s_out)
            if s_in <= s_out:
                _update(s_in, s_out, beams, b, a, out)
    for k in range(circles.shape[0]):
        o = boxes.shape[0] + k
        if (spans[o, 0] <= a < spans[o, 1]) or (spans[o, 2] <= a < spans[o, 3]):
            r = circles[k, 2]
            bb = dir_x * frames[o, 0] + dir_y * frames[o, 1]
            disc = bb * bb - (frames[o, 2] - r * r)
            if disc >= 0.0:
                root = math.sqrt(disc)
                _update(-bb - root, -bb + root, beams, o, a, out)
    for e in range(n_el):
        if not out[a, e] < beams.s_hi[e]:
            out[a, e] = np.inf


@kernel(inline=True)
def _update(s_in, s_out, beams, o, a, out):
    # velodyne._update_beams with the obstacle's row indexed in place of a row view; the two were not merged:
    # with views the fast kernel read 5.3-5.4x the reference against 5.6x, within this machine's noise, unsettled
    for e in range(out.shape[1]):  # branch-free, as the full caster's
        enter = max(s_in, beams.z_lo[o, e])
        ok = (enter <= min(s_out, beams.z_hi[o, e])) & (enter > beams.s_lo[e])
        out[a, e] = min(out[a, e], enter if ok else np.inf)
