"""Seeded random streams that numba kernels can draw from, one per environment and purpose.

Each stream is one ``uint64`` word of SplitMix64 state per environment (an array of shape (N,)), advanced in
place by the kernels. Streams are made from ``np.random.SeedSequence`` so that an environment seeded with
``s`` draws exactly the same numbers whether it runs alone or as member ``i`` of a batch seeded ``s - i``,
and so that separate purposes (episode layout: spawn, goal and zones; sensor noise) never share numbers.
Nothing here touches global random state.
"""

from __future__ import annotations

import math

import numpy as np

from deniednav.jit import kernel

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


@kernel()
def next_u64(state: np.ndarray, i: int) -> np.uint64:
    """Advance stream ``state[i]`` and return 64 random bits (SplitMix64)."""
    state[i] += _GOLDEN
    z = state[i]
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@kernel()
def uniform(state: np.ndarray, i: int, low: float, high: float) -> float:
    """A float uniform in [low, high)."""
    return low + (high - low) * (float(next_u64(state, i) >> _S11) * _INV53)


def _ziggurat_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Marsaglia and Tsang's 128-layer ziggurat for the standard normal (J. Stat. Softw. 5(8), 2000)."""
    m1 = 2.0**31
    dn = tn = 3.442619855899
    vn = 9.91256303526217e-3
    kn, wn, fn = np.zeros(128, dtype=np.int64), np.zeros(128), np.zeros(128)
    q = vn / math.exp(-0.5 * dn * dn)
    kn[0], kn[1] = int((dn / q) * m1), 0
    wn[0], wn[127] = q / m1, dn / m1
    fn[0], fn[127] = 1.0, math.exp(-0.5 * dn * dn)
    for i in range(126, 0, -1):
        dn = math.sqrt(-2.0 * math.log(vn / dn + math.exp(-0.5 * dn * dn)))
        kn[i + 1] = int((dn / tn) * m1)
        tn = dn
        fn[i] = math.exp(-0.5 * dn * dn)
        wn[i] = dn / m1
    return kn, wn, fn


_KN, _WN, _FN = _ziggurat_tables()
_ZIG_R = 3.442619855899
_S32, _S7 = np.uint64(32), np.uint64(127)
_HALF32 = 2**31


@kernel(inline=True)
def normal(state: np.ndarray, i: int) -> float:
    """A standard normal number from stream ``state[i]`` (ziggurat: one 64-bit draw in 97 % of calls)."""
    z = next_u64(state, i)
    iz = int(z & _S7)
    hz = int(z >> _S32) - _HALF32  # a signed 32-bit integer from the high bits, the layer from the low ones
    if abs(hz) < _KN[iz]:
        return hz * _WN[iz]
    return _normal_slow(state, i, iz, hz)


@kernel()
def _normal_slow(state: np.ndarray, i: int, iz: int, hz: int) -> float:
    """The ziggurat's rejection path: the tail, or a wedge between layers."""
    while True:
        x = hz * _WN[iz]
        if iz == 0:  # the tail beyond R
            while True:
                tx = -math.log(1.0 - uniform(state, i, 0.0, 1.0)) / _ZIG_R
                ty = -math.log(1.0 - uniform(state, i, 0.0, 1.0))
                if ty + ty >= tx * tx:
                    return _ZIG_R + tx if hz > 0 else -_ZIG_R - tx
        if _FN[iz] + uniform(state, i, 0.0, 1.0) * (_FN[iz - 1] - _FN[iz]) < math.exp(-0.5 * x * x):
            return x
        z = next_u64(state, i)
        iz = int(z & _S7)
        hz = int(z >> _S32) - _HALF32
        if abs(hz) < _KN[iz]:
            return hz * _WN[iz]


@kernel()
def fill_normal(state: np.ndarray, i: int, out: np.ndarray) -> None:
    """Fill a 1-D float array with standard normal numbers from stream ``state[i]``, in order."""
    for k in range(out.shape[0]):
        out[k] = normal(state, i)


# Inlined twins, for the hot loops of large kernels (where LLVM no longer inlines a call and each draw pays a
# call): the same numbers as the functions they mirror, from the same state.


@kernel(inline=True)
def next_u64_inlined(state: np.ndarray, i: int) -> np.uint64:
    """:func:`next_u64`, inlined into the caller."""
    state[i] += _GOLDEN
    z = state[i]
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@kernel(inline=True)
def uniform_inlined(state: np.ndarray, i: int, low: float, high: float) -> float:
    """:func:`uniform`, inlined into the caller."""
    return low + (high - low) * (float(next_u64_inlined(state, i) >> _S11) * _INV53)


@kernel(inline=True)
def normal_inlined(state: np.ndarray, i: int) -> float:
    """:func:`normal`, inlined into the caller (its rare rejection path stays a call)."""
    z = next_u64_inlined(state, i)
    iz = int(z & _S7)
    hz = int(z >> _S32) - _HALF32
    if abs(hz) < _KN[iz]:
        return hz * _WN[iz]
    return _normal_slow(state, i, iz, hz)
