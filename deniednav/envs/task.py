"""The navigation task over a batch: episode sampling, termination, reward and the goal vector (SPEC 4)."""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from deniednav.jit import kernel
from deniednav.sim.rng import uniform
from deniednav.sim.sampling import sample_free_point


class Outcome(IntEnum):
    """How a step left its episode. Set by the environment; metrics are computed from it, never from rewards."""

    NONE = 0
    """The episode goes on."""
    SUCCESS = 1
    """The goal was reached (terminated)."""
    COLLISION = 2
    """The body touched an obstacle (terminated)."""
    TIMEOUT = 3
    """``max_steps`` passed without either (truncated)."""


@kernel()
def sample_episodes(
    mask: np.ndarray,
    stream: np.ndarray,
    bounds: np.ndarray,
    keep_in: np.ndarray,
    keepout: np.ndarray,
    clearance: float,
    boxes: np.ndarray,
    circles: np.ndarray,
    spawn_pose: np.ndarray,
    random_goal: bool,
    goal_position: np.ndarray,
    goal_min_distance: float,
    goal_radius: float,
    anchors: np.ndarray,
    poses: np.ndarray,
    goals: np.ndarray,
    wheels: np.ndarray,
    prev_actions: np.ndarray,
    steps: np.ndarray,
    outcome: np.ndarray,
) -> bool:
    """Start a new episode in every masked environment, in place: spawn and goal drawn from its episode stream,
    wheels stopped, previous action, step count and outcome zeroed.

    ``spawn_pose`` is ``x, y, yaw`` or NaNs to sample. Draw order per environment: spawn point, yaw, goal.
    A random goal keeps ``goal_min_distance`` from its anchor: ``anchors[i]`` (the previous episode's final
    position, the reference's rule), or the new spawn where that row is NaN. A sampled spawn keeps at least
    ``goal_radius`` from a static goal, so no static-goal episode starts solved. Returns False if sampling failed.
    """
    sampled_spawn = math.isnan(spawn_pose[0])
    for i in range(mask.shape[0]):
        if not mask[i]:
            continue
        if sampled_spawn:
            if random_goal:
                ax, ay, dmin = 0.0, 0.0, 0.0
            else:
                ax, ay, dmin = goal_position[0], goal_position[1], goal_radius
            x, y = sample_free_point(stream, i, bounds, keep_in, keepout, clearance, boxes, circles, ax, ay, dmin)
            yaw = uniform(stream, i, -math.pi, math.pi)
        else:
            x, y, yaw = spawn_pose[0], spawn_pose[1], spawn_pose[2]
        if math.isnan(x):
            return False
        poses[i, 0], poses[i, 1], poses[i, 2] = x, y, yaw
        wheels[i, 0], wheels[i, 1], prev_actions[i, 0], prev_actions[i, 1] = 0.0, 0.0, 0.0, 0.0
        steps[i], outcome[i] = 0, 0
        if random_goal:
            ax, ay = (x, y) if math.isnan(anchors[i, 0]) else (anchors[i, 0], anchors[i, 1])
            gx, gy = sample_free_point(
                stream, i, bounds, keep_in, keepout, clearance, boxes, circles, ax, ay, goal_min_distance
            )
            if math.isnan(gx):
                return False
            goals[i, 0], goals[i, 1] = gx, gy
        else:
            goals[i, 0], goals[i, 1] = goal_position[0], goal_position[1]
    return True


@kernel()
def goal_vector(poses: np.ndarray, goals: np.ndarray, dist: np.ndarray, angle: np.ndarray) -> None:
    """Distance [m] and heading-relative angle [rad, wrapped into [-pi, pi)] to the goal, in place."""
    for i in range(poses.shape[0]):
        dx, dy = goals[i, 0] - poses[i, 0], goals[i, 1] - poses[i, 1]
        dist[i] = math.hypot(dx, dy)
        angle[i] = (math.atan2(dy, dx) - poses[i, 2] + math.pi) % (2.0 * math.pi) - math.pi


@kernel()
def judge_step(
    active: np.ndarray,
    actions: np.ndarray,
    prev_actions: np.ndarray,
    poses: np.ndarray,
    goals: np.ndarray,
    collided: np.ndarray,
    steps: np.ndarray,
    goal_radius: float,
    max_steps: int,
    step_penalty: float,
    dist: np.ndarray,
    angle: np.ndarray,
    outcome: np.ndarray,
    reward: np.ndarray,
    terminated: np.ndarray,
    truncated: np.ndarray,
) -> None:
    """Goal vector, outcome and reward of the step just taken by every active environment, in place.

    Goal first, then collision, then timeout. Active environments remember their (clipped) action.
    """
    goal_vector(poses, goals, dist, angle)
    for i in range(active.shape[0]):
        if not active[i]:
            outcome[i], reward[i], terminated[i], truncated[i] = 0, 0.0, False, False
            continue
        prev_actions[i, 0] = min(max(actions[i, 0], 0.0), 1.0)
        prev_actions[i, 1] = min(max(actions[i, 1], -1.0), 1.0)
        steps[i] += 1
        if dist[i] < goal_radius:
            outcome[i], reward[i], terminated[i], truncated[i] = 1, 1.0, True, False
        elif collided[i]:
            outcome[i], reward[i], terminated[i], truncated[i] = 2, -1.0, True, False
        elif steps[i] >= max_steps:
            outcome[i], reward[i], terminated[i], truncated[i] = 3, step_penalty, False, True
        else:
            outcome[i], reward[i], terminated[i], truncated[i] = 0, step_penalty, False, False
