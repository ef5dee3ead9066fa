"""What a denial effect may read besides the readings it changes: one :class:`Context` per call, the same for
every effect of every sensor, so that one dispatcher (:func:`deniednav.denial.registry.apply_effect`) applies
them all."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from deniednav.denial.history import History
from deniednav.sensors.lidar import LidarConfig
from deniednav.sim.geometry import Geometry


class Context(NamedTuple):
    """The batch an effect acts on, beside its readings: one entry per row for the arrays."""

    stream: np.ndarray
    """(N,) uint64: the rows' sensor-noise streams (:mod:`deniednav.sim.rng`); an effect advances only the
    streams of the rows inside its zone."""
    envs: np.ndarray
    """(N,) int: the environments the rows are (the batch may be a subset), to find their history."""
    severity: np.ndarray | None = None
    """(N,) float64, 0 to 1: how strongly a graded effect acts on each row (None: 1 everywhere)."""
    history: History | None = None
    """The sensor's recent clean readings, for ``freeze`` and ``delay`` (None: a one-off reading, which those
    effects leave clean)."""
    poses: np.ndarray | None = None
    """(N, 3) robot poses ``(x, y, theta)`` [m, rad], for effects that sense the world again (the Lidar's
    ``gaussian`` point cloud)."""
    geometry: Geometry | None = None
    """Every obstacle of the map (all heights), for the same effects."""
    max_range: float = LidarConfig().max_range
    """The Lidar's maximum range [m]: what a dropped sector reads and where noisy ranges are clipped."""
