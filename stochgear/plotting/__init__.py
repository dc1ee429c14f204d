"""Figures of the analyses' Datasets; every function returns a ``matplotlib.figure.Figure``, drawn in the one
style of :mod:`stochgear.plotting.style`.

* :mod:`~stochgear.plotting.diagrams`: bifurcation diagrams, exponents, sweeps, continuation;
* :mod:`~stochgear.plotting.responses`: Poincare sections, phase portraits, time histories, spectra, densities;
* :mod:`~stochgear.plotting.attractors`: basins, basin fractions, residence times;
* :mod:`~stochgear.plotting.predictions`: the small-noise prediction beside Monte Carlo;
* :mod:`~stochgear.plotting.escapes`: minimum-action escape paths and their noise histories;
* :mod:`~stochgear.plotting.engineering`: run-up over the frequency response, crossing rates, fatigue damage;
* :mod:`~stochgear.plotting.axes`: the helpers the figures share.
"""

from stochgear._lazy import by_module, lazy_exports

_EXPORTS = by_module(
    "stochgear.plotting",
    {
        "diagrams": (
            "plot_bifurcation",
            "plot_lle",
            "plot_bifurcation_lle",
            "plot_sweeps",
            "plot_pd_bifurcation",
            "plot_critical_eps",
            "plot_noisy_beside_deterministic",
            "plot_sigma_diagrams",
            "plot_lle_distributions",
            "plot_tau_sweep",
            "plot_indicator_curves",
            "plot_continuation",
            "plot_continuation_overview",
        ),
        "responses": (
            "plot_poincare",
            "plot_peak_histogram",
            "plot_phase_portrait",
            "plot_time_history",
            "SPECTRUM_FLOOR",
            "plot_spectrum",
            "plot_overview",
            "plot_density",
            "plot_joint_density",
            "plot_psd",
        ),
        "predictions": ("plot_spread_against_prediction", "plot_diagrams_over_band"),
        "escapes": ("plot_escape",),
        "engineering": ("plot_run_up", "plot_crossing_rates", "plot_fatigue"),
        "attractors": ("attractor_colours", "plot_basins", "plot_basin_fractions", "plot_residence"),
    },
)
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
