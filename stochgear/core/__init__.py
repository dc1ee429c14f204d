"""The toolkit's core: a run's description and what every analysis stamps on its result.

* :mod:`~stochgear.core.model`: :class:`Model`, a system with its parameters, forcing period, initial state and
  response, and the cases it is run for;
* :mod:`~stochgear.core.problem`: :class:`Problem`, a validated batch of runs (cases x realisations), and
  :func:`build_problem`;
* :mod:`~stochgear.core.profile`: :class:`Profile`, a parameter as a function of time (a run-up's speed);
* :mod:`~stochgear.core.execution`: running a problem's chunks here or on a Dask cluster, with progress;
* :mod:`~stochgear.core.manifest`, :mod:`~stochgear.core.status`, :mod:`~stochgear.core.outputs`: the
  manifest of a result, the per-path status codes, output folders whose files appear only when complete.
"""

from stochgear._lazy import by_module, lazy_exports

_EXPORTS = by_module(
    "stochgear.core",
    {
        "model": ("Model", "Cases"),
        "problem": ("Problem", "build_problem"),
        "run": ("Run", "Averaging"),
        "profile": ("Profile",),
    },
)
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
