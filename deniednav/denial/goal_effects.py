"""Goal-vector denial (GNSS denied): the goal distance and angle the robot is given, changed inside a zone.

``readings`` are the stacked ``(distance [m], angle [rad, in [-pi, pi)])``, (N, 2) float64, owned by the caller;
only the rows inside change, in place. ``goal_freeze`` is :func:`deniednav.denial.memory_effects.freeze` on them.
"""

from __future__ import annotations

import math

import numpy as np

from deniednav.denial.context import Context
from deniednav.denial.effect_params import GoalNoise
from deniednav.denial.zones import full_severity
from deniednav.jit import kernel
from deniednav.sim.rng import normal


def goal_noise(params: GoalNoise, readings: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """N(0, distance_std) on the distance (kept >= 0) and N(0, angle_std) on the angle (wrapped into [-pi, pi)),
    both stds times the severity, two normal draws per row inside (the distance's first)."""
    s = full_severity(context.severity, len(readings))
    _goal_noise(readings, inside, context.stream, params.distance_std * s, params.angle_std * s)


@kernel()
def _goal_noise(goal: np.ndarray, inside: np.ndarray, stream: np.ndarray, d_std: np.ndarray, a_std: np.ndarray) -> None:
    for i in range(goal.shape[0]):
        if inside[i]:
            goal[i, 0] = max(goal[i, 0] + d_std[i] * normal(stream, i), 0.0)
            x = goal[i, 1] + a_std[i] * normal(stream, i) + math.pi
            goal[i, 1] = x - 2.0 * math.pi * math.floor(x / (2.0 * math.pi)) - math.pi
