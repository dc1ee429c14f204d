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
from ._lazy import lazy_exports

# public name -> the module that defines it
_EXPORTS = {
    "zero_one_test": "stochgear.analysis.chaos",
    "basins": "stochgear.analysis.basin",
    "basin_fractions": "stochgear.analysis.basin",
    "switching": "stochgear.analysis.transitions",
    "bifurcation": "stochgear.analysis.response",
    "hysteresis": "stochgear.analysis.response",
    "simulate": "stochgear.analysis.response",
    "Model": "stochgear.core.model",
    "Run": "stochgear.core.run",
    "Averaging": "stochgear.core.run",
    "Gear": "stochgear.models.gear.pair",
    "Density": "stochgear.analysis.indicators",
    "Joint": "stochgear.analysis.indicators",
    "Settle": "stochgear.analysis.basin",
    "Problem": "stochgear.core.problem",
    "build_problem": "stochgear.core.problem",
    "critical_eps": "stochgear.analysis.readouts",
    "d_bifurcations": "stochgear.analysis.readouts",
    "diagram_indicators": "stochgear.analysis.readouts",
    "onset_curve": "stochgear.paper.readings",
    "p_bifurcations": "stochgear.analysis.readouts",
    "psd": "stochgear.analysis.readouts",
    "stationary_statistics": "stochgear.analysis.indicators",
    "lyapunov": "stochgear.analysis.exponents",
    "two_trajectory_lle": "stochgear.analysis.exponents",
    "HELICAL": "stochgear.models.gear.forms",
    "SPUR": "stochgear.models.gear.forms",
    "GearModel": "stochgear.models.gear.forms",
    "get_model": "stochgear.models.gear.forms",
    "continuation": "stochgear.analysis.orbits",
    "periodic_orbit": "stochgear.analysis.orbits",
    "first_passage": "stochgear.analysis.passage",
    "GearParams": "stochgear.models.gear.params",
    "classify": "stochgear.analysis.periodicity",
    "status_counts": "stochgear.core.status",
    "SweepConfig": "stochgear.runs.sweep",
    "run_sweep": "stochgear.runs.sweep",
    "rerun": "stochgear.runs.regression",
    "rerun_store": "stochgear.runs.regression",
}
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
