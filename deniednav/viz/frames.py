"""A frame of an episode as the agent sees it: the world from above (map, zones, path, goal, the Lidar rays it
observed, the robot) beside the camera image it observed. For ``deniednav record`` and ``deniednav play``."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from deniednav.envs.observations import GOAL_SCALE, VECTOR_SIZE
from deniednav.envs.task import Outcome
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.viz.topdown import camera_view, draw_env, figure_to_array, lidar_view

OUTCOME_TEXT = {Outcome.SUCCESS: ("goal reached", "#009E73"), Outcome.COLLISION: ("collision", "#D55E00"),
                Outcome.TIMEOUT: ("timeout", "#666666")}  # fmt: skip


def agent_frame(env: DeniedNavVectorEnv, obs: object, path: np.ndarray, title: str, outcome: Outcome) -> np.ndarray:
    """One frame as the agent sees it: the top-down view (map, zones, path, goal, rays, robot) beside the camera."""
    fig = Figure(figsize=(9.6, 4.8), dpi=80, layout="constrained")
    top, cam = fig.subplots(1, 2)
    draw_env(top, env, 0, sectors=_sectors(env, obs))
    top.plot(path[:, 0], path[:, 1], color="#0072B2", lw=1.5, zorder=4)
    top.set_axis_off()
    in_lidar, in_camera = env.zone_flags()
    top.set_title("Lidar denied" if in_lidar[0] else "from above", color="#D55E00" if in_lidar[0] else "black")
    cam.imshow(_image(env, obs), interpolation="nearest")
    cam.set_axis_off()
    cam.set_title("camera denied" if in_camera[0] else "camera", color="#D55E00" if in_camera[0] else "black")
    fig.suptitle(title)
    if outcome != Outcome.NONE:
        text, colour = OUTCOME_TEXT[outcome]
        fig.text(0.5, 0.5, text, ha="center", va="center", fontsize=30, color="white", weight="bold",
                 bbox={"fc": colour, "ec": "none", "alpha": 0.85, "boxstyle": "round,pad=0.4"})  # fmt: skip
    return figure_to_array(fig)


def _sectors(env: DeniedNavVectorEnv, obs: object) -> np.ndarray:
    """The Lidar sectors the agent observed; for the camera modality, what the Lidar would read."""
    if env.config.modality == "camera":
        return lidar_view(env, 0)
    vector = obs["vector"] if isinstance(obs, dict) else obs
    return np.asarray(vector)[0, 4:VECTOR_SIZE] * GOAL_SCALE


def _image(env: DeniedNavVectorEnv, obs: object) -> np.ndarray:
    """The image the agent observed; for the Lidar modality, what the camera would show."""
    if env.config.modality == "lidar":
        return camera_view(env, 0)
    image = obs["image"] if isinstance(obs, dict) else obs
    return np.asarray(image)[0]
