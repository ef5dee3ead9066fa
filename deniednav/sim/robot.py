"""The Pioneer 3-DX as a unicycle with a wheel-speed ramp, and the swept collision of its body disk (SPEC 2).

:func:`advance_robots` moves every robot of a batch by one control step in place. Inside a step the motion
is an exact arc for constant wheel speeds; while a wheel is still ramping towards its commanded speed the
step is cut into sub-steps, each an arc at that sub-step's mean wheel speeds. The body disk's centre path is
checked against every obstacle as a polyline of chords (at most ``CHORD_ANGLE`` of heading each), so a
fast turn next to a wall cannot pass through it. A robot that collides is left at the last collision-free
point of its path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from deniednav.jit import kernel
from deniednav.sim.geometry import Geometry


@dataclass(frozen=True)
class RobotParams:
    """Independent physical quantities of the robot."""

    wheel_separation: float = 0.3
    """Distance between the two wheels [m]."""
    max_wheel_accel: float = 1.8
    """Largest change of one wheel's speed [m/s^2]."""
    wheel_ramp: bool = True
    """Limit wheel acceleration (off: commanded speeds apply at once)."""
    body_radius: float = 0.25
    """Radius of the collision disk [m]."""
    body_offset: float = 0.045
    """How far the disk centre lies behind the reference point [m]."""
    body_height: float = 0.14
    """Height at which the body meets obstacles [m]."""

    def __post_init__(self) -> None:
        for name in ("wheel_separation", "max_wheel_accel", "body_radius"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.body_offset < 0 or self.body_height < 0:
            raise ValueError(f"body_offset and body_height must be >= 0, got {self.body_offset}, {self.body_height}")


class _Drive(NamedTuple):
    """One control step's drive, as the kernel reads it."""

    dt: float
    """Step length [s]."""
    separation: float
    """Wheel separation [m]."""
    max_accel: float
    """Largest change of one wheel's speed [m/s^2] (inf: no ramp)."""


class _Body(NamedTuple):
    """The collision disk and the obstacles it can meet."""

    radius: float
    """Radius of the disk [m]."""
    offset: float
    """Disk centre behind the reference point [m]."""
    segments: np.ndarray
    """Obstacle edges at body height (S, 8), :mod:`deniednav.sim.geometry` layout."""
    circles: np.ndarray
    """Obstacle cylinders at body height (C, 5)."""


@lru_cache(maxsize=64)
def _bundles(dt: float, params: RobotParams, body: Geometry) -> tuple[tuple, tuple]:
    """The fields of the step's :class:`_Drive` and :class:`_Body`, built once per (dt, robot, map): plain tuples
    cross into the kernel, which names them (numba dispatches a NamedTuple argument slower, and building the
    bundles every step cost a microsecond)."""
    accel = params.max_wheel_accel if params.wheel_ramp else np.inf
    drive = _Drive(dt, float(params.wheel_separation), float(accel))
    disk = _Body(float(params.body_radius), float(params.body_offset), body.segments, body.circles)
    return tuple(drive), tuple(disk)


RAMP_SUBSTEPS = 4
MIN_CHORDS = 2
CHORD_ANGLE = 0.05
"""Largest heading change along one chord of the checked path [rad]: sagitta below 1.5 mm per 0.23 m step."""


def advance_robots(
    poses: np.ndarray,
    wheels: np.ndarray,
    actions: np.ndarray,
    dt: float,
    params: RobotParams,
    body: Geometry,
    active: np.ndarray | None = None,
) -> np.ndarray:
    """Move robots by one step in place.

    ``poses`` (N, 3) ``x, y, yaw`` [m, rad]; ``wheels`` (N, 2) left and right wheel speeds [m/s];
    ``actions`` (N, 2) commanded ``v`` [m/s] and ``w`` [rad/s], clipped to [0, 1] x [-1, 1]; ``body`` the
    obstacles at body height; ``active`` which robots move (default: all). Returns a boolean (N,) array:
    which robots collided during the step.
    """
    collided = np.zeros(len(poses), dtype=np.bool_)
    if active is None:
        active = np.ones(len(poses), dtype=np.bool_)
    drive, disk = _bundles(float(dt), params, body)
    _advance(active, poses, wheels, np.ascontiguousarray(actions, dtype=np.float64), drive, disk, collided)
    return collided


@kernel()
def _point_segment_dist2(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    ex, ey = bx - ax, by - ay
    ll = ex * ex + ey * ey
    t = ((px - ax) * ex + (py - ay) * ey) / ll if ll > 0 else 0.0
    t = min(max(t, 0.0), 1.0)
    dx, dy = px - ax - t * ex, py - ay - t * ey
    return dx * dx + dy * dy


@kernel()
def _segment_segment_dist2(
    p0x: float, p0y: float, p1x: float, p1y: float, ax: float, ay: float, bx: float, by: float
) -> float:
    # Proper crossing -> 0; otherwise the closest pair involves an endpoint.
    d1x, d1y, d2x, d2y = p1x - p0x, p1y - p0y, bx - ax, by - ay
    den = d1x * d2y - d1y * d2x
    if den != 0.0:
        s = ((ax - p0x) * d2y - (ay - p0y) * d2x) / den
        u = ((ax - p0x) * d1y - (ay - p0y) * d1x) / den
        if 0.0 <= s <= 1.0 and 0.0 <= u <= 1.0:
            return 0.0
    best = _point_segment_dist2(p0x, p0y, ax, ay, bx, by)
    best = min(best, _point_segment_dist2(p1x, p1y, ax, ay, bx, by))
    best = min(best, _point_segment_dist2(ax, ay, p0x, p0y, p1x, p1y))
    return min(best, _point_segment_dist2(bx, by, p0x, p0y, p1x, p1y))


@kernel()
def _arc(x: float, y: float, th: float, vl: float, vr: float, t: float, sep: float) -> tuple[float, float, float]:
    v = 0.5 * (vl + vr)
    w = (vr - vl) / sep
    if abs(w) < 1e-9:
        return x + v * t * math.cos(th), y + v * t * math.sin(th), th
    r = v / w
    th1 = th + w * t
    return x + r * (math.sin(th1) - math.sin(th)), y - r * (math.cos(th1) - math.cos(th)), th1


@kernel()
def _chord_hits(
    p0x: float,
    p0y: float,
    p1x: float,
    p1y: float,
    radius: float,
    segs: np.ndarray,
    near: np.ndarray,
    circles: np.ndarray,
    near_c: np.ndarray,
) -> bool:
    r2 = radius * radius
    for k in range(segs.shape[0]):
        if near[k] and _segment_segment_dist2(p0x, p0y, p1x, p1y, segs[k, 0], segs[k, 1], segs[k, 2], segs[k, 3]) <= r2:
            return True
    for k in range(circles.shape[0]):
        if near_c[k]:
            rr = radius + circles[k, 2]
            if _point_segment_dist2(circles[k, 0], circles[k, 1], p0x, p0y, p1x, p1y) <= rr * rr:
                return True
    return False


@kernel()
def _advance(
    active: np.ndarray,
    poses: np.ndarray,
    wheels: np.ndarray,
    actions: np.ndarray,
    drive_fields: tuple,
    body_fields: tuple,
    collided: np.ndarray,
) -> None:
    """Move the active robots in place (the tuples are the fields of a :class:`_Drive` and a :class:`_Body`)."""
    drive, body = _Drive(*drive_fields), _Body(*body_fields)
    dt, sep, accel = drive.dt, drive.separation, drive.max_accel
    radius, offset, segs, circles = body.radius, body.offset, body.segments, body.circles
    n_seg, n_circ = segs.shape[0], circles.shape[0]
    near = np.zeros(n_seg, dtype=np.bool_)
    near_c = np.zeros(n_circ, dtype=np.bool_)
    max_dv = accel * dt
    for i in range(poses.shape[0]):
        if not active[i]:
            continue
        x, y, th = poses[i, 0], poses[i, 1], poses[i, 2]
        vl0, vr0 = wheels[i, 0], wheels[i, 1]
        v, w = min(max(actions[i, 0], 0.0), 1.0), min(max(actions[i, 1], -1.0), 1.0)
        tl, tr = v - 0.5 * sep * w, v + 0.5 * sep * w
        vl1 = vl0 + min(max(tl - vl0, -max_dv), max_dv)
        vr1 = vr0 + min(max(tr - vr0, -max_dv), max_dv)
        ramping = vl1 != vl0 or vr1 != vr0
        n_sub = RAMP_SUBSTEPS if ramping and accel < np.inf else 1
        # Broad phase: only obstacles within reach of this step's motion are checked chord by chord.
        vmax = max(abs(vl0), abs(vl1), abs(vr0), abs(vr1), abs(tl), abs(tr))
        reach = radius + vmax * dt + offset * min(2.0 * vmax / sep * dt, 2.0) + 1e-9
        cx, cy = x - offset * math.cos(th), y - offset * math.sin(th)
        any_near = False
        for k in range(n_seg):  # a bounding-box test: conservative, and the chords below are exact
            near[k] = (min(segs[k, 0], segs[k, 2]) - reach <= cx <= max(segs[k, 0], segs[k, 2]) + reach) and (
                min(segs[k, 1], segs[k, 3]) - reach <= cy <= max(segs[k, 1], segs[k, 3]) + reach
            )
            any_near |= near[k]
        for k in range(n_circ):
            rr = reach + circles[k, 2]
            near_c[k] = (cx - circles[k, 0]) ** 2 + (cy - circles[k, 1]) ** 2 <= rr * rr
            any_near |= near_c[k]
        hit = False
        h = dt / n_sub
        for s in range(n_sub):
            # Mean wheel speeds over this sub-step: the ramp is linear in time until the target is reached.
            a0, a1 = s * h, (s + 1) * h
            vl = _ramp_mean(vl0, tl, max_dv / dt, a0, a1) if n_sub > 1 else vl1
            vr = _ramp_mean(vr0, tr, max_dv / dt, a0, a1) if n_sub > 1 else vr1
            # Far from every obstacle one exact arc per sub-step is enough; near one, the path is checked in chords.
            chords = max(MIN_CHORDS, int(math.ceil(abs(vr - vl) / sep * h / CHORD_ANGLE))) if any_near else 1
            for _ in range(chords):
                nx, ny, nth = _arc(x, y, th, vl, vr, h / chords, sep)
                if any_near:
                    p1x, p1y = nx - offset * math.cos(nth), ny - offset * math.sin(nth)
                    if _chord_hits(cx, cy, p1x, p1y, radius, segs, near, circles, near_c):
                        hit = True
                        break
                    cx, cy = p1x, p1y
                x, y, th = nx, ny, nth
            if hit:
                break
        poses[i, 0], poses[i, 1] = x, y
        poses[i, 2] = (th + math.pi) % (2.0 * math.pi) - math.pi
        wheels[i, 0], wheels[i, 1] = (0.0, 0.0) if hit else (vl1, vr1)
        collided[i] = hit


@kernel()
def _ramp_distance(v0: float, target: float, accel: float, t: float) -> float:
    """Distance a wheel covers in time t while its speed moves from v0 towards target at rate accel, then holds."""
    t_reach = abs(target - v0) / accel
    sign = 1.0 if target >= v0 else -1.0
    tt = min(t, t_reach)
    return v0 * tt + 0.5 * sign * accel * tt * tt + target * max(t - t_reach, 0.0)


@kernel()
def _ramp_mean(v0: float, target: float, accel: float, a0: float, a1: float) -> float:
    """Mean wheel speed over the time interval [a0, a1] of the ramp."""
    return (_ramp_distance(v0, target, accel, a1) - _ramp_distance(v0, target, accel, a0)) / (a1 - a0)
