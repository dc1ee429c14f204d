"""Figures of the analyses' Datasets; every function returns a ``matplotlib.figure.Figure``, drawn in the one
style of :mod:`stochgear.plotting.style`.

* :mod:`~stochgear.plotting.diagrams`: bifurcation diagrams, exponents, sweeps, continuation;
* :mod:`~stochgear.plotting.responses`: Poincare sections, phase portraits, time histories, spectra, densities;
* :mod:`~stochgear.plotting.attractors`: basins, basin fractions, residence times;
* :mod:`~stochgear.plotting.axes`: the helpers the figures share.
"""

from stochgear._lazy import lazy_exports

_EXPORTS = {
    "plot_bifurcation": "stochgear.plotting.diagrams",
    "plot_lle": "stochgear.plotting.diagrams",
    "plot_bifurcation_lle": "stochgear.plotting.diagrams",
    "plot_sweeps": "stochgear.plotting.diagrams",
    "plot_pd_bifurcation": "stochgear.plotting.diagrams",
    "plot_critical_eps": "stochgear.plotting.diagrams",
    "plot_noisy_beside_deterministic": "stochgear.plotting.diagrams",
    "plot_sigma_diagrams": "stochgear.plotting.diagrams",
    "plot_lle_distributions": "stochgear.plotting.diagrams",
    "plot_tau_sweep": "stochgear.plotting.diagrams",
    "plot_indicator_curves": "stochgear.plotting.diagrams",
    "plot_continuation": "stochgear.plotting.diagrams",
    "plot_continuation_overview": "stochgear.plotting.diagrams",
    "plot_poincare": "stochgear.plotting.responses",
    "plot_peak_histogram": "stochgear.plotting.responses",
    "plot_phase_portrait": "stochgear.plotting.responses",
    "plot_time_history": "stochgear.plotting.responses",
    "SPECTRUM_FLOOR": "stochgear.plotting.responses",
    "plot_spectrum": "stochgear.plotting.responses",
    "plot_overview": "stochgear.plotting.responses",
    "plot_density": "stochgear.plotting.responses",
    "plot_joint_density": "stochgear.plotting.responses",
    "plot_psd": "stochgear.plotting.responses",
    "attractor_colours": "stochgear.plotting.attractors",
    "plot_basins": "stochgear.plotting.attractors",
    "plot_basin_fractions": "stochgear.plotting.attractors",
    "plot_residence": "stochgear.plotting.attractors",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
