"""The picture of a :class:`~deniednav.envs.frame.Frame`: what ``render()`` returns for ``render_mode="rgb_array"``,
the map from above, beside the camera's image for the camera and fusion modalities.

As in gymnasium's own environments, the env owns the code that draws it, so ``render()`` needs nothing above the
envs layer; ``deniednav.viz`` reuses these drawing functions (they take a matplotlib ``Axes``) for its richer
figures. matplotlib is imported only when a picture is drawn.
"""

from __future__ import annotations

import math
from typing import Any

import matplotlib.patches as mpatches
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from deniednav.envs.frame import Frame, ZoneView
from deniednav.sensors.kinds import Sensor
from deniednav.sim.map_data import MATERIAL_COLOURS, MATERIALS, Map

LIDAR_ZONE_COLOUR = "#d62728"  # translucent red
GOAL_ZONE_COLOUR = "#CC79A7"
CAMERA_ZONE_COLOUR = "#1f77b4"  # translucent blue
GOAL_COLOUR = "#ff00ff"
RAY_COLOUR = "#2ca02c"
ZONE_COLOURS = {Sensor.LIDAR: LIDAR_ZONE_COLOUR, Sensor.CAMERA: CAMERA_ZONE_COLOUR, Sensor.GOAL: GOAL_ZONE_COLOUR}
ZONE_LABELS = {Sensor.LIDAR: "Lidar zone", Sensor.CAMERA: "camera zone", Sensor.GOAL: "goal zone"}


def material_colour(material: str) -> tuple[float, float, float]:
    """The base colour the camera gives a material, for a consistent legend."""
    r, g, b = MATERIAL_COLOURS[MATERIALS.index(material), :3] / 255.0
    return float(r), float(g), float(b)


def draw_map(ax: Axes, m: Map, keepout: bool = True) -> None:
    """Obstacles (coloured by material, lighter when they stand above the Lidar) and the keep-out regions."""
    b = m.spawn_bounds
    ax.add_patch(mpatches.Rectangle((b.x0, b.y0), b.x1 - b.x0, b.y1 - b.y0, fc="#f4f4f4", ec="none", zorder=0))
    if keepout and m.keepout:
        for r in m.keepout:
            x0, x1 = max(r.x0, b.x0 - 1), min(r.x1, b.x1 + 1)
            y0, y1 = max(r.y0, b.y0 - 1), min(r.y1, b.y1 + 1)
            hatched: dict[str, Any] = {"fc": "none", "ec": "#9a9a9a", "hatch": "///", "lw": 0.4, "zorder": 1}
            ax.add_patch(mpatches.Rectangle((x0, y0), x1 - x0, y1 - y0, **hatched))
    for box in m.boxes:
        alpha = 0.45 if box.z0 > 0.288 or box.z1 < 0.288 else 1.0
        colour = material_colour(box.material)
        ax.add_patch(
            mpatches.Polygon(box.corners(), closed=True, fc=colour, ec="#333333", lw=0.5, alpha=alpha, zorder=3)
        )
    for c in m.circles:
        colour = material_colour(c.material)
        ax.add_patch(mpatches.Circle(c.center, c.radius, fc=colour, ec="#333333", lw=0.5, zorder=3))
    ax.set_xlim(b.x0 - 0.6, b.x1 + 0.6)
    ax.set_ylim(b.y0 - 0.6, b.y1 + 0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def draw_zone(ax: Axes, center: np.ndarray, side: float, colour: str, label: str) -> None:
    """A square denial zone, translucent."""
    if side <= 0:
        return
    corner = (center[0] - side / 2, center[1] - side / 2)
    style: dict[str, Any] = {"fc": colour, "alpha": 0.18, "ec": colour, "lw": 1.2, "zorder": 2, "label": label}
    ax.add_patch(mpatches.Rectangle(corner, side, side, **style))


def draw_zone_view(ax: Axes, zone: ZoneView) -> None:
    """A zone where it is now: translucent while it is on, faint and dashed while it is off."""
    (cx, cy), (hx, hy), colour = zone.center, zone.half, ZONE_COLOURS[zone.sensor]
    if zone.square:
        draw_zone(ax, np.array(zone.center), 2 * hx, colour, ZONE_LABELS[zone.sensor])
        return
    style: dict[str, Any] = {"fc": colour, "ec": colour, "lw": 1.2, "zorder": 2}
    style |= {"alpha": 0.18, "ls": "-"} if zone.on else {"alpha": 0.05, "ls": "--"}
    if zone.shape == "circle":
        ax.add_patch(mpatches.Circle((cx, cy), hx, **style))
    else:
        ax.add_patch(mpatches.Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, **style))


