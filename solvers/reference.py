"""Reference path: the same system through ``scipy.integrate.solve_ivp``.

This adapter calls the system's own compiled drift (no re-typed equations)
one path at a time. It is slow by design and exists for the tests and the
benchmark baseline.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from .system import System


def scipy_rhs(system: System, params: np.ndarray, constants: tuple):
    """``f(t, x)`` for one path with parameter vector ``params`` (n_params,)."""
    P = np.ascontiguousarray(np.asarray(params, dtype=float).reshape(-1, 1))
    q = tuple(float(c) for c in constants)
    X = np.empty((system.dim, 1))
    D = np.empty((system.dim, 1))
    drift, time_terms = system.drift, system.time_terms

    def rhs(t, x):
        X[:, 0] = x
        drift(t, time_terms(t, q), q, P, X, D, 0)
        return D[:, 0].copy()

    return rhs


def scipy_jac(system: System, params: np.ndarray, constants: tuple):
    """``J(t, x)`` for one path, from the system's analytic Jacobian."""
    P = np.ascontiguousarray(np.asarray(params, dtype=float).reshape(-1, 1))
    q = tuple(float(c) for c in constants)
    X = np.empty((system.dim, 1))
    J = np.zeros((system.dim, system.dim, 1))
    jac, time_terms = system.jacobian, system.time_terms

    def jacobian(t, x):
        X[:, 0] = x
        jac(t, time_terms(t, q), q, P, X, J, 0)
        return J[:, :, 0].copy()

    return jacobian


def solve_ivp_path(system: System, x0, params, constants, t_span, *, t_eval=None,
                   method: str = "RK45", rtol: float = 1e-10, atol: float = 1e-12, **kwargs):
    """Integrate one path with ``scipy.integrate.solve_ivp``; returns its result object."""
    rhs = scipy_rhs(system, params, constants)
    if method in ("Radau", "BDF", "LSODA") and system.jacobian is not None:
        kwargs.setdefault("jac", scipy_jac(system, params, constants))
    return solve_ivp(rhs, t_span, np.asarray(x0, dtype=float), method=method, t_eval=t_eval,
                     rtol=rtol, atol=atol, **kwargs)
