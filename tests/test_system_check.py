"""The check of a user system's hand-written derivatives against central differences of its drift."""

import math

import numpy as np
import pytest
from numba import njit

import stochgear as sg
from solvers import System
from solvers.system_check import SystemCheckError, check_once, check_system

from conftest import LINEAR, LORENZ


@njit(inline="always")
def _time_terms(t, q):
    return (math.cos(t),)


@njit(inline="always")
def _damped(t, tt, q, P, X, D, j):
    # x' = v, v' = -2 z v - x + F cos t (z = P[0], F = P[1])
    D[0, j] = X[1, j]
    D[1, j] = -2.0 * P[0, j] * X[1, j] - X[0, j] + P[1, j] * tt[0]


@njit(inline="always")
def _damped_jacobian(t, tt, q, P, X, J, j):
    J[0, 1, j] = 1.0
    J[1, 0, j] = -1.0
    J[1, 1, j] = -2.0 * P[0, j]


@njit(inline="always")
def _jacobian_without_damping(t, tt, q, P, X, J, j):
    J[0, 1, j] = 1.0
    J[1, 0, j] = -1.0


@njit(inline="always")
def _jacobian_out_of_bounds(t, tt, q, P, X, J, j):
    J[0, 1, j] = 1.0
    J[1, 0, j] = -1.0
    J[7, 7, j] = 0.0


@njit(inline="always")
def _damped_tangent(t, tt, q, P, X, V, out, j):
    out[0, j] = V[1, j]
    out[1, j] = -V[0, j] - 2.0 * P[0, j] * V[1, j]


@njit(inline="always")
def _tangent_wrong_sign(t, tt, q, P, X, V, out, j):
    out[0, j] = V[1, j]
    out[1, j] = V[0, j] - 2.0 * P[0, j] * V[1, j]


@njit(inline="always")
def _damped_direction(t, tt, q, P, X, G, j, k):
    if k == 0:
        G[1, j] = -2.0 * X[1, j]
    else:
        G[1, j] = tt[0]


@njit(inline="always")
def _direction_missing_factor(t, tt, q, P, X, G, j, k):
    if k == 0:
        G[1, j] = -X[1, j]
    else:
        G[1, j] = tt[0]


@njit(inline="always")
def _damped_direction_jvp(t, tt, q, P, X, V, out, j, k):
    if k == 0:
        out[1, j] = -2.0 * V[1, j]


@njit(inline="always")
def _direction_jvp_wrong(t, tt, q, P, X, V, out, j, k):
    if k == 0:
        out[1, j] = -2.0 * V[0, j]


def damped(**functions):
    parts = dict(
        jacobian=_damped_jacobian,
        tangent=_damped_tangent,
        noise_direction=_damped_direction,
        noise_direction_jvp=_damped_direction_jvp,
    )
    parts.update(functions)
    return System(
        name="damped",
        state_names=("x", "v"),
        param_names=("z", "F"),
        constant_names=(),
        drift=_damped,
        time_terms=_time_terms,
        **{k: v for k, v in parts.items() if v is not None},
    )


STATES = np.array([[0.3, -0.2], [1.5, 0.7], [-2.0, 0.1]]).T  # (dim, n): one state a column, as x0
PARAMS = np.array([0.05, 0.2])


def test_a_right_system_passes_and_every_derivative_is_compared():
    assert check_system(damped(), STATES, PARAMS, rows=[0, 1]) == 3 * (4 + 2 + 2 * 2 + 2 * 2)
    assert damped().check(STATES[:, 0], PARAMS, rows=[1]) == 4 + 2 + 2 + 2
    # the directions are checked only for the rows a noise is on
    assert check_system(damped(), STATES, PARAMS) == 3 * (4 + 2)


@pytest.mark.parametrize(
    ("functions", "message"),
    [
        (dict(jacobian=_jacobian_without_damping), r"jacobian\[1, 1\] is 0, but .* give -0.1 \(d v' / d v\)"),
        (dict(jacobian=_jacobian_out_of_bounds), r"jacobian indexes outside .*\(2, 2, n_paths\).*state dimension 2"),
        (dict(tangent=_tangent_wrong_sign), r"tangent\[1\] is"),
        (dict(noise_direction=_direction_missing_factor), r"noise_direction \(k=0\)\[1\] is .* \(d v' / d z\)"),
        (dict(noise_direction_jvp=_direction_jvp_wrong), r"noise_direction_jvp \(k=0\)\[1\] is"),
    ],
)
def test_a_wrong_derivative_is_named_with_its_entry(functions, message):
    with pytest.raises(SystemCheckError, match=message):
        check_system(damped(**functions), STATES, PARAMS, rows=[0])


