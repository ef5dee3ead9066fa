"""What the ``freeze`` and ``delay`` effects remember: each environment's recent clean readings of one sensor.

A :class:`History` is part of the environment's state, like its poses: the environment pushes every step's clean
reading (and resets the rows of new episodes), and the effects read from it. ``freeze`` repeats the reading of
the last step its zone was inactive; ``delay`` returns the reading ``k`` steps old, or the episode's first reading
while the episode is younger than ``k`` steps.
"""

from __future__ import annotations

import numpy as np

from deniednav.denial.effect_params import MAX_DELAY


class History:
    """The last ``keep`` clean readings of ``n`` environments (readings of any shape), and the last one taken
    outside the zone."""

    def __init__(self, n: int, shape: tuple[int, ...], dtype: np.dtype | type, keep: int = MAX_DELAY) -> None:
        self.keep = keep
        self.ring = np.zeros((keep + 1, n, *shape), dtype=dtype)
        """``ring[(head - k) % (keep + 1)]`` is the reading ``k`` steps ago."""
        self.head = 0
        self.age = np.zeros(n, dtype=np.int64)
        """Steps of the episode so far, per environment (0 at reset)."""
        self.last_clean = np.zeros((n, *shape), dtype=dtype)
        """The reading of the last step each environment was outside the zone."""

    def push(self, readings: np.ndarray, inside: np.ndarray, reset: np.ndarray | None = None) -> None:
        """Record this step's clean ``readings``; ``reset`` marks the rows whose episode starts with them."""
        self.head = (self.head + 1) % (self.keep + 1)
        self.ring[self.head] = readings
        self.age += 1
        outside = ~inside
        if reset is not None and reset.any():
            self.age[reset] = 0
            self.ring[:, reset] = readings[reset]  # before its first step, an episode's past is its first reading
            outside = outside | reset
        self.last_clean[outside] = readings[outside]

    def delayed(self, steps: int, rows: np.ndarray | None = None) -> np.ndarray:
        """The reading ``steps`` steps ago (the episode's first while it is younger) of every environment, or of
        the ``rows`` (a mask)."""
        if not 1 <= steps <= self.keep:
            raise ValueError(f"a delay of {steps} steps is more than the {self.keep} kept")
        index = np.arange(self.ring.shape[1]) if rows is None else np.flatnonzero(rows)
        k = np.minimum(self.age[index], steps)
        return self.ring[(self.head - k) % (self.keep + 1), index]


def freeze(readings: np.ndarray, inside: np.ndarray, history: History) -> np.ndarray:
    """The rows inside repeat their last reading from outside the zone (``history`` has this step pushed)."""
    out = readings.copy()
    out[inside] = history.last_clean[inside]
    return out


def delay(readings: np.ndarray, inside: np.ndarray, history: History, steps: int) -> np.ndarray:
    """The rows inside return their reading of ``steps`` steps ago (``history`` has this step pushed)."""
    out = readings.copy()
    if inside.any():
        out[inside] = history.delayed(steps, inside)
    return out
