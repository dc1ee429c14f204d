r"""The controlled system whose least-action path is the most probable escape, its compiled RK4 integration
with the discrete adjoint, and the augmented-Lagrangian solve (:mod:`stochgear.analysis.barriers` states what
each reading of the noise makes of it).

The state ``z = (x, y)`` holds the system's state ``x`` (dim) and one Ornstein-Uhlenbeck variable ``y_c`` per
coloured noise; the control ``u = (u_w, u_c)`` has one entry per white and per coloured noise:

.. math::

    x' = f(x, t; p + \sum_c y_c e_{r_c}) + \sum_w u_w\, g_w(x, t; p + \sum_c y_c e_{r_c}), \qquad
    y_c' = -y_c / \tau_c + \sqrt{2 / \tau_c}\, u_c,

with ``g_w = d f / d p_{r_w}`` the noise direction of the white noise's parameter row ``r_w``; a *held* row
takes the control itself as its offset, ``p_r + u`` (a per-cycle draw, one value a forcing period). The noise
enters through ``m`` directions of a ``dim + m_c`` dimensional state: rank-deficient whenever ``m`` is
smaller, as for every noise on a parameter. The action of a path is ``1/2 int |u|^2 dt``.

The control is held over each RK4 step of ``h``; the path is ``z_{k+1} = Psi_h(z_k, u_k, t_k)``, the action
``h/2 sum_k |u_k|^2``. The gradient of a function of the end state with respect to every ``u_k`` is the
discrete adjoint of the same steps (exact for the discrete path, the stage states kept from the forward
pass), so the optimiser sees the derivative of what it minimises. At the backlash's kinks the Jacobian jumps;
the vector field is continuous there, and the adjoint takes the one-sided Jacobian of the stage's side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

import solvers
from solvers import kernel_cache
from solvers.system import column_calls
from stochgear.analysis.descent import descend


@dataclass(frozen=True)
class Controls:
    """Where the controls enter: the white noises' parameter rows and the coloured noises' rows and times.

    Attributes
    ----------
    white_rows : tuple of int
        The parameter row of each white noise (its direction ``g_w = d f / d p_r``).
    coloured_rows : tuple of int
        The parameter row of each coloured noise.
    taus : tuple of float
        Each coloured noise's correlation time, ``> 0``.
    held_rows : tuple of int
        Rows whose offset is the control itself, ``p + a u`` (a draw held over a forcing period).
    gains : tuple of float
        Each control's strength relative to the reference one (white, coloured, then held; default all 1):
        several noises at once scale one small parameter.
    """

    white_rows: tuple = ()
    coloured_rows: tuple = ()
    taus: tuple = ()
    held_rows: tuple = ()
    gains: tuple | None = None

    @property
    def count(self) -> int:
        """``m``, the number of controls.

        Returns
        -------
        int
        """
        return len(self.white_rows) + len(self.coloured_rows) + len(self.held_rows)

    def arrays(self) -> tuple:
        """The kernel's arguments: ``(white_rows, coloured_rows, taus, held_rows, gains)`` as arrays.

        Returns
        -------
        tuple of ndarray
        """
        gains = np.ones(self.count) if self.gains is None else np.asarray(self.gains, dtype=float)
        return (
            np.asarray(self.white_rows, dtype=np.int64),
            np.asarray(self.coloured_rows, dtype=np.int64),
            np.asarray(self.taus, dtype=float),
            np.asarray(self.held_rows, dtype=np.int64),
            gains,
        )


@njit(inline="always")
def _dot(G, lam, n):
    """``G[:, 0] . lam[:n]``."""
    total = 0.0
    for i in range(n):
        total += G[i, 0] * lam[i]
    return total


def _field_functions(system: solvers.System):
    """The controlled field ``z'`` and its transposed Jacobians, compiled on ``system``'s column functions."""
    calls = column_calls(system)
    drift, jacobian, direction = calls.drift, calls.jacobian, calls.noise_direction
    jvp = calls.noise_direction_jvp
    time_terms = system.time_terms
    n = system.dim

    @njit
    def shifted(base, P, coloured, held, gains, z, u):
        """``P`` with each coloured row at ``base + y`` and each held row at ``base + a u``."""
        P[:, 0] = base
        for c in range(coloured.size):
            P[coloured[c], 0] = base[coloured[c]] + z[n + c]
        first = u.size - held.size
        for k in range(held.size):
            P[held[k], 0] = base[held[k]] + gains[first + k] * u[first + k]

    @njit
    def field(t, q, base, P, white, coloured, taus, held, gains, z, u, X, D, G, out):
        """``out = z'`` at ``(t, z)`` under the control ``u``."""
        shifted(base, P, coloured, held, gains, z, u)
        tt = time_terms(t, q)
        X[:, 0] = z[:n]
        drift(t, tt, q, P, X, D, 0)
        out[:n] = D[:, 0]
        for w in range(white.size):
            direction(t, tt, q, P, X, G, 0, white[w])
            out[:n] += gains[w] * u[w] * G[:, 0]
        mw = white.size
        for c in range(coloured.size):
            out[n + c] = -z[n + c] / taus[c] + gains[mw + c] * math.sqrt(2.0 / taus[c]) * u[mw + c]

    if jvp is not None:

        @njit
        def direction_derivative(t, tt, q, P, X, G, V, dG, k, out):
            """``out = d g_k / d x`` (dim, dim), column by column from the system's own derivative."""
            for j in range(n):
                V[:, 0] = 0.0
                V[j, 0] = 1.0
                jvp(t, tt, q, P, X, V, dG, 0, k)
                out[:, j] = dG[:, 0]

    else:

        @njit
        def direction_derivative(t, tt, q, P, X, G, V, dG, k, out):
            """``out = d g_k / d x`` (dim, dim) by central differences of the direction itself."""
            for j in range(n):
                x = X[j, 0]
                step = 1e-6 * (1.0 + abs(x))
                X[j, 0] = x + step
                direction(t, tt, q, P, X, G, 0, k)
                out[:, j] = G[:, 0]
                X[j, 0] = x - step
                direction(t, tt, q, P, X, G, 0, k)
                out[:, j] = (out[:, j] - G[:, 0]) / (2.0 * step)
                X[j, 0] = x

    @njit
    def transposed(t, q, base, P, white, coloured, taus, held, gains, z, u, lam, X, J, G, V, dG, M, gz, gu):
        """``gz = (dF/dz)^T lam`` and ``gu = (dF/du)^T lam`` at ``(t, z, u)``."""
        shifted(base, P, coloured, held, gains, z, u)
        tt = time_terms(t, q)
        X[:, 0] = z[:n]
        jacobian(t, tt, q, P, X, J, 0)
        mw = white.size
        for j in range(n):
            gz[j] = 0.0
            for i in range(n):
                gz[j] += J[i, j, 0] * lam[i]
        for w in range(mw):
            direction(t, tt, q, P, X, G, 0, white[w])
            gu[w] = gains[w] * _dot(G, lam, n)
            if u[w] != 0.0:
                direction_derivative(t, tt, q, P, X, G, V, dG, white[w], M)
                for j in range(n):
                    for i in range(n):
                        gz[j] += gains[w] * u[w] * M[i, j] * lam[i]
        for c in range(coloured.size):
            direction(t, tt, q, P, X, G, 0, coloured[c])
            gz[n + c] = _dot(G, lam, n) - lam[n + c] / taus[c]
            gu[mw + c] = gains[mw + c] * math.sqrt(2.0 / taus[c]) * lam[n + c]
        first = mw + coloured.size
        for k in range(held.size):
            direction(t, tt, q, P, X, G, 0, held[k])
            gu[first + k] = gains[first + k] * _dot(G, lam, n)

    return field, transposed


