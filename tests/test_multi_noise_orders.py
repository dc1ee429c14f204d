"""Strong orders of the SDE schemes under several white noises, on nested Brownian paths.

Closed forms: a linear SDE whose noise matrices commute, ``dX = a X dt + s1 X dW1 + s2 J X dW2``
(``J`` the rotation generator, ``J^2 = -I``), and a diagonal nonlinear one, ``dx_i = -s_i^2 x_i / 2 dt +
s_i sqrt(1 - x_i^2) dW_i`` (Ito; without the drift in Stratonovich), ``x_i = sin(s_i W_i + arcsin x_i(0))``.
With non-commuting matrices (``diag(1, -1)`` and ``J``) there is no closed form: the error is measured
against the same scheme on the finest grid of the same paths, and Euler-Maruyama and Heun show their
order 1/2 there (Milstein and srk refuse such noise).

Every system and scheme is a kernel of its own: the slow set.
"""

import dataclasses
import math

import numpy as np
import pytest
from numba import njit

import solvers
from solvers import random as rnd

pytestmark = pytest.mark.slow


@njit(inline="always")
def _no_time_terms(t, q):
    return (0.0,)


@njit(inline="always")
def _matrix_drift(t, tt, q, P, X, D, j):
    # x' = a x + b1 M1 x + b2 M2 x, M1 = q[0:4], M2 = q[4:8] (row-major 2 x 2); noise on b1 and b2
    x0, x1 = X[0, j], X[1, j]
    a, b1, b2 = P[0, j], P[1, j], P[2, j]
    D[0, j] = a * x0 + b1 * (q[0] * x0 + q[1] * x1) + b2 * (q[4] * x0 + q[5] * x1)
    D[1, j] = a * x1 + b1 * (q[2] * x0 + q[3] * x1) + b2 * (q[6] * x0 + q[7] * x1)


@njit(inline="always")
def _matrix_direction(t, tt, q, P, X, G, j, k):
    o = 0 if k == 1 else 4  # rows 1, 2: M1 x, M2 x; row 0 (a): x
    x0, x1 = X[0, j], X[1, j]
    if k == 0:
        G[0, j] = x0
        G[1, j] = x1
    else:
        G[0, j] = q[o] * x0 + q[o + 1] * x1
        G[1, j] = q[o + 2] * x0 + q[o + 3] * x1


@njit(inline="always")
def _matrix_direction_jvp(t, tt, q, P, X, V, out, j, k):
    _matrix_direction(t, tt, q, P, V, out, j, k)  # linear in x


MATRIX = solvers.System(
    name="test-matrix-linear",
    state_names=("x0", "x1"),
    param_names=("a", "b1", "b2"),
    constant_names=tuple(f"m{i}" for i in range(8)),
    drift=_matrix_drift,
    time_terms=_no_time_terms,
    noise_direction=_matrix_direction,
    noise_direction_jvp=_matrix_direction_jvp,
)


@njit(inline="always")
def _sine_drift(t, tt, q, P, X, D, j):
    # x_i' = p_i sqrt(1 - x_i^2) - c_i x_i / 2: noise on p_i (base 0), c_i = s_i^2 (Ito) or 0 (Stratonovich)
    for i in range(2):
        x = X[i, j]
        D[i, j] = P[i, j] * math.sqrt(max(0.0, 1.0 - x * x)) - 0.5 * P[2 + i, j] * x


@njit(inline="always")
def _sine_direction(t, tt, q, P, X, G, j, k):
    for i in range(2):
        x = X[i, j]
        G[i, j] = math.sqrt(max(0.0, 1.0 - x * x)) if i == k else 0.0


@njit(inline="always")
def _sine_direction_jvp(t, tt, q, P, X, V, out, j, k):
    for i in range(2):
        x = X[i, j]
        r = math.sqrt(max(1e-300, 1.0 - x * x))
        out[i, j] = -x / r * V[i, j] if i == k else 0.0


SINE = solvers.System(
    name="test-diagonal-sine",
    state_names=("x0", "x1"),
    param_names=("p0", "p1", "c0", "c1"),
    constant_names=(),
    drift=_sine_drift,
    time_terms=_no_time_terms,
    noise_direction=_sine_direction,
    noise_direction_jvp=_sine_direction_jvp,
    noise_structure="diagonal",  # checked at the initial states of every run
)

IDENTITY, ROTATION, REFLECTION = np.eye(2), np.array([[0.0, -1.0], [1.0, 0.0]]), np.diag([1.0, -1.0])
N_PATHS, FINE, LEVELS = 400, 2**10, (2**4, 2**5, 2**6, 2**7)


def _paths(seed):
    """Two independent Wiener paths on the finest grid of [0, 1], (2, FINE, N_PATHS)."""
    return np.stack([rnd.wiener_increments(np.uint64(seed + c), np.arange(N_PATHS), FINE, 1 / FINE) for c in (0, 1)])


