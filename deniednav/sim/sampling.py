"""Rejection sampling of free points (spawns and goals) inside numba kernels (SPEC 1.1, 1.3, 4.2).

The numba test mirrors :func:`deniednav.sim.geometry.free_points`, which is the readable reference and is
checked against this one in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from deniednav.jit import kernel
from deniednav.sim.geometry import compile_map
from deniednav.sim.map_data import Map
from deniednav.sim.rng import uniform

MAX_TRIES = 100_000


class SamplingError(ValueError):
    """No spawn or goal point that keeps the task's distances was found on a map in ``MAX_TRIES`` draws; the
    message names the map and the requirement."""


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


@kernel()
def is_free(
    x: float,
    y: float,
    keep_in: np.ndarray,
    keepout: np.ndarray,
    clearance: float,
    boxes: np.ndarray,
    circles: np.ndarray,
) -> bool:
    if x < keep_in[0] or x > keep_in[1] or y < keep_in[2] or y > keep_in[3]:
        return False
    for k in range(keepout.shape[0]):
        if keepout[k, 0] < x < keepout[k, 1] and keepout[k, 2] < y < keepout[k, 3]:
            return False
    if clearance < 0.0:
        return True
    for k in range(boxes.shape[0]):
        dx, dy = x - boxes[k, 0], y - boxes[k, 1]
        lx = abs(dx * boxes[k, 2] + dy * boxes[k, 3]) - boxes[k, 4]
        ly = abs(-dx * boxes[k, 3] + dy * boxes[k, 2]) - boxes[k, 5]
        if math.hypot(max(lx, 0.0), max(ly, 0.0)) < clearance:
            return False
    for k in range(circles.shape[0]):
        if math.hypot(x - circles[k, 0], y - circles[k, 1]) - circles[k, 2] < clearance:
            return False
    return True


@kernel()
def sample_free_point(
    stream: np.ndarray,
    i: int,
    bounds: np.ndarray,
    keep_in: np.ndarray,
    keepout: np.ndarray,
    clearance: float,
    boxes: np.ndarray,
    circles: np.ndarray,
    away_x: float,
    away_y: float,
    min_dist: float,
) -> tuple[float, float]:
    """A free point at least ``min_dist`` from ``(away_x, away_y)``, drawn from stream ``i``.

    Returns NaNs if none is found in ``MAX_TRIES`` draws (the caller raises).
    """
    for _ in range(MAX_TRIES):
        x = uniform(stream, i, bounds[0], bounds[1])
        y = uniform(stream, i, bounds[2], bounds[3])
        if math.hypot(x - away_x, y - away_y) >= min_dist and is_free(
            x, y, keep_in, keepout, clearance, boxes, circles
        ):
            return x, y
    return math.nan, math.nan
