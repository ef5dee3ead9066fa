"""Who is inside which sensor's zones, and how strongly each sensor's graded effect acts there, once per step."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from deniednav.denial import shapes, zones
from deniednav.envs.state import BatchConstants, BatchState
from deniednav.envs.world import World
from deniednav.sensors.kinds import SENSORS, Sensor


class Coverage(NamedTuple):
    """Per sensor, which rows are inside one of its zones, and the severity of its effect there."""

    inside: dict[str, np.ndarray]
    """Inside the square zone or any further zone; ``constants.none`` (shared, read-only) for a zoneless sensor.
    Keyed by :class:`~deniednav.sensors.kinds.Sensor` (a ``str``: its plain name finds the same entry)."""
    severity: dict[str, np.ndarray]
    """How strongly the graded effect acts (see :attr:`~deniednav.envs.observations.Denied.severity`)."""


def cover(world: World, state: BatchState, constants: BatchConstants) -> Coverage:
    """The coverage of every sensor for the batch's poses and episode times."""
    inside: dict[str, np.ndarray] = {}
    severity: dict[str, np.ndarray] = {}
    for sensor in SENSORS:
        inside[sensor], severity[sensor] = _sensor_coverage(world, state, constants, sensor)
    return Coverage(inside, severity)


def _sensor_coverage(
    world: World, state: BatchState, constants: BatchConstants, sensor: Sensor
) -> tuple[np.ndarray, np.ndarray]:
    """Inside the sensor's square zone or any of its further zones, and how strongly its graded effect acts there
    (the deepest zone sets it; ones where the effect is not graded or no zone falls off)."""
    sz, positions = world.zones[sensor], state.poses[:, :2]
    square, centers = sz.square, state.centers[sensor]
    inside = constants.none if square is None else zones.inside(positions, centers, square.width)
    severity = constants.ones
    if sz.falloff is not None:  # a graded effect in a zone that falls off
        if sz.falloff and square is not None:
            severity = zones.severity(positions, centers, square.width)
        else:
            severity = inside.astype(np.float64)
    if not sz.further:
        return inside, severity
    time_s = state.steps * world.config.dt
    for k in sz.further:
        zone = world.config.zones[k]
        _, covered, depth = shapes.zone_state(zone, state.zone_starts[k], time_s, positions, world.region.bounds)
        inside = inside | covered
        severity = severity if sz.falloff is None else np.maximum(severity, depth)
    return inside, severity
