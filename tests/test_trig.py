"""The vectorisable sin and cos of the system functions against the C library's (math.sin, math.cos)."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from solvers.trig import sincos


@njit
def _both(x, s, c):
    for i in range(x.size):
        s[i], c[i] = sincos(x[i])


def _compiled(x):
    s, c = np.empty_like(x), np.empty_like(x)
    _both(x, s, c)
    return s, c


def test_sincos_is_within_an_ulp_of_the_library_over_a_million_radians():
    rng = np.random.default_rng(0)
    x = np.concatenate(
        [
            rng.uniform(-1e6, 1e6, 200_000),
            rng.uniform(-10.0, 10.0, 200_000),
            np.arange(-64, 65) * (math.pi / 4),  # the quadrant edges and the reduction's boundaries
            np.arange(-64, 65) * (math.pi / 4) + 1e-9,
            [0.0, -0.0, 1e-300, 5e-324],
        ]
    )
    s, c = _compiled(x)
    np.testing.assert_allclose(s, np.sin(x), rtol=0, atol=2.3e-16)
    np.testing.assert_allclose(c, np.cos(x), rtol=0, atol=2.3e-16)


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e6, 1e6, allow_nan=False))
def test_sincos_matches_math_at_any_point(x):
    s, c = _compiled(np.array([x]))
    assert abs(s[0] - math.sin(x)) <= 2.3e-16 and abs(c[0] - math.cos(x)) <= 2.3e-16
