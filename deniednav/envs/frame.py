"""A frame: what one environment of the batch looks like now, as a value a viewer can draw.

The env hands out a :class:`Frame` (``env.frame(i)``); ``render()`` and every viewer in ``deniednav.viz`` draw
frames and never read the env's state, so the state can change shape without breaking a picture.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deniednav.denial import shapes
from deniednav.envs.coverage import Coverage
from deniednav.envs.state import BatchState
from deniednav.envs.world import World
from deniednav.sensors.kinds import SENSORS, Sensor
from deniednav.sim.map_data import Map


@dataclass(frozen=True)
class ZoneView:
    """One denial zone where it is now."""

    sensor: Sensor
    shape: str
    """``rectangle`` or ``circle``."""
    center: tuple[float, float]
    """Its centre now [m]."""
    half: tuple[float, float]
    """Half extents along x and y (the radius for a circle) [m]."""
    on: bool
    """Whether it is switched on now (an intermittent zone is off part of the time)."""
    square: bool
    """Whether it is the sensor's square zone (``lidar_zone``, ...) rather than one of ``config.zones``."""


@dataclass(frozen=True, eq=False)
class Frame:
    """Environment ``i`` of a batch now: the map, the robot, its goal, the zones and what the sensors read."""

    map: Map
    modality: str
    """The observation's modality (``lidar``, ``camera``, ``fusion``)."""
    pose: np.ndarray
    """``x, y, yaw`` [m, m, rad]."""
    goal: np.ndarray
    """The goal [m]."""
    goal_radius: float
    """Distance to the goal that counts as reached [m]."""
    steps: int
    """Steps taken in the episode."""
    zones: tuple[ZoneView, ...]
    """The square zones that exist (Lidar, camera, goal), then every zone of ``config.zones``."""
    inside: dict[Sensor, bool]
    """Per sensor, whether the robot is inside one of its zones."""
    lidar: np.ndarray
    """The Lidar's sector ranges now, zone effect included (drawn without advancing any stream) [m]."""
    image: np.ndarray | None
    """The camera's image now, zone effect included; None unless asked for."""


def make_frame(world: World, state: BatchState, coverage: Coverage, i: int, camera: bool) -> Frame:
    """The frame of environment ``i``; ``camera``: render its camera image too."""
    rows = slice(i, i + 1)
    inside = {sensor: coverage.inside[sensor][rows] for sensor in SENSORS}
    stream = state.sensor_stream[rows].copy()
    lidar = world.sensors.lidar_readings(state.poses[rows], inside[Sensor.LIDAR], stream)[0]
    image = None
    if camera:
        image = world.sensors.images(state.poses[rows], state.goals[rows], inside[Sensor.CAMERA])[0]
    return Frame(
        map=world.map,
        modality=world.config.modality,
        pose=state.poses[i].copy(),
        goal=state.goals[i].copy(),
        goal_radius=world.config.goal_radius,
        steps=int(state.steps[i]),
        zones=_zone_views(world, state, i),
        inside={sensor: bool(values[0]) for sensor, values in inside.items()},
        lidar=lidar,
        image=image,
    )


def _zone_views(world: World, state: BatchState, i: int) -> tuple[ZoneView, ...]:
    views = []
    for sensor in SENSORS:
        square = world.zones[sensor].square
        if square is not None:
            cx, cy = state.centers[sensor][i]
            views.append(ZoneView(sensor, "rectangle", (float(cx), float(cy)), square.half, True, True))
    time_s = np.array([state.steps[i] * world.config.dt])
    for zone, starts in zip(world.config.zones, state.zone_starts, strict=True):
        args = (zone, starts[i : i + 1], time_s, state.poses[i : i + 1, :2], world.region.bounds)
        centers, _, _ = shapes.zone_state(*args)
        on = bool(shapes.is_on(zone, time_s)[0])
        center = (float(centers[0, 0]), float(centers[0, 1]))
        views.append(ZoneView(Sensor(zone.sensor), zone.shape, center, zone.half, on, False))
    return tuple(views)
