"""The recorded frames: the top-down view marks the episode's start and its goal, with a legend."""

import dataclasses

import numpy as np
from matplotlib.figure import Figure

from deniednav.envs.config import EnvConfig
from deniednav.envs.task import Outcome
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.viz.frames import PATH_COLOUR, agent_frame, draw_start


def test_the_start_marker_is_at_the_first_point_of_the_path():
    ax = Figure().subplots()
    draw_start(ax, np.array([1.5, -2.0]))
    (line,) = ax.get_lines()
    assert line.get_label() == "start" and line.get_marker() == "o" and line.get_markeredgecolor() == PATH_COLOUR
    assert np.allclose(line.get_xydata(), [[1.5, -2.0]])


def test_a_frame_shows_the_start_where_the_robot_left_it():
    env = DeniedNavVectorEnv(1, **dataclasses.asdict(EnvConfig(map="empty")))
    obs, _ = env.reset(seed=3)
    start = env.state.poses[0, :2].copy()
    path = [start]
    for _ in range(5):
        obs, *_ = env.step(np.array([[1.0, 0.0]]))
        path.append(env.state.poses[0, :2].copy())
    moved = agent_frame(env.frame(0), obs, np.array(path), "t", Outcome.NONE)
    unmarked = agent_frame(env.frame(0), obs, np.array(path)[1:], "t", Outcome.NONE)  # the start one step later
    env.close()
    assert moved.shape == unmarked.shape == (384, 768, 3)
    assert (moved != unmarked).any(axis=2).sum() > 20  # the marker moved with the path's first point
