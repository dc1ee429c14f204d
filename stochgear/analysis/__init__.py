"""The analyses, one module each, side by side; each takes a model and its cases and returns a Dataset.

* :mod:`~stochgear.analysis.response`: time histories, bifurcation diagrams, hysteresis sweeps;
* :mod:`~stochgear.analysis.exponents`: Lyapunov exponents along each realisation;
* :mod:`~stochgear.analysis.indicators`: stationary statistics and stochastic bifurcation indicators;
* :mod:`~stochgear.analysis.orbits`: periodic orbits, Floquet multipliers and continuation;
* :mod:`~stochgear.analysis.small_noise`: the small-noise covariance of a periodic orbit, without Monte Carlo;
* :mod:`~stochgear.analysis.barriers` (with :mod:`~stochgear.analysis.action`): minimum-action escape paths
  and barriers;
* :mod:`~stochgear.analysis.passage`: first-passage times;
* :mod:`~stochgear.analysis.ramps`: run-up and coast-down through a resonance, the jump and its lag;
* :mod:`~stochgear.analysis.reliability`: crossing rates, counted and by Rice's formula, and the reliability;
* :mod:`~stochgear.analysis.damage`: fatigue damage by rainflow and Miner and by the spectral methods;
* :mod:`~stochgear.analysis.attractors`, :mod:`~stochgear.analysis.basin`,
  :mod:`~stochgear.analysis.transitions`: attractors, basins and basin fractions, noise-induced switching;
* :mod:`~stochgear.analysis.chaos`, :mod:`~stochgear.analysis.periodicity`,
  :mod:`~stochgear.analysis.readouts`, :mod:`~stochgear.analysis.statistics`: the 0-1 test, periodicity
  classes, rules read from diagrams, and the system-independent estimators.
"""

from stochgear._lazy import by_module, lazy_exports

#: Every analysis, declared once: its name (in result manifests, in :func:`stochgear.rerun`'s registry, and as
#: ``stochgear.<name>``) -> the module of this package that defines it with ``@analysis(name)``. The public names
#: of :mod:`stochgear` and of this package, and the registry a rerun looks in, are built from it.
ANALYSES = {
    "simulate": "response",
    "bifurcation": "response",
    "hysteresis": "response",
    "lyapunov": "exponents",
    "two_trajectory_lle": "exponents",
    "stationary_statistics": "indicators",
    "continuation": "orbits",
    "linear_response": "small_noise",
    "linear_response_along": "small_noise",
    "escape": "barriers",
    "first_passage": "passage",
    "crossing_rate": "reliability",
    "run_up": "ramps",
    "fatigue": "damage",
    "basins": "basin",
    "basin_fractions": "basin",
    "switching": "transitions",
}

# the public names that are not analyses: helpers beside them
_HELPERS = {
    "orbits": ("periodic_orbit", "continued_orbit"),
    "ramps": ("lag_exponent",),
    "damage": ("SNCurve", "Scales"),
    "chaos": ("zero_one_test",),
    "periodicity": ("classify",),
}

_EXPORTS = {name: f"stochgear.analysis.{module}" for name, module in ANALYSES.items()} | by_module(
    "stochgear.analysis", _HELPERS
)
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
