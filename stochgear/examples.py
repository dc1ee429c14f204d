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
a user writes a system: see the README's "Any system" section.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from solvers import System

from .ensemble import Model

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
    """The Duffing oscillator as a :class:`~stochgear.ensemble.Model` (period ``2 pi`` in ``tau = omega t``).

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