def draw_robot(ax: Axes, pose: np.ndarray, body_radius: float = 0.25, body_offset: float = 0.045) -> None:
    """The body disk and an arrow along the heading."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    body = (x - body_offset * c, y - body_offset * s)
    ax.add_patch(mpatches.Circle(body, body_radius, fc="#4d4d4d", ec="black", alpha=0.85, zorder=5))
    ax.add_patch(mpatches.FancyArrow(x, y, 0.35 * c, 0.35 * s, width=0.05, head_width=0.16, color="white", zorder=6))


def draw_lidar(ax: Axes, pose: np.ndarray, sectors: np.ndarray, mount_offset: float = 0.125) -> None:
    """One ray per sector, at the sector's centre angle, as long as its reading."""
    x, y, yaw = pose
    sx, sy = x + mount_offset * math.cos(yaw), y + mount_offset * math.sin(yaw)
    n = len(sectors)
    angles = yaw - math.pi / 2 + (np.arange(n) + 0.5) * math.pi / n
    for a, r in zip(angles, sectors, strict=True):
        ax.plot([sx, sx + r * math.cos(a)], [sy, sy + r * math.sin(a)], color=RAY_COLOUR, lw=0.8, alpha=0.8, zorder=4)


def draw_frame(ax: Axes, frame: Frame, sectors: np.ndarray | None = None) -> None:
    """Everything of a frame: map, zones, goal, Lidar rays and robot. The rays are ``sectors`` when given (what
    the agent observed), else what the Lidar reads now."""
    draw_map(ax, frame.map)
    for zone in frame.zones:
        draw_zone_view(ax, zone)
    goal = frame.goal
    ax.add_patch(
        mpatches.Circle((goal[0], goal[1]), frame.goal_radius, fc=GOAL_COLOUR, alpha=0.25, ec=GOAL_COLOUR, zorder=4)
    )
    ax.plot(*goal, marker="*", color=GOAL_COLOUR, ms=12, mec="black", mew=0.5, zorder=7, ls="none", label="goal")
    draw_lidar(ax, frame.pose, frame.lidar if sectors is None else sectors)
    draw_robot(ax, frame.pose)


def figure_to_array(fig: Figure) -> np.ndarray:
    """The figure drawn, as an RGB array (height, width, 3) uint8."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def draw_camera(ax: Axes, image: np.ndarray, title: str | None = None, colour: str = "black") -> None:
    """A camera image as it is (one screen pixel per image pixel at its size), without axes, under ``title``."""
    ax.imshow(image, interpolation="nearest")
    ax.set_axis_off()
    if title is not None:
        ax.set_title(title, color=colour)


def render_frame(frame: Frame, size_px: int = 480) -> np.ndarray:
    """The frame as an RGB array (uint8): the map from above, ``size_px`` square, and beside it the camera's image
    at the same height when the frame has one (``size_px x (size_px + size_px * W / H) x 3``)."""
    camera_px = 0 if frame.image is None else round(size_px * frame.image.shape[1] / frame.image.shape[0])
    width = size_px + camera_px
    fig = Figure(figsize=(width / 100, size_px / 100), dpi=100)
    ax = fig.add_axes((0.0, 0.0, size_px / width, 1.0))
    draw_frame(ax, frame)
    ax.set_axis_off()
    if frame.image is not None:
        draw_camera(fig.add_axes((size_px / width, 0.0, camera_px / width, 1.0)), frame.image)
    return figure_to_array(fig)
