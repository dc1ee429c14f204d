"""The development mode of the engine: a system's functions called through function pointers.

The optimised kernels inline a system's functions into the engine (:mod:`solvers.compiled`), so that the
loop over the lanes vectorises; the price is that every change of a drift compiles the whole engine again
(tens of seconds). While a model is being written that is the loop a researcher lives in. In development
mode (``solvers.solve(..., options=solvers.Options(compile="development"))``) the engine is compiled once per
state dimension and composition against a *stand-in* system whose functions call ``q[i](...)``: the
system's own functions, each compiled on its own as a C callable (``numba.cfunc``, about a second) with
its constants frozen in. The stand-in's kernel is the same for every system of that dimension, so it is
stored in the kernel cache (:mod:`solvers.kernel_cache`) and loaded, and an edited drift compiles only its
callable.

A call through a pointer cannot be inlined, so the lanes no longer vectorise: a run is several times slower
than the optimised kernel, and its last bits may differ from it (the floating-point flags are the same,
but the compiler sees a different program). Within the mode a seed gives the same bits on every run.

The stand-in passes each function the per-path parameters ``P``, the state ``X`` and the output, all
``float64`` 2-D arrays (3-D for the Jacobian), and the column ``j``; the callable computes the system's
``time_terms(t, q)`` itself, with ``q`` the run's constants.

``"auto"`` chooses per run: the optimised kernel where it is already compiled on this machine, development
mode where a system of the same name was run with other functions in the last day (its functions keep
changing; the runs in ``"auto"`` or ``"development"`` mode keep that history beside the kernels), and
otherwise the optimised kernel (:func:`choose`).
"""

from __future__ import annotations

import json
import os
import time
import warnings
from functools import cache

from numba import cfunc, njit, types

from . import kernel_cache
from .compiled import FASTMATH
from .fingerprint import fingerprint
from .system import COLUMN_FUNCTIONS, System

# the stand-in calls through first-class function types, which numba marks as experimental on every compile
warnings.filterwarnings("ignore", message="First-class function type feature is experimental")

#: the compile modes of :class:`solvers.arguments.Options`
COMPILE_MODES = ("optimised", "development", "auto")
#: where a process takes its default compile mode from
COMPILE_VARIABLE = "STOCHGEAR_COMPILE"
#: how long a system's other fingerprints count as "its functions keep changing" (``"auto"``)
RECENT_SECONDS = 24 * 3600.0

_F8, _I8, _A2, _A3 = types.float64, types.int64, types.float64[:, ::1], types.float64[:, :, ::1]
#: the signature of each function as the stand-in calls it
SIGNATURES = {
    "drift": types.void(_F8, _A2, _A2, _A2, _I8),
    "jacobian": types.void(_F8, _A2, _A2, _A3, _I8),
    "tangent": types.void(_F8, _A2, _A2, _A2, _A2, _I8),
    "noise_direction": types.void(_F8, _A2, _A2, _A2, _I8, _I8),
    "noise_direction_jvp": types.void(_F8, _A2, _A2, _A2, _A2, _I8, _I8),
    "observe": types.void(_F8, _A2, _A2, _A2, _I8),
}
SLOT = {name: index for index, name in enumerate(COLUMN_FUNCTIONS)}


def default_mode() -> str:
    """The compile mode of a run that does not choose one: :data:`COMPILE_VARIABLE`, else ``"optimised"``.

    Returns
    -------
    str
        One of :data:`COMPILE_MODES`.

    Raises
    ------
    ValueError
        Where the variable holds something else.
    """
    mode = os.environ.get(COMPILE_VARIABLE, "").strip() or "optimised"
    if mode not in COMPILE_MODES:
        raise ValueError(f"the environment variable {COMPILE_VARIABLE} must be one of {COMPILE_MODES}; got {mode!r}")
    return mode


def check_compile(mode) -> str:
    """A compile mode, checked; ``None`` is :func:`default_mode`.

    Parameters
    ----------
    mode : str or None

    Returns
    -------
    str
        One of :data:`COMPILE_MODES`.

    Raises
    ------
    ValueError
        Naming ``compile`` and the modes.
    """
    if mode is None:
        return default_mode()
    if not isinstance(mode, str) or mode not in COMPILE_MODES:
        raise ValueError(f"compile must be one of {COMPILE_MODES} or None; got {mode!r}")
    return mode


# ---------------------------------------------------------------------------------------------------------
# the stand-in system: one per dimension, number of observables and kind of linearisation


@njit(inline="always")
def _no_time_terms(t, q):
    return (0.0,)


