"""Pictures of the world seen from above, alone (``render_mode="rgb_array"``) or beside the camera image.

They draw a :class:`~deniednav.envs.frame.Frame`, the value the env hands out (``env.frame(i)``), never the env's
state. The drawing functions of a frame live with the env (:mod:`deniednav.envs.render`, so that ``render()``
needs nothing above the envs layer); they take a matplotlib ``Axes``, so this overview, the agent frames and the
evaluation's path plots reuse them.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")  # headless by construction; a viewer that wants a window picks its own backend

import matplotlib.patches as mpatches
from matplotlib.figure import Figure

from deniednav.envs.render import (
    CAMERA_ZONE_COLOUR,
    GOAL_COLOUR,
    LIDAR_ZONE_COLOUR,
    RAY_COLOUR,
    draw_camera,
    draw_frame,
)
from deniednav.io import write_bytes_atomic
from deniednav.sensors.kinds import Sensor

if TYPE_CHECKING:
    from deniednav.envs.vector_env import DeniedNavVectorEnv

__all__ = ["render_overview"]


def render_overview(env: DeniedNavVectorEnv, path: str | Path, i: int = 0, title: str | None = None) -> Path:
    """Write a PNG of environment ``i``'s frame: the map from above (obstacles, keep-outs, zones, robot, goal,
    rays) beside the camera image. ``path`` must end in ``.png``."""
    if Path(path).suffix.lower() != ".png":
        raise ValueError(f"--out {path}: the picture is a PNG, so the file name must end in .png")
    frame = env.frame(i)
    fig = Figure(figsize=(12, 5.6), dpi=120, layout="constrained")
    top, cam = fig.subplots(1, 2, width_ratios=(1.0, 1.0))
    draw_frame(top, frame)
    top.set_title("map from above")
    handles = [
        mpatches.Patch(fc=LIDAR_ZONE_COLOUR, alpha=0.3, label="Lidar denial zone"),
        mpatches.Patch(fc=CAMERA_ZONE_COLOUR, alpha=0.3, label="camera denial zone"),
        mpatches.Patch(fc="none", ec="#9a9a9a", hatch="///", label="keep-out (no spawn / goal)"),
        mpatches.Patch(fc=GOAL_COLOUR, label="goal"),
        mpatches.Patch(fc=RAY_COLOUR, label="Lidar sector readings"),
    ]
    top.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8, frameon=False)
    assert frame.image is not None
    h, w = frame.image.shape[:2]
    draw_camera(
        cam, frame.image, f"camera {w}x{h} (RGB)" + ("  [inside camera zone]" if frame.inside[Sensor.CAMERA] else "")
    )
    x, y, yaw = frame.pose
    fig.suptitle(
        title
        or f"{frame.map.name}: robot ({x:.2f}, {y:.2f}, {math.degrees(yaw):.0f} deg), goal "
        f"({frame.goal[0]:.2f}, {frame.goal[1]:.2f})"
        + ("  [inside Lidar zone]" if frame.inside[Sensor.LIDAR] else "")
    )
    path = Path(path)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    write_bytes_atomic(buffer.getvalue(), path)  # a full disk or a kill leaves no truncated PNG behind
    return path
