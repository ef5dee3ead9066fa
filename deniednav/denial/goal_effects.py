"""Goal-vector denial (GNSS denied): pure functions of the goal distance and angle the robot is given.

``distance`` [m] and ``angle`` [rad, in [-pi, pi)] are (N,); only the rows inside a zone change, and the input is
never modified. ``goal_freeze`` is :func:`deniednav.denial.history.freeze` on the stacked ``(distance, angle)``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from deniednav.denial.effect_params import GoalNoise
from deniednav.sim.rng import normal


def goal_noise(
    distance: np.ndarray, angle: np.ndarray, inside: np.ndarray, stream: np.ndarray, params: GoalNoise
) -> tuple[np.ndarray, np.ndarray]:
    """N(0, distance_std) on the distance (kept >= 0) and N(0, angle_std) on the angle (wrapped into [-pi, pi)),
    two normal draws per row inside."""
    d, a = distance.astype(np.float64), angle.astype(np.float64)
    _goal_noise(d, a, inside, stream, params.distance_std, params.angle_std)
    return d, a


@numba.njit(cache=True, error_model="numpy")
def _goal_noise(
    d: np.ndarray, a: np.ndarray, inside: np.ndarray, stream: np.ndarray, d_std: float, a_std: float
) -> None:
    for i in range(d.shape[0]):
        if inside[i]:
            d[i] = max(d[i] + d_std * normal(stream, i), 0.0)
            x = a[i] + a_std * normal(stream, i) + math.pi
            a[i] = x - 2.0 * math.pi * math.floor(x / (2.0 * math.pi)) - math.pi
