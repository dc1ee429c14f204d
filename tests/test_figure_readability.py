"""Every figure function on the regimes that stress it, checked as a reader would see it.

The data are synthetic (:mod:`figure_data`), so no kernel runs; :func:`readability.problems` inspects
the rendered artists (tick labels that overlap or run to many digits, data outside the axes, empty
panels, legends over data, missing labels or titles).
"""

import figure_data as data
import matplotlib.pyplot as plt
import numpy as np
import pytest
import xarray as xr
from readability import problems

from stochgear import plotting as figures
from stochgear.paper import figures as paper_figures

WIDE = np.linspace(0.0, 1.0, 201)
NARROW = np.linspace(0.2, 0.2001, 11)
SINGLE = [0.2]


def _table(cases: int = 2):
    """A sensitivity table: two landmarks, the default case and ``cases`` cases of one unknown."""
    rng = np.random.default_rng(3)
    location = np.array([0.32, 0.5]) + rng.normal(0, 0.02, (cases + 1, 2, 2))
    location[-1, 0, 1] = np.nan  # a landmark not found
    names = ["dopri5 tight", "dopri5 ode45 defaults"] + [f"rk4 at {64 * 2**k} steps a period" for k in range(cases)]
    return xr.Dataset(
        {
            "location": (("case", "reading", "landmark"), location),
            "unknown": ("case", ["default"] + ["integrator"] * cases),
            "value": ("case", [""] + names[:cases]),
        },
        coords={"reading": ["section", "maxima"], "landmark": ["jump", "band_end"]},
    )


PAPER = {"jump": 0.32, "band_end": 0.5}
LABELS = {"jump": "jump of the period-1 response", "band_end": "end of the quasi-periodic band (last eps)"}


def _joint():
    pinion, gear = np.linspace(0.1, 0.4, 7), np.linspace(0.1, 0.4, 7)
    chi2 = 1 + (pinion[:, None] - 0.24) ** 2 * 100 + (gear[None, :] - 0.3) ** 2 * 50
    return xr.Dataset(
        {"chi2": (("pinion", "gear", "reading"), np.stack([chi2, 2 * chi2], axis=-1))},
        coords={"pinion": pinion, "gear": gear, "reading": ["section", "maxima"]},
    )


def _along(lost: bool = False) -> xr.Dataset:
    """A linear_response_along result's shape: the spread per unit sigma over eps (NaN past the branch)."""
    eps = np.linspace(0.05, 0.4, 12)
    spread = np.where(eps < 0.38, 1.0 + 2.0 * eps, np.nan) * (np.nan if lost else 1.0)
    return xr.Dataset(
        {"spread_per_sigma": (("eps", "reading"), spread[:, None])}, coords={"eps": eps, "reading": ["x"]}
    )


def _escape(kind: str) -> xr.Dataset:
    """An escape result of the shape stochgear.escape returns: 12 mesh periods of 32 steps, the path
    spiralling out from (1.01, 0) in (x9, x10), the noise a pulse train (white), an offset (coloured, a state
    y_eps) or a draw a period (per-cycle)."""
    T, periods, steps = 2.0, 12, 32
    t = np.linspace(0.0, periods * T, periods * steps + 1)
    grow = np.exp(0.3 * (t / T - periods))
    states = list(data.STATES) + (["y_eps"] if kind == "coloured" else [])
    path = np.zeros((t.size, len(states)))
    path[:, states.index("x9")] = 1.01 + 0.01 * grow * np.cos(np.pi * t)
    path[:, states.index("x10")] = 0.004 * grow * np.sin(np.pi * t)
    attrs = {"forcing_period": T, "response": "x9"}
    if kind == "per-cycle":
        draws = 0.1 * np.sin(np.arange(periods)) * np.exp(0.3 * (np.arange(periods) - periods))
        return xr.Dataset(
            {
                "path": (("period", "coordinate"), path[::steps]),
                "noise_history": (("draw", "noise"), draws[:, None]),
                "converged": ((), np.int8(0)),
            },
            coords={"period": t[::steps], "coordinate": states, "draw": np.arange(periods), "noise": ["per-cycle"]},
            attrs=attrs,
        )
    if kind == "coloured":
        path[:, -1] = 0.08 * grow * (1.0 - grow)
    mid = 0.5 * (t[1:] + t[:-1])
    pulses = 0.5 * np.exp(0.3 * (mid / T - periods)) * np.sin(3 * np.pi * mid)
    return xr.Dataset(
        {
            "path": (("time", "coordinate"), path),
            "noise_history": (("time_", "noise"), pulses[:, None]),
            "converged": ((), np.int8(1)),
        },
        coords={"time": t, "coordinate": states, "time_": mid, "noise": [kind]},
        attrs=attrs,
    )


