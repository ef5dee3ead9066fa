"""A map compiled into flat arrays for the numba kernels, and free-space tests for sampling.

Layouts (all float64, C-contiguous):

* ``segments`` (S, 8): ``ax, ay, bx, by, nx, ny, z0, z1``: one footprint edge of a box, counter-clockwise,
  with its outward unit normal ``n``. A ray only needs the edges that face it (``(p - a) . n > 0``).
* ``circles`` (C, 5): ``cx, cy, r, z0, z1``.
* ``boxes`` (B, 8): ``cx, cy, cos(yaw), sin(yaw), half_length, half_thickness, z0, z1`` for 3-D slab tests.

Materials are integer codes into :data:`deniednav.sim.map_data.MATERIALS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from deniednav.sim.map_data import MATERIALS, Map


@dataclass(frozen=True, eq=False)
class Geometry:
    """Obstacles of one map as arrays (or the subset of them that reaches one height)."""

    segments: np.ndarray
    segment_material: np.ndarray
    circles: np.ndarray
    circle_material: np.ndarray
    boxes: np.ndarray
    box_material: np.ndarray

    def at_height(self, z: float) -> Geometry:
        """The obstacles whose height range covers ``z`` (what a sensor or body at that height meets)."""
        s = (self.segments[:, 6] <= z) & (z <= self.segments[:, 7])
        c = (self.circles[:, 3] <= z) & (z <= self.circles[:, 4])
        b = (self.boxes[:, 6] <= z) & (z <= self.boxes[:, 7])
        return Geometry(
            segments=np.ascontiguousarray(self.segments[s]),
            segment_material=np.ascontiguousarray(self.segment_material[s]),
            circles=np.ascontiguousarray(self.circles[c]),
            circle_material=np.ascontiguousarray(self.circle_material[c]),
            boxes=np.ascontiguousarray(self.boxes[b]),
            box_material=np.ascontiguousarray(self.box_material[b]),
        )


def compile_map(m: Map) -> Geometry:
    """Flatten a map's obstacles into the array layouts above."""
    return _compile_cached(m)


@lru_cache(maxsize=32)
def _compile_cached(m: Map) -> Geometry:
    segments, seg_mat, boxes, box_mat = [], [], [], []
    for box in m.boxes:
        corners = box.corners()
        code = MATERIALS.index(box.material)
        for k in range(4):
            a, b = corners[k], corners[(k + 1) % 4]
            edge = b - a
            normal = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)  # outward for a CCW polygon
            segments.append([a[0], a[1], b[0], b[1], normal[0], normal[1], box.z0, box.z1])
            seg_mat.append(code)
        c, s = np.cos(box.yaw), np.sin(box.yaw)
        boxes.append([box.center[0], box.center[1], c, s, box.length / 2, box.thickness / 2, box.z0, box.z1])
        box_mat.append(code)
    circles = [[c.center[0], c.center[1], c.radius, c.z0, c.z1] for c in m.circles]
    circ_mat = [MATERIALS.index(c.material) for c in m.circles]
    return Geometry(
        segments=np.array(segments, dtype=np.float64).reshape(-1, 8),
        segment_material=np.array(seg_mat, dtype=np.int32),
        circles=np.array(circles, dtype=np.float64).reshape(-1, 5),
        circle_material=np.array(circ_mat, dtype=np.int32),
        boxes=np.array(boxes, dtype=np.float64).reshape(-1, 8),
        box_material=np.array(box_mat, dtype=np.int32),
    )


def distance_to_obstacles(m: Map, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Distance from each point to the nearest obstacle footprint (0 inside one) [m]."""
    return distance_to_geometry(compile_map(m), x, y)


def distance_to_geometry(g: Geometry, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Distance from each point to the nearest footprint of ``g``'s boxes and circles (0 inside one) [m]: with
    :meth:`Geometry.at_height`, what a body at that height keeps from the obstacles it can meet."""
    d = np.full(np.shape(x), np.inf)
    for cx, cy, c, s, hl, ht, _, _ in g.boxes:
        lx = (x - cx) * c + (y - cy) * s
        ly = -(x - cx) * s + (y - cy) * c
        d = np.minimum(d, np.hypot(np.maximum(np.abs(lx) - hl, 0), np.maximum(np.abs(ly) - ht, 0)))
    for cx, cy, r, _, _ in g.circles:
        d = np.minimum(d, np.maximum(np.hypot(x - cx, y - cy) - r, 0))
    return d


def free_points(m: Map, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Which points may hold a spawn or a goal (SPEC 1.1 and 1.3)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    k = m.keep_in
    ok = (x >= k.x0) & (x <= k.x1) & (y >= k.y0) & (y <= k.y1)
    if m.keepout is None:
        return ok & (distance_to_obstacles(m, x, y) >= m.clearance)
    for rect in m.keepout:
        ok &= ~rect.contains_strictly(x, y)
    return ok
