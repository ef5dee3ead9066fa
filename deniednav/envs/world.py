"""The world of a batch: everything built once from an :class:`EnvConfig` that no step changes.

:class:`World` is gymnax's ``EnvParams`` on numpy: the map, where spawns and goals may be drawn, the robot, the
sensors, and per sensor its zones and what its effect needs to know of them. It is checked when built, so a
config that could never run (a zone larger than the map, a goal inside a wall) fails before the first reset.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from deniednav.denial import shapes, zones
from deniednav.denial.registry import is_graded
from deniednav.denial.shapes import Zone
from deniednav.envs.config import EnvConfig
from deniednav.envs.observations import Sensors
from deniednav.envs.task import Rules
from deniednav.sensors.kinds import SENSORS, Sensor
from deniednav.sim.geometry import Geometry, compile_map, distance_to_geometry, free_points
from deniednav.sim.map_data import Map
from deniednav.sim.maps import load_map
from deniednav.sim.robot import RobotParams
from deniednav.sim.sampling import SamplingRegion

SAMPLING_GRID = 0.05
"""Spacing of the grid on which a map's free points are checked to lie outside every obstacle [m]."""


@dataclass(frozen=True, eq=False)
class SensorZones:
    """One sensor's zones and what its effect needs to know of them."""

    sensor: Sensor
    square: Zone | None
    """The paper's square zone (``lidar_zone``, ...) at the current curriculum scale; None when its side is 0."""
    further: tuple[int, ...]
    """Which of ``config.zones`` (indices, also into ``BatchState.zone_starts``) deny this sensor."""
    falloff: bool | None
    """Whether the square zone falls off, for a sensor whose severity is needed (a graded effect in a zone that
    falls off); None when its severity is 1 wherever it is denied."""
    denied_names: np.ndarray
    """``["", effect name]``: a row's ``*_denied_by`` entry, indexed by whether it is inside."""


@dataclass(frozen=True, eq=False)
class World:
    """The map, the robot, the sensors and the zones of a batch; built once, never changed by a step."""

    config: EnvConfig
    map: Map
    region: SamplingRegion
    """Where spawns, goals and zone centres are drawn."""
    robot: RobotParams
    body: Geometry
    """The obstacles at the height of the robot's body (what it collides with)."""
    sensors: Sensors
    zones: dict[Sensor, SensorZones]
    spawn: np.ndarray
    """The static spawn pose ``x, y, yaw``, or NaNs to sample one."""
    goal_position: np.ndarray
    """The static goal [m]."""
    zone_center: np.ndarray
    """Where a static square zone sits [m]."""

    @classmethod
    def build(cls, config: EnvConfig) -> World:
        """The world of ``config``, checked (a ``ValueError`` names the field that cannot work)."""
        m = load_map(config.map)
        robot = RobotParams(wheel_ramp=config.wheel_ramp)
        geometry = compile_map(m)
        region = SamplingRegion.from_map(m)
        for sensor in SENSORS:
            zones.check_side(sensor, square_side(config, sensor), region.bounds)
        spawn = config.spawn_pose
        world = cls(
            config=config,
            map=m,
            region=region,
            robot=robot,
            body=geometry.at_height(robot.body_height),
            sensors=Sensors.build(config, geometry),
            zones={sensor: _sensor_zones(config, sensor, 1.0) for sensor in SENSORS},
            spawn=np.full(3, np.nan) if spawn is None else np.asarray(spawn, dtype=np.float64),
            goal_position=np.asarray(config.goal_position, dtype=np.float64),
            zone_center=np.asarray(config.zone_center, dtype=np.float64),
        )
        check_places(world)
        return world

    def scaled(self, scale: float) -> World:
        """The same world with the square zones at ``scale`` (0 to 1) of their configured sides."""
        return dataclasses.replace(self, zones={s: _sensor_zones(self.config, s, scale) for s in SENSORS})

    @cached_property
    def rule_fields(self) -> tuple:
        """The fields of the task's :class:`~deniednav.envs.task.Rules`, as the plain tuple ``judge_step`` takes."""
        c = self.config
        return tuple(Rules(goal_radius=c.goal_radius, max_steps=c.max_steps, step_penalty=c.step_penalty))

    def square_side(self, sensor: Sensor) -> float:
        """The side of the sensor's square zone now [m] (0: none)."""
        square = self.zones[sensor].square
        return 0.0 if square is None else square.width


