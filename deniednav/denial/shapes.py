"""Denial zones beyond the paper's square: rectangles and circles, placed at random, fixed or drawn from a list,
always on, intermittent or moving, with a severity that can fall off from the centre.

A :class:`Zone` is data (``EnvConfig.zones``, or a TOML / YAML list); the environment keeps each zone's centre
per environment (drawn at every episode start) and asks :func:`zone_state` where it is and whom it covers at the
current simulated time. The paper's single square per sensor (``lidar_zone``, ``camera_zone``, ``goal_zone``) is
one such zone (:func:`square`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from deniednav.denial import zones
from deniednav.sensors.kinds import SENSOR_NAMES
from deniednav.sim.rng import uniform
from deniednav.validation import check_fields, is_number

SENSORS = SENSOR_NAMES
SHAPES = ("rectangle", "circle")
PLACEMENTS = ("random", "static", "list")
SCHEDULES = ("always", "intermittent", "moving")


def _positive(name: str, value: object) -> float:
    if not is_number(value) or value <= 0:
        raise ValueError(f"{name} must be a number > 0, got {value!r}")
    return float(value)


def _pair(name: str, value: object) -> tuple[float, float]:
    if not isinstance(value, (tuple, list)) or len(value) != 2 or not all(is_number(v) for v in value):
        raise ValueError(f"{name} must be a pair of numbers (x, y), got {value!r}")
    return float(value[0]), float(value[1])


@dataclass(frozen=True)
class Zone:
    """One denial zone of one sensor."""

    sensor: str
    """The sensor it denies: ``lidar``, ``camera`` or ``goal`` (the goal vector, GNSS)."""
    shape: str = "rectangle"
    """``rectangle`` (``width`` x ``height``) or ``circle`` (``radius``)."""
    width: float = 3.0
    """Side along x of a rectangle [m]."""
    height: float | None = None
    """Side along y of a rectangle [m]; None = ``width`` (a square)."""
    radius: float = 1.5
    """Radius of a circle [m]."""
    placement: str = "random"
    """``random``: a centre uniform in the map (the zone inside it) every episode; ``static``: at ``center``;
    ``list``: one of ``centers`` drawn every episode."""
    center: tuple[float, float] = (0.0, 0.0)
    """Centre of a static zone (and where a moving one starts) [m]."""
    centers: tuple[tuple[float, float], ...] = ()
    """The centres a ``list`` zone is drawn from [m]."""
    schedule: str = "always"
    """``always`` on; ``intermittent``: on for ``on_s``, off for ``off_s``; ``moving`` at ``velocity``, bouncing
    off the map's edges."""
    on_s: float = 2.0
    """Simulated seconds an intermittent zone is on [s]."""
    off_s: float = 2.0
    """Simulated seconds an intermittent zone is off [s]."""
    phase_s: float = 0.0
    """Where in its on/off cycle an intermittent zone starts each episode [s]."""
    velocity: tuple[float, float] = (0.3, 0.0)
    """Velocity of a moving zone [m/s]."""
    falloff: bool = False
    """Severity falls linearly from 1 at the centre to 0 at the edge (else 1 everywhere inside); effects with a
    strength (the camera's ``gaussian``) scale by it."""

    def __post_init__(self) -> None:
        choices = {"sensor": SENSORS, "shape": SHAPES, "placement": PLACEMENTS, "schedule": SCHEDULES}
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise ValueError(f"zone {name}={getattr(self, name)!r} is not allowed; choose one of {list(allowed)}")
        _positive("width", self.width)
        if self.height is not None:
            _positive("height", self.height)
        _positive("radius", self.radius)
        _pair("center", self.center)
        _pair("velocity", self.velocity)
        if self.placement == "list" and not self.centers:
            raise ValueError("a zone placed from a list needs centers: [[x, y], ...]")
        for c in self.centers:
            _pair("centers", c)
        _positive("on_s", self.on_s)
        _positive("off_s", self.off_s)
        phase = self.phase_s
        if isinstance(phase, bool) or not isinstance(phase, (int, float)) or not math.isfinite(phase) or phase < 0:
            raise ValueError(f"phase_s must be a number >= 0, got {self.phase_s!r}")
        if not isinstance(self.falloff, bool):
            raise ValueError(f"falloff must be true or false, got {self.falloff!r}")

    @property
    def half(self) -> tuple[float, float]:
        """Half extents along x and y [m] (the radius for a circle)."""
        if self.shape == "circle":
            return self.radius, self.radius
        return 0.5 * self.width, 0.5 * (self.width if self.height is None else self.height)

    def validate(self, bounds: np.ndarray) -> None:
        """A ``ValueError`` unless the zone fits the map's bounds ``xmin, xmax, ymin, ymax``."""
        hx, hy = self.half
        if 2 * hx > bounds[1] - bounds[0] or 2 * hy > bounds[3] - bounds[2]:
            raise ValueError(
                f"a {self.shape} {self.sensor} zone of {2 * hx:g} x {2 * hy:g} m does not fit the map "
                f"({bounds[1] - bounds[0]:g} x {bounds[3] - bounds[2]:g} m)"
            )
        for c in (self.center, *self.centers):
            if not (bounds[0] <= c[0] <= bounds[1] and bounds[2] <= c[1] <= bounds[3]):
                raise ValueError(f"zone centre {c} lies outside the map")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Zone:
        """From a mapping (a config file's table), lists becoming tuples; unknown keys are named."""
        if isinstance(data, Zone):
            return data
        if not isinstance(data, Mapping):
            raise ValueError(f"a zone must be a table of its fields, got {data!r}")
        check_fields(cls, data, "zone field(s)")
        if "sensor" not in data:
            raise ValueError(f"a zone needs its sensor: one of {list(SENSORS)}")
        if not isinstance(data.get("centers", []), (list, tuple)):
            raise ValueError(f"centers must be a list of [x, y] pairs, got {data['centers']!r}")
        values = dict(data)
        for key in ("center", "velocity"):
            if isinstance(values.get(key), list):
                values[key] = tuple(values[key])
        if "centers" in values:
            values["centers"] = tuple(tuple(c) if isinstance(c, list) else c for c in values["centers"])
        return cls(**values)


