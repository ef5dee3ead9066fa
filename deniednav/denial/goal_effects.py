"""Goal-vector denial (GNSS denied): pure functions of the goal distance and angle the robot is given.

``distance`` [m] and ``angle`` [rad, in [-pi, pi)] are (N,); only the rows inside a zone change, and the input is
never modified. ``goal_freeze`` repeats the stacked ``(distance, angle)`` the history kept from outside the zone.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from deniednav.denial.effect_params import GoalNoise
from deniednav.denial.history import History
from deniednav.denial.zones import full_severity
from deniednav.jit import kernel
from deniednav.sim.rng import normal


def goal_noise(
    distance: np.ndarray, angle: np.ndarray, inside: np.ndarray, stream: np.ndarray, params: GoalNoise,
    severity: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """N(0, distance_std) on the distance (kept >= 0) and N(0, angle_std) on the angle (wrapped into [-pi, pi)),
    both stds times ``severity`` (per row, 0 to 1; None: 1), two normal draws per row inside."""
    d, a = distance.astype(np.float64), angle.astype(np.float64)
    s = full_severity(severity, len(d))
    _goal_noise(d, a, inside, stream, params.distance_std * s, params.angle_std * s)
    return d, a


@kernel()
def _goal_noise(
    d: np.ndarray, a: np.ndarray, inside: np.ndarray, stream: np.ndarray, d_std: np.ndarray, a_std: np.ndarray
) -> None:
    for i in range(d.shape[0]):
        if inside[i]:
            d[i] = max(d[i] + d_std[i] * normal(stream, i), 0.0)
            x = a[i] + a_std[i] * normal(stream, i) + math.pi
            a[i] = x - 2.0 * math.pi * math.floor(x / (2.0 * math.pi)) - math.pi


def perturb_goal(
    name: str, params: Any, distance: np.ndarray, angle: np.ndarray, inside: np.ndarray, stream: np.ndarray,
    history: History | None, index: np.ndarray, severity: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Apply the goal-vector effect ``name`` to the rows inside a zone; ``goal_freeze`` reads ``history``, which
    holds the stacked ``(distance, angle)``; ``severity`` scales ``goal_noise``."""
    if name == "goal_noise":
        return goal_noise(distance, angle, inside, stream, params, severity)
    if history is not None and name == "goal_freeze":  # freeze() on the stacked vector, without stacking it
        frozen = history.last_clean[index]
        return np.where(inside, frozen[:, 0], distance), np.where(inside, frozen[:, 1], angle)
    raise ValueError(f"no goal effect {name!r} (or no history for it)")
