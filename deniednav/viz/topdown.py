"""Pictures of the world seen from above, alone (``render_mode="rgb_array"``) or beside the camera image.

Drawing functions take a matplotlib ``Axes`` so that the evaluation's path plots can reuse them.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")  # headless by construction; a viewer that wants a window picks its own backend

import matplotlib.patches as mpatches
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from deniednav.denial import shapes
from deniednav.io import write_bytes_atomic
from deniednav.sensors.camera import MATERIAL_COLOURS
from deniednav.sim.maps import MATERIALS, Map

if TYPE_CHECKING:
    from deniednav.envs.vector_env import DeniedNavVectorEnv

LIDAR_ZONE_COLOUR = "#d62728"  # translucent red
GOAL_ZONE_COLOUR = "#CC79A7"
CAMERA_ZONE_COLOUR = "#1f77b4"  # translucent blue
GOAL_COLOUR = "#ff00ff"
RAY_COLOUR = "#2ca02c"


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
            ax.add_patch(mpatches.Rectangle((x0, y0), x1 - x0, y1 - y0, fc="none", ec="#9a9a9a", hatch="///",
                                            lw=0.4, zorder=1))  # fmt: skip
    for box in m.boxes:
        alpha = 0.45 if box.z0 > 0.288 or box.z1 < 0.288 else 1.0
        ax.add_patch(mpatches.Polygon(box.corners(), closed=True, fc=material_colour(box.material), ec="#333333",
                                      lw=0.5, alpha=alpha, zorder=3))  # fmt: skip
    for c in m.circles:
        ax.add_patch(mpatches.Circle(c.center, c.radius, fc=material_colour(c.material), ec="#333333", lw=0.5,
                                     zorder=3))  # fmt: skip
    ax.set_xlim(b.x0 - 0.6, b.x1 + 0.6)
    ax.set_ylim(b.y0 - 0.6, b.y1 + 0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def draw_zone(ax: Axes, center: np.ndarray, side: float, colour: str, label: str) -> None:
    """A square denial zone, translucent."""
    if side <= 0:
        return
    ax.add_patch(mpatches.Rectangle((center[0] - side / 2, center[1] - side / 2), side, side, fc=colour, alpha=0.18,
                                    ec=colour, lw=1.2, zorder=2, label=label))  # fmt: skip


def draw_robot(ax: Axes, pose: np.ndarray, body_radius: float = 0.25, body_offset: float = 0.045) -> None:
    """The body disk and an arrow along the heading."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    ax.add_patch(mpatches.Circle((x - body_offset * c, y - body_offset * s), body_radius, fc="#4d4d4d", ec="black",
                                 alpha=0.85, zorder=5))  # fmt: skip
    ax.add_patch(mpatches.FancyArrow(x, y, 0.35 * c, 0.35 * s, width=0.05, head_width=0.16, color="white", zorder=6))


def draw_lidar(ax: Axes, pose: np.ndarray, sectors: np.ndarray, mount_offset: float = 0.125) -> None:
    """One ray per sector, at the sector's centre angle, as long as its reading."""
    x, y, yaw = pose
    sx, sy = x + mount_offset * math.cos(yaw), y + mount_offset * math.sin(yaw)
    n = len(sectors)
    angles = yaw - math.pi / 2 + (np.arange(n) + 0.5) * math.pi / n
    for a, r in zip(angles, sectors, strict=True):
        ax.plot([sx, sx + r * math.cos(a)], [sy, sy + r * math.sin(a)], color=RAY_COLOUR, lw=0.8, alpha=0.8, zorder=4)


def draw_env(ax: Axes, env: DeniedNavVectorEnv, i: int = 0, sectors: np.ndarray | None = None) -> None:
    """Everything about environment ``i`` of a batch: map, zones, goal, Lidar rays and robot. The rays are
    ``sectors`` when given (what the agent observed), else what the Lidar reads now."""
    draw_map(ax, env.map)
    draw_zone(ax, env.lidar_centers[i], env.lidar_zone.side, LIDAR_ZONE_COLOUR, "Lidar zone")
    draw_zone(ax, env.camera_centers[i], env.camera_zone.side, CAMERA_ZONE_COLOUR, "camera zone")
    draw_goal_and_further_zones(ax, env, i)
    goal = env.goals[i]
    ax.add_patch(mpatches.Circle(goal, env.config.goal_radius, fc=GOAL_COLOUR, alpha=0.25, ec=GOAL_COLOUR, zorder=4))
    ax.plot(*goal, marker="*", color=GOAL_COLOUR, ms=12, mec="black", mew=0.5, zorder=7, ls="none", label="goal")
    draw_lidar(ax, env.poses[i], lidar_view(env, i) if sectors is None else sectors)
    draw_robot(ax, env.poses[i])


