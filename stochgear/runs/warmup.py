"""Compile the standard compositions into the kernel cache once (``stochgear cache warm``).

A cluster image, a CI job or a new laptop runs this once; afterwards every
process loads these kernels from the disk cache (:mod:`solvers.kernel_cache`)
in a fraction of a second. Each entry is a tiny call through the public API
that needs the same kernel as the real work (the kernel depends on the
composition, not on the number of paths or periods). It then writes the
bytecode of every module those calls imported that has none
(:func:`byte_compile_imported`): an environment installed with ``pip install
--no-compile`` and run with ``PYTHONDONTWRITEBYTECODE`` set would otherwise
compile xarray, pandas, scipy and numba from source in every process.
"""

from __future__ import annotations

import importlib.util
import os
import py_compile
import sys
import time
from collections.abc import Callable

import numpy as np
from numba import njit

import solvers
from solvers import kernel_cache
from stochgear.analysis.exponents import lyapunov
from stochgear.analysis.orbits import periodic_orbit
from stochgear.analysis.response import bifurcation, simulate
from stochgear.core.run import Averaging, Run
from stochgear.models.gear.params import GearParams
from stochgear.noise.catalogue import reading


def standard_calls() -> list[tuple[str, Callable[[], object]]]:
    """The calls that compile the kernels most work needs.

    The gear with rk4, dopri5 and srk, with and without the tangent, and the readings.

    Returns
    -------
    list of (str, callable)
        ``(what, call)``.
    """
    p = GearParams()
    eps = [0.2]
    tiny = dict(transient=1, record=20)  # 20 samples: the least the 0-1 test of lyapunov=True takes
    calls = [
        ("rk4 (deterministic, constant sample, per-cycle)", lambda: bifurcation(p, eps, **tiny)),
        ("rk4 + largest Lyapunov exponent", lambda: bifurcation(p, eps, lyapunov=True, **tiny)),
        (
            "rk4 + Lyapunov spectrum",
            lambda: lyapunov(p, eps, spectrum=True, zero_one=False, averaging=Averaging(transient=1, periods=2)),
        ),
        ("dopri5", lambda: simulate(p, eps, periods=2, run=Run(method="dopri5"))),
        ("dopri5 + variational (periodic orbits)", lambda: periodic_orbit(p, 0.2, transient=2)),
    ]
    for name in ("coloured", "white"):
        noise = reading(name, 0.03, 1.0, target="eps")
        calls.append(
            (f"{name} noise", lambda noise=noise: bifurcation(p, eps, run=Run(noise=noise, realisations=1), **tiny))
        )
        calls.append(
            (
                f"{name} noise + largest Lyapunov exponent",
                lambda noise=noise: bifurcation(p, eps, lyapunov=True, run=Run(noise=noise, realisations=1), **tiny),
            )
        )
    return calls


@njit(inline="always")
def _decay_time_terms(t, q):
    return (0.0,)


@njit(inline="always")
def _decay(t, tt, q, P, X, D, j):
    for k in range(X.shape[0]):
        D[k, j] = -X[k, j]


@njit(inline="always")
def _first_row(t, tt, q, P, X, G, j, k):
    G[0, j] = 1.0


def development_calls(dims) -> list[tuple[str, Callable[[], object]]]:
    """The calls that build the development engine (:mod:`solvers.development`) of each state dimension, for
    ``rk4`` and ``em``, for a system without a Jacobian or observables.

    Parameters
    ----------
    dims : sequence of int
        The state dimensions.

    Returns
    -------
    list of (str, callable)
        ``(what, call)``.
    """
    calls = []
    options = solvers.Options(compile="development")
    for dim in dims:
        system = solvers.System(
            name=f"decay, dim {dim}",
            state_names=tuple(f"x{k}" for k in range(dim)),
            param_names=("p",),
            constant_names=(),
            drift=_decay,
            time_terms=_decay_time_terms,
            noise_direction=_first_row,
        )
        x0, P = np.ones((dim, 1)), np.zeros((1, 1))
        noise = solvers.WhiteNoiseParam(param=0, sigma=np.full(1, 0.1), realisation=np.zeros(1, np.int64), seed=0)
        for method, kw in (("rk4", {}), ("em", {"noise": noise})):
            calls.append(
                (
                    f"development engine, dim {dim}, {method}",
                    lambda system=system, x0=x0, P=P, method=method, kw=kw: solvers.solve(
                        system, x0, P, (), t_span=(0.0, 1.0), method=method, dt=0.5, options=options, **kw
                    ),
                )
            )
    return calls


