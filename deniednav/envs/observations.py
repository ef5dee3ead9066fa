"""From world state to observations: sensors, then denial effects inside zones, then the agent's layout (SPEC 4.1)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from gymnasium import spaces

from deniednav.denial.context import Context
from deniednav.denial.history import History
from deniednav.denial.registry import apply_effect, effect
from deniednav.envs.config import EnvConfig
from deniednav.sensors.camera import CameraConfig, render_camera
from deniednav.sensors.lidar import LidarConfig, add_range_noise, cast_lidar
from deniednav.sim.geometry import Geometry

VECTOR_SIZE = 24
IMAGE_KEY = "image"
"""The key of the camera image in a fusion observation."""
VECTOR_KEY = "vector"
"""The key of the 24-vector in a fusion observation."""
GOAL_SCALE = 10.0
"""Distances in the vector are divided by this [m] (and the goal distance capped at 1)."""


def vector_space(n_sectors: int = 20, flags: int = 0) -> spaces.Box:
    """``[min(d/10, 1), (theta + pi) / (2 pi), v_prev, w_prev, l_0/10 ... l_19/10]`` with its true bounds, then
    ``flags`` health flags (0 or 1)."""
    low = np.zeros(4 + n_sectors + flags, dtype=np.float32)
    high = np.ones(4 + n_sectors + flags, dtype=np.float32)
    low[3] = -1.0
    return spaces.Box(low, high, dtype=np.float32)


def observation_space(config: EnvConfig) -> spaces.Space:
    """The single-environment observation space of a modality."""
    h, w = config.image_shape
    image = spaces.Box(0, 255, (h, w, 3), dtype=np.uint8)
    if config.modality == "lidar":
        return vector_space(flags=len(config.flagged_sensors))
    if config.modality == "camera":
        return image
    return spaces.Dict({IMAGE_KEY: image, VECTOR_KEY: vector_space(flags=len(config.flagged_sensors))})


class Denied(NamedTuple):
    """Where each row of a batch is denied, and which environments the rows are (the batch may be a subset)."""

    envs: np.ndarray
    """The environments the rows are (indices)."""
    lidar: np.ndarray
    """Inside the Lidar zone."""
    camera: np.ndarray
    """Inside the camera zone."""
    goal: np.ndarray
    """Inside the goal (GNSS) zone."""
    severity: dict[str, np.ndarray]
    """Per sensor, how strongly its graded effect acts on each row: 1 inside a zone, or for a zone that falls off,
    1 at its centre and 0 at its edge (ones for a sensor whose effect is not graded or whose zones do not fall
    off)."""
    record: np.ndarray
    """Rows whose clean readings go into the memory (a step, or a reset's new episodes; not re-observations)."""
    fresh: np.ndarray
    """Rows whose episode starts with this observation."""


class Memory:
    """The recent clean readings of the sensors whose effect needs them (``freeze``, ``delay``), per environment."""

    def __init__(self, config: EnvConfig, n: int, shapes: dict[str, tuple[tuple[int, ...], type]]) -> None:
        self.histories: dict[str, History] = {}
        for sensor, (shape, dtype) in shapes.items():
            name, params = config.effect(sensor)
            if effect(sensor, name).remembers:
                steps = getattr(params, "steps", 0)  # freeze keeps only its last clean reading, delay only its ring
                self.histories[sensor] = History(n, shape, dtype, keep=steps, clean=not steps)

    def record(self, sensor: str, readings: np.ndarray, inside: np.ndarray, denied: Denied) -> History | None:
        """Push the rows' clean readings (those ``denied.record`` marks) and return the sensor's history."""
        history = self.histories.get(sensor)
        if history is None or not denied.record.any():
            return history
        if denied.record.all():  # a step: every row, without copying the batch
            history.push(denied.envs, readings, inside, denied.fresh)
        else:
            keep = denied.record
            history.push(denied.envs[keep], readings[keep], inside[keep], denied.fresh[keep])
        return history


@dataclass(frozen=True, eq=False)
class Sensors:
    """The robot's sensors on one map, with the task's denial effects."""

    config: EnvConfig
    geometry: Geometry
    """Every obstacle (the camera and the 3-D point cloud see all heights)."""
    lidar: LidarConfig
    lidar_geometry: Geometry
    """The obstacles at the Lidar's height."""
    camera: CameraConfig

    @classmethod
    def build(cls, config: EnvConfig, geometry: Geometry) -> Sensors:
        lidar = LidarConfig(n_rays=config.lidar_rays)
        h, w = config.image_shape
        return cls(config, geometry, lidar, geometry.at_height(lidar.height), CameraConfig(height=h, width=w))

    def memory(self, n: int) -> Memory:
        """The memory ``n`` environments need for these sensors' effects."""
        h, w = self.camera.height, self.camera.width
        shapes: dict[str, tuple[tuple[int, ...], type]] = {
            "lidar": ((self.lidar.n_sectors,), np.float64),
            "camera": ((h, w, 3), np.uint8),
            "goal": ((2,), np.float64),
        }
        return Memory(self.config, n, shapes)

    def lidar_readings(
        self,
        poses: np.ndarray,
        in_zone: np.ndarray,
        stream: np.ndarray,
        memory: Memory | None = None,
        denied: Denied | None = None,
    ) -> np.ndarray:
        """Sector ranges [m], (N, 20): the clean cast, everyday noise, then the zone effect where inside."""
        readings = cast_lidar(self.lidar_geometry, poses, self.lidar)
        if self.config.lidar_noise_std > 0:
            everyone = np.ones(len(poses), np.bool_)
            add_range_noise(readings, everyone, stream, self.config.lidar_noise_std, self.lidar.max_range)
        history = memory.record("lidar", readings, in_zone, denied) if memory and denied else None
        if in_zone.any():
            self._deny("lidar", readings, in_zone, self._context("lidar", stream, history, denied, poses))
        return readings

    def images(
        self,
        poses: np.ndarray,
        goals: np.ndarray,
        in_zone: np.ndarray,
        stream: np.ndarray | None = None,
        memory: Memory | None = None,
        denied: Denied | None = None,
    ) -> np.ndarray:
        """RGB images (N, H, W, 3) uint8, with the camera effect applied where inside a zone (in place: the images
        are new, so only the rows inside cost)."""
        images = render_camera(self.geometry, poses, goals, self.camera)
        history = memory.record("camera", images, in_zone, denied) if memory and denied else None
        if in_zone.any():
            stream = np.zeros(len(poses), np.uint64) if stream is None else stream
            self._deny("camera", images, in_zone, self._context("camera", stream, history, denied, poses))
        return images

    def goal_vector(
        self, dist: np.ndarray, angle: np.ndarray, stream: np.ndarray, memory: Memory, denied: Denied
    ) -> tuple[np.ndarray, np.ndarray]:
        """The goal distance and angle the robot is given: the true ones, or the goal effect's inside a zone."""
        if "goal" not in memory.histories and not denied.goal.any():
            return dist, angle
        stacked = np.empty((len(dist), 2))  # the effects' readings: (distance, angle) per row
        stacked[:, 0], stacked[:, 1] = dist, angle
        history = memory.record("goal", stacked, denied.goal, denied)
        if not denied.goal.any():
            return dist, angle
        self._deny("goal", stacked, denied.goal, self._context("goal", stream, history, denied))
        return stacked[:, 0], stacked[:, 1]

    def _context(
        self,
        sensor: str,
        stream: np.ndarray,
        history: History | None,
        denied: Denied | None,
        poses: np.ndarray | None = None,
    ) -> Context:
        """What ``sensor``'s effect reads besides its readings (without ``denied``: a one-off reading of
        environments ``0..N-1`` at full severity)."""
        return Context(
            stream=stream,
            envs=denied.envs if denied else np.arange(len(stream)),
            severity=denied.severity[sensor] if denied else None,
            history=history,
            poses=poses,
            geometry=self.geometry,
            max_range=self.lidar.max_range,
        )

    def _deny(self, sensor: str, readings: np.ndarray, inside: np.ndarray, context: Context) -> None:
        """In place: the config's effect of ``sensor`` on the rows of ``readings`` inside its zone."""
        name, params = self.config.effect(sensor)
        apply_effect(sensor, name, params, readings, inside, context)

    def observe(
        self,
        poses: np.ndarray,
        goals: np.ndarray,
        prev_actions: np.ndarray,
        dist: np.ndarray,
        angle: np.ndarray,
        denied: Denied,
        stream: np.ndarray,
        memory: Memory,
    ) -> np.ndarray | dict[str, np.ndarray]:
        """The batch of observations in the modality's layout."""
        if self.config.modality == "camera":
            return self.images(poses, goals, denied.camera, stream, memory, denied)
        dist, angle = self.goal_vector(dist, angle, stream, memory, denied)
        flagged = self.config.flagged_sensors
        vector = np.empty((len(poses), VECTOR_SIZE + len(flagged)), dtype=np.float32)
        vector[:, 0] = np.minimum(dist / GOAL_SCALE, 1.0)
        vector[:, 1] = (angle + math.pi) / (2.0 * math.pi)
        vector[:, 2:4] = prev_actions
        readings = self.lidar_readings(poses, denied.lidar, stream, memory, denied)
        vector[:, 4:VECTOR_SIZE] = readings / self.lidar.max_range
        for k, sensor in enumerate(flagged):
            vector[:, VECTOR_SIZE + k] = getattr(denied, sensor)
        if self.config.modality == "lidar":
            return vector
        return {IMAGE_KEY: self.images(poses, goals, denied.camera, stream, memory, denied), VECTOR_KEY: vector}
