"""An animated GIF of a few evaluation episodes: the world from above with zones, path and Lidar rays, beside the
camera image, as the agent sees them (``deniednav record``)."""

from __future__ import annotations

import io
from dataclasses import asdict
from pathlib import Path

import numpy as np
from PIL import Image
from tqdm.auto import tqdm

from deniednav.envs.layout import to_sb3_obs
from deniednav.envs.task import Outcome
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.evaluation.protocol import PolicyInfo, check_policy_space
from deniednav.evaluation.rollout import Policy
from deniednav.evaluation.spec import EvalSpec, episode_seed
from deniednav.io import write_bytes_atomic
from deniednav.viz.frames import agent_frame

END_MS = 1500
"""Display time of an episode's last frame, which names its outcome."""


def record_episodes(
    policy: Policy,
    info: PolicyInfo,
    spec: EvalSpec,
    out: Path | str,
    episodes: int = 3,
    zone: float = 3.0,
    repeat: int = 0,
    progress: bool = True,
) -> tuple[Path, int]:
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
    frame_ms = round(1000 * config.dt)  # one control step per frame: the GIF plays in simulated real time
    for j in tqdm(range(episodes), desc="record", unit="episode", disable=not progress):
        obs, _ = env.reset(seed=episode_seed(spec.seed, repeat, j))
        path = [env.state.poses[0, :2].copy()]
        start, state, outcome = np.ones(1, dtype=np.bool_), None, Outcome.NONE
        while True:
            frame = env.frame(0)
            title = f"{info.policy_id}: episode {j + 1}/{episodes}, step {frame.steps}"
            frames.append(Image.fromarray(agent_frame(frame, obs, np.array(path), title, outcome)))
            durations.append(END_MS if outcome != Outcome.NONE else frame_ms)
            if outcome != Outcome.NONE:
                break
            actions, state = policy.predict(
                to_sb3_obs(obs), state=state, episode_start=start, deterministic=spec.deterministic
            )
            obs, _, terminated, truncated, step_info = env.step(actions)
            start = np.zeros(1, dtype=np.bool_)
            path.append(env.state.poses[0, :2].copy())
            if terminated[0] or truncated[0]:
                outcome = Outcome(int(step_info["outcome"][0]))
    env.close()
    write_bytes_atomic(_gif_bytes(frames, durations), out)
    return out, len(frames)


def _gif_bytes(frames: list[Image.Image], durations: list[int]) -> bytes:
    buffer = io.BytesIO()
    frames[0].save(buffer, format="GIF", save_all=True, append_images=frames[1:], duration=durations, loop=0)
    return buffer.getvalue()