@njit(inline="always")
def _drift(t, tt, q, P, X, D, j):
    q[0](t, P, X, D, j)


@njit(inline="always")
def _jacobian(t, tt, q, P, X, J, j):
    q[1](t, P, X, J, j)


@njit(inline="always")
def _tangent(t, tt, q, P, X, V, out, j):
    q[2](t, P, X, V, out, j)


@njit(inline="always")
def _noise_direction(t, tt, q, P, X, G, j, k):
    q[3](t, P, X, G, j, k)


@njit(inline="always")
def _noise_direction_jvp(t, tt, q, P, X, V, out, j, k):
    q[4](t, P, X, V, out, j, k)


@njit(inline="always")
def _observe(t, tt, q, P, X, out, j):
    q[5](t, P, X, out, j)


@cache
def stand_in(dim: int, observables: int, linearisation: str | None) -> System:
    """The stand-in system whose functions call the pointers of ``q`` (module docstring).

    Parameters
    ----------
    dim : int
        The state dimension (a compile-time extent of the kernel).
    observables : int
        The number of observables.
    linearisation : {"tangent", "jacobian", None}
        Which the system defines (the tangent is used where both are).

    Returns
    -------
    System
        The same object for the same arguments, so that its kernels are built once per process.
    """
    return System(
        name=f"development stand-in, dim {dim}",
        state_names=tuple(f"x{k}" for k in range(dim)),
        param_names=(),
        constant_names=tuple(COLUMN_FUNCTIONS),
        drift=_drift,
        time_terms=_no_time_terms,
        jacobian=_jacobian if linearisation == "jacobian" else None,
        tangent=_tangent if linearisation == "tangent" else None,
        noise_direction=_noise_direction,
        noise_direction_jvp=_noise_direction_jvp,
        observe=_observe if observables else None,
        observable_names=tuple(f"o{i}" for i in range(observables)),
        # the stand-in's calls zero the output first (solvers.system.column_calls), as for the system itself
    )


def stand_in_for(system: System) -> System:
    """The stand-in system for ``system`` (its dimension, observables and linearisation).

    Parameters
    ----------
    system : System

    Returns
    -------
    System
    """
    linearisation = "tangent" if system.tangent is not None else "jacobian" if system.jacobian is not None else None
    return stand_in(system.dim, len(system.observable_names), linearisation)


# ---------------------------------------------------------------------------------------------------------
# the callables


def _wrapper(name: str, fn, time_terms, constants: tuple):
    """The Python function of one callable: ``fn`` with ``time_terms(t, constants)`` and ``constants``."""
    q = constants
    if name in ("drift", "jacobian", "observe"):

        def call(t, P, X, out, j):  # numpydoc ignore=GL08
            fn(t, time_terms(t, q), q, P, X, out, j)

    elif name == "tangent":

        def call(t, P, X, V, out, j):  # numpydoc ignore=GL08
            fn(t, time_terms(t, q), q, P, X, V, out, j)

    elif name == "noise_direction":

        def call(t, P, X, G, j, k):  # numpydoc ignore=GL08
            fn(t, time_terms(t, q), q, P, X, G, j, k)

    else:

        def call(t, P, X, V, out, j, k):  # numpydoc ignore=GL08
            fn(t, time_terms(t, q), q, P, X, V, out, j, k)

    return call


def _compiled_callable(signature, function):
    return cfunc(signature, fastmath=FASTMATH)(function)


def _nothing2(t, P, X, out, j):  # numpydoc ignore=GL08
    pass


def _nothing3(t, P, X, V, out, j):  # numpydoc ignore=GL08
    pass


def _nothing_direction(t, P, X, G, j, k):  # numpydoc ignore=GL08
    pass


def _nothing_along(t, P, X, V, out, j, k):  # numpydoc ignore=GL08
    pass


_NOTHING = {
    "drift": _nothing2,
    "jacobian": _nothing2,
    "observe": _nothing2,
    "tangent": _nothing3,
    "noise_direction": _nothing_direction,
    "noise_direction_jvp": _nothing_along,
}


@cache
def _placeholder(name: str):
    """The callable that does nothing, in the slot of a function a run does not call."""
    return _compiled_callable(SIGNATURES[name], _NOTHING[name])


_callables: dict = {}


