"""From world state to observations: sensors, then denial effects inside zones, then the agent's layout (SPEC 4.1)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from deniednav.denial.camera_effects import perturb_camera
from deniednav.denial.lidar_effects import perturb_lidar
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


def vector_space(n_sectors: int = 20) -> spaces.Box:
    """``[min(d/10, 1), (theta + pi) / (2 pi), v_prev, w_prev, l_0/10 ... l_19/10]`` with its true bounds."""
    low = np.zeros(4 + n_sectors, dtype=np.float32)
    high = np.ones(4 + n_sectors, dtype=np.float32)
    low[3] = -1.0
    return spaces.Box(low, high, dtype=np.float32)


def observation_space(config: EnvConfig) -> spaces.Space:
    """The single-environment observation space of a modality."""
    h, w = config.image_shape
    image = spaces.Box(0, 255, (h, w, 3), dtype=np.uint8)
    if config.modality == "lidar":
        return vector_space()
    if config.modality == "camera":
        return image
    return spaces.Dict({IMAGE_KEY: image, VECTOR_KEY: vector_space()})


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

    def lidar_readings(self, poses: np.ndarray, in_zone: np.ndarray, stream: np.ndarray) -> np.ndarray:
        """Sector ranges [m], (N, 20): the clean cast, everyday noise, then the zone effect where inside."""
        readings = cast_lidar(self.lidar_geometry, poses, self.lidar)
        if self.config.lidar_noise_std > 0:
            add_range_noise(readings, np.ones(len(poses), np.bool_), stream, self.config.lidar_noise_std,
                            self.lidar.max_range)  # fmt: skip
        if in_zone.any():
            readings = perturb_lidar(
                self.config.lidar_effect, readings, poses, in_zone, stream, self.config.lidar_effect_std,
                self.geometry, self.lidar.max_range,
            )  # fmt: skip
        return readings

    def images(self, poses: np.ndarray, goals: np.ndarray, in_zone: np.ndarray) -> np.ndarray:
        """RGB images (N, H, W, 3) uint8, with the camera effect applied where inside a zone."""
        images = render_camera(self.geometry, poses, goals, self.camera)
        return perturb_camera(self.config.camera_effect, images, in_zone)

    def observe(
        self, poses: np.ndarray, goals: np.ndarray, prev_actions: np.ndarray, dist: np.ndarray, angle: np.ndarray,
        in_lidar_zone: np.ndarray, in_camera_zone: np.ndarray, stream: np.ndarray,
    ) -> np.ndarray | dict[str, np.ndarray]:  # fmt: skip
        """The batch of observations in the modality's layout."""
        if self.config.modality == "camera":
            return self.images(poses, goals, in_camera_zone)
        vector = np.empty((len(poses), VECTOR_SIZE), dtype=np.float32)
        vector[:, 0] = np.minimum(dist / GOAL_SCALE, 1.0)
        vector[:, 1] = (angle + math.pi) / (2.0 * math.pi)
        vector[:, 2:4] = prev_actions
        vector[:, 4:] = self.lidar_readings(poses, in_lidar_zone, stream) / self.lidar.max_range
        if self.config.modality == "lidar":
            return vector
        return {IMAGE_KEY: self.images(poses, goals, in_camera_zone), VECTOR_KEY: vector}
