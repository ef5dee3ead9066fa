import math

import numba
import numpy as np

from deniednav.sim.rng import STREAMS, fill_normal, seed_streams, uniform


@numba.njit
def _uniforms(state, n):
    out = np.empty(n)
    for k in range(n):
        out[k] = uniform(state, 0, -2.0, 3.0)
    return out


def test_streams_are_seeded_and_distinct():
    a, b = seed_streams(7), seed_streams(7)
    assert set(a) == set(STREAMS) and a == b
    assert a["episode"] != a["sensor"] and seed_streams(8)["episode"] != a["episode"]


def test_uniform_range_and_moments():
    u = _uniforms(np.array([seed_streams(0)["episode"]], dtype=np.uint64), 200_000)
    assert u.min() >= -2.0 and u.max() < 3.0
    assert abs(u.mean() - 0.5) < 0.02 and abs(u.var() - 25 / 12) < 0.03


def test_normal_moments_tails_and_independence():
    state = np.array([seed_streams(1)["sensor"]], dtype=np.uint64)
    x = np.empty(2_000_000)
    fill_normal(state, 0, x)
    assert abs(x.mean()) < 0.003 and abs(x.var() - 1) < 0.004 and abs((x**4).mean() - 3) < 0.03
    for k in (1.0, 2.0, 3.0, 3.5):  # tail masses, including across the ziggurat's base layer (3.44)
        expected = math.erfc(k / math.sqrt(2))
        assert abs((np.abs(x) > k).mean() - expected) < 5 * math.sqrt(expected / x.size)
    assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < 0.003


def test_fill_normal_is_reproducible_and_advances_only_its_stream():
    s1 = np.array([11, 12], dtype=np.uint64)
    s2 = s1.copy()
    a, b = np.empty(100), np.empty(100)
    fill_normal(s1, 0, a)
    fill_normal(s2, 0, b)
    assert np.array_equal(a, b) and s1[1] == 12 and s1[0] != 11