def pointers(system: System, constants: tuple, needed: frozenset) -> tuple:
    """The stand-in's constants: one callable per function slot (:data:`SLOT`).

    Parameters
    ----------
    system : System
    constants : tuple of float
        The run's constants, frozen into each callable.
    needed : frozenset of str
        The functions the run calls; the other slots hold a callable that does nothing (so that a run
        without white noise compiles no noise direction).

    Returns
    -------
    tuple
        Six numba C callables, in the order of :data:`solvers.system.COLUMN_FUNCTIONS`. Each is compiled
        once per process for the system's functions and the constants.
    """
    out = []
    for name in COLUMN_FUNCTIONS:
        fn = getattr(system, name)
        if fn is None or name not in needed:
            out.append(_placeholder(name))
            continue
        key = (id(fn), id(system.time_terms), name, constants)
        entry = _callables.get(key)
        if entry is None or entry[0] is not fn:  # the id of a function that was freed can come back
            entry = (fn, _compiled_callable(SIGNATURES[name], _wrapper(name, fn, system.time_terms, constants)))
            _callables[key] = entry
        out.append(entry[1])
    return tuple(out)


# ---------------------------------------------------------------------------------------------------------
# choosing the mode


@cache
def system_fingerprint(system: System) -> str | None:
    """A digest of the system's functions and what they reach (:func:`solvers.fingerprint.fingerprint`).

    Parameters
    ----------
    system : System

    Returns
    -------
    str or None
        ``None`` where the functions cannot be fingerprinted.
    """
    functions = [getattr(system, name) for name in ("time_terms",) + COLUMN_FUNCTIONS]
    return fingerprint(system.name, system.dim, *[fn for fn in functions if fn is not None])


def _history_path():
    directory = kernel_cache.usable_directory()
    return None if directory is None else directory / "development-systems.json"


def _read_history(path) -> dict:
    try:
        history = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return history if isinstance(history, dict) else {}


_noted: set = set()


def note_system(system: System) -> str | None:
    """Record on this machine that ``system``'s functions, as they are now, were run (once per process).

    Parameters
    ----------
    system : System

    Returns
    -------
    str or None
        The system's fingerprint, ``None`` where it has none or there is no cache directory.
    """
    digest = system_fingerprint(system)
    path = _history_path()
    if digest is None or path is None or (system.name, digest) in _noted:
        return digest
    history = _read_history(path)
    now = time.time()
    entries = {d: s for d, s in history.get(system.name, {}).items() if now - float(s) < RECENT_SECONDS}
    entries[digest] = now
    history[system.name] = entries
    temporary = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    try:
        temporary.write_text(json.dumps(history))
        os.replace(temporary, path)
    except OSError:
        return digest
    _noted.add((system.name, digest))
    return digest


def changing(system: System) -> bool:
    """Whether a system of the same name was run with other functions on this machine in the last day.

    Parameters
    ----------
    system : System

    Returns
    -------
    bool
    """
    path = _history_path()
    digest = system_fingerprint(system)
    if path is None or digest is None:
        return False
    now = time.time()
    entries = _read_history(path).get(system.name, {})
    return any(d != digest and now - float(s) < RECENT_SECONDS for d, s in entries.items())


def choose(mode: str, system: System, optimised_kernel) -> str:
    """The mode a run uses: ``"optimised"`` or ``"development"``.

    Parameters
    ----------
    mode : str
        The run's mode (:data:`COMPILE_MODES`).
    system : System
    optimised_kernel : solvers.kernels.Kernel
        The optimised kernel the run would use (built, not compiled).

    Returns
    -------
    str
        For ``"auto"``: ``"optimised"`` where that kernel is compiled in this process or stored on disk, else
        ``"development"`` where :func:`changing`, else ``"optimised"``.
    """
    if mode != "auto":
        return mode
    if optimised_kernel.compile_notice() is None:
        return "optimised"
    return "development" if changing(system) else "optimised"


def kernel_and_constants(system: System, constants: tuple, mode: str, build, needed: frozenset) -> tuple:
    """The kernel a run calls and the constants it takes.

    Parameters
    ----------
    system : System
    constants : tuple of float
        The run's constants.
    mode : str
        The run's mode (:data:`COMPILE_MODES`).
    build : callable
        ``build(system)``: the run's kernel (:class:`solvers.kernels.Kernel`) for a system.
    needed : frozenset of str
        The functions the run calls (:func:`pointers`).

    Returns
    -------
    kernel : solvers.kernels.Kernel
        ``build(system)``, or in development mode ``build`` of the :func:`stand_in_for` it.
    constants : tuple
        ``constants``, or in development mode the callables (:func:`pointers`).
    """
    if mode != "optimised":  # the history auto reads: kept by the runs that may take development mode
        note_system(system)
    mode = choose(mode, system, build(system)) if mode == "auto" else mode
    if mode == "development":
        return build(stand_in_for(system)), pointers(system, constants, needed)
    return build(system), constants