def warm_cache(log: Callable[[str], None] = print, development=()) -> dict:
    """Run :func:`standard_calls`, so that later processes load their kernels from the disk cache.

    Parameters
    ----------
    log : callable
        Receives one line per call.
    development : sequence of int
        State dimensions whose development engines are built too (:func:`development_calls`).

    Returns
    -------
    dict
        ``seconds`` (``{what: seconds}``), and the numbers of kernels ``compiled`` and ``loaded``.
    """
    seconds = {}
    before = dict(kernel_cache.STATS)
    for what, call in standard_calls() + development_calls(development):
        misses = kernel_cache.STATS["misses"]
        t0 = time.perf_counter()
        call()
        seconds[what] = time.perf_counter() - t0
        done = "compiled" if kernel_cache.STATS["misses"] > misses else "loaded"
        log(f"{what}: {done} in {seconds[what]:.1f} s")
    compiled = kernel_cache.STATS["misses"] - before["misses"]
    loaded = kernel_cache.STATS["hits"] - before["hits"]
    t0 = time.perf_counter()
    written = byte_compile_imported()
    log(f"bytecode: {written} imported modules written in {time.perf_counter() - t0:.1f} s")
    return {"seconds": seconds, "compiled": compiled, "loaded": loaded, "bytecode": written}


@njit
def _increment(x):
    return x + 1


def import_everything() -> int:
    """Import every module of stochgear and solvers (and so what they import: numpy, scipy, numba, xarray,
    matplotlib), and what the first run imports on its way: numba's compiler (by compiling one tiny function)
    and ``dask.array``, which xarray imports when it first checks whether an array is a dask array. No
    kernel runs.

    Returns
    -------
    int
        The modules now imported.
    """
    import pkgutil

    import solvers
    import stochgear

    for package in (stochgear, solvers):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            if info.name.endswith("__main__"):
                continue
            try:
                importlib.import_module(info.name)
            except ModuleNotFoundError:  # an optional dependency not installed (pytest, for the plugin)
                continue
    _increment(1)
    if importlib.util.find_spec("dask") is not None:
        importlib.import_module("dask.array")
    return len(sys.modules)


def byte_compile_imported(modules=None) -> int:
    """Write the bytecode of each imported module whose cached bytecode is missing or older than its source.

    Python reads bytecode whether or not ``PYTHONDONTWRITEBYTECODE`` is set, but with it set never writes
    any: after ``pip install --no-compile`` every process would compile the same sources again. The files are
    written where an import would write them (``__pycache__`` beside each source); a folder that cannot be
    written is left as it is.

    Parameters
    ----------
    modules : iterable of module or None
        Default: every module in ``sys.modules``.

    Returns
    -------
    int
        The files written.
    """
    written = 0
    for module in list(sys.modules.values() if modules is None else modules):
        source = getattr(module, "__file__", None)
        if not isinstance(source, str) or not source.endswith(".py") or not os.path.isfile(source):
            continue
        try:
            cached = importlib.util.cache_from_source(source)
        except (NotImplementedError, ValueError):
            continue
        if os.path.exists(cached) and os.path.getmtime(cached) >= os.path.getmtime(source):
            continue
        try:
            py_compile.compile(source, cfile=cached, doraise=True)
        except (py_compile.PyCompileError, OSError):  # a read-only install: its imports stay as they are
            continue
        written += 1
    return written


if __name__ == "__main__":  # ``python -m stochgear.runs.warmup``: the bytecode alone, no kernels (an install step)
    import_everything()
    print(f"bytecode: {byte_compile_imported()} imported modules written")
