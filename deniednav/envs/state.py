"""The batch's state: one row per environment, and the constant arrays a batch of that size hands out.

:class:`BatchState` is gymnax's ``EnvState`` on numpy: every array that changes during an episode, with one row
per environment. :meth:`BatchState.subset` copies some rows and :meth:`BatchState.assign` writes them back, so a
part of the batch can be observed (or re-observed) without hand-saving any of its random streams.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from deniednav.envs.task import Robots
from deniednav.sensors.kinds import SENSORS, Sensor

INFO_KEYS = (
    "outcome",
    "position",
    "yaw",
    "goal",
    "dist_to_goal",
    "angle_to_goal",
    "in_lidar_zone",
    "in_camera_zone",
    "in_goal_zone",
    "steps",
    "lidar_denied_by",
    "camera_denied_by",
    "goal_denied_by",
)
"""The keys of a step's ``info``, in the order it lists them."""


@dataclass(frozen=True, eq=False)
class BatchState:
    """Per-environment arrays, row ``i`` for environment ``i``; the arrays change in place, never the fields."""

    poses: np.ndarray
    """``x, y, yaw`` of each robot's reference point (N, 3) [m, m, rad]."""
    wheels: np.ndarray
    """The wheels' current linear and angular speeds (N, 2)."""
    prev_actions: np.ndarray
    """The last (clipped) action ``v, w`` (N, 2)."""
    goals: np.ndarray
    """The goal of each episode (N, 2) [m]."""
    steps: np.ndarray
    """Steps taken in each episode (N,)."""
    episode_stream: np.ndarray
    """SplitMix64 state of the stream that draws spawns, goals and zone centres (N,) uint64."""
    sensor_stream: np.ndarray
    """SplitMix64 state of the stream that draws sensor noise and denial effects (N,) uint64."""
    has_previous: np.ndarray
    """Whether the environment ran an episode since it was seeded (its final pose anchors a ``previous_pose``
    goal) (N,)."""
    needs_reset: np.ndarray
    """Whether the environment's episode ended and the next step starts a new one (``NEXT_STEP``) (N,)."""
    dist: np.ndarray
    """True distance to the goal (N,) [m]."""
    angle: np.ndarray
    """True heading-relative angle to the goal (N,) [rad]."""
    outcome: np.ndarray
    """How the last step left each episode, an :class:`~deniednav.envs.task.Outcome` (N,) int8."""
    centers: dict[Sensor, np.ndarray]
    """Per sensor, the centre of its square zone in each environment (N, 2) [m]."""
    zone_starts: np.ndarray
    """Where each of ``config.zones`` is at each environment's episode start (K, N, 2) [m]."""

    @classmethod
    def zeros(cls, n: int, zone_center: np.ndarray, further: int) -> BatchState:
        """The state of ``n`` environments before their first reset: square zones at ``zone_center``."""
        return cls(
            poses=np.zeros((n, 3)),
            wheels=np.zeros((n, 2)),
            prev_actions=np.zeros((n, 2)),
            goals=np.zeros((n, 2)),
            steps=np.zeros(n, dtype=np.int64),
            episode_stream=np.zeros(n, dtype=np.uint64),
            sensor_stream=np.zeros(n, dtype=np.uint64),
            has_previous=np.zeros(n, dtype=np.bool_),
            needs_reset=np.zeros(n, dtype=np.bool_),
            dist=np.zeros(n),
            angle=np.zeros(n),
            outcome=np.zeros(n, dtype=np.int8),
            centers={sensor: np.tile(zone_center, (n, 1)) for sensor in SENSORS},
            zone_starts=np.zeros((further, n, 2)),
        )

    @property
    def num_envs(self) -> int:
        return len(self.poses)

    @cached_property
    def robot_fields(self) -> tuple:
        """The fields of a :class:`~deniednav.envs.task.Robots` (the arrays the task kernels reset and judge), as
        the plain tuple those kernels take; built once, as the arrays change in place, never the fields."""
        return tuple(
            Robots(
                poses=self.poses,
                goals=self.goals,
                wheels=self.wheels,
                prev_actions=self.prev_actions,
                steps=self.steps,
                outcome=self.outcome,
            )
        )

    def subset(self, rows: np.ndarray) -> BatchState:
        """A copy of the ``rows`` (an index array or a bool mask: numpy copies on such indexing; a slice would give
        views), as a state of their own."""
        arrays = {f.name: getattr(self, f.name)[rows] for f in _ROW_FIELDS}
        centers = {sensor: values[rows] for sensor, values in self.centers.items()}
        return BatchState(**arrays, centers=centers, zone_starts=self.zone_starts[:, rows])

    def assign(self, rows: np.ndarray, part: BatchState) -> None:
        """Write ``part`` (a :meth:`subset` of the same ``rows``) back into those rows."""
        for f in _ROW_FIELDS:
            getattr(self, f.name)[rows] = getattr(part, f.name)
        for sensor, values in self.centers.items():
            values[rows] = part.centers[sensor]
        self.zone_starts[:, rows] = part.zone_starts


_ROW_FIELDS = tuple(f for f in dataclasses.fields(BatchState) if f.name not in ("centers", "zone_starts"))


@dataclass(frozen=True, eq=False)
class BatchConstants:
    """Read-only arrays a batch of ``n`` environments hands out at every step, allocated once."""

    index: np.ndarray
    """``0 .. n-1``: every row is its own environment."""
    ones: np.ndarray
    """A severity of 1 for every row."""
    all: np.ndarray
    """Every environment (a mask)."""
    none: np.ndarray
    """No environment (a mask): the answer for a sensor without zones."""
    info_masks: dict[str, np.ndarray]
    """``_key`` for every info key: every environment has every entry."""
    undenied: dict[Sensor, np.ndarray]
    """Per sensor, the ``*_denied_by`` of a batch nobody is denied in."""

    @classmethod
    def build(cls, n: int, denied_names: dict[Sensor, np.ndarray]) -> BatchConstants:
        everyone, nobody = _read_only(np.ones(n, dtype=np.bool_)), _read_only(np.zeros(n, dtype=np.bool_))
        undenied = {sensor: _read_only(np.full(n, "", names.dtype)) for sensor, names in denied_names.items()}
        return cls(
            index=np.arange(n),
            ones=np.ones(n),
            all=everyone,
            none=nobody,
            info_masks={"_" + key: everyone for key in INFO_KEYS},
            undenied=undenied,
        )


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array
