"""Seeded random streams that numba kernels can draw from, one per environment and purpose.

Each stream is one ``uint64`` word of SplitMix64 state per environment (an array of shape (N,)), advanced in
place by the kernels. Streams are made from ``np.random.SeedSequence`` so that an environment seeded with
``s`` draws exactly the same numbers whether it runs alone or as member ``i`` of a batch seeded ``s - i``,
and so that separate purposes (episode layout: spawn, goal and zones; sensor noise) never share numbers.
Nothing here touches global random state.
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: Names of the streams every environment owns, in spawn order of its SeedSequence.
STREAMS: tuple[str, ...] = ("episode", "sensor")

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0


def seed_streams(seed: int | None) -> dict[str, np.uint64]:
    """Initial state of every stream of one environment (``None``: fresh OS entropy)."""
    children = np.random.SeedSequence(seed).spawn(len(STREAMS))
    return {name: child.generate_state(1, np.uint64)[0] for name, child in zip(STREAMS, children, strict=True)}


@numba.njit(cache=True, error_model="numpy")
def next_u64(state: np.ndarray, i: int) -> np.uint64:
    """Advance stream ``state[i]`` and return 64 random bits (SplitMix64)."""
    state[i] += _GOLDEN
    z = state[i]
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@numba.njit(cache=True, error_model="numpy")
def uniform(state: np.ndarray, i: int, low: float, high: float) -> float:
    """A float uniform in [low, high)."""
    return low + (high - low) * (float(next_u64(state, i) >> _S11) * _INV53)


@numba.njit(cache=True, error_model="numpy")
def normal_pair(state: np.ndarray, i: int) -> tuple[float, float]:
    """Two independent standard normal numbers (Marsaglia's polar method)."""
    while True:
        u = uniform(state, i, -1.0, 1.0)
        v = uniform(state, i, -1.0, 1.0)
        s = u * u + v * v
        if 0.0 < s < 1.0:
            f = math.sqrt(-2.0 * math.log(s) / s)
            return u * f, v * f


@numba.njit(cache=True, error_model="numpy")
def fill_normal(state: np.ndarray, i: int, out: np.ndarray) -> None:
    """Fill a 1-D float array with standard normal numbers from stream ``state[i]``."""
    n = out.shape[0]
    for k in range(0, n - 1, 2):
        out[k], out[k + 1] = normal_pair(state, i)
    if n % 2:
        out[n - 1] = normal_pair(state, i)[0]
