"""What the ``freeze`` and ``delay`` effects remember: each environment's recent clean readings of one sensor.

A :class:`History` is part of the environment's state, like its poses: the environment pushes every step's clean
reading (and resets the rows of new episodes), and the effects read from it. ``freeze`` repeats the reading of
the last step its zone was inactive; ``delay`` returns the reading ``k`` steps old, or the episode's first reading
while the episode is younger than ``k`` steps.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from deniednav.denial.effect_params import MAX_DELAY


class History:
    """The last ``keep`` clean readings of ``n`` environments (readings of any shape), and the last one taken
    outside the zone."""

    def __init__(self, n: int, shape: tuple[int, ...], dtype: np.dtype | type, keep: int = MAX_DELAY) -> None:
        self.keep = keep
        self.ring = np.zeros((keep + 1, n, *shape), dtype=dtype)
        """``ring[(head[i] - k) % (keep + 1), i]`` is environment ``i``'s reading ``k`` steps ago."""
        self.head = np.zeros(n, dtype=np.int64)
        self.age = np.zeros(n, dtype=np.int64)
        """Steps of the episode so far, per environment (0 at reset)."""
        self.last_clean = np.zeros((n, *shape), dtype=dtype)
        """The reading of the last step each environment was outside the zone."""

    def push(self, index: np.ndarray, readings: np.ndarray, inside: np.ndarray, fresh: np.ndarray) -> None:
        """Record this step's clean ``readings`` of the environments ``index`` (``inside``: in the zone now;
        ``fresh``: their episode starts with this reading). Environments not in ``index`` keep their history."""
        self.head[index] = (self.head[index] + 1) % (self.keep + 1)
        self.ring[self.head[index], index] = readings
        self.age[index] += 1
        if fresh.any():
            rows = index[fresh]
            self.age[rows] = 0
            self.ring[:, rows] = readings[fresh]  # before its first step, an episode's past is its first reading
        outside = ~inside | fresh
        self.last_clean[index[outside]] = readings[outside]

    def delayed(self, steps: int, index: np.ndarray) -> np.ndarray:
        """The reading ``steps`` steps ago of the environments ``index`` (their episode's first while younger)."""
        if not 1 <= steps <= self.keep:
            raise ValueError(f"a delay of {steps} steps is more than the {self.keep} kept")
        k = np.minimum(self.age[index], steps)
        return self.ring[(self.head[index] - k) % (self.keep + 1), index]


def freeze(readings: np.ndarray, inside: np.ndarray, history: History, index: np.ndarray) -> np.ndarray:
    """The rows inside repeat their last reading from outside the zone (``history`` has this step pushed;
    ``index``: the environments the rows are)."""
    out = readings.copy()
    out[inside] = history.last_clean[index[inside]]
    return out


def delay(readings: np.ndarray, inside: np.ndarray, history: History, index: np.ndarray, steps: int) -> np.ndarray:
    """The rows inside return their reading of ``steps`` steps ago (``history`` has this step pushed)."""
    out = readings.copy()
    if inside.any():
        out[inside] = history.delayed(steps, index[inside])
    return out


def remembered(name: str, params: Any, readings: np.ndarray, inside: np.ndarray, history: History | None,
               index: np.ndarray) -> np.ndarray:  # fmt: skip
    """``freeze`` or ``delay`` (``name``) of any sensor. Without a history (a one-off picture, the viewer's) the
    clean readings are returned."""
    if history is None:
        return readings
    if name == "freeze":
        return freeze(readings, inside, history, index)
    return delay(readings, inside, history, index, params.steps)
