r"""The linearisation along a periodic orbit that the small-noise response is built from
(:mod:`stochgear.analysis.small_noise` states the equations): the orbit with its fundamental matrix
``Phi(t)``, the response ``b(t)`` to a step of a parameter, and the covariance each reading of the noise
gives, integrated by ``scipy.integrate.solve_ivp`` (``DOP853``) on the system's own compiled drift, Jacobian
and noise direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.integrate import solve_ivp

import solvers
from solvers.periodic import PeriodMap, shoot

#: the relative step of the orbits at ``p +- h`` that give a constant sample's second-order term
SECOND_ORDER_STEP = 3e-3


def truncated_moments(truncate: float) -> tuple[float, float]:
    """The second and fourth moments of the standard normal truncated to ``[-a, a]`` by resampling.

    With ``Z = 2 Phi(a) - 1`` and ``phi`` the normal density, ``m2 = 1 - 2 a phi(a) / Z`` and
    ``m4 = 3 m2 - 2 a^3 phi(a) / Z`` (from ``int x^n phi = (n - 1) int x^(n-2) phi - 2 a^(n-1) phi(a)``).

    Parameters
    ----------
    truncate : float
        ``a > 0``; ``inf`` for no truncation.

    Returns
    -------
    m2, m4 : float
    """
    if math.isinf(truncate):
        return 1.0, 3.0
    a = float(truncate)
    density = math.exp(-0.5 * a * a) / math.sqrt(2.0 * math.pi)
    mass = math.erf(a / math.sqrt(2.0))
    m2 = 1.0 - 2.0 * a * density / mass
    return m2, 3.0 * m2 - 2.0 * a**3 * density / mass


@dataclass(frozen=True)
class Linearisation:
    """The orbit and its linearisation on a grid over one orbit period, for one perturbed parameter row.

    Attributes
    ----------
    times : ndarray (n_times,)
        ``t0 + K T j / P``, ``P`` points a forcing period (every section time ``t0 + j T`` is on the grid).
    state : ndarray (n_times, dim)
        The orbit ``x*(t)``.
    phi : ndarray (n_times, dim, dim)
        ``Phi(t)``, the fundamental matrix from ``t0``.
    b : ndarray (n_times, dim)
        The response to a unit step of the parameter from ``t0``.
    white : ndarray (n_times, dim, dim)
        ``Q(t)``: the covariance gained from ``C(t0) = 0`` under unit white noise on the parameter.
    per_period : int
        ``P``.
    """

    times: np.ndarray
    state: np.ndarray
    phi: np.ndarray
    b: np.ndarray
    white: np.ndarray
    per_period: int

    @property
    def monodromy(self) -> np.ndarray:
        """``M = Phi(t0 + K T)`` (dim, dim).

        Returns
        -------
        ndarray
        """
        return self.phi[-1]


class OrbitFields:
    """The drift, its Jacobian and the noise direction of one parameter row, at one state of one path.

    Parameters
    ----------
    system : solvers.System
    params : ndarray (n_params,)
    constants : tuple of float
    row : int
        The perturbed parameter row.
    """

    def __init__(self, system: solvers.System, params: np.ndarray, constants: tuple, row: int):
        n = system.dim
        self.dim, self.row = n, int(row)
        self.P = np.ascontiguousarray(np.asarray(params, dtype=float).reshape(-1, 1))
        self.q = tuple(float(c) for c in constants)
        self.X, self.D = np.empty((n, 1)), np.empty((n, 1))
        self.J, self.G = np.zeros((n, n, 1)), np.zeros((n, 1))
        self.drift = solvers.system.batch_function(system, "drift")
        self.jacobian = solvers.system.batch_function(system, "jacobian")
        self.direction = solvers.system.batch_function(system, "noise_direction")

    def __call__(self, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(f, A, g)`` at ``(t, x)``: the drift (dim,), ``df/dx`` (dim, dim) and ``df/dp`` (dim,).

        Parameters
        ----------
        t : float
        x : ndarray (dim,)

        Returns
        -------
        f, A, g : ndarray
        """
        self.X[:, 0] = x
        self.J[:] = 0.0  # a function may write only its non-zero entries
        self.G[:] = 0.0
        self.drift(float(t), self.q, self.P, self.X, self.D)
        self.jacobian(float(t), self.q, self.P, self.X, self.J)
        self.direction(float(t), self.q, self.P, self.X, self.G, self.row)
        return self.D[:, 0].copy(), self.J[:, :, 0], self.G[:, 0]


