"""The sensors a denial zone can deny: the one key of everything that exists per sensor."""

from __future__ import annotations

from enum import StrEnum


class Sensor(StrEnum):
    """A deniable sensor. A member equals its name (``Sensor.LIDAR == "lidar"``), so configs, records and
    dictionaries keyed by the plain names keep working."""

    LIDAR = "lidar"
    """The 180-degree Lidar (its 20 sector ranges)."""
    CAMERA = "camera"
    """The front RGB camera."""
    GOAL = "goal"
    """The goal vector (distance and angle to the goal, from GNSS)."""


SENSORS: tuple[Sensor, ...] = tuple(Sensor)
"""Every sensor, in the order the records and observations list them."""
SENSOR_NAMES: tuple[str, ...] = tuple(sensor.value for sensor in Sensor)
"""Their names, as plain strings (for messages and allowed-value lists)."""
