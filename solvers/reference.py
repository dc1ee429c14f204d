"""Reference path: the same system through ``scipy.integrate.solve_ivp``.

This adapter calls the system's own compiled drift (no re-typed equations)
one path at a time. It is slow by design and exists for the tests and the
benchmark baseline.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from .system import System, batch_function


def scipy_rhs(system: System, params: np.ndarray, constants: tuple):
    """The drift of one path as the right-hand side ``f(t, x)`` SciPy's integrators take.

    Parameters
    ----------
    system : System
    params : array_like (n_params,)
        The path's parameters.
    constants : tuple of float

    Returns
    -------
    callable
        ``f(t, x) -> ndarray (dim,)``.
    """
    P = np.ascontiguousarray(np.asarray(params, dtype=float).reshape(-1, 1))
    q = tuple(float(c) for c in constants)
    X = np.empty((system.dim, 1))
    D = np.empty((system.dim, 1))
    drift = batch_function(system, "drift")

    def rhs(t, x):  # numpydoc ignore=GL08
        X[:, 0] = x
        drift(float(t), q, P, X, D)
        return D[:, 0].copy()

    return rhs


def scipy_jac(system: System, params: np.ndarray, constants: tuple):
    """The system's analytic Jacobian of one path as ``J(t, x)`` for SciPy's implicit integrators.

    Parameters
    ----------
    system : System
        A system with ``jacobian``.
    params : array_like (n_params,)
    constants : tuple of float

    Returns
    -------
    callable
        ``J(t, x) -> ndarray (dim, dim)``.
    """
    P = np.ascontiguousarray(np.asarray(params, dtype=float).reshape(-1, 1))
    q = tuple(float(c) for c in constants)
    X = np.empty((system.dim, 1))
    J = np.zeros((system.dim, system.dim, 1))
    jac = batch_function(system, "jacobian")

    def jacobian(t, x):  # numpydoc ignore=GL08
        X[:, 0] = x
        jac(float(t), q, P, X, J)
        return J[:, :, 0].copy()

    return jacobian


def solve_ivp_path(
    system: System,
    x0,
    params,
    constants,
    t_span,
    *,
    t_eval=None,
    method: str = "RK45",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    **kwargs,
):
    """Integrate one path with ``scipy.integrate.solve_ivp``.

    Parameters
    ----------
    system : System
    x0 : array_like (dim,)
    params : array_like (n_params,)
    constants : tuple of float
    t_span : (t0, t1)
    t_eval : array_like or None
        Output times.
    method : str
        A ``solve_ivp`` method; the implicit ones get the analytic Jacobian where the system has one.
    rtol, atol : float
        Tolerances.
    **kwargs
        Passed to ``solve_ivp``.

    Returns
    -------
    scipy.integrate OdeResult
    """
    rhs = scipy_rhs(system, params, constants)
    if method in ("Radau", "BDF", "LSODA") and system.jacobian is not None:
        kwargs.setdefault("jac", scipy_jac(system, params, constants))
    return solve_ivp(
        rhs, t_span, np.asarray(x0, dtype=float), method=method, t_eval=t_eval, rtol=rtol, atol=atol, **kwargs
    )


# --- SDE reference solvers (sdeint, torchsde) on the same compiled system -------------------------


def batch_functions(system: System):
    """Compiled batch evaluators of the drift and the noise direction.

    They loop the system's own column functions over all paths in one call, so
    a reference solver pays one Python call per step, not per path.

    Parameters
    ----------
    system : System

    Returns
    -------
    drift_batch : callable
        ``drift_batch(t, q, P, X, D)``: ``D (dim, n)`` from ``X (dim, n)``.
    direction_batch : callable
        ``direction_batch(t, q, P, X, G, k)``: ``G = d a / d P[k]`` (dim, n).
    """
    return batch_function(system, "drift"), batch_function(system, "noise_direction")


class WhiteDrive:
    """A batch of paths of ``dx = a(t, x; P) dt + sum_c sigma_c (d a / d P[row_c]) dW_c``, for the reference solvers.

    Parameters
    ----------
    system : System
    params : array_like (n_params, n_paths)
        The paths' parameters.
    constants : tuple of float
    param : int or sequence of int (m,)
        The parameter row(s) the white noise perturbs, one Wiener process each.
    sigma : float or sequence of float (m,)
        Noise intensities.
    """

    def __init__(self, system: System, params, constants, param, sigma):
        self.system = system
        self.drift_batch, self.direction_batch = batch_functions(system)
        self.rows = np.atleast_1d(param).astype(int)
        self.scale = np.atleast_1d(np.asarray(sigma, dtype=float))
        self.P = np.ascontiguousarray(np.asarray(params, dtype=float))
        self.q = tuple(float(c) for c in constants)

    def drift(self, t: float, X: np.ndarray) -> np.ndarray:
        """The drift of every path.

        Parameters
        ----------
        t : float
            The time.
        X : ndarray (dim, n_paths)
            The paths' states, one column each.

        Returns
        -------
        ndarray (dim, n_paths)
        """
        D = np.empty_like(X)
        self.drift_batch(float(t), self.q, self.P, X, D)
        return D

    def columns(self, t: float, X: np.ndarray) -> np.ndarray:
        """The noise columns ``sigma_c d a / d P[row_c]`` of every path.

        Parameters as :meth:`drift`.

        Returns
        -------
        ndarray (n_paths, dim, m)
        """
        G = np.empty_like(X)
        out = np.empty((X.shape[1], self.system.dim, self.rows.size))
        for c, (row, s) in enumerate(zip(self.rows, self.scale)):
            self.direction_batch(float(t), self.q, self.P, X, G, int(row))
            out[:, :, c] = s * G.T
        return out


def sdeint_path(
    system: System,
    x0,
    params,
    constants,
    *,
    param,
    sigma,
    tspan,
    method: str = "itoEuler",
    dW=None,
    generator=None,
):
    """One path of ``dx = a dt + sum_c sigma_c (d a / d P[param_c]) dW_c`` (Ito) through sdeint.

    Parameters
    ----------
    system : System
    x0 : array_like (dim,)
        The initial state.
    params : array_like (n_params,)
        The path's parameters.
    constants : tuple of float
    param : int or sequence of int (m,)
        The perturbed rows, one Wiener process each (:class:`WhiteDrive`).
    sigma : float or sequence of float (m,)
        Their intensities.
    tspan : array_like (n_times,)
        The output (and step) times.
    method : {"itoEuler", "itoSRI2"}
        The sdeint scheme (``itoSRI2``: Roessler's SRI2, strong order 1 for any noise).
    dW : ndarray (n_times - 1, m) or None
        Given Wiener increments.
    generator : numpy.random.Generator or None
        sdeint's generator when ``dW`` is not given.

    Returns
    -------
    ndarray (n_times, dim)
    """
    import sdeint

    drive = WhiteDrive(system, np.asarray(params, dtype=float).reshape(-1, 1), constants, param, sigma)

    def f(y, t):  # numpydoc ignore=GL08
        return drive.drift(t, np.ascontiguousarray(y.reshape(-1, 1)))[:, 0]

    def G(y, t):  # numpydoc ignore=GL08
        return drive.columns(t, np.ascontiguousarray(y.reshape(-1, 1)))[0]

    solver = {"itoEuler": sdeint.itoEuler, "itoSRI2": sdeint.itoSRI2}[method]
    return solver(f, G, np.asarray(x0, dtype=float), np.asarray(tspan, dtype=float), dW=dW, generator=generator)


def torchsde_paths(
    system: System,
    x0,
    params,
    constants,
    *,
    ts,
    dt: float,
    param,
    sigma,
    method: str = "euler",
    brownian=None,
    sde_type: str = "ito",
    noise_type: str | None = None,
):
    """Paths of the same SDE through torchsde (float64), one Wiener process per perturbed row.

    Parameters
    ----------
    system : System
    x0 : array_like (dim, n_paths)
    params : array_like (n_params, n_paths)
    constants : tuple of float
    ts : array_like (n_times,)
        Output times.
    dt : float
        torchsde's step.
    param : int or sequence of int (m,)
        The perturbed rows, as in :class:`WhiteDrive`.
    sigma : float or sequence of float (m,)
        Their intensities.
    method : str
        A torchsde method (``"euler"``, ``"milstein"``, ``"srk"``, ...).
    brownian : ndarray (n_steps, n_paths) or (m, n_steps, n_paths), int or None
        Given Wiener increments on the grid ``0, dt, 2 dt, ...``; or torchsde draws its own
        (``BrownianInterval``), from the seed ``brownian`` when it is an int.
    sde_type : {"ito", "stratonovich"}
    noise_type : str or None
        torchsde's noise type: ``"scalar"`` (one row, the default there), ``"general"`` (the default
        for several rows), ``"diagonal"`` (as many rows as states, column ``c`` acting on state ``c``
        only) or ``"additive"``.

    Returns
    -------
    ndarray (n_times, n_paths, dim)
    """
    import torch
    import torchsde

    drive = WhiteDrive(system, params, constants, param, sigma)
    n, m = drive.P.shape[1], drive.rows.size
    kind = noise_type or ("scalar" if m == 1 else "general")

    class SDE(torch.nn.Module):  # numpydoc ignore=GL08
        noise_type = kind

        def __init__(self):
            super().__init__()
            self.sde_type = sde_type

        def f(self, t, y):  # numpydoc ignore=GL08
            return torch.from_numpy(drive.drift(t, np.ascontiguousarray(y.detach().numpy().T)).T.copy())

        def g(self, t, y):  # numpydoc ignore=GL08
            out = drive.columns(t, np.ascontiguousarray(y.detach().numpy().T))
            if kind == "diagonal":  # torchsde takes the diagonal itself, (batch, dim)
                return torch.from_numpy(np.diagonal(out, axis1=1, axis2=2).copy())
            return torch.from_numpy(out)

    y0 = torch.tensor(np.asarray(x0, dtype=float).T.copy(), dtype=torch.float64)
    ts_t = torch.tensor(np.asarray(ts, dtype=float), dtype=torch.float64)
    if brownian is None or isinstance(brownian, (int, np.integer)):
        if brownian is not None:
            torch.manual_seed(int(brownian))
        bm = torchsde.BrownianInterval(
            t0=float(ts[0]),
            t1=float(ts[-1]),
            size=(n, m),
            dtype=torch.float64,
            levy_area_approximation="space-time" if method == "srk" else "none",
        )
    else:
        bm = GivenBrownian(np.asarray(brownian, dtype=float), dt, float(ts[0]))
    with torch.no_grad():
        out = torchsde.sdeint(SDE(), y0, ts_t, bm=bm, method=method, dt=dt)
    return out.numpy()


def _given_brownian_class():
    from torchsde._brownian import BaseBrownian

    class _Given(BaseBrownian):
        """A Brownian motion on a uniform grid from given increments (n_steps, n_paths)."""

        def __init__(self, increments, dt, t0):
            import torch

            dW = increments[None] if increments.ndim == 2 else increments  # (m, n_steps, n_paths)
            W = np.concatenate([np.zeros((dW.shape[0], 1, dW.shape[2])), np.cumsum(dW, axis=1)], axis=1)
            self._W = torch.from_numpy(np.ascontiguousarray(W.transpose(1, 2, 0)))  # (n_steps + 1, n_paths, m)
            self._dt, self._t0 = dt, t0

        def _index(self, t):
            k = (float(t) - self._t0) / self._dt
            i = int(round(k))
            if abs(k - i) > 1e-6:
                raise ValueError(f"time {float(t)} is off the increments' grid")
            return i

        def __call__(self, ta, tb=None, return_U=False, return_A=False):
            if tb is None:
                return self._W[self._index(ta)]
            return self._W[self._index(tb)] - self._W[self._index(ta)]

        def __repr__(self):
            return f"GivenBrownian(steps={self._W.shape[0] - 1}, dt={self._dt})"

        dtype = property(lambda self: self._W.dtype)
        device = property(lambda self: self._W.device)
        shape = property(lambda self: self._W.shape[1:])
        levy_area_approximation = property(lambda self: "none")

    return _Given


def GivenBrownian(increments, dt, t0=0.0):
    """A torchsde Brownian motion that replays given increments on the grid ``t0 + k dt``.

    Parameters
    ----------
    increments : ndarray (n_steps, n_paths) or (m, n_steps, n_paths)
    dt : float
    t0 : float

    Returns
    -------
    torchsde.BaseBrownian
    """
    return _given_brownian_class()(increments, dt, t0)