def _band(lost: bool = False) -> tuple:
    """A linear_response_along result with its orbit, and the period-1 diagrams at two sigmas scattered about
    that orbit by the predicted spread (the larger sigma: a third of the realisations on another orbit)."""
    along = _along(lost)
    eps = along.eps.values
    centre = np.zeros((eps.size, len(data.STATES)))
    centre[:, 2] = 0.9 + 0.2 * (0.6 + 0.01 * eps)  # the diagram's period-1 x9
    along["section"] = (("eps", "state"), centre)
    along = along.assign_coords(state=data.STATES)
    along.attrs["response"] = "x9"
    rng = np.random.default_rng(5)
    diagrams = {}
    for sigma in (0.01, 0.05):
        ds = data.diagram(eps, "period-1", realisations=6)
        scatter = rng.normal(0.0, 1.0, ds.poincare.shape) * (sigma * (1.0 + 2.0 * eps))[:, None, None]
        if sigma > 0.01:
            scatter[eps > 0.3, :2] += 0.9  # beyond the scale: drawn at the edge
        diagrams[sigma] = ds.assign(poincare=ds.poincare + scatter)
    return along, diagrams


def _rates(scale: float):
    """A crossing_rate result over four eps, one level."""
    eps = np.array([0.1, 0.2, 0.3, 0.4])
    counted = scale * np.array([1e-4, 1e-3, 1e-2, 0.1])[:, None]
    variables = {
        "rate_mean": counted,
        "rate_low": 0.8 * counted,
        "rate_high": 1.2 * counted,
        "rice_gaussian": np.full((4, 1), 0.02),
        "rice_joint": 1.5 * counted,
        "passage_rate": 0.9 * counted,
    }
    return xr.Dataset({k: (("eps", "level"), v) for k, v in variables.items()}, coords={"eps": eps, "level": [1.0]})


def _damage(factor: float, realisations: bool = True):
    """A fatigue result at one eps."""
    mean = factor * np.array([[1e-26, 2.5e-25, 2.4e-25, 2.3e-25]])
    spread = 0.1 * mean if realisations else np.full(mean.shape, np.nan)
    estimates = ["rainflow", "narrowband", "dirlik", "tovo_benasciutti"]
    variables = {"damage_rate_mean": mean, "damage_rate_low": mean - spread, "damage_rate_high": mean + spread}
    return xr.Dataset(
        {k: (("eps", "estimate"), v) for k, v in variables.items()}, coords={"eps": [0.2], "estimate": estimates}
    )


def _sweep(up: bool, realisations: int = 1):
    """A run_up result of one profile, its swing jumping at 0.82 (up) or 0.68 (down)."""
    w = np.linspace(0.6, 1.0, 200) if up else np.linspace(1.0, 0.6, 200)
    swing = np.where((w > 0.82) if up else (w > 0.68), 0.35 - 0.2 * (w - 0.7), 0.05 + 0.08 * (w - 0.6))
    noise = np.random.default_rng(1).normal(0, 0.002, (realisations, 200))
    high = (1.1 + swing + noise)[None, None, :, :, None]
    low = (1.1 - swing + noise)[None, None, :, :, None]
    dims = ("profile", "eps", "realisation", "window", "quantity")
    return xr.Dataset(
        {"envelope_high": (dims, high), "envelope_low": (dims, low), "window_value": (("profile", "window"), w[None])},
        coords={"eps": [0.2], "quantity": ["x"]},
    )