def _coarse(dW, steps):
    return dW.reshape(dW.shape[0], steps, FINE // steps, dW.shape[2]).sum(axis=2)


def _final(system, P, q, x0, method, calculus, dW, rows, sigma):
    steps = dW.shape[1]
    noise = [
        solvers.WhiteNoiseParam(r, np.full(N_PATHS, s), np.arange(N_PATHS), 0, calculus, increments=dW[c])
        for c, (r, s) in enumerate(zip(rows, sigma))
    ]
    x = np.tile(np.asarray(x0, float)[:, None], (1, N_PATHS))
    sol = solvers.solve(system, x, P, q, t_span=(0.0, 1.0), method=method, dt=1 / steps, noise=noise)
    return sol.final_state


def _rms_errors(system, P, q, x0, method, calculus, dW, rows, sigma, reference):
    """RMS over the paths of the final-state error against ``reference`` (dim, n), one per step count of LEVELS."""
    return [
        np.sqrt(
            np.mean(
                np.sum((_final(system, P, q, x0, method, calculus, _coarse(dW, k), rows, sigma) - reference) ** 2, 0)
            )
        )
        for k in LEVELS
    ]


def _slope(errors):
    h = 1.0 / np.array(LEVELS)
    return np.polyfit(np.log(h), np.log(errors), 1)[0]


def _expm_rotation(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])  # (2, 2, n)


@pytest.mark.parametrize(
    "method, calculus, order",
    [("em", "ito", 0.5), ("milstein", "ito", 1.0), ("srk", "ito", 1.0), ("heun", "stratonovich", 1.0)],
)
def test_commuting_linear_noise_has_the_schemes_strong_order(method, calculus, order):
    a, s1, s2, x0 = -0.3, 0.5, 0.4, np.array([1.0, 0.5])
    q = tuple(np.concatenate([IDENTITY.ravel(), ROTATION.ravel()]))
    P = np.tile(np.array([a, 0.0, 0.0])[:, None], (1, N_PATHS))
    dW = _paths(11)
    W = dW.sum(axis=1)  # (2, n)
    # exp(drift + s1 W1 I + s2 W2 J) with the Ito correction -(s1^2 I + s2^2 J^2) / 2 = -(s1^2 - s2^2) / 2 I
    growth = a + (0.0 if calculus == "stratonovich" else -0.5 * (s1**2 - s2**2))
    exact = np.exp(growth + s1 * W[0]) * np.einsum("abn,b->an", _expm_rotation(s2 * W[1]), x0)
    errors = _rms_errors(MATRIX, P, q, x0, method, calculus, dW, (1, 2), (s1, s2), exact)
    assert abs(_slope(errors) - order) < 0.15, errors


@pytest.mark.parametrize(
    "method, calculus, order",
    [("em", "ito", 0.5), ("milstein", "ito", 1.0), ("srk", "ito", 1.0), ("heun", "stratonovich", 1.0)],
)
def test_diagonal_nonlinear_noise_has_the_schemes_strong_order(method, calculus, order):
    s, x0 = np.array([0.3, 0.25]), np.array([0.0, 0.2])
    c = s**2 if calculus == "ito" else np.zeros(2)
    P = np.tile(np.array([0.0, 0.0, c[0], c[1]])[:, None], (1, N_PATHS))
    dW = _paths(21)
    W = dW.sum(axis=1)
    exact = np.sin(s[:, None] * W + np.arcsin(x0)[:, None])
    errors = _rms_errors(SINE, P, (), x0, method, calculus, dW, (0, 1), s, exact)
    assert abs(_slope(errors) - order) < 0.15, errors


@pytest.mark.parametrize("method, calculus", [("em", "ito"), ("heun", "stratonovich")])
def test_non_commuting_linear_noise_gives_order_one_half(method, calculus):
    a, s1, s2, x0 = -0.3, 0.5, 0.5, np.array([1.0, 0.5])
    q = tuple(np.concatenate([REFLECTION.ravel(), ROTATION.ravel()]))
    P = np.tile(np.array([a, 0.0, 0.0])[:, None], (1, N_PATHS))
    dW = _paths(31)
    ref = _final(MATRIX, P, q, x0, method, calculus, dW, (1, 2), (s1, s2))
    errors = _rms_errors(MATRIX, P, q, x0, method, calculus, dW, (1, 2), (s1, s2), ref)
    assert abs(_slope(errors) - 0.5) < 0.15, errors
    with pytest.raises(ValueError, match="not commutative"):
        _final(MATRIX, P, q, x0, "milstein", "ito", _coarse(dW, 16), (1, 2), (s1, s2))
    # declared, the structure is checked: these matrices do not commute; the commuting pair's do
    x, declared = np.tile(x0[:, None], (1, 4)), dataclasses.replace(MATRIX, noise_structure="commutative")
    with pytest.raises(ValueError, match="declares noise_structure='commutative', but the white noises on 'b1'"):
        declared.check_noise_structure(0.0, x, P[:, :4], q, (1, 2))
    commuting = tuple(np.concatenate([IDENTITY.ravel(), ROTATION.ravel()]))
    declared.check_noise_structure(0.0, x, P[:, :4], commuting, (1, 2))


def test_diagonal_noise_same_increments_as_torchsde_diagonal():
    from solvers.reference import torchsde_paths

    pytest.importorskip("torchsde")
    s, x0 = np.array([0.3, 0.25]), np.array([0.0, 0.2])
    P = np.tile(np.array([0.0, 0.0, s[0] ** 2, s[1] ** 2])[:, None], (1, N_PATHS))
    dW = _coarse(_paths(41), 64)
    ours = _final(SINE, P, (), x0, "em", "ito", dW, (0, 1), s)
    x = np.tile(x0[:, None], (1, N_PATHS))
    theirs = torchsde_paths(
        SINE, x, P, (), param=(0, 1), sigma=s, ts=np.array([0.0, 1.0]), dt=1 / 64, brownian=dW, noise_type="diagonal"
    )
    np.testing.assert_allclose(ours.T, theirs[-1], atol=1e-12, rtol=0)
