"""An animated GIF of a few evaluation episodes: the world from above with zones, path and Lidar rays, beside the
camera image, as the agent sees them (``deniednav record``)."""

from __future__ import annotations

import io
from dataclasses import asdict
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from PIL import Image
from tqdm.auto import tqdm

from deniednav.agents.vec_env import to_sb3_obs
from deniednav.envs.observations import GOAL_SCALE
from deniednav.envs.task import Outcome
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.evaluation.protocol import PolicyInfo, check_policy_space
from deniednav.evaluation.records import write_bytes_atomic
from deniednav.evaluation.rollout import Policy
from deniednav.evaluation.spec import EvalSpec, episode_seed
from deniednav.viz.topdown import camera_view, draw_env, figure_to_array, lidar_view

OUTCOME_TEXT = {Outcome.SUCCESS: ("goal reached", "#009E73"), Outcome.COLLISION: ("collision", "#D55E00"),
                Outcome.TIMEOUT: ("timeout", "#666666")}  # fmt: skip
FRAME_MS = 200
"""Display time of one frame: one control step of 0.2 s, so the GIF plays in simulated real time."""
END_MS = 1500
"""Display time of an episode's last frame, which names its outcome."""


def record_episodes(
    policy: Policy, info: PolicyInfo, spec: EvalSpec, out: Path | str, episodes: int = 3, zone: float = 3.0,
    repeat: int = 0, progress: bool = True,
) -> tuple[Path, int]:  # fmt: skip
    """Drive episodes ``0 .. episodes-1`` of ``spec``'s repeat ``repeat`` at zone size ``zone`` and write them as
    a GIF: one frame at the spawn and one after every step. Returns the file and its number of frames."""
    out = Path(out)
    if out.suffix.lower() != ".gif":
        raise ValueError(f"--out must be a .gif file, got {str(out)!r}")
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    check_policy_space(policy, info.env)
    config = spec.condition(info.env, float(zone))
    env = DeniedNavVectorEnv(1, autoreset_mode="Disabled", **asdict(config))
    frames: list[Image.Image] = []
    durations: list[int] = []
    for j in tqdm(range(episodes), desc="record", unit="episode", disable=not progress):
        obs, _ = env.reset(seed=episode_seed(spec.seed, repeat, j))
        path = [env.poses[0, :2].copy()]
        start, state, outcome = np.ones(1, dtype=np.bool_), None, Outcome.NONE
        while True:
            title = f"{info.policy_id}: episode {j + 1}/{episodes}, step {int(env.steps[0])}"
            frames.append(Image.fromarray(_frame(env, obs, np.array(path), title, outcome)))
            durations.append(END_MS if outcome != Outcome.NONE else FRAME_MS)
            if outcome != Outcome.NONE:
                break
            actions, state = policy.predict(to_sb3_obs(obs), state=state, episode_start=start,
                                            deterministic=spec.deterministic)  # fmt: skip
            obs, _, terminated, truncated, step_info = env.step(actions)
            start = np.zeros(1, dtype=np.bool_)
            path.append(env.poses[0, :2].copy())
            if terminated[0] or truncated[0]:
                outcome = Outcome(int(step_info["outcome"][0]))
    env.close()
    write_bytes_atomic(_gif_bytes(frames, durations), out)
    return out, len(frames)


def _gif_bytes(frames: list[Image.Image], durations: list[int]) -> bytes:
    buffer = io.BytesIO()
    frames[0].save(buffer, format="GIF", save_all=True, append_images=frames[1:], duration=durations, loop=0)
    return buffer.getvalue()


def _frame(env: DeniedNavVectorEnv, obs: object, path: np.ndarray, title: str, outcome: Outcome) -> np.ndarray:
    """One frame: the top-down view (map, zones, path, goal, rays, robot) beside the camera image."""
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
    return np.asarray(vector)[0, 4:] * GOAL_SCALE


def _image(env: DeniedNavVectorEnv, obs: object) -> np.ndarray:
    """The image the agent observed; for the Lidar modality, what the camera would show."""
    if env.config.modality == "lidar":
        return camera_view(env, 0)
    image = obs["image"] if isinstance(obs, dict) else obs
    return np.asarray(image)[0]
