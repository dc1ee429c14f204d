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
    A system that declares ``noise_structure="additive"`` needs none: its
    directions do not depend on the state, and the derivative is zero.
``observe(t, tt, q, P, X, out, j)`` (optional; with ``observable_names``)
    Writes ``out[i, j]``, ``i < len(observable_names)``: derived quantities that
    the in-kernel statistics (:class:`~solvers.recorders.Moments`,
    :class:`~solvers.recorders.Histogram`) record beside the state, as quantity
    index ``dim + i`` (the gear's dynamic mesh force, ...).

All must be ``numba.njit`` functions; the engine inlines them into its
kernels.

**Output rule.** Each function may write only the non-zero entries of its
output column: before every call the engine (and every adapter that calls
these functions: the scipy, sdeint and torchsde references, the Python-level
``evaluate_*``) sets that column to zero (``D[:, j]``, ``J[:, :, j]``,
``out[:, j]``, ``G[:, j]``; ``out[:len(observable_names), j]`` for ``observe``),
so a Jacobian that writes only ``J[0, 1, j]`` and ``J[2, 2, j]``, or a branch
that writes an entry on one side of a contact only, reads as zero elsewhere.
A function may also accumulate into its output (``+=``). It must not read
other entries of its output, nor any entry of the arrays it is given beyond
column ``j`` (those belong to other paths), and must not write its inputs.
:func:`column_calls` builds the zeroing calls.

The zeroing is one store per output entry and call; in the hot loops of the
built-in gear it would cost 4-7 % of the throughput. A system whose function
writes every entry of its output column on every call, whatever the state,
may say so in ``writes_every_entry`` (the gear models do, and a test checks
it on states on both sides of every contact); the engine then calls that
function as it is. A function named there that leaves an entry out reads
zeros where the pattern of its writes is fixed (the scratch starts at zero)
and stale values where it changes with the state: name only functions that
write unconditionally. Constants are shared by every path of one call (so that time-only
terms are computed once); parameters may differ per path (a swept parameter,
a perturbed one).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache, partial
from typing import Any, NamedTuple

import numpy as np
from numba import njit

COLUMN_FUNCTIONS = ("drift", "jacobian", "tangent", "noise_direction", "noise_direction_jvp", "observe")
#: what the optional functions that a run may need compute, as an error message names them
SIGNATURES = {
    "jacobian": "jacobian(t, tt, q, P, X, J, j) writing J[a, b, j] = d a_a / d x_b",
    "tangent": "tangent(t, tt, q, P, X, V, out, j) writing out[:, j] = J V[:, j]",
    "noise_direction": "noise_direction(t, tt, q, P, X, G, j, k) writing G[:, j] = d a / d P[k]",
    "noise_direction_jvp": (
        "noise_direction_jvp(t, tt, q, P, X, V, out, j, k) writing out[:, j] = (d/dx (d a / d P[k])) V[:, j]"
    ),
}
#: where the documentation describes them
GUIDE = "the guide's page 'Your own system on the engine' (docs/guide/own_system.md)"


@njit(inline="always")
def zero_direction_jvp(t, tt, q, P, X, V, out, j, k):
    """The derivative of a noise direction that does not depend on the state (additive noise): zero, which the
    engine's zeroed output column already holds.

    Parameters
    ----------
    t, tt, q, P, X, V, out, j, k
        As ``noise_direction_jvp`` takes them (module docstring); ``out`` is left as it is.
    """
    return


#: what a system may declare of its noise directions ``g_c = d a / d P[c]`` (the columns of the diffusion matrix)
NOISE_STRUCTURES = ("additive", "diagonal", "commutative", "general")


@dataclass(frozen=True, eq=False)
class System:
    """A user- or library-defined system for the batch engine.

    Attributes
    ----------
    name : str
    state_names : tuple of str
        One name per state coordinate; ``dim = len(state_names)``.
    param_names : tuple of str
        Rows of the per-path parameter array ``P``.
    constant_names : tuple of str
        Entries of the shared constants tuple ``q``.
    drift, time_terms, jacobian, tangent, noise_direction, noise_direction_jvp, observe : numba dispatchers
        See the module docstring for their signatures.
    observable_names : tuple of str
        One name per row that ``observe`` writes.
    writes_every_entry : frozenset of str
        Names of the functions (``"drift"``, ``"jacobian"``, ``"tangent"``,
        ``"noise_direction"``, ``"noise_direction_jvp"``, ``"observe"``) that
        write every entry of their output column on every call, so that the
        engine need not zero it first (module docstring). Default: none.
    noise_structure : str or None
        What the noise directions are, for white noise on several parameters at once (the columns ``g_c`` of
        the diffusion matrix ``g(t, x)``, shape (dim, m)): ``"additive"`` (no ``g_c`` depends on the state),
        ``"diagonal"`` (each ``g_c`` has one non-zero coordinate ``i_c`` of its own and depends on ``x[i_c]``
        only), ``"commutative"`` (``L^c g_d = L^d g_c``, ``L^c = g_c . d/dx``) or ``"general"``. Additive and
        diagonal noise commute. The engine checks a declaration at the run's initial states and refuses the
        run when it does not hold; Milstein and ``srk`` refuse several columns of ``"general"`` noise without
        a check (Euler-Maruyama and Heun take any). ``None`` (default): undeclared, and the commutation is
        checked at the initial states when a scheme needs it.

    Notes
    -----
    Each function writes column ``j`` of its output and may leave out the
    entries that are zero: every caller zeroes that column first (the output
    rule of the module docstring, :func:`column_calls`). A Jacobian of the
    Rössler system written as its six non-zero entries is right as it stands.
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
    writes_every_entry: frozenset = frozenset()
    noise_structure: str | None = None

    def __post_init__(self):
        names = frozenset(self.writes_every_entry)
        unknown = sorted(n for n in names if n not in COLUMN_FUNCTIONS or getattr(self, n) is None)
        if unknown:
            defined = tuple(n for n in COLUMN_FUNCTIONS if getattr(self, n) is not None)
            raise ValueError(
                f"writes_every_entry must name functions that system {self.name!r} defines {defined}; got {unknown}"
            )
        object.__setattr__(self, "writes_every_entry", names)
        if self.noise_structure is not None and self.noise_structure not in NOISE_STRUCTURES:
            raise ValueError(f"noise_structure must be one of {NOISE_STRUCTURES} or None; got {self.noise_structure!r}")
        if self.noise_structure == "additive" and self.noise_direction is not None and self.noise_direction_jvp is None:
            object.__setattr__(self, "noise_direction_jvp", zero_direction_jvp)  # additive: its derivative is zero

    def not_a_parameter(self, name: str, role: str) -> str:
        """The message for a name given where a per-path parameter is needed: a constant is said to be one,
        with how to make it a parameter; another name gets the parameters listed.

        Parameters
        ----------
        name : str
            The name given.
        role : str
            What it was given as (``"noise target"``, ``"parameter"``).

        Returns
        -------
        str
        """
        if name in self.constant_names:
            return (
                f"{role} {name!r} is a constant of system {self.name!r} (constant_names {self.constant_names}: one "
                f"value shared by every path, fixed for a run), and a {role} must be a per-path parameter: move "
                f"{name!r} from constant_names to param_names and give its value in the parameters (Model(params=...))"
            )
        return f"{role} must be one of the parameters {self.param_names} of {self.name!r}; got {name!r}"

    def missing(self, name: str, needed_by: str) -> str:
        """The message for a run that needs a function this system does not define: its signature, and where
        the guide describes it.

        Parameters
        ----------
        name : str
            The function (:data:`SIGNATURES`).
        needed_by : str
            What needs it, in words (``"white noise with method 'srk'"``).

        Returns
        -------
        str
        """
        extra = (
            "; for additive noise (directions that do not depend on the state) declare "
            "noise_structure='additive' instead, and its derivative is zero"
            if name == "noise_direction_jvp"
            else ""
        )
        return (
            f"{needed_by} needs system.{name}, which system {self.name!r} does not define: a numba function "
            f"{SIGNATURES[name]} (see {GUIDE}){extra}"
        )

    @property
    def dim(self) -> int:
        """The state dimension, ``len(state_names)``.

        Returns
        -------
        int
        """
        return len(self.state_names)

    @property
    def quantity_names(self) -> tuple[str, ...]:
        """Names of the recordable quantities: the state, then the observables (index ``dim + i``).

        Returns
        -------
        tuple of str
        """
        return self.state_names + self.observable_names

    def quantity_index(self, name) -> int:
        """Index of a quantity for the statistics recorders.

        Parameters
        ----------
        name : str or int
            A name of :attr:`quantity_names`, or already an index.

        Returns
        -------
        int
            The quantity's row in what a recorder records.

        Raises
        ------
        ValueError
            For an unknown name or an index out of range.
        """
        names = self.quantity_names
        if isinstance(name, str):
            if name not in names:
                raise ValueError(f"quantity must be one of {names}; got {name!r}")
            return names.index(name)
        if isinstance(name, bool) or int(name) != name or not 0 <= name < len(names):
            raise ValueError(f"quantity index must be in [0, {len(names)}) ({names}); got {name!r}")
        return int(name)

    def check(self, states, params, constants=(), *, t: float = 0.0, rows=None, rtol=1e-5, atol=1e-7) -> int:
        """Check the Jacobian, tangent, noise directions and their jvps against central differences of the
        drift at ``states``, through bounds-checked copies of the functions
        (:func:`solvers.system_check.check_system`).

        Parameters
        ----------
        states : array_like (dim, n) or (dim,)
            One state per column, as ``x0``.
        params : array_like (n_params, n) or (n_params,)
            Their parameters, one column per state or one for all, as the system's functions see them.
        constants : tuple of float
        t : float
        rows : sequence of int or None
            The parameter rows a noise is on, whose noise directions are checked (``None``: none).
        rtol, atol : float
            The tolerance on each entry.

        Returns
        -------
        int
            How many entries were compared.

        Raises
        ------
        solvers.system_check.SystemCheckError
            Naming the first entry that differs, or a function that indexes outside its arrays.
        """
        from .system_check import check_system

        return check_system(self, states, params, constants, t=t, rows=rows, rtol=rtol, atol=atol)

    def check_inputs(self, x0: np.ndarray, params: np.ndarray, constants: tuple) -> None:
        """Refuse arrays without this system's shapes, or not finite.

        Parameters
        ----------
        x0 : ndarray (dim, n_paths)
        params : ndarray (n_params, n_paths)
        constants : tuple of float

        Raises
        ------
        ValueError
            Naming the array, the expected shape and the one given.
        """
        if x0.ndim != 2 or x0.shape[0] != self.dim:
            raise ValueError(f"x0 must have shape (dim={self.dim}, n_paths); got {x0.shape}")
        if params.ndim != 2 or params.shape != (len(self.param_names), x0.shape[1]):
            raise ValueError(
                f"params must have shape (n_params={len(self.param_names)}, n_paths={x0.shape[1]}); got {params.shape}"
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
        """The drift ``a(t, x)`` for a batch.

        Parameters
        ----------
        t : float
            Time.
        x : ndarray (dim, n)
            States.
        params : ndarray (n_params, n)
            Per-path parameters.
        constants : tuple of float
            ``constant_names``.

        Returns
        -------
        ndarray (dim, n)
        """
        t, x, params, constants = _batch_inputs(t, x, params, constants)
        out = np.zeros_like(x)
        batch_function(self, "drift")(t, constants, params, x, out)
        return out

    def evaluate_noise_direction(
        self, t: float, x: np.ndarray, params: np.ndarray, constants: tuple, k: int, along: np.ndarray | None = None
    ) -> np.ndarray:
        """The noise direction ``d a / d P[k]`` for a batch; with ``along``, its derivative along it.

        Parameters
        ----------
        t, x, params, constants
            As :meth:`evaluate_drift`.
        k : int
            The perturbed parameter row.
        along : ndarray (dim, n) or None
            With it, ``(d/dx (d a / d P[k])) along`` (``noise_direction_jvp``).

        Returns
        -------
        ndarray (dim, n)
        """
        name = "noise_direction" if along is None else "noise_direction_jvp"
        if getattr(self, name) is None:
            raise ValueError(f"system {self.name!r} defines no {name}")
        t, x, params, constants = _batch_inputs(t, x, params, constants)
        out = np.zeros_like(x)
        if along is None:
            batch_function(self, name)(t, constants, params, x, out, int(k))
        else:
            batch_function(self, name)(t, constants, params, x, np.ascontiguousarray(along, dtype=float), out, int(k))
        return out

    def check_noise_structure(
        self, t: float, x: np.ndarray, params: np.ndarray, constants: tuple, rows, method: str | None = None
    ) -> None:
        """Check white noise on the parameter ``rows`` against ``noise_structure`` (and ``method``'s needs).

        The columns are ``g_c = d a / d P[rows[c]]``. The checks are numerical, at up to eight of the given
        states, each also moved by a deterministic random offset: ``"additive"``, no column changes with the
        state; ``"diagonal"``, each column is non-zero in one coordinate of its own and unchanged when the
        others move; ``"commutative"`` (and undeclared noise under Milstein or ``srk``), the commutator
        ``L^c g_d - L^d g_c`` vanishes. Milstein and ``srk`` refuse several columns of ``"general"`` noise
        without a check. The solver calls it when a run starts.

        Parameters
        ----------
        t : float
            Time.
        x : ndarray (dim, n)
            States (the run's initial states).
        params : ndarray (n_params, n)
            Their parameters.
        constants : tuple of float
            ``constant_names``.
        rows : sequence of int
            The parameter rows carrying white noise.
        method : str or None
            The scheme: ``"milstein"`` and ``"srk"`` need commuting columns.

        Raises
        ------
        ValueError
            The declaration does not hold at the states, or ``method`` cannot integrate the noise.
        """
        rows = [int(r) for r in rows]
        structure = self.noise_structure
        several_strong = len(rows) >= 2 and method in ("milstein", "srk")
        if not rows or (structure in (None, "general") and not several_strong):
            return
        names = self.param_names
        label = f"system {self.name!r} declares noise_structure={structure!r}, but"
        if structure == "general":
            raise ValueError(
                f"system {self.name!r} declares noise_structure='general': method {method!r} assumes commutative "
                f"noise and the white noises on {[names[r] for r in rows]} may not commute: use 'em' (Ito) or "
                "'heun' (Stratonovich)"
            )
        take = slice(0, min(8, x.shape[1]))
        x = np.asarray(x, dtype=float)[:, take]
        moved = x + 0.1 * (1.0 + np.abs(x)) * np.random.default_rng(0).standard_normal(x.shape)
        P = np.asarray(params, dtype=float)[:, take]

        def direction(states, row, along=None):  # numpydoc ignore=GL08
            return self.evaluate_noise_direction(
                t, states, np.tile(P, (1, states.shape[1] // P.shape[1])), constants, row, along=along
            )

        def same(a, b):  # numpydoc ignore=GL08
            return np.all(np.abs(a - b) <= 1e-9 * (np.abs(a) + np.abs(b)).max() + 1e-300)

        if structure == "additive":
            for row in rows:
                if not same(direction(x, row), direction(moved, row)):
                    raise ValueError(f"{label} the direction of the noise on {names[row]!r} changes with the state")
            return
        if structure == "diagonal":
            owners = []
            for row in rows:
                g = direction(x, row)
                nonzero = np.flatnonzero(np.any(g != 0.0, axis=1) | np.any(direction(moved, row) != 0.0, axis=1))
                if nonzero.size > 1:
                    raise ValueError(
                        f"{label} the noise on {names[row]!r} acts on {nonzero.size} coordinates "
                        f"{[self.state_names[i] for i in nonzero]}"
                    )
                if not nonzero.size:  # zero at every state tried: nothing to place
                    continue
                own = int(nonzero[0])
                if own in owners:
                    raise ValueError(f"{label} two noises act on the coordinate {self.state_names[own]!r}")
                owners.append(own)
                others = moved.copy()
                others[own] = x[own]
                if not same(g, direction(others, row)):
                    raise ValueError(
                        f"{label} the noise on {names[row]!r} changes with coordinates other than its own, "
                        f"{self.state_names[own]!r}"
                    )
            return
        if self.noise_direction_jvp is None:  # "commutative" declared for em or heun: no derivative to check by
            return
        both = np.concatenate([x, moved], axis=1)
        D = [direction(both, r) for r in rows]
        for c in range(len(rows)):
            for d in range(c + 1, len(rows)):
                if same(direction(both, rows[d], along=D[c]), direction(both, rows[c], along=D[d])):
                    continue
                pair = f"{names[rows[c]]!r} and {names[rows[d]]!r}"
                if structure == "commutative":
                    raise ValueError(f"{label} the white noises on {pair} do not commute at the initial states")
                raise ValueError(
                    f"white noise on {pair} is not commutative (L^c g_d != L^d g_c at the initial states); method "
                    f"{method!r} assumes commutative noise: use 'em' (Ito) or 'heun' (Stratonovich)"
                )

    def evaluate_tangent(
        self, t: float, x: np.ndarray, v: np.ndarray, params: np.ndarray, constants: tuple
    ) -> np.ndarray:
        """``J(t, x) v`` for a batch, by ``tangent`` (or the Jacobian when absent).

        Parameters
        ----------
        t, x
            As :meth:`evaluate_drift`.
        v : ndarray (dim, n)
            Tangent vectors.
        params, constants
            As :meth:`evaluate_drift`.

        Returns
        -------
        ndarray (dim, n)
        """
        if self.tangent is None:
            return np.einsum("abn,bn->an", self.evaluate_jacobian(t, x, params, constants), v)
        t, x, params, constants = _batch_inputs(t, x, params, constants)
        out = np.zeros_like(x)
        batch_function(self, "tangent")(t, constants, params, x, np.ascontiguousarray(v, dtype=float), out)
        return out

    def evaluate_observables(self, t: float, x: np.ndarray, params: np.ndarray, constants: tuple) -> np.ndarray:
        """The observables for a batch.

        Parameters as :meth:`evaluate_drift`.

        Returns
        -------
        ndarray (n_observables, n)
        """
        if self.observe is None:
            raise ValueError(f"system {self.name!r} defines no observables")
        t, x, params, constants = _batch_inputs(t, x, params, constants)
        out = np.zeros((len(self.observable_names), x.shape[1]))
        batch_function(self, "observe")(t, constants, params, x, out)
        return out

    def evaluate_jacobian(self, t: float, x: np.ndarray, params: np.ndarray, constants: tuple) -> np.ndarray:
        """The Jacobian ``d a / d x`` for a batch.

        Parameters as :meth:`evaluate_drift`.

        Returns
        -------
        ndarray (dim, dim, n)
        """
        if self.jacobian is None:
            raise ValueError(f"system {self.name!r} has no Jacobian")
        t, x, params, constants = _batch_inputs(t, x, params, constants)
        out = np.zeros((self.dim, self.dim, x.shape[1]))
        batch_function(self, "jacobian")(t, constants, params, x, out)
        return out


def _batch_inputs(t, x, params, constants) -> tuple:
    return (
        float(t),
        np.ascontiguousarray(x, dtype=float),
        np.ascontiguousarray(params, dtype=float),
        tuple(float(c) for c in constants),
    )


class ColumnCalls(NamedTuple):
    """A system's functions as every caller calls them: each first zeroes the output column it writes.

    Same signatures as the system's own functions (module docstring); an entry
    is ``None`` where the system does not define the function, and the
    function itself where the system names it in ``writes_every_entry``. Built
    once per system by :func:`column_calls`; inlined into the kernels, where the
    zeroing is ``dim`` (or ``dim**2`` for the Jacobian) stores per call.
    """

    drift: Callable[..., Any]
    jacobian: Callable[..., Any] | None
    tangent: Callable[..., Any] | None
    noise_direction: Callable[..., Any] | None
    noise_direction_jvp: Callable[..., Any] | None
    observe: Callable[..., Any] | None


@njit(inline="always")
def _clear_column(out, j, rows):
    for i in range(rows):
        out[i, j] = 0.0


def _zero_first(fn, rows: int):
    """``fn(t, tt, q, P, X, out, j)`` after ``out[:rows, j] = 0`` (drift, observe)."""

    @njit(inline="always")
    def call(t, tt, q, P, X, out, j):
        _clear_column(out, j, rows)
        fn(t, tt, q, P, X, out, j)

    return call


def _zero_first_matrix(fn, rows: int):
    """``fn(t, tt, q, P, X, J, j)`` after ``J[:rows, :rows, j] = 0`` (jacobian)."""

    @njit(inline="always")
    def call(t, tt, q, P, X, J, j):
        for r in range(rows):
            for c in range(rows):
                J[r, c, j] = 0.0
        fn(t, tt, q, P, X, J, j)

    return call


def _zero_first_along(fn, rows: int):
    """``fn(t, tt, q, P, X, V, out, j)`` after ``out[:rows, j] = 0`` (tangent)."""

    @njit(inline="always")
    def call(t, tt, q, P, X, V, out, j):
        _clear_column(out, j, rows)
        fn(t, tt, q, P, X, V, out, j)

    return call


def _zero_first_direction(fn, rows: int, along: bool):
    """``fn(t, tt, q, P, X, G, j, k)`` after ``G[:rows, j] = 0`` (noise_direction), or with ``along``
    ``fn(t, tt, q, P, X, V, out, j, k)`` after ``out[:rows, j] = 0`` (noise_direction_jvp)."""
    if along:

        @njit(inline="always")
        def call_along(t, tt, q, P, X, V, out, j, k):
            _clear_column(out, j, rows)
            fn(t, tt, q, P, X, V, out, j, k)

        return call_along

    @njit(inline="always")
    def call(t, tt, q, P, X, G, j, k):
        _clear_column(G, j, rows)
        fn(t, tt, q, P, X, G, j, k)

    return call


@cache
def column_calls(system: System) -> ColumnCalls:
    """The zeroing calls of ``system`` (the output rule of the module docstring), built once per system.

    Parameters
    ----------
    system : System

    Returns
    -------
    ColumnCalls
    """

    def wrap(name, make, rows):  # numpydoc ignore=GL08
        fn = getattr(system, name)
        return fn if fn is None or name in system.writes_every_entry else make(fn, rows)

    dim = system.dim
    return ColumnCalls(
        drift=wrap("drift", _zero_first, dim),
        jacobian=wrap("jacobian", _zero_first_matrix, dim),
        tangent=wrap("tangent", _zero_first_along, dim),
        noise_direction=wrap("noise_direction", partial(_zero_first_direction, along=False), dim),
        noise_direction_jvp=wrap("noise_direction_jvp", partial(_zero_first_direction, along=True), dim),
        observe=wrap("observe", _zero_first, len(system.observable_names)),
    )


def _batch_loop(fn, time_terms, name: str):
    """A compiled loop of ``fn`` (through its zeroing call) over every column of one batch."""
    if name in ("drift", "observe", "jacobian"):

        def loop(t, q, P, X, out):
            tt = time_terms(t, q)
            for j in range(X.shape[1]):
                fn(t, tt, q, P, X, out, j)

    elif name == "tangent":

        def loop(t, q, P, X, V, out):
            tt = time_terms(t, q)
            for j in range(X.shape[1]):
                fn(t, tt, q, P, X, V, out, j)

    elif name == "noise_direction":

        def loop(t, q, P, X, out, k):
            tt = time_terms(t, q)
            for j in range(X.shape[1]):
                fn(t, tt, q, P, X, out, j, k)

    else:  # noise_direction_jvp

        def loop(t, q, P, X, V, out, k):
            tt = time_terms(t, q)
            for j in range(X.shape[1]):
                fn(t, tt, q, P, X, V, out, j, k)

    return njit(loop)


@cache
def batch_function(system: System, name: str):
    """The compiled batch evaluator of one of the system's functions, for the Python side.

    ``drift``, ``observe``, ``jacobian``: ``f(t, q, P, X, out)``; ``tangent``:
    ``f(t, q, P, X, V, out)``; ``noise_direction``: ``f(t, q, P, X, out, k)``;
    ``noise_direction_jvp``: ``f(t, q, P, X, V, out, k)``. ``out`` is written
    column by column through :func:`column_calls`. Used by the ``evaluate_*``
    methods, the reference adapters and the stability checks; compiled once
    per machine (:mod:`solvers.kernel_cache`), like the engine's kernels.

    Parameters
    ----------
    system : System
    name : str
        One of :data:`COLUMN_FUNCTIONS`.

    Returns
    -------
    numba dispatcher
    """
    from . import kernel_cache

    if name not in COLUMN_FUNCTIONS or getattr(system, name) is None:
        raise ValueError(f"system {system.name!r} defines no {name}")
    fn = getattr(column_calls(system), name)
    return kernel_cache.attach(
        _batch_loop(fn, system.time_terms, name), description=f"batch {name} evaluator for {system.name!r}"
    )
