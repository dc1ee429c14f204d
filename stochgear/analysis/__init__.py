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

_EXPORTS = by_module(
    "stochgear.analysis",
    {
        "response": ("simulate", "bifurcation", "hysteresis"),
        "exponents": ("lyapunov", "two_trajectory_lle"),
        "indicators": ("stationary_statistics",),
        "orbits": ("periodic_orbit", "continued_orbit", "continuation"),
        "small_noise": ("linear_response",),
        "barriers": ("escape",),
        "passage": ("first_passage",),
        "reliability": ("crossing_rate",),
        "ramps": ("run_up", "lag_exponent"),
        "damage": ("fatigue", "SNCurve", "Scales"),
        "basin": ("basins", "basin_fractions"),
        "transitions": ("switching",),
        "chaos": ("zero_one_test",),
        "periodicity": ("classify",),
    },
)
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
