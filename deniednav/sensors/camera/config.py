"""The camera's configuration, its shading constants, and the optics bundle its kernels read.

:class:`Optics` holds everything that is fixed for one :class:`CameraConfig`: the mounting, the field of view
as ray slopes per column and image heights per row, the floor / background grey per row, and the palette of
the map's materials. It is a NamedTuple, so numba passes it to the kernels as one struct with named fields.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from deniednav.jit import kernel
from deniednav.sim.map_data import MATERIAL_COLOURS, MATERIAL_PATTERNS

#: Direction the single directional light travels in (world frame, not normalised; downwards).
LIGHT_DIRECTION = (-0.5, 0.5, -1.0)
AMBIENT = 0.6
DIFFUSE = 0.45
#: Distance shading: brightness is scaled by ``max(1 - FALLOFF * depth, MIN_DISTANCE_SHADE)``.
FALLOFF = 0.03
MIN_DISTANCE_SHADE = 0.5
FLOOR_GREY = 0.55
BACKGROUND_GREY = 0.7
GOAL_RGB = (255, 0, 255)
#: Hits per column kept (nearest first); a map where a ray crosses more front faces drops the farthest.
MAX_HITS = 32
#: Near clipping distance in front of the camera [m].
NEAR = 1e-3

_NORM = math.sqrt(sum(v * v for v in LIGHT_DIRECTION))
#: Unit vector towards the light (world frame).
LIGHT_X, LIGHT_Y, LIGHT_Z = (-v / _NORM for v in LIGHT_DIRECTION)


@dataclass(frozen=True)
class CameraConfig:
    """The camera's image size, optics and mounting, and the goal marker it alone sees."""

    height: int = 160
    """Image rows [px]."""
    width: int = 160
    """Image columns [px]."""
    hfov: float = 1.92
    """Horizontal field of view [rad] (110 deg)."""
    vfov: float = 2 * math.atan(math.tan(1.92 / 2) * 256 / 512)
    """Vertical field of view [rad] (about 71 deg: a 512 x 256 sensor with the default hfov)."""
    mount_height: float = 0.32
    """Height of the optical centre above the floor [m]."""
    mount_offset: float = 0.025
    """Optical centre ahead of the robot's reference point [m]."""
    goal_radius: float = 0.3
    """Radius of the magenta goal sphere [m]."""
    goal_height: float = 0.25
    """Height of the goal sphere's centre above the goal point [m]."""
    max_depth: float = 30.0
    """Obstacles farther than this are not drawn; the floor's shading stops darkening here [m]."""

    def __post_init__(self) -> None:
        for name in ("height", "width"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 8:
                raise ValueError(f"CameraConfig.{name} must be an integer >= 8 [px], got {value!r}")
        for name in ("hfov", "vfov"):
            value = getattr(self, name)
            if not (0.0 < value < math.pi):
                raise ValueError(f"CameraConfig.{name} must be in (0, pi) rad, got {value!r}")
        for name in ("mount_height", "goal_radius", "max_depth"):
            value = getattr(self, name)
            if not (0.0 < value < math.inf):
                raise ValueError(f"CameraConfig.{name} must be positive and finite [m], got {value!r}")
        for name in ("mount_offset", "goal_height"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"CameraConfig.{name} must be finite [m], got {value!r}")


class Palette(NamedTuple):
    """The map's materials as the kernels read them, one row per material code (read-only arrays)."""

    base: np.ndarray
    """Base RGB (M, 3), int64."""
    line: np.ndarray
    """Line RGB (M, 3), int64."""
    period_u: np.ndarray
    """Line period along the surface (M,) [m]; 0 for no lines."""
    period_z: np.ndarray
    """Line period in height (M,) [m]; 0 for no courses."""
    half_width: np.ndarray
    """Line half width (M,) [m]."""
    stagger: np.ndarray
    """Shift of the u lines on odd courses (M,) [periods]."""
    grain: np.ndarray
    """Brightness ripple along u (M,)."""
    inv_period_u: np.ndarray
    """1 / period_u (M,), 0 for no lines."""
    inv_period_z: np.ndarray
    """1 / period_z (M,), 0 for no courses."""


def _tables() -> tuple[np.ndarray, np.ndarray]:
    """The materials as two arrays: colours (2, M, 3) (base, line) and patterns (7, M) (:class:`Palette`'s order)."""
    patterns = MATERIAL_PATTERNS
    inverse = np.array([[1 / p if p else 0.0 for p in row[:2]] for row in patterns]).reshape(-1, 2)
    colours = np.ascontiguousarray(np.stack([MATERIAL_COLOURS[:, :3], MATERIAL_COLOURS[:, 3:]]))
    rows = np.ascontiguousarray(np.concatenate([patterns.T, inverse.T]))
    for a in (colours, rows):
        a.setflags(write=False)
    return colours, rows


COLOUR_TABLE, PATTERN_TABLE = _tables()


@kernel(fastmath=True, nrt=False, inline=True)
def palette_of(colours: np.ndarray, patterns: np.ndarray) -> Palette:
    """The :class:`Palette` as views of the two tables (built inside the kernel: fewer arrays to pass in)."""
    return Palette(
        colours[0],
        colours[1],
        patterns[0],
        patterns[1],
        patterns[2],
        patterns[3],
        patterns[4],
        patterns[5],
        patterns[6],
    )


class Optics(NamedTuple):
    """Everything fixed for one camera config, as the kernels read it."""

    mount_height: float
    """Height of the optical centre [m]."""
    mount_offset: float
    """Optical centre ahead of the reference point [m]."""
    tan_half_vfov: float
    """tan(vfov / 2): the elevation slope of the image's top edge."""
    column_slope: float
    """2 tan(hfov / 2) / width: the change of ray slope from one column to the next."""
    goal_radius: float
    """Radius of the goal sphere [m]."""
    goal_height: float
    """Height of the goal sphere's centre above the goal point [m]."""
    max_depth: float
    """Nothing farther is drawn [m]."""
    slopes: np.ndarray
    """Per column, the ray slope k (left per forward), (W,)."""
    row_heights: np.ndarray
    """Per row, the normalised image height (+1 at the top), (H,)."""
    grey: np.ndarray
    """Per row, the floor / background grey (H,), uint8."""
    colours: np.ndarray
    """The materials' base and line RGB (2, M, 3), int64: see :func:`palette_of`."""
    patterns: np.ndarray
    """The materials' pattern values (7, M), in :class:`Palette`'s order: see :func:`palette_of`."""


@lru_cache(maxsize=16)
def optics_of(config: CameraConfig) -> Optics:
    """The :class:`Optics` of ``config`` (cached: the tables are built once per config)."""
    w, h = config.width, config.height
    x_ndc = (np.arange(w) + 0.5) / w * 2 - 1
    kcol = -x_ndc * math.tan(config.hfov / 2)
    yrow = 1 - (np.arange(h) + 0.5) / h * 2
    light = -np.array(LIGHT_DIRECTION) / np.linalg.norm(LIGHT_DIRECTION)
    with np.errstate(divide="ignore"):
        depth = np.where(yrow < 0, -config.mount_height / (yrow * math.tan(config.vfov / 2)), np.inf)
    depth = np.minimum(depth, config.max_depth)
    fade = np.maximum(1 - FALLOFF * depth, MIN_DISTANCE_SHADE)
    floor = FLOOR_GREY * (AMBIENT + DIFFUSE * max(light[2], 0.0)) * fade
    grey = np.where(yrow < 0, floor, BACKGROUND_GREY)
    grey = np.clip(np.round(grey * 255), 0, 255).astype(np.uint8)
    for a in (kcol, yrow, grey):
        a.setflags(write=False)
    return Optics(
        mount_height=float(config.mount_height),
        mount_offset=float(config.mount_offset),
        tan_half_vfov=math.tan(config.vfov / 2),
        column_slope=2 * math.tan(config.hfov / 2) / config.width,
        goal_radius=float(config.goal_radius),
        goal_height=float(config.goal_height),
        max_depth=float(config.max_depth),
        slopes=kcol,
        row_heights=yrow,
        grey=grey,
        colours=COLOUR_TABLE,
        patterns=PATTERN_TABLE,
    )
