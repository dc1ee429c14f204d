"""Butcher tableaux: order conditions, stability functions, stability limits (closed forms)."""

import numpy as np
import pytest

from solvers import DOPRI5, RK4, max_stable_step


def order_conditions(A, b, c):
    """The classical order conditions up to order 5 as (achieved, required) pairs, by order."""
    Ac = A @ c
    return {
        1: [(b.sum(), 1.0)],
        2: [(b @ c, 1 / 2)],
        3: [(b @ c**2, 1 / 3), (b @ Ac, 1 / 6)],
        4: [(b @ c**3, 1 / 4), (b @ (c * Ac), 1 / 8), (b @ (A @ c**2), 1 / 12), (b @ (A @ Ac), 1 / 24)],
        5: [
            (b @ c**4, 1 / 5),
            (b @ (c**2 * Ac), 1 / 10),
            (b @ (c * (A @ c**2)), 1 / 15),
            (b @ (c * (A @ Ac)), 1 / 30),
            (b @ Ac**2, 1 / 20),
            (b @ (A @ c**3), 1 / 20),
            (b @ (A @ (c * Ac)), 1 / 40),
            (b @ (A @ (A @ c**2)), 1 / 60),
            (b @ (A @ (A @ Ac)), 1 / 120),
        ],
    }


@pytest.mark.parametrize("tab, weights, order", [(RK4, "b", 4), (DOPRI5, "b", 5), (DOPRI5, "b_hat", 4)])
def test_order_conditions_hold(tab, weights, order):
    b = getattr(tab, weights)
    np.testing.assert_allclose(tab.A.sum(axis=1), tab.c, atol=1e-15)
    conds = order_conditions(tab.A, b, tab.c)
    for p in range(1, order + 1):
        for got, want in conds[p]:
            assert got == pytest.approx(want, abs=1e-13), (tab.name, weights, p)
    if order < 5:  # the next order must fail, or the stated order is wrong
        assert any(abs(g - w) > 1e-6 for g, w in conds[order + 1])


def test_rk4_stability_function_is_the_taylor_polynomial():
    z = np.array([0.3 + 0.1j, -1.2, 2.0j, -2.5 + 1.0j])
    np.testing.assert_allclose(RK4.stability_function(z), 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24, rtol=1e-13)


def test_rk4_stability_limits_match_closed_forms():
    # imaginary axis: |R(iy)| <= 1 for y <= 2 sqrt(2); real axis: the root of R(x) = -1 near -2.785
    assert max_stable_step(RK4, [1j]) == pytest.approx(2 * np.sqrt(2), rel=1e-9)
    assert max_stable_step(RK4, [-1.0]) == pytest.approx(2.785293563405, rel=1e-9)
    assert max_stable_step(RK4, [-2.0]) == pytest.approx(2.785293563405 / 2, rel=1e-9)
    assert max_stable_step(RK4, [0.5]) == np.inf  # growth of the system itself sets no limit
