"""stochgear: stochastic nonlinear dynamics of gear transmissions.

The package is laid out along its seams:

* :mod:`stochgear.core`: a run's description (:class:`Model`, :class:`Problem`), manifests, path status and
  output folders;
* :mod:`stochgear.noise`: the readings of a random perturbation, behind one interface;
* :mod:`stochgear.models`: the gear (time and phase forms) and the example systems;
* :mod:`stochgear.analysis`: the analyses, one module each, side by side;
* :mod:`stochgear.plotting`: the figures of the analyses' Datasets, in one style;
* :mod:`stochgear.runs`: runs at scale and for regression suites (sweeps, reruns, the pytest fixture, the
  kernel-cache warm-up);
* :mod:`stochgear.paper`: the paper's study, its sensitivity study, landmarks, coexistence and the readings
  compared.

The compiled engine is the separate ``solvers`` package; results are ``xarray.Dataset`` objects. The public
names below are imported on first use (``sg.bifurcation`` imports :mod:`stochgear.analysis.response` then),
so ``import stochgear`` costs milliseconds and a call pays only for what it needs.
"""

from importlib import metadata as _metadata

from . import _moved
from ._lazy import by_module, lazy_exports
from .analysis import ANALYSES as _ANALYSES

# the analyses that are top-level names (the small-noise response along a branch is reached in its module)
_PUBLIC_ANALYSES = set(_ANALYSES) - {"linear_response_along"}

# public name -> the module that defines it: every analysis of the analyses' one table, and the rest
_EXPORTS = {name: f"stochgear.analysis.{module}" for name, module in _ANALYSES.items() if name in _PUBLIC_ANALYSES}
_EXPORTS |= by_module(
    "stochgear",
    {
        "analysis.chaos": ("zero_one_test",),
        "analysis.basin": ("Settle",),
        "core.model": ("Model",),
        "core.run": ("Run", "Averaging"),
        "models.gear.pair": ("Gear",),
        "analysis.indicators": ("Density", "Joint"),
        "core.problem": ("Problem", "build_problem"),
        "analysis.readouts": ("critical_eps", "d_bifurcations", "diagram_indicators", "p_bifurcations", "psd"),
        "paper.readings": ("onset_curve",),
        "models.gear.forms": ("HELICAL", "SPUR", "GearModel", "get_model"),
        "analysis.orbits": ("continued_orbit", "periodic_orbit"),
        "core.profile": ("Profile",),
        "analysis.damage": ("SNCurve",),
        "models.gear.params": ("GearParams",),
        "analysis.periodicity": ("classify",),
        "core.status": ("status_counts",),
        "runs.sweep": ("SweepConfig", "run_sweep"),
        "runs.regression": ("rerun", "rerun_store"),
    },
)
# the subpackages, importable as attributes too (``stochgear.noise.readings.ConstantSample`` after ``import stochgear``)
_SUBPACKAGES = ("core", "noise", "models", "analysis", "plotting", "runs", "paper", "cli")

try:
    __version__ = _metadata.version("stochgear")
except _metadata.PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"

__all__ = [*_EXPORTS, "__version__"]

_moved.install()
__getattr__, __dir__ = lazy_exports(
    __name__,
    _EXPORTS | {name: f"stochgear.{name}" for name in _SUBPACKAGES},
    {old.rpartition(".")[2]: old for old in _moved.MOVED if old.rpartition(".")[2] not in _EXPORTS},
)