def _branch():
    """A softening resonance: the lower branch to a fold at 0.81, back to 0.68, the upper one onwards."""
    lower, middle, upper = np.linspace(0.6, 0.81, 40), np.linspace(0.81, 0.68, 30), np.linspace(0.68, 1.0, 50)
    value = np.concatenate([lower, middle, upper])
    amplitude = np.concatenate([0.05 + 0.3 * (lower - 0.6), np.linspace(0.12, 0.34, 30), 0.35 - 0.2 * (upper - 0.7)])
    return {"value": value, "amplitude": amplitude, "stable": np.r_[np.ones(40), np.zeros(30), np.ones(50)]}


CASES = {
    # the diagram and its exponent
    "bifurcation wide": lambda: figures.plot_bifurcation(data.diagram(WIDE)),
    "bifurcation narrow period-1": lambda: figures.plot_bifurcation(data.diagram(NARROW, "period-1")),
    "bifurcation single eps": lambda: figures.plot_bifurcation(data.diagram(SINGLE, "period-1")),
    "bifurcation diverged": lambda: figures.plot_bifurcation(data.diagram(WIDE, "diverged")),
    "bifurcation many realisations": lambda: figures.plot_bifurcation(data.diagram(WIDE, realisations=8)),
    "lle one realisation": lambda: figures.plot_lle(data.diagram(WIDE)),
    "lle many realisations": lambda: figures.plot_lle(data.diagram(WIDE, realisations=8)),
    "lle single eps": lambda: figures.plot_lle(data.diagram(SINGLE, "period-1")),
    "bifurcation_lle wide": lambda: figures.plot_bifurcation_lle(data.diagram(WIDE, realisations=4)),
    "bifurcation_lle narrow period-1": lambda: figures.plot_bifurcation_lle(data.diagram(NARROW, "period-1")),
    "sweeps": lambda: figures.plot_sweeps(
        data.diagram(WIDE), data.diagram(WIDE, realisations=1), differ=(WIDE > 0.3) & (WIDE < 0.42)
    ),
    "sweeps single eps": lambda: figures.plot_sweeps(data.diagram(SINGLE), data.diagram(SINGLE)),
    # one eps
    "poincare period-1": lambda: figures.plot_poincare(data.simulation("period-1")),
    "poincare of a diagram's period-1 case": lambda: figures.plot_poincare(data.diagram(NARROW, "period-1"), 0.2),
    "poincare of a one-eps period-1 diagram": lambda: figures.plot_poincare(data.diagram(SINGLE, "period-1")),
    "poincare chaotic": lambda: figures.plot_poincare(data.simulation("chaotic")),
    "peak histogram period-1": lambda: figures.plot_peak_histogram(data.diagram(SINGLE, "period-1")),
    "peak histogram many realisations": lambda: figures.plot_peak_histogram(data.diagram(WIDE, realisations=8), 0.9),
    "peak histogram diverged": lambda: figures.plot_peak_histogram(data.diagram(SINGLE, "diverged")),
    "poincare diverged": lambda: figures.plot_poincare(data.simulation("diverged")),
    "phase portrait period-1": lambda: figures.plot_phase_portrait(data.simulation("period-1")),
    "phase portrait diverged": lambda: figures.plot_phase_portrait(data.simulation("diverged")),
    "time history chaotic": lambda: figures.plot_time_history(data.simulation("chaotic"), periods=10),
    "spectrum period-1": lambda: figures.plot_spectrum(data.simulation("period-1")),
    "spectrum diverged": lambda: figures.plot_spectrum(data.simulation("diverged")),
    "overview period-1": lambda: figures.plot_overview(data.simulation("period-1"), 0.2, title="eps = 0.2"),
    "overview chaotic": lambda: figures.plot_overview(data.simulation("chaotic")),
    "overview diverged": lambda: figures.plot_overview(data.simulation("diverged")),
    "noisy beside deterministic": lambda: figures.plot_noisy_beside_deterministic(
        data.simulation("period-1"), data.simulation("period-1", realisations=12), label="noisy"
    ),
    "noisy beside deterministic, some diverged": lambda: figures.plot_noisy_beside_deterministic(
        data.simulation("period-1"), data.simulation("some-diverged", realisations=3), label="noisy"
    ),
    "sigma diagrams": lambda: figures.plot_sigma_diagrams(
        data.diagram(WIDE),
        {"sigma 0.01": data.diagram(WIDE, realisations=4), "all diverged": data.diagram(WIDE, "diverged")},
    ),
    # indicators
    "density": lambda: figures.plot_density(data.statistics([0.2, 0.4, 0.6, 0.8])),
    "density degenerate": lambda: figures.plot_density(data.statistics([0.2], degenerate=True)),
    "joint density": lambda: figures.plot_joint_density(data.statistics([0.2, 0.6]), 0.6),
    "joint density degenerate": lambda: figures.plot_joint_density(data.statistics([0.2], degenerate=True)),
    "pd bifurcation": lambda: figures.plot_pd_bifurcation(data.statistics(np.linspace(0.1, 0.9, 17))),
    "pd bifurcation single eps": lambda: figures.plot_pd_bifurcation(data.statistics([0.3])),
    "psd": lambda: figures.plot_psd(data.spectrum()),
    "critical eps": lambda: figures.plot_critical_eps(
        {"constant": data.onset_curve([0.0, 0.02, 0.04]), "white": data.onset_curve([0.0, 0.02, 0.04], shift=-0.02)}
    ),
    "critical eps, wide sigma, one missing": lambda: figures.plot_critical_eps(
        {"a": data.onset_curve([0.0, 0.1, 0.2], missing=True), "b": data.onset_curve([0.0, 0.1, 0.2], shift=0.01)}
    ),
    "lle distributions": lambda: figures.plot_lle_distributions(
        {"constant": np.r_[-0.01, -0.012, -0.009], "white": np.r_[0.01, 0.02, np.nan]}, eps=0.6, reference=-0.01
    ),
    "lle distributions one value": lambda: figures.plot_lle_distributions({"only": np.r_[-0.01]}, eps=0.2),
    "tau sweep": lambda: figures.plot_tau_sweep(data.tau_sweep()),
    "spread against prediction": lambda: figures.plot_spread_against_prediction(
        _along(), {0.01: np.linspace(0.011, 0.03, 12), 0.05: np.linspace(0.05, 0.2, 12)}, {0.01: 0.36, 0.05: np.nan}
    ),
    "spread against prediction, branch lost": lambda: figures.plot_spread_against_prediction(
        _along(lost=True), {0.02: np.full(12, np.nan)}
    ),
    "diagrams over band": lambda: figures.plot_diagrams_over_band(*_band()),
    "diagrams over band, branch lost": lambda: figures.plot_diagrams_over_band(*_band(lost=True)),
    "indicator curves": lambda: figures.plot_indicator_curves(
        xr.Dataset(
            {
                "complex_share": (("perturbation", "eps"), np.array([np.linspace(0, 1, 9), np.linspace(0, 0.8, 9)])),
                "contact_loss": (("perturbation", "eps"), np.array([np.linspace(0, 0.3, 9), np.linspace(0, 0.2, 9)])),
                "onset": ("perturbation", [0.5, np.nan]),
            },
            coords={"perturbation": ["constant", "white"], "eps": np.linspace(0.1, 0.9, 9)},
        ),
        title="indicators",
    ),
    # continuation
    "continuation": lambda: figures.plot_continuation(data.continuation(0.9), diagram=data.diagram(WIDE)),
    "continuation window": lambda: figures.plot_continuation(
        data.continuation(), diagram=data.diagram(WIDE), eps_window=(0.45, 0.55)
    ),
    "continuation overview": lambda: figures.plot_continuation_overview(
        data.continuation(), data.diagram(WIDE), window=(0.45, 0.55)
    ),
    # sensitivity
    "landmark effects": lambda: paper_figures.plot_landmark_effects(_table(), "integrator", PAPER, labels=LABELS),
    "landmark effects, many cases": lambda: paper_figures.plot_landmark_effects(_table(8), "integrator", PAPER),
    "landmark effects, reading": lambda: paper_figures.plot_landmark_effects(_table(), "reading", PAPER, labels=LABELS),
    "coupling curves": lambda: paper_figures.plot_coupling_curves(
        {
            "together": (np.linspace(0.1, 0.4, 7), np.c_[np.linspace(0.5, 0.28, 7), np.linspace(0.7, 0.45, 7)]),
            "pinion apart": (np.linspace(0.1, 0.4, 7), np.c_[np.linspace(0.49, 0.3, 7), np.linspace(0.65, 0.5, 7)]),
        },
        PAPER,
        default=0.24,
    ),
    "joint fit": lambda: paper_figures.plot_joint_fit(_joint(), data.diagram(WIDE), PAPER, (0.24, 0.3)),
    # coexistence
    "basins": lambda: figures.plot_basins(data.basins()),
    "basins, many attractors": lambda: figures.plot_basins(data.basins(attractors=5, diverged_share=0.0)),
    "basin fractions": lambda: figures.plot_basin_fractions(
        data.basin_fractions(np.linspace(0.2, 0.46, 27)), folds=[0.27, 0.42]
    ),
    "basin fractions single value": lambda: figures.plot_basin_fractions(data.basin_fractions([0.35])),
    "escape paths over the basins": lambda: figures.plot_escape(
        {kind: _escape(kind) for kind in ("white", "coloured", "per-cycle")}, data.basins(), scales={"white": 2.0}
    ),
    "escape path alone": lambda: figures.plot_escape({"white": _escape("white")}, periods=2.0),
    # engineering
    "run-up over the branch": lambda: figures.plot_run_up(
        _branch(),
        {"run-up": (_sweep(True), 0), "coast-down": (_sweep(False), 0)},
        {"run-up with noise": (_sweep(True, 4), 0)},
    ),
    "run-up alone": lambda: figures.plot_run_up(None, {"run-up": (_sweep(True), 0)}),
    "crossing rates": lambda: figures.plot_crossing_rates({"s = 0.03": _rates(0.1), "s = 0.1": _rates(1.0)}),
    "crossing rates, one panel": lambda: figures.plot_crossing_rates({"s = 0.1": _rates(1.0)}),
    "fatigue by reading": lambda: figures.plot_fatigue(
        {"deterministic": _damage(1.0, False), "constant": _damage(1.05), "white": _damage(20.0)}, "deterministic"
    ),
    "residence": lambda: figures.plot_residence(
        {
            "per-cycle": (
                np.r_[0.04, 0.06, 0.08],
                np.r_[2000.0, 200, 30],
                np.r_[1600.0, 150, 25],
                np.r_[2500.0, 260, 36],
            ),
            "white": (np.r_[0.04, 0.06, 0.08], np.r_[np.inf, 600, 50], np.r_[4000.0, 500, 40], np.r_[np.nan, 700, 60]),
        },
        fits={"per-cycle": {"barrier": 8e-3, "log_prefactor": 2.0}},
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_reads_at_once(case):
    fig = CASES[case]()
    try:
        found = problems(fig)
        assert not found, "\n".join(found)
    finally:
        plt.close(fig)


def test_the_checks_flag_a_section_autoscaled_to_its_rounding_noise():
    # the Poincare panel of a period-1 orbit as it was before the style: autoscaled to a spread of rounding
    # size and labelled in full
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot(1.0123668706787 + 1e-13 * np.arange(5), 0.0042611042560 + 2e-16 * np.arange(5), ".")
    ax.ticklabel_format(useOffset=False)
    ax.set(title="Poincare map", xlabel="x9", ylabel="x10")
    ax.legend(["section"], loc="center")
    found = problems(fig)
    plt.close(fig)
    assert any("overlap" in f for f in found)
    assert any("more than 6 digits" in f for f in found)
    assert any("legend covers" in f for f in found)


def test_a_panels_figure_with_crowded_categories_and_ticks_is_tidied():
    from stochgear.plotting import style

    title = "eight long categories and a narrow band far from zero"
    with style.panels(1, 2, title=title, figsize=(5, 3)) as (fig, axes):
        left, right = axes[0]
        left.plot(np.arange(8), np.arange(8.0), "o")
        left.set_xticks(range(8), [f"case number {k}" for k in range(8)])
        left.set(xlabel="case", ylabel="value")
        right.plot(np.linspace(12200.0, 12560.0, 50), np.linspace(0, 1, 50))
        right.set(xlabel="t (dimensionless)", ylabel="share")
    try:
        found = problems(fig)
        assert not found, "\n".join(found)
        assert left.xaxis.get_ticklabels()[0].get_rotation() == 90  # the categories turned upright
        assert len(right.get_xticks()) <= 6  # the times thinned
    finally:
        plt.close(fig)
