"""The analyses, one module each, side by side; each takes a model and its cases and returns a Dataset.

* :mod:`~stochgear.analysis.response`: time histories, bifurcation diagrams, hysteresis sweeps;
* :mod:`~stochgear.analysis.exponents`: Lyapunov exponents along each realisation;
* :mod:`~stochgear.analysis.indicators`: stationary statistics and stochastic bifurcation indicators;
* :mod:`~stochgear.analysis.orbits`: periodic orbits, Floquet multipliers and continuation;
* :mod:`~stochgear.analysis.passage`: first-passage times;
* :mod:`~stochgear.analysis.attractors`, :mod:`~stochgear.analysis.basin`,
  :mod:`~stochgear.analysis.transitions`: attractors, basins and basin fractions, noise-induced switching;
* :mod:`~stochgear.analysis.chaos`, :mod:`~stochgear.analysis.periodicity`,
  :mod:`~stochgear.analysis.readouts`, :mod:`~stochgear.analysis.statistics`: the 0-1 test, periodicity
  classes, rules read from diagrams, and the system-independent estimators.
"""

from stochgear._lazy import lazy_exports

_EXPORTS = {
    "simulate": "stochgear.analysis.response",
    "bifurcation": "stochgear.analysis.response",
    "hysteresis": "stochgear.analysis.response",
    "lyapunov": "stochgear.analysis.exponents",
    "two_trajectory_lle": "stochgear.analysis.exponents",
    "stationary_statistics": "stochgear.analysis.indicators",
    "periodic_orbit": "stochgear.analysis.orbits",
    "continuation": "stochgear.analysis.orbits",
    "first_passage": "stochgear.analysis.passage",
    "basins": "stochgear.analysis.basin",
    "basin_fractions": "stochgear.analysis.basin",
    "switching": "stochgear.analysis.transitions",
    "zero_one_test": "stochgear.analysis.chaos",
    "classify": "stochgear.analysis.periodicity",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