@njit(inline="always")
def _dead_zone(t, tt, q, P, X, D, j):
    # x' = v, v' = -f(x), f the dead zone of half-width 1
    x = X[0, j]
    D[0, j] = X[1, j]
    D[1, j] = -(x - 1.0) if x > 1.0 else (-(x + 1.0) if x < -1.0 else 0.0)


@njit(inline="always")
def _dead_zone_jacobian(t, tt, q, P, X, J, j):
    J[0, 1, j] = 1.0
    J[1, 0, j] = -1.0 if abs(X[0, j]) > 1.0 else 0.0


def test_a_state_on_a_kink_of_a_non_smooth_drift_is_not_held_against_the_jacobian():
    system = System(
        name="dead-zone",
        state_names=("x", "v"),
        param_names=("p",),
        constant_names=(),
        drift=_dead_zone,
        time_terms=_time_terms,
        jacobian=_dead_zone_jacobian,
    )
    assert check_system(system, np.array([[1.0, 0.0], [1.0 + 1e-7, 0.0], [2.0, 0.3], [0.2, 0.1]]).T, [0.0]) == 16


def test_the_shared_test_systems_pass():
    assert check_system(LORENZ, np.array([[1.0, 2.0, 20.0], [-3.0, 1.0, 10.0]]).T, [10.0, 28.0, 8.0 / 3.0]) > 0
    assert check_system(LINEAR, [[0.7, -1.2]], [-0.5, 0.3], rows=[0, 1]) > 0


@pytest.mark.slow  # compiles the damped system's tangent kernels
def test_an_analysis_checks_a_new_system_once_before_any_work_and_check_false_skips_it():
    bad = damped(jacobian=_jacobian_without_damping, tangent=None)
    model = sg.Model(bad, params=PARAMS, period=2 * np.pi, x0=[0.5, 0.0])
    with pytest.raises(SystemCheckError, match=r"jacobian\[1, 1\]"):
        sg.lyapunov(model, averaging=sg.Averaging(periods=5), zero_one=False)
    # unchecked, the wrong Jacobian gives a wrong exponent: 0 instead of -z = -0.05 (x'' + 2 z x' + x = F cos t)
    unchecked = sg.lyapunov(
        sg.Model(bad, params=PARAMS, period=2 * np.pi, x0=[0.5, 0.0], check=False), averaging=sg.Averaging(periods=40)
    )
    assert abs(float(unchecked.lle_mean.values.ravel()[0])) < 0.01
    good = damped(tangent=None)
    assert check_once(good, STATES, PARAMS) in (True, False)  # (a marker from an earlier run may exist)
    assert check_once(good, STATES, PARAMS) is False  # seen: not checked again
    right = sg.lyapunov(
        sg.Model(good, params=PARAMS, period=2 * np.pi, x0=[0.5, 0.0]), averaging=sg.Averaging(periods=40)
    )
    assert float(right.lle_mean.values.ravel()[0]) == pytest.approx(-0.05, abs=0.01)


def test_the_arrays_are_laid_out_as_the_systems_functions_see_them():
    # (dim, n) states and (n_params, n) parameters, as x0 and params; the earlier (n, dim) layout is refused
    per_state = np.tile(PARAMS[:, None], (1, 3))
    assert check_system(damped(), STATES, per_state, rows=[1]) == check_system(damped(), STATES, PARAMS, rows=[1])
    with pytest.raises(ValueError, match=r"states must have shape \(dim=2, n\) or \(dim,\), as x0; got \(3, 3\)"):
        check_system(damped(), np.zeros((3, 3)), PARAMS)
    with pytest.raises(ValueError, match=r"params must have shape \(n_params=2, n=3\), .*; got \(3, 2\)"):
        check_system(damped(), STATES, per_state.T)
