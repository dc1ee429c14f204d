"""Closed-form systems of large-deviation theory for the escape checks, written against the solvers interface
only: the underdamped double well with noise on the velocity, the Maier-Stein system, and the rocked double
well."""

import math

from numba import njit

from solvers import System


@njit(inline="always")
def _none(t, q):
    return (0.0,)


@njit(inline="always")
def _rocking_terms(t, q):
    return (math.cos(q[0] * t),)


# the underdamped double well: x' = v, v' = -gamma v + x - x^3 + F; noise on the force F drives v alone
@njit(inline="always")
def _underdamped_drift(t, tt, q, P, X, D, j):
    x, v = X[0, j], X[1, j]
    D[0, j] = v
    D[1, j] = -P[0, j] * v + x - x * x * x + P[1, j]


@njit(inline="always")
def _underdamped_jacobian(t, tt, q, P, X, J, j):
    J[0, 1, j] = 1.0
    J[1, 0, j] = 1.0 - 3.0 * X[0, j] * X[0, j]
    J[1, 1, j] = -P[0, j]


@njit(inline="always")
def _underdamped_direction(t, tt, q, P, X, G, j, k):
    if k == 1:
        G[1, j] = 1.0
    else:  # d/d gamma
        G[1, j] = -X[1, j]


UNDERDAMPED = System(
    name="underdamped_double_well",
    state_names=("x", "v"),
    param_names=("gamma", "force"),
    constant_names=(),
    drift=_underdamped_drift,
    time_terms=_none,
    jacobian=_underdamped_jacobian,
    noise_direction=_underdamped_direction,
    writes_every_entry=frozenset({"drift"}),
)


# Maier-Stein: x' = x - x^3 - beta x y^2 + fx, y' = -(1 + x^2) y + fy; gradient at beta = 1
@njit(inline="always")
def _maier_stein_drift(t, tt, q, P, X, D, j):
    x, y = X[0, j], X[1, j]
    D[0, j] = x - x * x * x - P[0, j] * x * y * y + P[1, j]
    D[1, j] = -(1.0 + x * x) * y + P[2, j]


@njit(inline="always")
def _maier_stein_jacobian(t, tt, q, P, X, J, j):
    x, y = X[0, j], X[1, j]
    J[0, 0, j] = 1.0 - 3.0 * x * x - P[0, j] * y * y
    J[0, 1, j] = -2.0 * P[0, j] * x * y
    J[1, 0, j] = -2.0 * x * y
    J[1, 1, j] = -(1.0 + x * x)


@njit(inline="always")
def _maier_stein_direction(t, tt, q, P, X, G, j, k):
    if k == 1:
        G[0, j] = 1.0
    elif k == 2:
        G[1, j] = 1.0
    else:
        G[0, j] = -X[0, j] * X[1, j] * X[1, j]


MAIER_STEIN = System(
    name="maier_stein",
    state_names=("x", "y"),
    param_names=("beta", "fx", "fy"),
    constant_names=(),
    drift=_maier_stein_drift,
    time_terms=_none,
    jacobian=_maier_stein_jacobian,
    noise_direction=_maier_stein_direction,
    writes_every_entry=frozenset({"drift"}),
)


# the rocked double well: x' = x - x^3 + A cos(omega t) + F, omega a constant
@njit(inline="always")
def _rocked_drift(t, tt, q, P, X, D, j):
    x = X[0, j]
    D[0, j] = x - x * x * x + P[0, j] * tt[0] + P[1, j]


@njit(inline="always")
def _rocked_jacobian(t, tt, q, P, X, J, j):
    J[0, 0, j] = 1.0 - 3.0 * X[0, j] * X[0, j]


@njit(inline="always")
def _rocked_direction(t, tt, q, P, X, G, j, k):
    G[0, j] = tt[0] if k == 0 else 1.0


ROCKED = System(
    name="rocked_double_well",
    state_names=("x",),
    param_names=("amplitude", "force"),
    constant_names=("omega",),
    drift=_rocked_drift,
    time_terms=_rocking_terms,
    jacobian=_rocked_jacobian,
    noise_direction=_rocked_direction,
    writes_every_entry=frozenset({"drift"}),
)