def square_side(config: EnvConfig, sensor: Sensor) -> float:
    """The configured side of the sensor's square zone (``lidar_zone``, ``camera_zone``, ``goal_zone``) [m]."""
    return float(getattr(config, f"{sensor}_zone"))


def _sensor_zones(config: EnvConfig, sensor: Sensor, scale: float) -> SensorZones:
    name = config.effect(sensor)[0]
    falls = config.zone_falloff or (sensor == Sensor.CAMERA and name == "gaussian")
    side = square_side(config, sensor) * scale
    further = tuple(k for k, zone in enumerate(config.zones) if zone.sensor == sensor)
    further_falls = any(config.zones[k].falloff for k in further)
    return SensorZones(
        sensor=sensor,
        square=shapes.square(sensor, side, config.zone_placement, config.zone_center, falls) if side > 0 else None,
        further=further,
        falloff=(falls if falls or further_falls else None) if is_graded(sensor, name) else None,
        denied_names=np.array(["", name]),
    )


def check_places(world: World) -> None:
    """Every zone fits the map, and every configured point lies on it and is free."""
    c = world.config
    for zone in c.zones:
        zone.validate(world.region.bounds)
    _check_inside_map(world, "goal_position", c.goal_position)
    _check_inside_map(world, "zone_center", c.zone_center)
    if c.spawn_pose is not None:
        _check_inside_map(world, "spawn_pose", c.spawn_pose[:2])
    _check_free_places(world)


def _check_inside_map(world: World, name: str, point: tuple[float, ...]) -> None:
    x0, x1, y0, y1 = world.region.bounds
    if not (x0 <= point[0] <= x1 and y0 <= point[1] <= y1):
        raise ValueError(
            f"{name}={tuple(point)} lies outside map {world.map.name!r}: x must be in [{x0:g}, {x1:g}] and "
            f"y in [{y0:g}, {y1:g}] m"
        )


def _check_free_places(world: World) -> None:
    """A static goal lies outside every obstacle; a static spawn leaves the robot's body clear of every obstacle it
    can meet, and away from a static goal (else every episode would start ended)."""
    c, body, robot, name = world.config, world.body, world.robot, world.map.name
    gx, gy = c.goal_position
    if c.goal == "static" and distance_to_geometry(body, np.array(gx), np.array(gy)) <= 0.0:
        raise ValueError(
            f"goal_position={(gx, gy)} lies inside an obstacle of map {name!r}: the goal could never be reached; "
            "pick a free point"
        )
    if c.spawn_pose is None or c.goal != "static":
        _check_sampled_places(world)
    if c.spawn_pose is None:
        return
    x, y, yaw = c.spawn_pose
    bx, by = x - robot.body_offset * np.cos(yaw), y - robot.body_offset * np.sin(yaw)
    clear = float(distance_to_geometry(body, np.array(bx), np.array(by)))
    if clear < robot.body_radius:
        raise ValueError(
            f"spawn_pose={(x, y, yaw)} puts the robot's body (a disk of radius {robot.body_radius:g} m) "
            f"{'inside' if clear <= 0 else 'against'} an obstacle of map {name!r} ({clear:.3f} m from it): every "
            "episode would start in a collision; pick a free point"
        )
    if c.goal == "static" and np.hypot(x - gx, y - gy) < c.goal_radius:
        raise ValueError(
            f"spawn_pose={(x, y, yaw)} lies within goal_radius={c.goal_radius:g} m of goal_position={(gx, gy)}: "
            "every episode would start at the goal; move one of them"
        )


def _check_sampled_places(world: World) -> None:
    """The points the map lets spawns and goals be drawn from (its keep-out list or clearance) lie outside every
    obstacle: checked on a 5 cm grid of the spawn bounds, so a map whose keep-out list misses an obstacle is an
    error here, not robots spawned inside it."""
    b = world.map.spawn_bounds
    xs, ys = np.meshgrid(np.arange(b.x0, b.x1, SAMPLING_GRID), np.arange(b.y0, b.y1, SAMPLING_GRID))
    free = free_points(world.map, xs, ys)
    inside = free & (distance_to_geometry(world.body, xs, ys) <= 0.0)
    if inside.any():
        x, y = float(xs[inside][0]), float(ys[inside][0])
        raise ValueError(
            f"map {world.map.name!r} lets spawns and goals be drawn inside an obstacle (at ({x:.2f}, {y:.2f}), "
            f"{int(inside.sum())} points of a {SAMPLING_GRID * 100:g} cm grid): cover its obstacles with keepout "
            "rectangles, or drop keepout and give a clearance > 0"
        )