def square(sensor: str, side: float, placement: str, center: tuple[float, float], falloff: bool) -> Zone:
    """The paper's square zone of a sensor (``lidar_zone``, ...) as a zone: always on, ``side`` wide, placed at
    random every episode or at ``center``. The environment keeps its edge test and falloff on the kernels of
    :mod:`deniednav.denial.zones`, as the reference computes them."""
    return Zone(sensor, "rectangle", width=side, placement=placement, center=center, falloff=falloff)


def draw_centers(zone: Zone, mask: np.ndarray, stream: np.ndarray, bounds: np.ndarray, out: np.ndarray) -> None:
    """The centre of every masked environment's zone for a new episode, in place (random and list placements
    draw one uniform number or two from ``stream``, the episode stream)."""
    hx, hy = zone.half
    if zone.placement == "random":
        zones.sample_rectangle_centers(mask, stream, hx, hy, bounds, out)
    elif zone.placement == "list":
        for index in np.flatnonzero(mask):
            i = int(index)
            k = min(int(uniform(stream, i, 0.0, len(zone.centers))), len(zone.centers) - 1)
            out[i] = zone.centers[k]
    else:
        out[mask] = zone.center


def zone_state(
    zone: Zone, starts: np.ndarray, time_s: np.ndarray, positions: np.ndarray, bounds: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(centres (N, 2), inside (N,), severity (N,))`` of the zone at each environment's episode time ``time_s``,
    for robots at ``positions``; ``starts`` are the centres drawn at the episode start."""
    centers = starts
    if zone.schedule == "moving":
        centers = _bounce(starts, np.outer(time_s, zone.velocity), bounds, zone.half)
    d = np.abs(positions - centers)
    hx, hy = zone.half
    if zone.shape == "circle":
        depth = np.hypot(d[:, 0], d[:, 1]) / zone.radius
    else:
        depth = np.maximum(d[:, 0] / hx, d[:, 1] / hy)
    inside = (depth <= 1.0) & is_on(zone, time_s)
    severity = np.where(inside, np.clip(1.0 - depth, 0.0, 1.0) if zone.falloff else 1.0, 0.0)
    return centers, inside, severity


def is_on(zone: Zone, time_s: np.ndarray) -> np.ndarray:
    """Whether the zone is switched on at each episode time (always, but for an intermittent zone's off time)."""
    if zone.schedule != "intermittent":
        return np.ones(len(time_s), dtype=np.bool_)
    x, period = np.round(time_s + zone.phase_s, 9), zone.on_s + zone.off_s  # with a tolerance: 12 steps of 0.2 s
    cycle = np.round(x - period * np.floor(x / period + 1e-9), 9)  # are 3 whole cycles of 0.8 s, not 2.99999...
    return cycle < round(zone.on_s, 9)


def _bounce(starts: np.ndarray, shift: np.ndarray, bounds: np.ndarray, half: tuple[float, float]) -> np.ndarray:
    """Centres moved by ``shift``, reflected off the walls so the zone stays inside the map."""
    out = np.empty_like(starts)
    for axis, (lo, hi) in enumerate(((bounds[0], bounds[1]), (bounds[2], bounds[3]))):
        lo, hi = lo + half[axis], hi - half[axis]
        span = hi - lo
        if span <= 0:
            out[:, axis] = 0.5 * (lo + hi)
            continue
        x = np.mod(starts[:, axis] - lo + shift[:, axis], 2 * span)
        out[:, axis] = lo + np.where(x > span, 2 * span - x, x)
    return out
