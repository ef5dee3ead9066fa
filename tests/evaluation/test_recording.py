"""``record``: a GIF or an MP4 of evaluation episodes of any policy, written whole or not at all."""

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

from deniednav.envs.config import EnvConfig
from deniednav.evaluation.recording import even_padded, hold_frames, video_format
from deniednav.training.evaluate import record

from .policies import Straight, TurnToGoal

TASK = EnvConfig(map="empty", max_steps=2, image_size=16)
"""Short episodes: at most 3 pictures each (a picture takes up to a second on a busy machine)."""


def leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_an_mp4_of_two_episodes_has_every_picture_held_end_frames_and_even_sizes(tmp_path):
    out = tmp_path / "episodes.mp4"
    path, pictures = record(TurnToGoal(), out, env=TASK, episodes=1, zones=[0, 3], progress=False)
    assert path == out and leftovers(tmp_path) == []
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = sum(1 for _ in reader)
    episodes = 2  # one episode at each of two zone sizes
    assert frames == pictures + episodes * (hold_frames(TASK.dt) - 1)
    assert meta["size"] == (768, 384) and meta["fps"] == pytest.approx(1 / TASK.dt)
    assert episodes * 2 <= pictures <= episodes * (TASK.max_steps + 1)


def test_the_gif_of_a_policy_object_is_the_same_pictures_as_the_mp4(tmp_path):
    _, gif_pictures = record(Straight(), tmp_path / "a", env=TASK, episodes=1, zones=3, progress=False)
    _, mp4_pictures = record(Straight(), tmp_path / "a.mp4", env=TASK, episodes=1, zones=3, progress=False)
    with Image.open(tmp_path / "a") as gif:  # no suffix: a GIF
        assert gif.format == "GIF" and gif.n_frames == gif_pictures == mp4_pictures


def test_a_policy_object_needs_its_task_and_a_matching_modality(tmp_path):
    with pytest.raises(ValueError, match="needs env=EnvConfig"):
        record(Straight(), tmp_path / "a.gif", progress=False)
    with pytest.raises(ValueError, match="modality 'lidar', but 'camera'"):
        record(Straight(), tmp_path / "a.gif", env=TASK, modality="camera", progress=False)
    with pytest.raises(ValueError, match="zones must not repeat"):
        record(Straight(), tmp_path / "a.gif", env=TASK, zones=[3, 3], progress=False)
    with pytest.deprecated_call():
        _, pictures = record(Straight(), tmp_path / "z.gif", env=TASK, episodes=1, zone=0.0, progress=False)
    assert pictures >= 2


def test_a_policy_that_fails_leaves_no_file(tmp_path):
    class Broken:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            raise RuntimeError("broken policy")

    with pytest.raises(RuntimeError, match="broken policy"):
        record(Broken(), tmp_path / "a.mp4", env=TASK, progress=False)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("out", "fmt", "expected"),
    [("a.gif", None, "gif"), ("a.MP4", None, "mp4"), ("a", None, "gif"), ("a", "mp4", "mp4"), ("a.mp4", "mp4", "mp4")],
)
def test_the_format_comes_from_the_flag_else_the_suffix(out, fmt, expected):
    assert video_format(out, fmt) == expected


@pytest.mark.parametrize(
    ("out", "fmt", "message"),
    [
        ("a.avi", None, r"writes no \.avi video; name a \.gif or \.mp4"),
        ("a.gif", "mp4", r"does not end in \.mp4"),
        ("a.gif", "webm", r"format='webm' is not allowed; choose one of \['gif', 'mp4'\]"),
    ],
)
def test_a_format_that_does_not_fit_is_refused_naming_both(out, fmt, message, tmp_path):
    with pytest.raises(ValueError, match=message):
        video_format(out, fmt)
    with pytest.raises(ValueError, match=message):  # before any episode runs
        record(TurnToGoal(), tmp_path / out, env=TASK, format=fmt, progress=False)


def test_odd_sizes_are_padded_white_never_scaled():
    picture = np.zeros((5, 7, 3), dtype=np.uint8)
    padded = even_padded(picture)
    assert padded.shape == (6, 8, 3)
    assert (padded[:5, :7] == 0).all() and (padded[5] == 255).all() and (padded[:, 7] == 255).all()
    even = np.zeros((4, 6, 3), dtype=np.uint8)
    assert even_padded(even) is even
