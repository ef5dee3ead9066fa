"""Map data: obstacles as extruded 2-D shapes, placement rectangles, the map itself and its surface materials.

Plain frozen dataclasses and constants, with no behaviour beyond geometry of one shape: the loader
(:mod:`deniednav.sim.maps`), the compiled arrays (:mod:`deniednav.sim.geometry`), the camera and the viewer
all read them, and this module imports nothing of deniednav.

A material is part of the world, not of a sensor: its colours and its pattern (mortar, grout, plank joints)
say what the surface looks like, and both the camera and the top-down viewer draw it from this table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Material:
    """What a surface looks like: its colour, the colour of its lines and the pattern the lines draw."""

    name: str
    rgb: tuple[int, int, int]
    """Base colour (0..255)."""
    line_rgb: tuple[int, int, int]
    """Colour of the lines: mortar, grout, plank joints (0..255)."""
    period_u: float = 0.0
    """Line period along the surface [m] (0: no lines across it)."""
    period_z: float = 0.0
    """Line period in height [m] (0: no courses)."""
    half_width: float = 0.0
    """Half width of a line [m]."""
    stagger: float = 0.0
    """Shift of the lines along the surface on odd courses [periods]."""
    grain: float = 0.0
    """Brightness ripple along the surface (wood grain) [-]."""

    @property
    def pattern(self) -> tuple[float, float, float, float, float]:
        """``period_u, period_z, half_width, stagger, grain``: one row of :data:`MATERIAL_PATTERNS`."""
        return (self.period_u, self.period_z, self.half_width, self.stagger, self.grain)


#: The surface materials, in the order of their integer codes. No colour has a low green with high red and
#: blue: that is reserved for the camera's goal marker.
MATERIAL_TABLE: tuple[Material, ...] = (
    Material("wood", (143, 94, 54), (115, 74, 41), period_u=0.30, half_width=0.006, grain=0.08),
    Material("tiles", (209, 209, 201), (143, 143, 140), period_u=0.25, period_z=0.25, half_width=0.008),
    Material("bricks", (158, 66, 43), (189, 179, 163), period_u=0.30, period_z=0.12, half_width=0.009, stagger=0.5),
    Material("red", (204, 18, 13), (204, 18, 13)),
    Material("grey", (140, 140, 145), (140, 140, 145)),
)

#: Material names in the order of their integer codes (what a map file's ``material`` may be).
MATERIALS: tuple[str, ...] = tuple(m.name for m in MATERIAL_TABLE)

#: Per material code: base RGB then line RGB (0..255), shape (M, 6).
MATERIAL_COLOURS = np.array([m.rgb + m.line_rgb for m in MATERIAL_TABLE], dtype=np.int64)
#: Per material code: :attr:`Material.pattern`, shape (M, 5).
MATERIAL_PATTERNS = np.array([m.pattern for m in MATERIAL_TABLE], dtype=np.float64)
for _table in (MATERIAL_COLOURS, MATERIAL_PATTERNS):
    _table.setflags(write=False)


@dataclass(frozen=True)
class Box:
    """A rotated rectangle extruded over a height range."""

    name: str
    center: tuple[float, float]
    """Centre of the footprint [m]."""
    yaw: float
    """Rotation of the footprint's length axis from the x axis [rad]."""
    length: float
    """Extent along the rotated x axis [m]."""
    thickness: float
    """Extent along the rotated y axis [m]."""
    z0: float
    """Bottom of the height range [m]."""
    z1: float
    """Top of the height range [m]."""
    material: str

    def corners(self) -> np.ndarray:
        """The four footprint corners, counter-clockwise, shape (4, 2) [m]."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hl, ht = self.length / 2, self.thickness / 2
        local = np.array([[hl, -ht], [hl, ht], [-hl, ht], [-hl, -ht]])
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.array(self.center)


@dataclass(frozen=True)
class Circle:
    """A disk extruded over a height range."""

    name: str
    center: tuple[float, float]
    """Centre [m]."""
    radius: float
    """Radius [m]."""
    z0: float
    """Bottom of the height range [m]."""
    z1: float
    """Top of the height range [m]."""
    material: str


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle ``x0 < x < x1, y0 < y < y1`` (bounds may be infinite)."""

    x0: float
    x1: float
    y0: float
    y1: float

    def contains_strictly(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return (x > self.x0) & (x < self.x1) & (y > self.y0) & (y < self.y1)


@dataclass(frozen=True)
class Map:
    """A world: obstacles, where the robot and the goal may be placed, and where zones may be drawn."""

    name: str
    description: str
    boxes: tuple[Box, ...]
    circles: tuple[Circle, ...]
    spawn_bounds: Rect
    """Where spawn, goal and zone centres are drawn from [m]."""
    keep_in: Rect
    """A sampled point outside this rectangle is rejected [m]."""
    keepout: tuple[Rect, ...] | None
    """Rejection rectangles; ``None`` means: keep ``clearance`` from every obstacle instead."""
    clearance: float
    """Distance kept from every obstacle when there is no keep-out list [m]."""

    @property
    def size(self) -> float:
        """The smaller side of the spawn bounds [m]: no denial zone may be larger."""
        b = self.spawn_bounds
        return min(b.x1 - b.x0, b.y1 - b.y0)
