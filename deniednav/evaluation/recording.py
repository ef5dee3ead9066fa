"""A video of a few evaluation episodes, GIF or MP4: the world from above with zones, start, goal, path and Lidar
rays, beside the camera image, as the agent sees them (``deniednav record``)."""

from __future__ import annotations

import io
import os
from collections.abc import Iterator
from dataclasses import asdict
from pathlib import Path

import numpy as np
from PIL import Image

from deniednav.envs.layout import to_sb3_obs
from deniednav.envs.task import Outcome
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.evaluation.protocol import PolicyInfo, check_policy_space
from deniednav.evaluation.rollout import Policy
from deniednav.evaluation.spec import EvalSpec, episode_seed
from deniednav.io import write_bytes_atomic
from deniednav.progress import Progress
from deniednav.viz.frames import agent_frame

END_MS = 1500
"""Display time of an episode's last frame, which names its outcome."""
FORMATS = ("gif", "mp4")
"""The video formats ``record`` writes."""
MP4_CODEC = "libx264"
"""The MP4's codec, in yuv420p: what browsers, slides and players show; it needs even frame sizes."""


def video_format(out: Path | str, format: str | None = None) -> str:
    """``gif`` or ``mp4``: ``format`` when given, else ``out``'s suffix, ``gif`` for a file without one. A format
    other than :data:`FORMATS`, or a suffix that names another format, is a ``ValueError`` naming both."""
    suffix = Path(out).suffix.lower().lstrip(".")
    if format is None:
        format = suffix or "gif"
        if format not in FORMATS:
            raise ValueError(f"--out {str(out)!r}: record writes no .{format} video; name a .gif or .mp4 file")
    if format not in FORMATS:
        raise ValueError(f"format={format!r} is not allowed; choose one of {list(FORMATS)}")
    if suffix and suffix != format:
        raise ValueError(f"--out {str(out)!r} does not end in .{format}, the format asked for (--format {format})")
    return format


def record_episodes(
    policy: Policy,
    info: PolicyInfo,
    spec: EvalSpec,
    out: Path | str,
    episodes: int = 3,
    repeat: int = 0,
    progress: bool = True,
    format: str | None = None,
) -> tuple[Path, int]:
    """Drive episodes ``0 .. episodes-1`` of ``spec``'s repeat ``repeat`` at each zone size of ``spec.zones`` in
    turn, and write them as a GIF or an MP4 (``format``, else ``out``'s suffix; :func:`video_format`): one frame at
    the spawn and one after every step, in simulated real time, the last frame of each episode shown for 1.5 s.
    Returns the file and its number of pictures (the MP4 repeats each last one to hold it)."""
    out = Path(out)
    kind = video_format(out, format)
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    check_policy_space(policy, info.env)
    frame_s = info.env.dt  # one picture per control step: the video plays in simulated real time
    pictures: list[np.ndarray] = []
    ends: list[bool] = []
    bar = Progress(episodes * len(spec.zones), desc="record", unit="episode", enabled=progress)
    for zone in spec.zones:
        config = spec.condition(info.env, float(zone))
        env = DeniedNavVectorEnv(1, autoreset_mode="Disabled", **asdict(config))  # one per zone, reset per episode
        where = f"zone {zone:g} m" if zone else "clean"
        try:
            for j in range(episodes):
                title = f"{info.policy_id}, {where}: episode {j + 1}/{episodes}"
                for picture, end in _episode(policy, env, spec, episode_seed(spec.seed, repeat, j), title):
                    pictures.append(picture)
                    ends.append(end)
                bar.advance()
        finally:
            env.close()
    bar.close()
    if kind == "gif":
        write_bytes_atomic(_gif_bytes(pictures, ends, frame_s), out)
    else:
        _write_mp4(pictures, ends, frame_s, out)
    return out, len(pictures)


def _episode(
    policy: Policy, env: DeniedNavVectorEnv, spec: EvalSpec, seed: int, title: str
) -> Iterator[tuple[np.ndarray, bool]]:
    """The pictures of one episode of ``env`` (one environment, the condition's) from its reset with ``seed``,
    each with whether it is the last (its outcome)."""
    obs, _ = env.reset(seed=seed)
    path = [env.state.poses[0, :2].copy()]
    start, state, outcome = np.ones(1, dtype=np.bool_), None, Outcome.NONE
    while True:
        frame = env.frame(0)
        picture = agent_frame(frame, obs, np.array(path), f"{title}, step {frame.steps}", outcome)
        yield picture, outcome != Outcome.NONE
        if outcome != Outcome.NONE:
            return
        actions, state = policy.predict(
            to_sb3_obs(obs), state=state, episode_start=start, deterministic=spec.deterministic
        )
        obs, _, terminated, truncated, step_info = env.step(actions)
        start = np.zeros(1, dtype=np.bool_)
        path.append(env.state.poses[0, :2].copy())
        if terminated[0] or truncated[0]:
            outcome = Outcome(int(step_info["outcome"][0]))


def _gif_bytes(pictures: list[np.ndarray], ends: list[bool], frame_s: float) -> bytes:
    """The GIF: one frame per picture, each shown one control step, the last of an episode :data:`END_MS`."""
    frames = [Image.fromarray(p) for p in pictures]
    durations = [END_MS if end else round(1000 * frame_s) for end in ends]
    buffer = io.BytesIO()
    frames[0].save(buffer, format="GIF", save_all=True, append_images=frames[1:], duration=durations, loop=0)
    return buffer.getvalue()


def hold_frames(frame_s: float) -> int:
    """How many frames of the MP4 show an episode's last picture: :data:`END_MS` at one frame per control step."""
    return max(1, round(END_MS / (1000 * frame_s)))


def even_padded(picture: np.ndarray) -> np.ndarray:
    """The picture with a white row or column added where its height or width is odd (yuv420p needs even sizes;
    padding keeps every pixel as drawn, where scaling would blur it)."""
    h, w = picture.shape[:2]
    if h % 2 == 0 and w % 2 == 0:
        return picture
    return np.pad(picture, ((0, h % 2), (0, w % 2), (0, 0)), constant_values=255)


def _write_mp4(pictures: list[np.ndarray], ends: list[bool], frame_s: float, out: Path) -> None:
    """The MP4 (H.264, one frame per control step, each episode's last picture held :data:`END_MS`), written to
    a temporary name beside ``out`` and renamed into place."""
    import imageio_ffmpeg

    first = even_padded(pictures[0])
    h, w = first.shape[:2]
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp{os.getpid()}.mp4")
    try:
        writer = imageio_ffmpeg.write_frames(
            str(tmp),
            (w, h),
            fps=1.0 / frame_s,
            codec=MP4_CODEC,
            pix_fmt_out="yuv420p",
            macro_block_size=1,  # the sizes are even already: never let the writer rescale
            quality=7,
            ffmpeg_log_level="error",
        )
        try:
            writer.send(None)  # start ffmpeg
            for picture, end in zip(pictures, ends, strict=True):
                data = np.ascontiguousarray(even_padded(picture))
                for _ in range(hold_frames(frame_s) if end else 1):
                    writer.send(data)
        finally:
            writer.close()  # waits for ffmpeg to finish the file (or stops it)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
