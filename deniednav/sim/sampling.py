"""Rejection sampling of free points (spawns and goals) inside numba kernels (SPEC 1.1, 1.3, 4.2).

The numba test mirrors :func:`deniednav.sim.geometry.free_points`, which is the readable reference and is
checked against this one in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from deniednav.jit import kernel
from deniednav.sim.geometry import compile_map
from deniednav.sim.map_data import Map
from deniednav.sim.rng import uniform

MAX_TRIES = 100_000


class SamplingError(ValueError):
    """No spawn or goal point that keeps the task's distances was found on a map in ``MAX_TRIES`` draws; the
    message names the map and the requirement."""


class Region(NamedTuple):
    """A :class:`SamplingRegion` as the kernels see it (a struct of its arrays, in the same order)."""

    bounds: np.ndarray
    keep_in: np.ndarray
    keepout: np.ndarray
    clearance: float
    boxes: np.ndarray
    circles: np.ndarray


@dataclass(frozen=True, eq=False)
class SamplingRegion:
    """Where points may be drawn, as arrays: ``bounds`` and ``keep_in`` are ``xmin, xmax, ymin, ymax``."""

    bounds: np.ndarray
    keep_in: np.ndarray
    keepout: np.ndarray
    """(K, 4) rectangles ``x0, x1, y0, y1``; points strictly inside are rejected."""
    clearance: float
    """Distance to keep from every obstacle [m]; negative when the map has a keep-out list instead."""
    boxes: np.ndarray
    circles: np.ndarray

    @classmethod
    def from_map(cls, m: Map) -> SamplingRegion:
        g = compile_map(m)
        b, k = m.spawn_bounds, m.keep_in
        keepout = [(r.x0, r.x1, r.y0, r.y1) for r in (m.keepout or ())]
        return cls(
            bounds=np.array([b.x0, b.x1, b.y0, b.y1]),
            keep_in=np.array([k.x0, k.x1, k.y0, k.y1]),
            keepout=np.array(keepout, dtype=np.float64).reshape(-1, 4),
            clearance=-1.0 if m.keepout is not None else m.clearance,
            boxes=g.boxes,
            circles=g.circles,
        )

    def region(self) -> Region:
        """The kernels' view of it."""
        return Region(
            bounds=self.bounds,
            keep_in=self.keep_in,
            keepout=self.keepout,
            clearance=self.clearance,
            boxes=self.boxes,
            circles=self.circles,
        )

    def fields(self) -> tuple:
        """The fields of its :class:`Region`, as a plain tuple: what a kernel called from Python takes (numba
        dispatches a tuple faster than a NamedTuple) and names again inside."""
        return tuple(self.region())


@kernel()
def is_free(x: float, y: float, region: Region) -> bool:
    """Whether ``(x, y)`` lies inside the keep-in rectangle, outside every keep-out rectangle and at least the
    clearance from every obstacle (no obstacle check when the clearance is negative: a keep-out list)."""
    r = region
    if x < r.keep_in[0] or x > r.keep_in[1] or y < r.keep_in[2] or y > r.keep_in[3]:
        return False
    for k in range(r.keepout.shape[0]):
        if r.keepout[k, 0] < x < r.keepout[k, 1] and r.keepout[k, 2] < y < r.keepout[k, 3]:
            return False
    if r.clearance < 0.0:
        return True
    for k in range(r.boxes.shape[0]):
        dx, dy = x - r.boxes[k, 0], y - r.boxes[k, 1]
        lx = abs(dx * r.boxes[k, 2] + dy * r.boxes[k, 3]) - r.boxes[k, 4]
        ly = abs(-dx * r.boxes[k, 3] + dy * r.boxes[k, 2]) - r.boxes[k, 5]
        if math.hypot(max(lx, 0.0), max(ly, 0.0)) < r.clearance:
            return False
    for k in range(r.circles.shape[0]):
        if math.hypot(x - r.circles[k, 0], y - r.circles[k, 1]) - r.circles[k, 2] < r.clearance:
            return False
    return True


@kernel()
def sample_free_point(
    stream: np.ndarray, i: int, region: Region, away_x: float, away_y: float, min_dist: float
) -> tuple[float, float]:
    """A free point at least ``min_dist`` from ``(away_x, away_y)``, drawn from stream ``i``.

    Returns NaNs if none is found in ``MAX_TRIES`` draws (the caller raises).
    """
    bounds = region.bounds
    for _ in range(MAX_TRIES):
        x = uniform(stream, i, bounds[0], bounds[1])
        y = uniform(stream, i, bounds[2], bounds[3])
        if math.hypot(x - away_x, y - away_y) >= min_dist and is_free(x, y, region):
            return x, y
    return math.nan, math.nan
