"""Check a system's derivatives against central differences of its drift, with bounds-checked copies.

A user writes a drift and, by hand, what the engine derives from it: the
Jacobian ``J = d a / d x``, the tangent ``J V``, the noise directions
``g_k = d a / d P[k]`` and their derivatives along a vector. An error in any of
them does not fail a run: it gives a wrong Lyapunov exponent or a wrong noise,
silently. :func:`check_system` compares each against central differences of
the drift at a few states, and calls every function through a copy compiled
with numba's bounds checking, so that a write outside the output column (an
index beyond the state's dimension) is an error rather than memory corrupted.

The central quotients use two steps, ``h`` and ``h / 4`` (``h = 1e-6 (1 +
|x_b|)``). An entry is reported when it differs from both, the two agree with
each other, and the forward and backward quotients agree too: on a kink of a
non-smooth drift (a dead zone) they do not, and the entry is not held against
the function.

:func:`check_once` runs the check the first time a system's fingerprint is
seen on this machine (a marker file in the kernel cache) and in this process.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
from numba import njit

from . import kernel_cache
from .fingerprint import fingerprint
from .system import System

DERIVATIVES = ("jacobian", "tangent", "noise_direction", "noise_direction_jvp")
MARKER_PREFIX = "system-check-"  # a system checked on this machine: NAME-<fingerprint>.ok in the cache folder

_checked_here: set = set()
_lock = threading.Lock()


class SystemCheckError(ValueError):
    """A system's derivative (or a write of one of its functions) does not match its drift."""


@cache
def _bounds_checked(fn):
    """A copy of the numba function ``fn`` compiled with bounds checking (once per function and process)."""
    return njit(boundscheck=True)(fn.py_func)


class _Calls:
    """The system's functions, compiled with bounds checking, called column by column from Python."""

    def __init__(self, system: System, t: float, constants: tuple):
        self.system, self.t, self.q = system, float(t), tuple(float(c) for c in constants)
        self.tt = system.time_terms(self.t, self.q)
        self.fns = {
            name: _bounds_checked(getattr(system, name))
            for name in ("drift", *DERIVATIVES)
            if getattr(system, name) is not None
        }

    def _call(self, name: str, out_shape: tuple, P, X, *extra) -> np.ndarray:
        out = np.zeros(out_shape + (1,))
        X = np.ascontiguousarray(X.reshape(-1, 1), dtype=float)
        P = np.ascontiguousarray(P.reshape(-1, 1), dtype=float)
        vectors = [np.ascontiguousarray(v.reshape(-1, 1), dtype=float) for v in extra if isinstance(v, np.ndarray)]
        ints = [v for v in extra if not isinstance(v, np.ndarray)]
        try:
            self.fns[name](self.t, self.tt, self.q, P, X, *vectors, out, 0, *ints)
        except IndexError as err:
            raise SystemCheckError(
                f"system {self.system.name!r}: {name} indexes outside its arrays ({err}); it must write only "
                f"column j of its output, of shape ({', '.join(map(str, out_shape))}, n_paths), and read only "
                f"column j of its inputs (state dimension {self.system.dim})"
            ) from None
        return out[..., 0]

    def drift(self, P, x):  # numpydoc ignore=GL08
        return self._call("drift", (self.system.dim,), P, x)

    def jacobian(self, P, x):  # numpydoc ignore=GL08
        return self._call("jacobian", (self.system.dim, self.system.dim), P, x)

    def tangent(self, P, x, v):  # numpydoc ignore=GL08
        return self._call("tangent", (self.system.dim,), P, x, v)

    def direction(self, P, x, k):  # numpydoc ignore=GL08
        return self._call("noise_direction", (self.system.dim,), P, x, int(k))

    def direction_jvp(self, P, x, v, k):  # numpydoc ignore=GL08
        return self._call("noise_direction_jvp", (self.system.dim,), P, x, v, int(k))