# the overdamped cubic well: x' = -V'(x) + F with V = x^2/2 - x^3/3, a well at 0 and a saddle at 1 beyond which
# the drift x^2 - x runs away to infinity in finite time (the standard metastable escape)
@njit(inline="always")
def _cubic_drift(t, tt, q, P, X, D, j):
    x = X[0, j]
    D[0, j] = -x + x * x + P[0, j]


@njit(inline="always")
def _cubic_jacobian(t, tt, q, P, X, J, j):
    J[0, 0, j] = -1.0 + 2.0 * X[0, j]


@njit(inline="always")
def _cubic_direction(t, tt, q, P, X, G, j, k):
    G[0, j] = 1.0


CUBIC_WELL = System(
    name="cubic_well",
    state_names=("x",),
    param_names=("force",),
    constant_names=(),
    drift=_cubic_drift,
    time_terms=_none,
    jacobian=_cubic_jacobian,
    noise_direction=_cubic_direction,
    writes_every_entry=frozenset({"drift"}),
)


# the underdamped cubic well: x' = v, v' = -gamma v - x + x^2 + F; noise on the force F drives v alone
@njit(inline="always")
def _underdamped_cubic_drift(t, tt, q, P, X, D, j):
    x, v = X[0, j], X[1, j]
    D[0, j] = v
    D[1, j] = -P[0, j] * v - x + x * x + P[1, j]


@njit(inline="always")
def _underdamped_cubic_jacobian(t, tt, q, P, X, J, j):
    J[0, 1, j] = 1.0
    J[1, 0, j] = -1.0 + 2.0 * X[0, j]
    J[1, 1, j] = -P[0, j]


UNDERDAMPED_CUBIC = System(
    name="underdamped_cubic_well",
    state_names=("x", "v"),
    param_names=("gamma", "force"),
    constant_names=(),
    drift=_underdamped_cubic_drift,
    time_terms=_none,
    jacobian=_underdamped_cubic_jacobian,
    noise_direction=_underdamped_direction,
    writes_every_entry=frozenset({"drift"}),
)


# a gradient field plus a rotation orthogonal to it: b = -grad V + alpha J grad V, V = x^2/2 - x^3/3 + y^2/2, J the
# quarter turn; (J grad V) . grad V = 0, so the quasi-potential is 2 V whatever alpha (a non-gradient system
# with a closed form), the well at 0 a stable focus, the saddle at (1, 0), past which x runs away
@njit(inline="always")
def _rotated_drift(t, tt, q, P, X, D, j):
    x, y, a = X[0, j], X[1, j], P[0, j]
    vx, vy = x - x * x, y  # grad V
    D[0, j] = -vx - a * vy + P[1, j]
    D[1, j] = -vy + a * vx + P[2, j]


@njit(inline="always")
def _rotated_jacobian(t, tt, q, P, X, J, j):
    x, a = X[0, j], P[0, j]
    J[0, 0, j] = -(1.0 - 2.0 * x)
    J[0, 1, j] = -a
    J[1, 0, j] = a * (1.0 - 2.0 * x)
    J[1, 1, j] = -1.0


@njit(inline="always")
def _rotated_direction(t, tt, q, P, X, G, j, k):
    if k == 1:
        G[0, j] = 1.0
    elif k == 2:
        G[1, j] = 1.0
    else:  # d/d alpha
        G[0, j] = -X[1, j]
        G[1, j] = X[0, j] - X[0, j] * X[0, j]


ROTATED_CUBIC = System(
    name="rotated_cubic_well",
    state_names=("x", "y"),
    param_names=("alpha", "fx", "fy"),
    constant_names=(),
    drift=_rotated_drift,
    time_terms=_none,
    jacobian=_rotated_jacobian,
    noise_direction=_rotated_direction,
    writes_every_entry=frozenset({"drift"}),
)