def _make_kernels(system: solvers.System):
    """The compiled forward pass and its adjoint for ``system`` (module docstring)."""
    field, transposed = _field_functions(system)
    n = system.dim

    @njit
    def forward(t0, h, q, base, white, coloured, taus, held, gains, z0, U, stages):
        """Integrate from ``z0`` under ``U`` (N, m); ``stages`` (N, 4, dz) gets each step's stage states.
        Returns the end state and whether every state stayed finite."""
        dz = z0.size
        P = np.empty((base.size, 1))
        X, D, G = np.empty((n, 1)), np.empty((n, 1)), np.empty((n, 1))
        k1, k2, k3, k4 = np.empty(dz), np.empty(dz), np.empty(dz), np.empty(dz)
        z = z0.copy()
        for i in range(U.shape[0]):
            t, u = t0 + i * h, U[i]
            stages[i, 0] = z
            field(t, q, base, P, white, coloured, taus, held, gains, z, u, X, D, G, k1)
            stages[i, 1] = z + 0.5 * h * k1
            field(t + 0.5 * h, q, base, P, white, coloured, taus, held, gains, stages[i, 1], u, X, D, G, k2)
            stages[i, 2] = z + 0.5 * h * k2
            field(t + 0.5 * h, q, base, P, white, coloured, taus, held, gains, stages[i, 2], u, X, D, G, k3)
            stages[i, 3] = z + h * k3
            field(t + h, q, base, P, white, coloured, taus, held, gains, stages[i, 3], u, X, D, G, k4)
            z = z + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if not np.all(np.isfinite(z)):
                return z, False
        return z, True

    @njit
    def backward(t0, h, q, base, white, coloured, taus, held, gains, U, stages, w_end, grad):
        """The adjoint of :func:`forward`: ``grad`` (N, m) gets ``d phi / d u_k`` for ``d phi / d z_N = w_end``.
        Returns ``d phi / d z_0``."""
        dz = w_end.size
        m = U.shape[1]
        P = np.empty((base.size, 1))
        X, G, V, dG = np.empty((n, 1)), np.empty((n, 1)), np.empty((n, 1)), np.empty((n, 1))
        J, M = np.zeros((n, n, 1)), np.empty((n, n))
        work = (X, J, G, V, dG, M)
        gz, gu = np.empty(dz), np.empty(m)
        lam = w_end.copy()
        times = (0.0, 0.5, 0.5, 1.0)
        weights = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)
        feeds = (0.5, 0.5, 1.0)  # stage s + 1 is at z + feeds[s] h k_s
        for i in range(U.shape[0] - 1, -1, -1):
            t, u = t0 + i * h, U[i]
            total = lam.copy()
            grad[i] = 0.0
            carried = np.zeros(dz)  # the adjoint of k_s from stage s + 1
            for s in range(3, -1, -1):
                b = h * weights[s] * lam + carried
                at = t + times[s] * h
                transposed(at, q, base, P, white, coloured, taus, held, gains, stages[i, s], u, b, *work, gz, gu)
                total += gz
                grad[i] += gu
                if s > 0:
                    carried = feeds[s - 1] * h * gz
            lam = total
        return lam

    return (
        kernel_cache.attach(forward, description=f"controlled RK4 of {system.name!r}"),
        kernel_cache.attach(backward, description=f"adjoint of the controlled RK4 of {system.name!r}"),
    )