@dataclass(frozen=True)
class Quotients:
    """Difference quotients along a direction: central with steps ``h`` and ``h / 4``, and whether the
    function is smooth there (the forward and backward quotients agree: not on a kink).

    Attributes
    ----------
    central, fine : ndarray
        The central quotients with steps ``h`` and ``h / 4``.
    smooth : ndarray of bool
        Where the forward and backward quotients agree.
    """

    central: np.ndarray
    fine: np.ndarray
    smooth: np.ndarray

    @classmethod
    def of(cls, f, x: np.ndarray, direction: np.ndarray, h: float) -> Quotients:
        """The quotients of ``f`` at ``x`` along ``direction``.

        Parameters
        ----------
        f : callable
            ``f(x) -> ndarray``.
        x : ndarray
            The point.
        direction : ndarray
            The direction, shaped as ``x``.
        h : float
            The step.

        Returns
        -------
        Quotients
        """
        here, up, down = f(x), f(x + h * direction), f(x - h * direction)
        central = (up - down) / (2.0 * h)
        fine = (f(x + 0.25 * h * direction) - f(x - 0.25 * h * direction)) / (0.5 * h)
        forward, backward = (up - here) / h, (here - down) / h
        return cls(central, fine, np.abs(forward - backward) <= 1e-3 * (1.0 + np.abs(central)))

    @classmethod
    def stack(cls, columns: list) -> Quotients:
        """The quotients of several directions side by side (the columns of a Jacobian).

        Parameters
        ----------
        columns : list of Quotients

        Returns
        -------
        Quotients
        """
        return cls(*(np.stack([getattr(c, name) for c in columns], axis=-1) for name in ("central", "fine", "smooth")))

    def times(self, v: np.ndarray) -> Quotients:
        """The stacked quotients applied to ``v`` (smooth where every column is).

        Parameters
        ----------
        v : ndarray (dim,)

        Returns
        -------
        Quotients
        """
        return Quotients(self.central @ v, self.fine @ v, self.smooth.all(axis=-1))


def _first_difference(given, q: Quotients, rtol: float, atol: float):
    """The first index where ``given`` differs from both central quotients, which agree with each other, at a
    point where the function is smooth; ``None`` when there is none."""
    scale = atol + rtol * np.maximum(np.abs(q.central), np.abs(q.fine))
    wrong = (np.abs(given - q.central) > scale) & (np.abs(given - q.fine) > scale)
    wrong &= (np.abs(q.central - q.fine) <= scale) & q.smooth
    if not wrong.any():
        return None
    return tuple(int(i) for i in np.argwhere(wrong)[0])


