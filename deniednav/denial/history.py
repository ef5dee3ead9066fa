"""What the ``freeze`` and ``delay`` effects remember: each environment's recent clean readings of one sensor.

The effects themselves are in :mod:`deniednav.denial.memory_effects`.

A :class:`History` is part of the environment's state, like its poses: the environment pushes every step's clean
reading (and resets the rows of new episodes), and the effects read from it. ``freeze`` repeats the reading of
the last step its zone was inactive; ``delay`` returns the reading ``k`` steps old, or the episode's first reading
while the episode is younger than ``k`` steps.

Each keeps only what it needs, so that the cost of a step grows with the rows that change: ``freeze`` the last
clean reading (copied for the rows outside a zone), ``delay`` a ring of the last ``k`` readings. The row copies
are numba loops over the flattened readings, one pass each.
"""

from __future__ import annotations

import math

import numpy as np

from deniednav.denial.effect_params import MAX_DELAY
from deniednav.jit import kernel


class History:
    """The last ``keep`` clean readings of ``n`` environments (readings of any shape; ``keep=0``: none), and, with
    ``clean``, the last one taken outside the zone."""

    def __init__(
        self, n: int, shape: tuple[int, ...], dtype: np.dtype | type, keep: int = MAX_DELAY, *, clean: bool = True
    ) -> None:
        self.keep = keep
        self.ring = np.zeros((keep + 1 if keep else 0, n, *shape), dtype=dtype)
        """``ring[(head[i] - k) % (keep + 1), i]`` is environment ``i``'s reading ``k`` steps ago."""
        self.head = np.zeros(n, dtype=np.int64)
        self.age = np.zeros(n, dtype=np.int64)
        """Steps of the episode so far, per environment (0 at reset)."""
        self.last_clean = np.zeros((n if clean else 0, *shape), dtype=dtype)
        """The reading of the last step each environment was outside the zone (``clean`` only)."""

    def push(self, index: np.ndarray, readings: np.ndarray, inside: np.ndarray, fresh: np.ndarray) -> None:
        """Record this step's clean ``readings`` of the environments ``index`` (``inside``: in the zone now;
        ``fresh``: their episode starts with this reading). Environments not in ``index`` keep their history."""
        rows = rows_view(np.ascontiguousarray(readings))
        ring = self.ring.reshape(len(self.ring), len(self.age), rows.shape[1])
        index = np.asarray(index, dtype=np.int64)
        _push(ring, rows_view(self.last_clean), self.head, self.age, index, rows, inside, fresh)

    def delayed(self, steps: int, index: np.ndarray) -> np.ndarray:
        """The reading ``steps`` steps ago of the environments ``index`` (their episode's first while younger)."""
        if not 1 <= steps <= self.keep:
            raise ValueError(f"a delay of {steps} steps is more than the {self.keep} kept")
        k = np.minimum(self.age[index], steps)
        return self.ring[(self.head[index] - k) % (self.keep + 1), index]

    def fill_clean(self, out: np.ndarray, mask: np.ndarray, index: np.ndarray) -> None:
        """In place: the masked rows of ``out`` get the last clean reading of their environment (``index``: the
        environments the rows of ``out`` are)."""
        if not len(self.last_clean):
            raise ValueError("this history keeps no clean reading to freeze on (it was made with clean=False)")
        _take_rows(rows_view(out), mask, rows_view(self.last_clean), np.asarray(index, dtype=np.int64))

    def fill_delayed(self, out: np.ndarray, mask: np.ndarray, index: np.ndarray, steps: int) -> None:
        """In place: the masked rows of ``out`` get their environment's reading of ``steps`` steps ago (the
        episode's first while it is younger)."""
        if not 1 <= steps <= self.keep:
            raise ValueError(f"a delay of {steps} steps is more than the {self.keep} kept")
        ring = self.ring.reshape(self.keep + 1, len(self.age), -1)
        _take_delayed(rows_view(out), mask, ring, self.head, self.age, np.asarray(index, np.int64), steps)


def rows_view(array: np.ndarray, what: str = "readings") -> np.ndarray:
    """``array`` as (rows, values): a view, so that writing to it writes to ``array`` (``what``: its name in the
    error for an array that is not C-contiguous)."""
    if not array.flags.c_contiguous:
        raise ValueError(f"{what} must be a C-contiguous array, got one of strides {array.strides}")
    return array.reshape(len(array), math.prod(array.shape[1:]))


@kernel()
def _push(
    ring: np.ndarray,
    last_clean: np.ndarray,
    head: np.ndarray,
    age: np.ndarray,
    index: np.ndarray,
    rows: np.ndarray,
    inside: np.ndarray,
    fresh: np.ndarray,
) -> None:
    """Per row: advance the environment's head and age and write its reading into the ring (a fresh episode's
    reading fills its whole past), and into ``last_clean`` when outside the zone or fresh. Either may have no
    slots (0 rows): it is then not kept."""
    slots = ring.shape[0]
    for r in range(index.shape[0]):
        i = index[r]
        age[i] = 0 if fresh[r] else age[i] + 1
        if slots:
            head[i] = (head[i] + 1) % slots
            for s in range(slots) if fresh[r] else range(head[i], head[i] + 1):
                _copy(ring[s, i], rows[r])
        if last_clean.shape[0] and (fresh[r] or not inside[r]):
            _copy(last_clean[i], rows[r])


@kernel(inline=True)
def _copy(out: np.ndarray, row: np.ndarray) -> None:
    """``out[:] = row``, as a loop: numba compiles it to vector moves, a slice assignment to 12 times slower code."""
    for j in range(out.shape[0]):
        out[j] = row[j]


@kernel()
def _take_rows(out: np.ndarray, mask: np.ndarray, source: np.ndarray, index: np.ndarray) -> None:
    """``out[r] = source[index[r]]`` for the masked ``r``."""
    for r in range(out.shape[0]):
        if mask[r]:
            _copy(out[r], source[index[r]])


@kernel()
def _take_delayed(
    out: np.ndarray,
    mask: np.ndarray,
    ring: np.ndarray,
    head: np.ndarray,
    age: np.ndarray,
    index: np.ndarray,
    steps: int,
) -> None:
    """``out[r]`` = environment ``index[r]``'s reading ``steps`` ago (its episode's first while younger)."""
    slots = ring.shape[0]
    for r in range(out.shape[0]):
        if mask[r]:
            i = index[r]
            _copy(out[r], ring[(head[i] - min(age[i], steps)) % slots, i])