def draw_goal_and_further_zones(ax: Axes, env: DeniedNavVectorEnv, i: int) -> None:
    """The goal (GNSS) square zone and every zone of ``config.zones`` where it is now (solid while it is on)."""
    colours = {"lidar": LIDAR_ZONE_COLOUR, "camera": CAMERA_ZONE_COLOUR, "goal": GOAL_ZONE_COLOUR}
    draw_zone(ax, env.goal_centers[i], env.goal_zone.side, GOAL_ZONE_COLOUR, "goal zone")
    time_s = np.array([env.steps[i] * env.config.dt])
    for zone, starts in zip(env.config.zones, env.zone_starts, strict=True):
        centers, _, _ = shapes.zone_state(zone, starts[i : i + 1], time_s, env.poses[i : i + 1, :2], env.region.bounds)
        (cx, cy), (hx, hy) = centers[0], zone.half
        on_now = bool(shapes.is_on(zone, time_s)[0])
        style: dict[str, Any] = {"fc": colours[zone.sensor], "ec": colours[zone.sensor], "lw": 1.2, "zorder": 2,
                                 "alpha": 0.18 if on_now else 0.05, "ls": "-" if on_now else "--"}  # fmt: skip
        patch = mpatches.Circle((cx, cy), hx, **style) if zone.shape == "circle" else \
            mpatches.Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, **style)  # fmt: skip
        ax.add_patch(patch)


def lidar_view(env: DeniedNavVectorEnv, i: int) -> np.ndarray:
    """The sectors robot ``i`` reads now, zone effect included, drawn without advancing the env's streams."""
    in_lidar, _ = env.zone_flags()
    stream = env.sensor_stream[i : i + 1].copy()
    return env.sensors.lidar_readings(env.poses[i : i + 1], in_lidar[i : i + 1], stream)[0]


def camera_view(env: DeniedNavVectorEnv, i: int) -> np.ndarray:
    """The image robot ``i``'s camera takes now, zone effect included."""
    _, in_camera = env.zone_flags()
    return env.sensors.images(env.poses[i : i + 1], env.goals[i : i + 1], in_camera[i : i + 1])[0]


def figure_to_array(fig: Figure) -> np.ndarray:
    """The figure drawn, as an RGB array (height, width, 3) uint8."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def render_topdown(env: DeniedNavVectorEnv, i: int = 0, size_px: int = 480) -> np.ndarray:
    """The top-down view of environment ``i`` as an RGB array (size_px x size_px x 3, uint8)."""
    fig = Figure(figsize=(size_px / 100, size_px / 100), dpi=100)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    draw_env(ax, env, i)
    ax.set_axis_off()
    return figure_to_array(fig)


def render_overview(env: DeniedNavVectorEnv, path: str | Path, i: int = 0, title: str | None = None) -> Path:
    """Write a PNG: the map from above (obstacles, keep-outs, zones, robot, goal, rays) beside the camera image.
    ``path`` must end in ``.png``."""
    if Path(path).suffix.lower() != ".png":
        raise ValueError(f"--out {path}: the picture is a PNG, so the file name must end in .png")
    fig = Figure(figsize=(12, 5.6), dpi=120, layout="constrained")
    top, cam = fig.subplots(1, 2, width_ratios=(1.0, 1.0))
    draw_env(top, env, i)
    top.set_title("map from above")
    handles = [
        mpatches.Patch(fc=LIDAR_ZONE_COLOUR, alpha=0.3, label="Lidar denial zone"),
        mpatches.Patch(fc=CAMERA_ZONE_COLOUR, alpha=0.3, label="camera denial zone"),
        mpatches.Patch(fc="none", ec="#9a9a9a", hatch="///", label="keep-out (no spawn / goal)"),
        mpatches.Patch(fc=GOAL_COLOUR, label="goal"),
        mpatches.Patch(fc=RAY_COLOUR, label="Lidar sector readings"),
    ]
    top.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8, frameon=False)
    in_lidar, in_camera = env.zone_flags()
    cam.imshow(camera_view(env, i), interpolation="nearest")
    cam.set_title(
        f"camera {env.config.image_shape[1]}x{env.config.image_shape[0]} (RGB)"
        + ("  [inside camera zone]" if in_camera[i] else "")
    )
    cam.set_axis_off()
    x, y, yaw = env.poses[i]
    fig.suptitle(
        title
        or f"{env.map.name}: robot ({x:.2f}, {y:.2f}, {math.degrees(yaw):.0f} deg), goal "
        f"({env.goals[i, 0]:.2f}, {env.goals[i, 1]:.2f})"
        + ("  [inside Lidar zone]" if in_lidar[i] else "")
    )
    path = Path(path)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    write_bytes_atomic(buffer.getvalue(), path)  # a full disk or a kill leaves no truncated PNG behind
    return path