def check_system(
    system: System,
    states,
    params,
    constants=(),
    *,
    t: float = 0.0,
    rows=None,
    rtol: float = 1e-5,
    atol: float = 1e-7,
) -> int:
    """Check the Jacobian, tangent, noise directions and their jvps of ``system`` against its drift.

    At each state ``x`` (with its parameters ``p``) and time ``t``:

    * ``jacobian``: ``J[a, b]`` against ``(a_a(x + h e_b) - a_a(x - h e_b)) / 2h``;
    * ``tangent``: ``tangent(V)`` against the differences of the drift along ``V`` (a fixed random ``V``);
    * ``noise_direction`` for each parameter row ``k`` of ``rows``: against ``d a / d p_k`` by differences;
    * ``noise_direction_jvp``: ``jvp(V)`` against the differences of ``g_k`` along ``V``.

    Every function runs through a copy compiled with bounds checking. The arrays are laid out as the engine
    and the system's functions see them, the paths (here the states) on the last axis; a noise direction is
    needed, and checked, only for the rows a noise is on (``rows``: a stochgear ``Model`` passes its white
    noises' rows), so that a direction written for the perturbed parameters alone passes.

    Parameters
    ----------
    system : System
    states : array_like (dim, n) or (dim,)
        The states to check at (a few: the run's initial states, moved a little), one per column.
    params : array_like (n_params, n) or (n_params,)
        Their parameters (one column for all, or one per state).
    constants : tuple of float
        The system's constants.
    t : float
        The time.
    rows : sequence of int or None
        The parameter rows whose noise directions are checked (``None``: none).
    rtol, atol : float
        An entry differs when it is farther than ``atol + rtol |difference quotient|`` from both quotients.

    Returns
    -------
    int
        The number of entries compared.

    Raises
    ------
    SystemCheckError
        Naming the function, the entry, the state, and both values, for the first entry that differs; or a
        function that indexes outside its arrays.
    """
    X = np.asarray(states, dtype=float)
    P = np.asarray(params, dtype=float)
    X, P = (X[:, None] if X.ndim == 1 else X), (P[:, None] if P.ndim == 1 else P)
    n_params = len(system.param_names)
    if X.ndim != 2 or X.shape[0] != system.dim:
        raise ValueError(f"states must have shape (dim={system.dim}, n) or (dim,), as x0; got {np.shape(states)}")
    if P.ndim != 2 or P.shape[0] != n_params or P.shape[1] not in (1, X.shape[1]):
        raise ValueError(
            f"params must have shape (n_params={n_params}, n={X.shape[1]}), (n_params, 1) or (n_params,), as the "
            f"system's functions see them; got {np.shape(params)}"
        )
    X, P = X.T, np.broadcast_to(P, (n_params, X.shape[1])).T  # one state and its parameters a row, below
    rows = () if rows is None else [int(r) for r in rows]
    calls = _Calls(system, t, constants)
    rng = np.random.default_rng(12345)
    compared = 0
    names = system.state_names

    def fail(fn, entry, x, given, expected, what):  # numpydoc ignore=GL08
        raise SystemCheckError(
            f"system {system.name!r}: {fn}{list(entry)} is {given:.6g}, but central differences of the drift give "
            f"{expected:.6g} ({what}) at the state {dict(zip(names, np.round(x, 6).tolist()))}: correct {fn}, or "
            "pass check=False if the drift is not differentiable there"
        )

    for x, p in zip(X, P):
        calls.drift(p, x)  # the drift itself, bounds checked
        h = 1e-6 * (1.0 + np.abs(x))
        drift = lambda states, p=p: calls.drift(p, states)  # noqa: E731
        if system.jacobian is not None or system.tangent is not None:
            columns = Quotients.stack([Quotients.of(drift, x, np.eye(system.dim)[b], h[b]) for b in range(system.dim)])
        if system.jacobian is not None:
            J = calls.jacobian(p, x)
            entry = _first_difference(J, columns, rtol, atol)
            compared += J.size
            if entry is not None:
                what = f"d {names[entry[0]]}' / d {names[entry[1]]}"
                fail("jacobian", entry, x, J[entry], columns.central[entry], what)
        if system.tangent is not None:
            v = rng.standard_normal(system.dim)
            out = calls.tangent(p, x, v)
            along = columns.times(v)
            entry = _first_difference(out, along, rtol, atol)
            compared += out.size
            if entry is not None:
                fail("tangent", entry, x, out[entry], along.central[entry], "the drift's derivative along V")
        for k in rows if system.noise_direction is not None else ():
            G = calls.direction(p, x, k)
            by_p = Quotients.of(lambda q, x=x: calls.drift(q, x), p, np.eye(len(p))[k], 1e-6 * (1.0 + abs(p[k])))
            entry = _first_difference(G, by_p, rtol, atol)
            compared += G.size
            if entry is not None:
                what = f"d {names[entry[0]]}' / d {system.param_names[k]}"
                fail(f"noise_direction (k={k})", entry, x, G[entry], by_p.central[entry], what)
            if system.noise_direction_jvp is not None:
                v = rng.standard_normal(system.dim)
                out = calls.direction_jvp(p, x, v, k)
                along = Quotients.of(lambda s, k=k, p=p: calls.direction(p, s, k), x, v, 1e-6 * (1.0 + np.abs(x).max()))
                entry = _first_difference(out, along, rtol, atol)
                compared += out.size
                if entry is not None:
                    fail(f"noise_direction_jvp (k={k})", entry, x, out[entry], along.central[entry], "along V")
    return compared


def check_once(system: System, states, params, constants=(), *, t: float = 0.0, rows=None) -> bool:
    """:func:`check_system` the first time this system (by fingerprint) is seen here: once per process, and
    once per machine when the kernel cache is in use (a marker file beside the kernels).

    Parameters
    ----------
    system : System
    states, params, constants, t, rows
        As for :func:`check_system`.

    Returns
    -------
    bool
        Whether the check ran (``False``: checked before, or nothing to check).

    Raises
    ------
    SystemCheckError
        As :func:`check_system`.
    """
    if all(getattr(system, name) is None for name in DERIVATIVES):
        return False
    rows = None if rows is None else tuple(int(r) for r in rows)
    key = fingerprint(*(getattr(system, name) for name in ("drift", "time_terms", *DERIVATIVES)), rows)
    folder = kernel_cache.usable_directory()
    marker = None
    if key is not None and folder is not None:
        safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in system.name)[:40]
        marker = Path(folder) / f"{MARKER_PREFIX}{safe}-{key[:32]}.ok"
    with _lock:
        if key is not None and (key in _checked_here or (marker is not None and marker.exists())):
            _checked_here.add(key)
            return False
        check_system(system, states, params, constants, t=t, rows=rows)
        if key is not None:
            _checked_here.add(key)
        if marker is not None:
            try:
                marker.write_text(system.name)
            except OSError:
                pass
    return True
