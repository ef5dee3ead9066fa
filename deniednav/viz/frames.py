"""A frame of an episode as the agent sees it: the world from above (map, zones, start, path, goal, the Lidar rays
it observed, the robot) beside the camera image it observed. For ``deniednav record`` and ``deniednav play``."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from deniednav.envs.frame import Frame
from deniednav.envs.observations import GOAL_SCALE, IMAGE_KEY, VECTOR_KEY, VECTOR_SIZE
from deniednav.envs.render import draw_camera, draw_frame, figure_to_array
from deniednav.envs.task import Outcome
from deniednav.sensors.kinds import Sensor

OUTCOME_TEXT = {
    Outcome.SUCCESS: ("goal reached", "#009E73"),
    Outcome.COLLISION: ("collision", "#D55E00"),
    Outcome.TIMEOUT: ("timeout", "#666666"),
}
DENIED = "#D55E00"
PATH_COLOUR = "#0072B2"


def agent_frame(frame: Frame, obs: object, path: np.ndarray, title: str, outcome: Outcome) -> np.ndarray:
    """One picture as the agent sees it: the top-down view (map, zones, start, path, goal, rays, robot) beside the
    camera, with a legend of the start and the goal. ``frame`` is environment 0's (``env.frame(0)``), ``obs`` the
    batch's observation, ``path`` the positions since the spawn (its first row is the start)."""
    fig = Figure(figsize=(9.6, 4.8), dpi=80, layout="constrained")
    top, cam = fig.subplots(1, 2)
    draw_frame(top, frame, sectors=_sectors(frame, obs))
    top.plot(path[:, 0], path[:, 1], color=PATH_COLOUR, lw=1.5, zorder=4)
    draw_start(top, path[0])
    top.legend(
        handles=[h for h in top.get_lines() if h.get_label() in ("start", "goal")],
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        ncols=2,
        fontsize=8,
        frameon=False,
    )
    top.set_axis_off()
    in_lidar, in_camera = frame.inside[Sensor.LIDAR], frame.inside[Sensor.CAMERA]
    top.set_title("Lidar denied" if in_lidar else "from above", color=DENIED if in_lidar else "black")
    draw_camera(cam, _image(frame, obs), "camera denied" if in_camera else "camera", DENIED if in_camera else "black")
    fig.suptitle(title)
    if outcome != Outcome.NONE:
        text, colour = OUTCOME_TEXT[outcome]
        box = {"fc": colour, "ec": "none", "alpha": 0.85, "boxstyle": "round,pad=0.4"}
        fig.text(0.5, 0.5, text, ha="center", va="center", fontsize=30, color="white", weight="bold", bbox=box)
    return figure_to_array(fig)


def draw_start(ax: Axes, start: np.ndarray) -> None:
    """The episode's start: a white disk ringed in the path's colour, under the robot, labelled ``start``."""
    ax.plot(*start[:2], marker="o", ms=9, mfc="white", mec=PATH_COLOUR, mew=2, ls="none", zorder=6, label="start")


def _sectors(frame: Frame, obs: object) -> np.ndarray:
    """The Lidar sectors the agent observed; for the camera modality, what the Lidar would read."""
    if frame.modality == "camera":
        return frame.lidar
    vector = obs[VECTOR_KEY] if isinstance(obs, dict) else obs
    return np.asarray(vector)[0, 4:VECTOR_SIZE] * GOAL_SCALE


def _image(frame: Frame, obs: object) -> np.ndarray:
    """The image the agent observed; for the Lidar modality, what the camera would show."""
    if frame.modality == "lidar":
        assert frame.image is not None, "agent_frame needs a frame with its camera image"
        return frame.image
    image = obs[IMAGE_KEY] if isinstance(obs, dict) else obs
    return np.asarray(image)[0]