_KERNELS: dict = {}


def kernels(system: solvers.System):
    """The compiled forward pass and adjoint of ``system``, built once per system and process.

    Parameters
    ----------
    system : solvers.System

    Returns
    -------
    forward, backward : numba dispatchers
    """
    if system not in _KERNELS:
        _KERNELS[system] = _make_kernels(system)
    return _KERNELS[system]


@dataclass(frozen=True)
class ActionProblem:
    """One least-action problem: leave ``start`` at ``t0`` and be at ``end`` after ``steps`` steps of ``h``.

    Attributes
    ----------
    system : solvers.System
    params : ndarray (n_params,)
        The unperturbed parameters.
    constants : tuple of float
    controls : Controls
    start, end : ndarray (dz,)
        The augmented states at the two ends (the coloured variables are 0 at both: their most probable
        value on an orbit).
    t0, h : float
        The start time and the step.
    steps : int
        ``N``, the number of steps.
    project : ndarray (k, dz) or None
        The end condition is ``project (z_N - end) = 0`` (default: ``z_N = end``, every coordinate). One row,
        the saddle orbit's left unstable eigenvector, asks for the path to reach the saddle's stable
        manifold (the basin boundary) in its tangent plane at ``end``.
    """

    system: solvers.System
    params: np.ndarray
    constants: tuple
    controls: Controls
    start: np.ndarray
    end: np.ndarray
    t0: float
    h: float
    steps: int
    project: np.ndarray | None = None

    def miss(self, z_end: np.ndarray) -> np.ndarray:
        """The end condition's value ``c = project (z_N - end)``.

        Parameters
        ----------
        z_end : ndarray (dz,)

        Returns
        -------
        ndarray (k,)
        """
        gap = z_end - self.end
        return gap if self.project is None else self.project @ gap

    def pulled_back(self, weight: np.ndarray) -> np.ndarray:
        """``d phi / d z_N`` for ``d phi / d c = weight``: ``project^T weight``.

        Parameters
        ----------
        weight : ndarray (k,)

        Returns
        -------
        ndarray (dz,)
        """
        return weight if self.project is None else self.project.T @ weight

    def integrate(self, U: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """The path under ``U``.

        Parameters
        ----------
        U : ndarray (steps, m)

        Returns
        -------
        end : ndarray (dz,)
        stages : ndarray (steps, 4, dz)
            Each step's RK4 stage states; ``stages[:, 0]`` the path at the step's start.
        finite : bool
        """
        forward, _ = kernels(self.system)
        stages = np.empty((self.steps, 4, self.start.size))
        q = tuple(float(c) for c in self.constants)
        end, finite = forward(self.t0, self.h, q, self.params, *self.controls.arrays(), self.start, U, stages)
        return end, stages, bool(finite)

    def path(self, stages: np.ndarray, end: np.ndarray) -> np.ndarray:
        """The states at the step times, ``(steps + 1, dz)``.

        Parameters
        ----------
        stages : ndarray (steps, 4, dz)
            From :meth:`integrate`.
        end : ndarray (dz,)

        Returns
        -------
        ndarray
        """
        return np.vstack([stages[:, 0], end[None, :]])

    def gradient(self, U: np.ndarray, stages: np.ndarray, w_end: np.ndarray) -> np.ndarray:
        """``d phi / d U`` (steps, m) for ``d phi / d z_N = w_end``, by the adjoint of :meth:`integrate`.

        Parameters
        ----------
        U : ndarray (steps, m)
        stages : ndarray (steps, 4, dz)
            From :meth:`integrate` under the same ``U``.
        w_end : ndarray (dz,)

        Returns
        -------
        ndarray (steps, m)
        """
        _, backward = kernels(self.system)
        grad = np.empty_like(U)
        q = tuple(float(c) for c in self.constants)
        backward(self.t0, self.h, q, self.params, *self.controls.arrays(), U, stages, w_end, grad)
        return grad


@dataclass(frozen=True)
class HeldActionProblem:
    """Per-cycle draws: the controls of an :class:`ActionProblem` on held rows, one value a forcing period.

    The draw ``eta_k`` shifts the held row over period ``k`` (``x' = f(x, t; p + eta_k)``), and the action is
    ``1/2 sum_k eta_k^2``: one control a period, ``h = 1``.

    Attributes
    ----------
    inner : ActionProblem
        The path, its controls on ``held_rows`` only, over whole forcing periods.
    per_period : int
        The inner problem's steps a forcing period.
    """

    inner: ActionProblem
    per_period: int
    h = 1.0

    @property
    def steps(self) -> int:
        """The forcing periods.

        Returns
        -------
        int
        """
        return self.inner.steps // self.per_period

    @property
    def controls(self) -> Controls:
        """The inner problem's controls.

        Returns
        -------
        Controls
        """
        return self.inner.controls

    @property
    def start(self) -> np.ndarray:
        """The state left.

        Returns
        -------
        ndarray
        """
        return self.inner.start

    @property
    def end(self) -> np.ndarray:
        """The state reached.

        Returns
        -------
        ndarray
        """
        return self.inner.end

    def miss(self, z_end: np.ndarray) -> np.ndarray:
        """The inner problem's end condition.

        Parameters
        ----------
        z_end : ndarray (dz,)

        Returns
        -------
        ndarray
        """
        return self.inner.miss(z_end)

    def pulled_back(self, weight: np.ndarray) -> np.ndarray:
        """The inner problem's pull-back of the end condition's weight.

        Parameters
        ----------
        weight : ndarray

        Returns
        -------
        ndarray (dz,)
        """
        return self.inner.pulled_back(weight)

    def integrate(self, V: np.ndarray):
        """The path under the draws ``V`` (periods, m), each held over its period.

        Parameters
        ----------
        V : ndarray (periods, m)

        Returns
        -------
        end, stages, finite
            As :meth:`ActionProblem.integrate`.
        """
        return self.inner.integrate(np.repeat(V, self.per_period, axis=0))

    def path(self, stages: np.ndarray, end: np.ndarray) -> np.ndarray:
        """The states at the start of each period, and the end, ``(periods + 1, dz)``.

        Parameters
        ----------
        stages : ndarray
        end : ndarray (dz,)

        Returns
        -------
        ndarray
        """
        return self.inner.path(stages, end)[:: self.per_period]

    def gradient(self, V: np.ndarray, stages: np.ndarray, w_end: np.ndarray) -> np.ndarray:
        """``d phi / d V``: the inner gradient summed over each period's steps.

        Parameters
        ----------
        V : ndarray (periods, m)
        stages : ndarray
        w_end : ndarray (dz,)

        Returns
        -------
        ndarray (periods, m)
        """
        U = np.repeat(V, self.per_period, axis=0)
        grad = self.inner.gradient(U, stages, w_end)
        return grad.reshape(self.steps, self.per_period, -1).sum(axis=1)


@dataclass(frozen=True)
class ActionPath:
    """A least-action path found by :func:`least_action`.

    Attributes
    ----------
    action : float
        ``h/2 sum |u_k|^2``.
    controls : ndarray (steps, m)
        The optimal noise history ``u``.
    path : ndarray (steps + 1, dz)
        The states at the step times.
    residual : float
        ``|z_N - end|``, in the scale of the problem's states.
    converged : bool
        Whether the residual is under the tolerance and the last inner solve converged.
    iterations : int
        Gradient evaluations, all outer rounds together.
    message : str
    multiplier : ndarray (k,)
        The end condition's Lagrange multiplier: the action's sensitivity to the end state, which carries
        over to a longer horizon or a finer resolution (with ``penalty``, a warm start's second half).
    penalty : float
        The augmented Lagrangian's last penalty weight ``mu``.
    """

    action: float
    controls: np.ndarray
    path: np.ndarray
    residual: float
    converged: bool
    iterations: int
    message: str
    multiplier: np.ndarray
    penalty: float


def least_action(
    problem: ActionProblem,
    guess: np.ndarray | None = None,
    multiplier: np.ndarray | None = None,
    penalty: float | None = None,
    *,
    tol: float = 1e-6,
    rounds: int = 12,
) -> ActionPath:
    r"""Minimise the action over the controls that take ``problem.start`` to ``problem.end``.

    The end condition ``c(U) = z_N - end = 0`` is enforced by an augmented Lagrangian: each round minimises
    ``h/2 |U|^2 + lambda . c + mu/2 |c|^2`` by L-BFGS with the adjoint gradient
    (:func:`~stochgear.analysis.descent.descend`, which shortens a step that throws the path to infinity), then
    updates ``lambda <- lambda + mu c`` and raises ``mu`` tenfold while ``|c|`` did not fall by a quarter.

    Parameters
    ----------
    problem : ActionProblem
    guess : ndarray (steps, m) or None
        The first controls (default: zero, the path resting on the start orbit).
    multiplier : ndarray (k,) or None
        The first Lagrange multiplier (default 0): a warm start's, so that the first round keeps to the
        guess rather than relaxing it towards the free, unconstrained minimum. One of another shape (another
        end condition's) is left out, with ``penalty``.
    penalty : float or None
        The first penalty weight (default ``10 / max(1, |end - start|)^2``): a warm start's, without which
        the augmented Lagrangian, convex only on the end condition's tangent space, can run off from a good
        guess.
    tol : float
        The end residual ``|c|`` accepted, relative to ``max(1, |end - start|)``.
    rounds : int
        The most augmented-Lagrangian rounds.

    Returns
    -------
    ActionPath
        ``converged`` is False, with the residual, where the rounds ran out; such a path is no barrier.
    """
    m = problem.controls.count
    U = np.zeros((problem.steps, m)) if guess is None else np.array(guess, dtype=float).reshape(problem.steps, m)
    scale = max(1.0, float(np.linalg.norm(problem.end - problem.start)))
    k = problem.miss(problem.end).size
    if multiplier is None or np.shape(multiplier) != (k,):  # another end condition's multiplier is not carried over
        lam, mu = np.zeros(k), 10.0 / scale**2
    else:
        lam, mu = np.array(multiplier, dtype=float), 10.0 / scale**2 if penalty is None else float(penalty)
    h = problem.h
    evaluations = 0
    previous = np.inf
    inner_ok = False
    message = ""

    root = math.sqrt(h)  # the optimiser's variables are v = sqrt(h) u: the action is |v|^2 / 2

    def objective(flat):  # numpydoc ignore=GL08
        nonlocal evaluations
        evaluations += 1
        V = flat.reshape(U.shape) / root
        end, stages, finite = problem.integrate(V)
        if not finite:
            return np.inf, np.zeros_like(flat)
        c = problem.miss(end)
        with np.errstate(over="ignore", invalid="ignore"):  # a path thrown far off: an infinite value, refused
            value = 0.5 * float(flat @ flat) + float(lam @ c) + 0.5 * mu * float(c @ c)
        if not np.isfinite(value):
            return np.inf, np.zeros_like(flat)
        return value, flat + problem.gradient(V, stages, problem.pulled_back(lam + mu * c)).ravel() / root

    done = 0
    for _ in range(rounds):
        done += 1
        x, inner_ok, message = descend(objective, root * U.ravel())
        U = x.reshape(U.shape) / root
        end, _, _ = problem.integrate(U)
        c = problem.miss(end)
        residual = float(np.linalg.norm(c))
        if residual <= tol * scale and inner_ok:
            break
        lam = lam + mu * c
        if residual > 0.25 * previous:
            mu *= 10.0
        previous = residual
    end, stages, finite = problem.integrate(U)
    residual = float(np.linalg.norm(problem.miss(end)))
    path = problem.path(stages, end)
    converged = bool(finite and inner_ok and residual <= tol * scale)
    if not finite:
        message = "the path found is not finite: the controls throw it where the drift runs away"
    elif not converged and residual > tol * scale:
        message = (
            f"the end condition was not met: its miss {residual:.3g} stayed above the tolerance {tol * scale:.3g} "
            f"after {done} augmented-Lagrangian rounds (penalty raised to {mu:.3g}); the last inner solve: {message}. "
            "A longer horizon (periods), a finer resolution or a warm start from a converged escape may help"
        )
    elif not converged:
        message = f"the end condition was met but the last inner solve did not converge: {message}"
    multiplier = lam + mu * problem.miss(end)
    action = 0.5 * h * float(np.sum(U * U))
    return ActionPath(action, U, path, residual, converged, evaluations, message, multiplier, mu)
