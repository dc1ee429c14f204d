"""The linear oscillator driven by a random force, written against the solvers interface only: a Gaussian
process whose stationary moments solve a Lyapunov equation, for the crossing-rate and fatigue checks."""

import math

import numpy as np
import scipy.linalg
from numba import njit

import stochgear as sg
from solvers import System


@njit(inline="always")
def _no_terms(t, q):
    return ()


# x'' + 2 zeta x' + x = F, with F an Ornstein-Uhlenbeck force (a coloured perturbation of the parameter F)
@njit(inline="always")
def _oscillator_drift(t, tt, q, P, X, D, j):
    D[0, j] = X[1, j]
    D[1, j] = -2.0 * P[0, j] * X[1, j] - X[0, j] + P[1, j]


OSCILLATOR = System(
    name="forced_linear_oscillator",
    state_names=("x", "v"),
    param_names=("zeta", "F"),
    constant_names=(),
    drift=_oscillator_drift,
    time_terms=_no_terms,
)


def oscillator(zeta: float) -> sg.Model:
    """The oscillator of damping ratio ``zeta`` at rest, sampled on its natural period ``2 pi``."""
    return sg.Model(OSCILLATOR, params=[zeta, 0.0], period=2.0 * math.pi, x0=[0.0, 0.0])


def stationary_covariance(zeta: float, sigma: float, tau: float) -> np.ndarray:
    """The stationary covariance of ``(x, v, F)`` for ``dF = -F / tau dt + sigma sqrt(2 / tau) dW``: the solution
    of ``A S + S A^T + B B^T = 0``."""
    A = np.array([[0.0, 1.0, 0.0], [-1.0, -2.0 * zeta, 1.0], [0.0, 0.0, -1.0 / tau]])
    BBt = np.diag([0.0, 0.0, 2.0 * sigma**2 / tau])
    return scipy.linalg.solve_continuous_lyapunov(A, -BBt)
