"""``deniednav play``: keys to actions, a clear refusal without a display, and the loop itself on SDL's dummy
video driver (a window nobody sees)."""

import numpy as np
import pytest

from deniednav.cli import main
from deniednav.envs.config import EnvConfig
from deniednav.viz.play import PlayUnavailable, action_from_keys, check_display, play


def test_keys_map_to_actions():
    np.testing.assert_array_equal(action_from_keys(False, False, False), [0.0, 0.0])
    np.testing.assert_array_equal(action_from_keys(True, False, False), [1.0, 0.0])
    np.testing.assert_array_equal(action_from_keys(True, True, False), [1.0, 1.0])  # left is positive w
    np.testing.assert_array_equal(action_from_keys(False, False, True), [0.0, -1.0])
    np.testing.assert_array_equal(action_from_keys(False, True, True), [0.0, 0.0])


def test_headless_play_refuses_with_a_clear_message(monkeypatch, capsys):
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    with pytest.raises(PlayUnavailable, match="no display here"):
        check_display()
    assert main(["play", "--lidar-zone", "3"]) == 2
    assert "deniednav play needs a window" in capsys.readouterr().err


def test_the_loop_runs_on_the_dummy_video_driver(monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    episodes = play(
        EnvConfig(modality="fusion", image_size=16, lidar_zone=5.0, camera_zone=5.0), speed=1000.0, frames=4
    )
    assert episodes == 1  # no key held: the robot waits, and the episode goes on
