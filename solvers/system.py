"""Description of a system ``dx/dt = a(t, x; q, p)`` for the compiled engine.

The engine integrates many paths at once in a ``(dim, n_paths)`` layout, with
the paths in the innermost, vectorised loop. A system is therefore written as
numba functions that act on one column ``j`` of that layout:

``time_terms(t, q) -> tuple``
    Terms that depend on time and the shared constants only (``cos(w t)``,
    ...). Evaluated once per stage for the whole batch.
``drift(t, tt, q, P, X, D, j)``
    Writes ``D[:, j] = a(t, X[:, j])``. ``tt`` is the tuple from
    ``time_terms``, ``q`` the tuple of shared constants, ``P`` the per-path
    parameters with shape ``(n_params, n_paths)``.
``jacobian(t, tt, q, P, X, J, j)`` (optional)
    Writes ``J[a, b, j] = d a_a / d x_b`` at ``(t, X[:, j])``; ``J`` has shape
    ``(dim, dim, n_paths)``.
``tangent(t, tt, q, P, X, V, out, j)`` (optional; Lyapunov exponents)
    Writes ``out[:, j] = J V[:, j]``, the drift linearised along ``V``. Without
    it the engine multiplies by the ``jacobian`` (slower for large ``dim``).
``noise_direction(t, tt, q, P, X, G, j, k)`` (optional; needed for white noise)
    Writes ``G[:, j] = d a / d P[k]``: the direction in which a perturbation of
    parameter ``k`` acts. White noise on parameter ``k`` with intensity ``s``
    is the SDE ``dx = a dt + s (d a / d P[k]) dW``.
``noise_direction_jvp(t, tt, q, P, X, V, out, j, k)`` (optional; Milstein, srk)
    Writes ``out[:, j] = (d/dx (d a / d P[k])) V[:, j]``, the derivative of that
    direction along ``V``; with ``V = G`` it is the Milstein term ``g' g / s^2``.
``observe(t, tt, q, P, X, out, j)`` (optional; with ``observable_names``)
    Writes ``out[i, j]``, ``i < len(observable_names)``: derived quantities that
    the in-kernel statistics (:class:`~solvers.recorders.Moments`,
    :class:`~solvers.recorders.Histogram`) record beside the state, as quantity
    index ``dim + i`` (the gear's dynamic mesh force, ...).

All must be ``numba.njit`` functions; the engine inlines them into its
kernels. Constants are shared by every path of one call (so that time-only
terms are computed once); parameters may differ per path (a swept parameter,
a perturbed one).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np


@dataclass(frozen=True, eq=False)
class System:
    """A user- or library-defined system for the batch engine.

    Parameters
    ----------
    name : str
    state_names : tuple of str
        One name per state coordinate; ``dim = len(state_names)``.
    param_names : tuple of str
        Rows of the per-path parameter array ``P``.
    constant_names : tuple of str
        Entries of the shared constants tuple ``q``.
    drift, time_terms, jacobian : numba dispatchers
        See the module docstring for their signatures.
    """

    name: str
    state_names: tuple[str, ...]
    param_names: tuple[str, ...]
    constant_names: tuple[str, ...]
    drift: Callable[..., Any]
    time_terms: Callable[..., Any]
    jacobian: Callable[..., Any] | None = None
    tangent: Callable[..., Any] | None = None
    noise_direction: Callable[..., Any] | None = None
    noise_direction_jvp: Callable[..., Any] | None = None
    observe: Callable[..., Any] | None = None
    observable_names: tuple[str, ...] = ()

    @property
    def dim(self) -> int:
        return len(self.state_names)

    @property
    def quantity_names(self) -> tuple[str, ...]:
        """Names of the recordable quantities: the state, then the observables (index ``dim + i``)."""
        return self.state_names + self.observable_names

    def quantity_index(self, name) -> int:
        """Index of a quantity given by name (or already as an index) for the statistics recorders."""
        names = self.quantity_names
        if isinstance(name, str):
            if name not in names:
                raise ValueError(f"quantity must be one of {names}; got {name!r}")
            return names.index(name)
        if isinstance(name, bool) or int(name) != name or not 0 <= name < len(names):
            raise ValueError(f"quantity index must be in [0, {len(names)}) ({names}); got {name!r}")
        return int(name)

    def check_inputs(self, x0: np.ndarray, params: np.ndarray, constants: tuple) -> None:
        """Raise ``ValueError`` unless the arrays have this system's shapes and are finite."""
        if x0.ndim != 2 or x0.shape[0] != self.dim:
            raise ValueError(f"x0 must have shape (dim={self.dim}, n_paths); got {x0.shape}")
        if params.ndim != 2 or params.shape != (len(self.param_names), x0.shape[1]):
            raise ValueError(
                f"params must have shape (n_params={len(self.param_names)}, n_paths={x0.shape[1]}); "
                f"got {params.shape}"
            )
        if len(constants) != len(self.constant_names):
            raise ValueError(
                f"constants must have {len(self.constant_names)} entries {self.constant_names}; got {len(constants)}"
            )
        if not np.all(np.isfinite(x0)):
            raise ValueError("x0 must be finite")
        if not np.all(np.isfinite(params)):
            raise ValueError("params must be finite")
        if not all(np.isfinite(c) for c in constants):
            raise ValueError("constants must be finite")

    def evaluate_drift(self, t: float, x: np.ndarray, params: np.ndarray, constants: tuple) -> np.ndarray:
        """``a(t, x)`` for a batch: ``x`` (dim, n), ``params`` (n_params, n) -> (dim, n). Python-level, for tests."""
        x = np.ascontiguousarray(x, dtype=float)
        params = np.ascontiguousarray(params, dtype=float)
        out = np.empty_like(x)
        tt = self.time_terms(float(t), constants)
        for j in range(x.shape[1]):
            self.drift(float(t), tt, constants, params, x, out, j)
        return out

    def evaluate_noise_direction(self, t: float, x: np.ndarray, params: np.ndarray, constants: tuple, k: int,
                                 along: np.ndarray | None = None) -> np.ndarray:
        """``d a / d P[k]`` for a batch (dim, n); with ``along`` (dim, n), its derivative along it. For tests."""
        fn = self.noise_direction if along is None else self.noise_direction_jvp
        if fn is None:
            raise ValueError(f"system {self.name!r} defines no noise direction")
        x = np.ascontiguousarray(x, dtype=float)
        params = np.ascontiguousarray(params, dtype=float)
        out = np.zeros_like(x)
        tt = self.time_terms(float(t), constants)
        for j in range(x.shape[1]):
            if along is None:
                fn(float(t), tt, constants, params, x, out, j, k)
            else:
                fn(float(t), tt, constants, params, x, np.ascontiguousarray(along, dtype=float), out, j, k)
        return out

    def evaluate_tangent(self, t: float, x: np.ndarray, v: np.ndarray, params: np.ndarray,
                         constants: tuple) -> np.ndarray:
        """``J(t, x) v`` for a batch (dim, n), by ``tangent`` (or the Jacobian when absent). For tests."""
        x = np.ascontiguousarray(x, dtype=float)
        v = np.ascontiguousarray(v, dtype=float)
        params = np.ascontiguousarray(params, dtype=float)
        if self.tangent is None:
            return np.einsum("abn,bn->an", self.evaluate_jacobian(t, x, params, constants), v)
        out = np.zeros_like(x)
        tt = self.time_terms(float(t), constants)
        for j in range(x.shape[1]):
            self.tangent(float(t), tt, constants, params, x, v, out, j)
        return out

    def evaluate_observables(self, t: float, x: np.ndarray, params: np.ndarray, constants: tuple) -> np.ndarray:
        """The observables for a batch: ``x`` (dim, n) -> (n_observables, n). Python-level, for tests."""
        if self.observe is None:
            raise ValueError(f"system {self.name!r} defines no observables")
        x = np.ascontiguousarray(x, dtype=float)
        params = np.ascontiguousarray(params, dtype=float)
        out = np.zeros((len(self.observable_names), x.shape[1]))
        tt = self.time_terms(float(t), constants)
        for j in range(x.shape[1]):
            self.observe(float(t), tt, constants, params, x, out, j)
        return out

    def evaluate_jacobian(self, t: float, x: np.ndarray, params: np.ndarray, constants: tuple) -> np.ndarray:
        """Jacobian for a batch: ``x`` (dim, n) -> (dim, dim, n). Python-level, for tests."""
        if self.jacobian is None:
            raise ValueError(f"system {self.name!r} has no Jacobian")
        x = np.ascontiguousarray(x, dtype=float)
        params = np.ascontiguousarray(params, dtype=float)
        out = np.zeros((self.dim, self.dim, x.shape[1]))
        tt = self.time_terms(float(t), constants)
        for j in range(x.shape[1]):
            self.jacobian(float(t), tt, constants, params, x, out, j)
        return out