def linearise(fields: OrbitFields, x0, t0: float, T: float, periods: int, per_period: int, tolerances) -> Linearisation:
    """Integrate the orbit from ``x0`` with ``Phi``, ``b`` and the white-noise covariance ``Q`` (module docstring).

    Parameters
    ----------
    fields : OrbitFields
    x0 : array_like (dim,)
        The orbit's section point at ``t0``.
    t0, T : float
        The section time and the forcing period.
    periods : int
        ``K``: the orbit's period in forcing periods.
    per_period : int
        Grid points a forcing period.
    tolerances : (float, float)
        ``rtol, atol`` of ``DOP853``.

    Returns
    -------
    Linearisation
    """
    n = fields.dim
    sizes = (n, n * n, n, n * n)
    cuts = np.cumsum(sizes)[:-1]

    def rhs(t, y):  # numpydoc ignore=GL08
        x, phi, b, Q = np.split(y, cuts)
        f, A, g = fields(t, x)
        phi, Q = phi.reshape(n, n), Q.reshape(n, n)
        AQ = A @ Q
        return np.concatenate([f, (A @ phi).ravel(), A @ b + g, (AQ + AQ.T + np.outer(g, g)).ravel()])

    y0 = np.concatenate([np.asarray(x0, dtype=float), np.eye(n).ravel(), np.zeros(n), np.zeros(n * n)])
    times = t0 + T * np.arange(periods * per_period + 1) / per_period
    rtol, atol = tolerances
    sol = solve_ivp(rhs, (times[0], times[-1]), y0, method="DOP853", t_eval=times, rtol=rtol, atol=atol)
    if not sol.success:
        raise ValueError(f"the linearisation along the orbit failed: {sol.message}")
    x, phi, b, Q = np.split(sol.y.T, cuts, axis=1)
    return Linearisation(times, x, phi.reshape(-1, n, n), b, Q.reshape(-1, n, n), per_period)


def coloured_covariance(fields: OrbitFields, lin: Linearisation, tau: float, tolerances) -> np.ndarray:
    """The periodic covariance (n_times, dim, dim) under unit-variance OU noise of correlation time ``tau``.

    The state augmented by the OU variable: ``A_aug = [[A, g], [0, -1/tau]]``, driven by ``sqrt(2/tau) xi``
    on the last coordinate; the fixed point of ``C = M_aug C M_aug^T + Z`` over one orbit period.

    Parameters
    ----------
    fields : OrbitFields
    lin : Linearisation
        The orbit (its grid and states).
    tau : float
    tolerances : (float, float)

    Returns
    -------
    ndarray
        The state's block of the augmented covariance.
    """
    n = fields.dim
    m = n + 1
    cut = m * m
    start = lin.state[0]

    def rhs(t, y):  # numpydoc ignore=GL08
        x, phi, Z = y[:n], y[n : n + cut].reshape(m, m), y[n + cut :].reshape(m, m)
        f, A, g = fields(t, x)
        Aa = np.zeros((m, m))
        Aa[:n, :n], Aa[:n, n], Aa[n, n] = A, g, -1.0 / tau
        AZ = Aa @ Z
        drive = np.zeros((m, m))
        drive[n, n] = 2.0 / tau
        return np.concatenate([f, (Aa @ phi).ravel(), (AZ + AZ.T + drive).ravel()])

    y0 = np.concatenate([start, np.eye(m).ravel(), np.zeros(cut)])
    rtol, atol = tolerances
    sol = solve_ivp(rhs, (lin.times[0], lin.times[-1]), y0, method="DOP853", t_eval=lin.times, rtol=rtol, atol=atol)
    if not sol.success:
        raise ValueError(f"the coloured-noise linearisation failed: {sol.message}")
    phi = sol.y[n : n + cut].T.reshape(-1, m, m)
    Z = sol.y[n + cut :].T.reshape(-1, m, m)
    return periodic_covariance(phi, Z)[:, :n, :n]


