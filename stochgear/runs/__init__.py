"""Runs at scale and for regression suites.

* :mod:`~stochgear.runs.sweep` and :mod:`~stochgear.runs.store`: chunked, resumable sweeps on local cores or
  a Dask cluster, and their store on disk;
* :mod:`~stochgear.runs.regression`: rerun a result from its manifest and compare;
* :mod:`~stochgear.runs.pytest_plugin`: the ``stochgear_regression`` fixture;
* :mod:`~stochgear.runs.warmup`: compile the standard compositions into the kernel cache.
"""

from stochgear._lazy import by_module, lazy_exports

_EXPORTS = by_module(
    "stochgear.runs",
    {
        "sweep": ("SweepConfig", "run_sweep"),
        "regression": ("rerun", "rerun_store", "compare", "Rules"),
    },
)
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
