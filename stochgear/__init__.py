"""stochgear: stochastic nonlinear dynamics of gear transmissions.

The models (:mod:`stochgear.models`) are integrated by the generic compiled
engine of the ``solvers`` package; results are ``xarray.Dataset`` objects.

The public names below are imported on first use (``sg.bifurcation`` imports
:mod:`stochgear.dynamics` then), so ``import stochgear`` costs milliseconds
and a call pays only for what it needs.
"""
from importlib import import_module as _import_module
from importlib import metadata as _metadata

# public name -> the module that defines it
_EXPORTS = {
    "zero_one_test": "chaos",
    "bifurcation": "dynamics", "hysteresis": "dynamics", "simulate": "dynamics",
    "critical_eps": "indicators", "d_bifurcations": "indicators", "diagram_indicators": "indicators",
    "onset_curve": "indicators", "p_bifurcations": "indicators", "psd": "indicators",
    "stationary_statistics": "indicators",
    "lyapunov": "lyapunov", "two_trajectory_lle": "lyapunov",
    "HELICAL": "models", "SPUR": "models", "GearModel": "models", "get_model": "models",
    "continuation": "orbits", "periodic_orbit": "orbits",
    "GearParams": "params",
    "classify": "periodicity",
    "status_counts": "status",
    "SweepConfig": "sweep", "run_sweep": "sweep",
}

try:
    __version__ = _metadata.version("stochgear")
except _metadata.PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"

__all__ = [*_EXPORTS, "__version__"]


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'stochgear' has no attribute {name!r}")
    value = getattr(_import_module(f".{module}", __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
