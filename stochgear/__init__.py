"""stochgear: stochastic nonlinear dynamics of gear transmissions.

The models (:mod:`stochgear.models`) are integrated by the generic compiled
engine of the ``solvers`` package; results are ``xarray.Dataset`` objects.

The public names below are imported on first use (``sg.bifurcation`` imports
:mod:`stochgear.dynamics` then), so ``import stochgear`` costs milliseconds
and a call pays only for what it needs.
"""

import sys as _sys
import types as _types
from importlib import import_module as _import_module
from importlib import metadata as _metadata

# public name -> the module that defines it
_EXPORTS = {
    "zero_one_test": "chaos",
    "basins": "basins",
    "basin_fractions": "basins",
    "switching": "switching",
    "bifurcation": "dynamics",
    "hysteresis": "dynamics",
    "simulate": "dynamics",
    "Model": "ensemble",
    "Problem": "ensemble",
    "build_problem": "ensemble",
    "critical_eps": "readouts",
    "d_bifurcations": "readouts",
    "diagram_indicators": "readouts",
    "onset_curve": "comparison",
    "p_bifurcations": "readouts",
    "psd": "readouts",
    "stationary_statistics": "indicators",
    "lyapunov": "lyapunov",
    "two_trajectory_lle": "lyapunov",
    "HELICAL": "models",
    "SPUR": "models",
    "GearModel": "models",
    "get_model": "models",
    "continuation": "orbits",
    "periodic_orbit": "orbits",
    "first_passage": "passage",
    "GearParams": "params",
    "classify": "periodicity",
    "status_counts": "status",
    "SweepConfig": "sweep",
    "run_sweep": "sweep",
    "rerun": "regression",
    "rerun_store": "regression",
}

# submodules, importable as attributes too (``stochgear.noise.ConstantSample`` after ``import stochgear``)
_SUBMODULES = (
    "attractors",
    "chaos",
    "coexistence",
    "cli",
    "comparison",
    "dynamics",
    "ensemble",
    "examples",
    "exponents",
    "figures",
    "indicators",
    "landmarks",
    "lyapunov",
    "manifest",
    "models",
    "noise",
    "orbits",
    "outputs",
    "paper",
    "params",
    "passage",
    "periodicity",
    "readouts",
    "regression",
    "statistics",
    "status",
    "sweep",
    "warmup",
)

try:
    __version__ = _metadata.version("stochgear")
except _metadata.PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"

__all__ = [*_EXPORTS, "__version__"]


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is not None:
        value = getattr(_import_module(f".{module}", __name__), name)
        globals()[name] = value  # later look-ups skip this function
        return value
    if name in _SUBMODULES:
        return _import_module(f".{name}", __name__)
    raise AttributeError(f"module 'stochgear' has no attribute {name!r}")


class _Package(_types.ModuleType):
    """The package module: a submodule named like a public function (``lyapunov``) does not hide the function.

    Importing ``stochgear.lyapunov`` makes the import system set the package attribute ``lyapunov`` to the
    module; the function of that name is bound instead, as when the package imported everything eagerly.
    """

    def __setattr__(self, name, value):
        if name in _EXPORTS and isinstance(value, _types.ModuleType) and hasattr(value, name):
            value = getattr(value, name)
        super().__setattr__(name, value)


_sys.modules[__name__].__class__ = _Package


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS) | set(_SUBMODULES))
