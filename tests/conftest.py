"""Shared fixtures: small user-defined systems written against the solvers interface only."""

import math

import numpy as np
import pytest
from numba import njit

from solvers import System


@njit(inline="always")
def _no_time_terms(t, q):
    return (math.cos(t),)


@njit(inline="always")
def _oscillator_drift(t, tt, q, P, X, D, j):
    # x1' = x2, x2' = -w^2 x1 (w per path), y' = y cos(t): x1 = cos(w t), y = exp(sin t)
    w = P[0, j]
    D[0, j] = X[1, j]
    D[1, j] = -w * w * X[0, j]
    D[2, j] = X[2, j] * tt[0]


@njit(inline="always")
def _blowup_drift(t, tt, q, P, X, D, j):
    # x' = p x^2: x(t) = x0 / (1 - p x0 t), blows up at t = 1 / (p x0)
    D[0, j] = P[0, j] * X[0, j] * X[0, j]


@njit(inline="always")
def _linear_drift(t, tt, q, P, X, D, j):
    # x' = lam x + c; white noise on lam is geometric Brownian motion, on c (lam = -theta) Ornstein-Uhlenbeck
    D[0, j] = P[0, j] * X[0, j] + P[1, j]


@njit(inline="always")
def _linear_direction(t, tt, q, P, X, G, j, k):
    G[0, j] = X[0, j] if k == 0 else 1.0


@njit(inline="always")
def _linear_direction_jvp(t, tt, q, P, X, V, out, j, k):
    out[0, j] = V[0, j] if k == 0 else 0.0


@njit(inline="always")
def _linear_jacobian(t, tt, q, P, X, J, j):
    J[0, 0, j] = P[0, j]


@njit(inline="always")
def _lorenz_drift(t, tt, q, P, X, D, j):
    x, y, z = X[0, j], X[1, j], X[2, j]
    D[0, j] = P[0, j] * (y - x)
    D[1, j] = x * (P[1, j] - z) - y
    D[2, j] = x * y - P[2, j] * z


@njit(inline="always")
def _lorenz_jacobian(t, tt, q, P, X, J, j):
    x, y, z = X[0, j], X[1, j], X[2, j]
    J[0, 0, j] = -P[0, j]
    J[0, 1, j] = P[0, j]
    J[0, 2, j] = 0.0
    J[1, 0, j] = P[1, j] - z
    J[1, 1, j] = -1.0
    J[1, 2, j] = -x
    J[2, 0, j] = y
    J[2, 1, j] = x
    J[2, 2, j] = -P[2, j]


LINEAR = System(
    name="test-linear",
    state_names=("x",),
    param_names=("lam", "c"),
    constant_names=(),
    drift=_linear_drift,
    time_terms=_no_time_terms,
    jacobian=_linear_jacobian,
    noise_direction=_linear_direction,
    noise_direction_jvp=_linear_direction_jvp,
)
# Lorenz (sigma, rho, beta per path), with a Jacobian and no tangent: the engine multiplies by J
LORENZ = System(
    name="test-lorenz",
    state_names=("x", "y", "z"),
    param_names=("sigma", "rho", "beta"),
    constant_names=(),
    drift=_lorenz_drift,
    time_terms=_no_time_terms,
    jacobian=_lorenz_jacobian,
)

OSCILLATOR = System(
    name="test-oscillator",
    state_names=("x1", "x2", "y"),
    param_names=("w",),
    constant_names=(),
    drift=_oscillator_drift,
    time_terms=_no_time_terms,
)
BLOWUP = System(
    name="test-blowup",
    state_names=("x",),
    param_names=("p",),
    constant_names=(),
    drift=_blowup_drift,
    time_terms=_no_time_terms,
)


def oscillator_exact(t, w):
    """Exact state (3, len(w)) of OSCILLATOR from x0 = (1, 0, 1)."""
    t = np.asarray(t)[..., None]
    return np.stack([np.cos(w * t), -w * np.sin(w * t), np.exp(np.sin(t)) * np.ones_like(w)], axis=-2)


@pytest.fixture
def linear():
    return LINEAR


@pytest.fixture
def oscillator():
    return OSCILLATOR


@pytest.fixture
def blowup():
    return BLOWUP


@njit(inline="always")
def _pitchfork_drift(t, tt, q, P, X, D, j):
    # x' = a x - x^3 + c; white noise on c is the additive-noise pitchfork
    x = X[0, j]
    D[0, j] = P[0, j] * x - x * x * x + P[1, j]


@njit(inline="always")
def _pitchfork_jacobian(t, tt, q, P, X, J, j):
    J[0, 0, j] = P[0, j] - 3.0 * X[0, j] * X[0, j]


@njit(inline="always")
def _additive_direction(t, tt, q, P, X, G, j, k):
    G[0, j] = 1.0


@njit(inline="always")
def _additive_direction_jvp(t, tt, q, P, X, V, out, j, k):
    out[0, j] = 0.0


PITCHFORK = System(
    name="test-pitchfork",
    state_names=("x",),
    param_names=("a", "c"),
    constant_names=(),
    drift=_pitchfork_drift,
    time_terms=_no_time_terms,
    jacobian=_pitchfork_jacobian,
    noise_direction=_additive_direction,
    noise_direction_jvp=_additive_direction_jvp,
)


@pytest.fixture(autouse=True)
def saved_figures_read_at_once(monkeypatch):
    """Every figure a test saves (the studies', the experiments', the command line's) passes the readability
    checks of :mod:`readability` (the problems of all of them are listed when the test ends)."""
    from matplotlib.figure import Figure
    from readability import problems

    found = []
    save = Figure.savefig

    def checked(fig, fname, *args, **kwargs):
        found.extend(f"{getattr(fname, 'name', fname)}: {p}" for p in problems(fig))
        return save(fig, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", checked)
    yield
    assert not found, "figures that do not read at once:\n" + "\n".join(found)
