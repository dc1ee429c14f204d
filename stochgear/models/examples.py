r"""A research system besides the gear: the forced Duffing oscillator, written against :class:`solvers.System`.

.. math::

    x'' + \delta x' + \alpha x + \beta x^3 = \gamma \cos(\omega t)

is integrated in the forcing phase ``tau = omega t``, so that the forcing
period is ``2 pi`` whatever ``omega`` (the section, the renormalisation and
the continuation all use one period, and ``omega`` is a parameter like any
other). With ``v = dx/dt``, the state ``(x, v)`` obeys

.. math::

    dx/d\tau = v / \omega, \qquad
    dv/d\tau = (\gamma \cos\tau - \delta v - \alpha x - \beta x^3) / \omega .

Parameters (per path) ``delta, alpha, beta, gamma, omega``; no constants. The
noise direction of a perturbed parameter ``p`` is ``d(drift)/dp``: for
``gamma`` it is ``(0, cos(tau) / omega)``, a function of time only, so white
noise on ``gamma`` is additive. This module is also the worked example of how
a user writes a system: see the documentation's "Your own system on the engine".
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from solvers import System
from stochgear.core.model import Model

D_DELTA, D_ALPHA, D_BETA, D_GAMMA, D_OMEGA = range(5)


@njit(inline="always")
def _duffing_time_terms(t, q):
    return (math.cos(t),)


@njit(inline="always")
def _duffing_drift(t, tt, q, P, X, D, j):
    x, v, w = X[0, j], X[1, j], P[D_OMEGA, j]
    D[0, j] = v / w
    D[1, j] = (P[D_GAMMA, j] * tt[0] - P[D_DELTA, j] * v - P[D_ALPHA, j] * x - P[D_BETA, j] * x * x * x) / w


@njit(inline="always")
def _duffing_jacobian(t, tt, q, P, X, J, j):
    x, w = X[0, j], P[D_OMEGA, j]
    J[0, 1, j] = 1.0 / w
    J[1, 0, j] = -(P[D_ALPHA, j] + 3.0 * P[D_BETA, j] * x * x) / w
    J[1, 1, j] = -P[D_DELTA, j] / w


@njit(inline="always")
def _duffing_noise_direction(t, tt, q, P, X, G, j, k):
    # d(drift)/dP[k]: the entries that are not zero (the engine zeroes the column first)
    x, v, w = X[0, j], X[1, j], P[D_OMEGA, j]
    if k == D_DELTA:
        G[1, j] = -v / w
    elif k == D_ALPHA:
        G[1, j] = -x / w
    elif k == D_BETA:
        G[1, j] = -x * x * x / w
    elif k == D_GAMMA:
        G[1, j] = tt[0] / w
    else:  # omega
        G[0, j] = -v / (w * w)
        G[1, j] = -(P[D_GAMMA, j] * tt[0] - P[D_DELTA, j] * v - P[D_ALPHA, j] * x - P[D_BETA, j] * x * x * x) / (w * w)


@njit(inline="always")
def _duffing_noise_direction_jvp(t, tt, q, P, X, V, out, j, k):
    # (d g / d x) V for the direction g of parameter k
    x, w = X[0, j], P[D_OMEGA, j]
    if k == D_DELTA:
        out[1, j] = -V[1, j] / w
    elif k == D_ALPHA:
        out[1, j] = -V[0, j] / w
    elif k == D_BETA:
        out[1, j] = -3.0 * x * x * V[0, j] / w
    elif k == D_OMEGA:
        out[0, j] = -V[1, j] / (w * w)
        out[1, j] = ((P[D_ALPHA, j] + 3.0 * P[D_BETA, j] * x * x) * V[0, j] + P[D_DELTA, j] * V[1, j]) / (w * w)


DUFFING = System(
    name="duffing",
    state_names=("x", "v"),
    param_names=("delta", "alpha", "beta", "gamma", "omega"),
    constant_names=(),
    drift=_duffing_drift,
    time_terms=_duffing_time_terms,
    jacobian=_duffing_jacobian,
    noise_direction=_duffing_noise_direction,
    noise_direction_jvp=_duffing_noise_direction_jvp,
    writes_every_entry=frozenset({"drift"}),
)


def duffing(
    delta: float = 0.3, alpha: float = -1.0, beta: float = 1.0, gamma: float = 0.3, omega: float = 1.2, x0=(1.0, 0.0)
) -> Model:
    """The Duffing oscillator as a :class:`~stochgear.core.model.Model` (period ``2 pi`` in ``tau = omega t``).

    The defaults are the double-well oscillator of Guckenheimer and Holmes
    (``delta = 0.3, alpha = -1, beta = 1, omega = 1.2``), whose diagram over
    ``gamma`` runs from period 1 through period doubling to chaos.

    Parameters
    ----------
    delta : float
        Damping.
    alpha : float
        Linear stiffness (negative: two wells).
    beta : float
        Cubic stiffness.
    gamma : float
        Forcing amplitude.
    omega : float
        Forcing frequency.
    x0 : array_like (2,)
        Initial state ``(x, x')``.

    Returns
    -------
    Model
        Response ``x``, initial state ``x0`` (2,).
    """
    return Model(
        DUFFING,
        params=np.array([delta, alpha, beta, gamma, omega]),
        constants=(),
        period=2.0 * math.pi,
        x0=np.asarray(x0, dtype=float),
        response="x",
    )


W_SHEAR, W_FORCE = range(2)


@njit(inline="always")
def _no_time_terms(t, q):
    return (0.0,)


@njit(inline="always")
def _double_well_drift(t, tt, q, P, X, D, j):
    x, y, a = X[0, j], X[1, j], P[W_SHEAR, j]
    u = x - a * y * y
    D[0, j] = u - u * u * u - 2.0 * a * y * y + P[W_FORCE, j]
    D[1, j] = -y


@njit(inline="always")
def _double_well_jacobian(t, tt, q, P, X, J, j):
    x, y, a = X[0, j], X[1, j], P[W_SHEAR, j]
    u = x - a * y * y
    du = 1.0 - 3.0 * u * u
    J[0, 0, j] = du
    J[0, 1, j] = -2.0 * a * y * du - 4.0 * a * y
    J[1, 1, j] = -1.0


@njit(inline="always")
def _double_well_noise_direction(t, tt, q, P, X, G, j, k):
    # d(drift)/dP[k]
    x, y, a = X[0, j], X[1, j], P[W_SHEAR, j]
    if k == W_FORCE:
        G[0, j] = 1.0
    else:  # the shear a
        u = x - a * y * y
        G[0, j] = -(y * y) * (1.0 - 3.0 * u * u) - 2.0 * y * y


@njit(inline="always")
def _double_well_noise_direction_jvp(t, tt, q, P, X, V, out, j, k):
    # (d g / d x) V; the force's direction is constant
    if k != W_FORCE:
        x, y, a = X[0, j], X[1, j], P[W_SHEAR, j]
        u = x - a * y * y
        y2 = y * y
        du_dx, du_dy = 1.0, -2.0 * a * y
        dg_dx = 6.0 * y2 * u * du_dx
        dg_dy = -2.0 * y * (1.0 - 3.0 * u * u) + 6.0 * y2 * u * du_dy - 4.0 * y
        out[0, j] = dg_dx * V[0, j] + dg_dy * V[1, j]


DOUBLE_WELL = System(
    name="double_well",
    state_names=("x", "y"),
    param_names=("a", "force"),
    constant_names=(),
    drift=_double_well_drift,
    time_terms=_no_time_terms,
    jacobian=_double_well_jacobian,
    noise_direction=_double_well_noise_direction,
    noise_direction_jvp=_double_well_noise_direction_jvp,
    writes_every_entry=frozenset({"drift"}),
)


def double_well(a: float = 0.0, force: float = 0.0, interval: float = 0.25, x0=(1.0, 0.0)) -> Model:
    r"""An overdamped double well, sheared so that its separatrix is a parabola: closed-form answers.

    With ``u = x - a y^2``,

    .. math::

        x' = u - u^3 - 2 a y^2 + F, \qquad y' = -y ,

    is the gradient flow ``u' = u - u^3 + F``, ``y' = -y`` seen through the shear ``x = u + a y^2``.
    For ``F = 0`` the attractors are ``(+-1, 0)`` and the basin of ``(1, 0)`` is ``x > a y^2``
    exactly (the separatrix ``u = 0`` is invariant), so on the box ``|x|, |y| <= L`` with
    ``a L <= 1`` the fraction of uniform starts that reach it is ``1/2 - a L / 6``; for ``a = 0``
    the system is symmetric under ``x -> -x`` and every symmetric start law gives one half.

    White noise on the force ``F`` (``WhiteNoise(s, target="force")``) is additive,
    ``dx = (x - x^3) dt + s dW`` on ``y = 0``: the potential ``V(x) = x^4/4 - x^2/2`` with diffusion
    ``D = s^2/2``, whose mean first-passage time from ``x = -c`` to ``x = c`` is

    .. math::

        \tau(c) = \frac{1}{D} \int_{-c}^{c} e^{V(y)/D} \int_{-\infty}^{y} e^{-V(z)/D}\,dz\,dy ,

    and for small ``D`` Kramers' ``tau ~ sqrt(2) pi exp(1 / (4 D))`` (barrier ``1/4``, curvatures 2 and 1).

    Parameters
    ----------
    a : float
        The shear of the separatrix ``x = a y^2``.
    force : float
        The constant force ``F`` (tilts the wells; 0: symmetric).
    interval : float
        The sampling interval (the "period" of an autonomous system: the section and the occupation).
    x0 : array_like (2,)
        Initial state ``(x, y)``.

    Returns
    -------
    Model
        Response ``x``.
    """
    return Model(
        DOUBLE_WELL,
        params=np.array([a, force], dtype=float),
        constants=(),
        period=float(interval),
        x0=np.asarray(x0, dtype=float),
        response="x",
    )
