"""The navigation task over a batch: episode sampling, termination, reward and the goal vector (SPEC 4)."""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from deniednav.jit import kernel
from deniednav.sim.rng import uniform
from deniednav.sim.sampling import Region, sample_free_point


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

    def __str__(self) -> str:
        """``Outcome.SUCCESS``, as ``print(info["outcome"])`` shows it (an ``IntEnum`` would print ``1``)."""
        return f"{type(self).__name__}.{self.name}"

    def __format__(self, spec: str) -> str:
        """``f"{outcome}"`` is :meth:`__str__`; a format spec formats the number: ``f"{outcome:d}"`` is ``1``."""
        return str(self) if not spec else int(self).__format__(spec)


class GoalRule(NamedTuple):
    """Where goals go: drawn at random, or the static ``position``."""

    random: bool
    position: np.ndarray
    """The static goal ``x, y`` [m]."""
    min_distance: float
    """How far a random goal keeps from its anchor [m]."""
    radius: float
    """The goal radius [m]: a sampled spawn keeps this far from a static goal."""


class Robots(NamedTuple):
    """The per-environment arrays an episode start resets and a step judges (rows of the batch state)."""

    poses: np.ndarray
    goals: np.ndarray
    wheels: np.ndarray
    prev_actions: np.ndarray
    steps: np.ndarray
    outcome: np.ndarray


class Rules(NamedTuple):
    """How a step is judged."""

    goal_radius: float
    max_steps: int
    step_penalty: float


class Judged(NamedTuple):
    """What judging a step writes, besides the robots' outcome and step count."""

    dist: np.ndarray
    angle: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray


# The kernels called from Python take plain tuples of these bundles' fields and name them inside: numba
# dispatches a tuple faster than a NamedTuple of the same fields.


@kernel()
def sample_episodes(
    mask: np.ndarray,
    stream: np.ndarray,
    region_fields: tuple,
    spawn_pose: np.ndarray,
    goal_fields: tuple,
    anchors: np.ndarray,
    robot_fields: tuple,
) -> bool:
    """Start a new episode in every masked environment, in place: spawn and goal drawn from its episode stream,
    wheels stopped, previous action, step count and outcome zeroed. The tuples are the fields of a
    :class:`~deniednav.sim.sampling.Region`, a :class:`GoalRule` and :class:`Robots`.

    ``spawn_pose`` is ``x, y, yaw`` or NaNs to sample. Draw order per environment: spawn point, yaw, goal.
    A random goal keeps ``goal.min_distance`` from its anchor: ``anchors[i]`` (the previous episode's final
    position, the reference's rule), or the new spawn where that row is NaN. A sampled spawn keeps at least
    ``goal.radius`` from a static goal, so no static-goal episode starts solved. Returns False if sampling failed.
    """
    region, goal, robots = Region(*region_fields), GoalRule(*goal_fields), Robots(*robot_fields)
    sampled_spawn = math.isnan(spawn_pose[0])
    for i in range(mask.shape[0]):
        if not mask[i]:
            continue
        if sampled_spawn:
            if goal.random:
                ax, ay, dmin = 0.0, 0.0, 0.0
            else:
                ax, ay, dmin = goal.position[0], goal.position[1], goal.radius
            x, y = sample_free_point(stream, i, region, ax, ay, dmin)
            yaw = uniform(stream, i, -math.pi, math.pi)
        else:
            x, y, yaw = spawn_pose[0], spawn_pose[1], spawn_pose[2]
        if math.isnan(x):
            return False
        robots.poses[i, 0], robots.poses[i, 1], robots.poses[i, 2] = x, y, yaw
        robots.wheels[i, 0], robots.wheels[i, 1] = 0.0, 0.0
        robots.prev_actions[i, 0], robots.prev_actions[i, 1] = 0.0, 0.0
        robots.steps[i], robots.outcome[i] = 0, 0
        if goal.random:
            ax, ay = (x, y) if math.isnan(anchors[i, 0]) else (anchors[i, 0], anchors[i, 1])
            gx, gy = sample_free_point(stream, i, region, ax, ay, goal.min_distance)
            if math.isnan(gx):
                return False
            robots.goals[i, 0], robots.goals[i, 1] = gx, gy
        else:
            robots.goals[i, 0], robots.goals[i, 1] = goal.position[0], goal.position[1]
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
    active: np.ndarray, actions: np.ndarray, collided: np.ndarray, robot_fields: tuple, rules: tuple, out: tuple
) -> None:
    """Goal vector, outcome and reward of the step just taken by every active environment, in place. The tuples
    are the fields of :class:`Robots`, :class:`Rules` and :class:`Judged`.

    Goal first, then collision, then timeout. Active environments remember their (clipped) action.
    """
    robots, rule, judged = Robots(*robot_fields), Rules(*rules), Judged(*out)
    outcome, reward, terminated, truncated = robots.outcome, judged.reward, judged.terminated, judged.truncated
    goal_vector(robots.poses, robots.goals, judged.dist, judged.angle)
    for i in range(active.shape[0]):
        if not active[i]:
            outcome[i], reward[i], terminated[i], truncated[i] = 0, 0.0, False, False
            continue
        robots.prev_actions[i, 0] = min(max(actions[i, 0], 0.0), 1.0)
        robots.prev_actions[i, 1] = min(max(actions[i, 1], -1.0), 1.0)
        robots.steps[i] += 1
        if judged.dist[i] < rule.goal_radius:
            outcome[i], reward[i], terminated[i], truncated[i] = 1, 1.0, True, False
        elif collided[i]:
            outcome[i], reward[i], terminated[i], truncated[i] = 2, -1.0, True, False
        elif robots.steps[i] >= rule.max_steps:
            outcome[i], reward[i], terminated[i], truncated[i] = 3, rule.step_penalty, False, True
        else:
            outcome[i], reward[i], terminated[i], truncated[i] = 0, rule.step_penalty, False, False
