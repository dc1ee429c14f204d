"""stochgear: stochastic nonlinear dynamics of gear transmissions.

The models (:mod:`stochgear.models`) are integrated by the generic compiled
engine of the ``solvers`` package; results are ``xarray.Dataset`` objects.
"""
from importlib import metadata as _metadata

from .chaos import zero_one_test
from .dynamics import bifurcation, hysteresis, simulate
from .indicators import (critical_eps, d_bifurcations, diagram_indicators, onset_curve, p_bifurcations, psd,
                         stationary_statistics)
from .lyapunov import lyapunov, two_trajectory_lle
from .models import HELICAL, SPUR, GearModel, get_model
from .orbits import continuation, periodic_orbit
from .params import GearParams
from .periodicity import classify
from .status import status_counts
from .sweep import SweepConfig, run_sweep

try:
    __version__ = _metadata.version("stochgear")
except _metadata.PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"

__all__ = ["GearParams", "GearModel", "HELICAL", "SPUR", "get_model", "simulate", "bifurcation", "hysteresis", "classify",
           "lyapunov", "two_trajectory_lle", "zero_one_test", "stationary_statistics", "p_bifurcations",
           "d_bifurcations", "critical_eps", "onset_curve", "diagram_indicators", "psd", "SweepConfig", "run_sweep", "status_counts",
           "continuation", "periodic_orbit",
           "__version__"]