def periodic_covariance(phi: np.ndarray, gained: np.ndarray) -> np.ndarray:
    """The periodic solution ``C(t) = Phi(t) C0 Phi(t)^T + Q(t)``, with ``C0 = M C0 M^T + Q(t0 + K T)``.

    ``Q(t)`` is the covariance gained from ``C = 0`` at the section over ``[t0, t]``, and ``M = Phi(t0 + K T)``
    the monodromy; ``C0`` solves the discrete Lyapunov equation (``scipy.linalg.solve_discrete_lyapunov``).

    Parameters
    ----------
    phi : ndarray (n_times, m, m)
        The fundamental matrix on the orbit's grid, ``Phi(t0) = I``.
    gained : ndarray (n_times, m, m)
        ``Q(t)`` on the same grid.

    Returns
    -------
    ndarray (n_times, m, m)
        The covariance over the orbit; its first entry is ``C0``.
    """
    C0 = scipy.linalg.solve_discrete_lyapunov(phi[-1], gained[-1])
    return phi @ C0 @ np.transpose(phi, (0, 2, 1)) + gained


def white_covariance(lin: Linearisation) -> np.ndarray:
    """The periodic covariance (n_times, dim, dim) under unit white noise: ``Phi C0 Phi^T + Q(t)``.

    Parameters
    ----------
    lin : Linearisation
        Its ``phi`` and ``white`` (the ``Q(t)`` of unit white noise on the parameter).

    Returns
    -------
    ndarray
        ``C(t)`` per unit ``s^2``, by :func:`periodic_covariance` of the gained ``Q(t)``.
    """
    return periodic_covariance(lin.phi, lin.white)


def per_cycle_covariance(lin: Linearisation, variance: float) -> np.ndarray:
    """The periodic covariance (n_times, dim, dim) under a fresh draw of variance ``variance`` each forcing
    period (module docstring).

    Parameters
    ----------
    lin : Linearisation
    variance : float
        ``v``: the draw's variance per unit sigma.

    Returns
    -------
    ndarray
        ``C(t)`` per unit sigma^2, by :func:`periodic_covariance` of the covariance gained over the period.
    """
    P = lin.per_period
    periods = (lin.times.size - 1) // P
    inverse = [np.linalg.inv(lin.phi[j * P]) for j in range(periods)]
    gained = np.empty_like(lin.phi)  # Q(t): from C = 0 at t0; the draws are fresh each period
    C = np.zeros_like(lin.phi[0])
    for j in range(periods):
        a = j * P
        for i in range(a, a + P + 1):
            step = lin.phi[i] @ inverse[j]  # Phi(t, jT)
            beta = lin.b[i] - step @ lin.b[a]
            gained[i] = step @ C @ step.T + variance * np.outer(beta, beta)
        C = gained[a + P]
    return periodic_covariance(lin.phi, gained)


def orbit_derivative(lin: Linearisation) -> np.ndarray:
    """``dx*(t)/dp`` (n_times, dim): ``Phi(t) (I - M)^{-1} b(t0 + K T) + b(t)``.

    Parameters
    ----------
    lin : Linearisation
        Its ``phi``, ``monodromy`` and ``b`` (the state's response to a step in the row).

    Returns
    -------
    ndarray
        The orbit's shift per unit change of the perturbed row, at each time of the grid.
    """
    n = lin.phi.shape[1]
    start = np.linalg.solve(np.eye(n) - lin.monodromy, lin.b[-1])
    return lin.phi @ start + lin.b


def orbit_curvature(pmap: PeriodMap, x0, p: float, lin: Linearisation, fields_at, tolerances) -> np.ndarray:
    """``d^2 x*(t)/dp^2`` (n_times, dim): the central difference of ``dx*(t)/dp`` (:func:`orbit_derivative`)
    between the orbits at ``p +- h``, each found by Newton and linearised as the orbit at ``p`` is.

    A difference of first derivatives divides their errors by ``2 h``, not ``h^2``: the run's tolerances
    are enough.

    Parameters
    ----------
    pmap : solvers.periodic.PeriodMap
        The period map with the perturbed row free.
    x0 : ndarray (dim,)
        The orbit's section point at ``p``.
    p : float
        The perturbed row's value.
    lin : Linearisation
        The orbit's grid and period.
    fields_at : callable
        ``fields_at(value) -> OrbitFields`` with the perturbed row at ``value``.
    tolerances : (float, float)
        ``rtol, atol`` of the linearisations.

    Returns
    -------
    ndarray
    """
    h = SECOND_ORDER_STEP * max(abs(p), 1.0)
    k = (lin.times.size - 1) // lin.per_period
    T, t0 = pmap.period, lin.times[0]
    slopes = []
    for value in (p - h, p + h):
        near = shoot(pmap, x0, value, k)
        slopes.append(orbit_derivative(linearise(fields_at(value), near.x, t0, T, k, lin.per_period, tolerances)))
    return (slopes[1] - slopes[0]) / (2.0 * h)
