"""The readouts and figures on a researcher's own model swept over a parameter other than eps: the case
dimension, the period's name and the axis labels come from the result, never the gear's. Duffing over its
forcing amplitude gamma (the kernels the Duffing tests compile); the 3-state Lorenz system over rho in the
slow set (kernels of its own)."""

import dataclasses
import re

import matplotlib.pyplot as plt
import numpy as np
import pytest

import stochgear as sg
from stochgear import plotting
from stochgear.models.examples import duffing
from stochgear.noise.readings import WhiteNoise
from tests.readability import problems

GEAR_WORDS = re.compile(r"\bmesh\b|\beps\b|varepsilon|\bx9\b|dimensionless")
GAMMA = [0.2, 0.25, 0.3]


def _texts(fig) -> str:
    parts = [t.get_text() for t in fig.texts]
    for ax in fig.axes:
        parts += [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()]
        legend = ax.get_legend()
        parts += [t.get_text() for t in legend.get_texts()] if legend is not None else []
    return " ".join(parts)


def _reads_as_its_own(fig, names):
    try:
        text = _texts(fig)
        assert GEAR_WORDS.search(text) is None, text
        assert any(name in text for name in names), text
        assert problems(fig) == []
    finally:
        plt.close(fig)


@pytest.fixture(scope="module")
def duffing_results():
    """Duffing's trajectory, diagram (with exponents), statistics and continuation over gamma."""
    model = duffing()
    return {
        "sim": sg.simulate(model, GAMMA, parameter="gamma", transient=10, periods=20),
        "diagram": sg.bifurcation(model, GAMMA, parameter="gamma", transient=40, record=16, lyapunov=True),
        "stats": sg.stationary_statistics(
            model, GAMMA, parameter="gamma", averaging=sg.Averaging(periods=50), joint=sg.Joint(("x", "v"))
        ),
        "continuation": sg.continuation(model, (0.1, 0.3), parameter="gamma", max_period=1),
        "pair": [
            sg.simulate(model, [0.2], parameter="gamma", run=run, transient=10, periods=20, lyapunov=True)
            for run in (sg.Run(), sg.Run(noise=WhiteNoise(0.02, target="gamma"), realisations=3, method="em"))
        ],
    }


def test_a_result_names_its_case_dimension_and_its_forcing_period(duffing_results):
    sim = duffing_results["sim"]
    assert sim.attrs["case_dimension"] == "gamma" and "gamma" in sim.dims
    assert sim.attrs["period_name"] == "forcing period"
    assert sim.attrs["forcing_period"] == pytest.approx(2 * np.pi)
    assert sg.Gear(sg.GearParams()).period_name == "mesh period" and duffing().period_name == "forcing period"
    assert sim.attrs["state_units"] == "" and sg.Gear(sg.GearParams()).state_units == "dimensionless"
    # a model that gives its unit is labelled with it
    metres = dataclasses.replace(duffing(), units="m")
    fig = plotting.plot_time_history(sg.simulate(metres, [0.2], parameter="gamma", transient=10, periods=20))
    try:
        assert fig.axes[0].get_ylabel() == "x (m)" and fig.axes[0].get_xlabel() == "t"
    finally:
        plt.close(fig)
    with pytest.raises(ValueError, match="units must be a string"):
        dataclasses.replace(duffing(), units=3)


def test_the_spectrum_is_over_the_swept_parameter_with_the_forcing_frequency(duffing_results):
    spectrum = sg.psd(duffing_results["sim"])
    assert spectrum.dims == ("gamma", "frequency")
    np.testing.assert_array_equal(spectrum.gamma.values, GAMMA)
    assert spectrum.attrs["forcing_frequency"] == pytest.approx(1 / (2 * np.pi))
    # the period-1 response at gamma = 0.2: Welch's largest peak at the forcing frequency
    peak = float(spectrum.frequency[int(np.argmax(spectrum.isel(gamma=0).values))])
    assert abs(peak - 1 / (2 * np.pi)) < 2 * float(spectrum.frequency[1])


def test_the_readouts_of_a_diagram_are_over_gamma(duffing_results):
    diagram = duffing_results["diagram"]
    indicators = sg.diagram_indicators(diagram, diagram)
    assert indicators.clusters.dims == ("gamma", "realisation")
    np.testing.assert_array_equal(indicators.spread.values, 0.0)  # the diagram against itself
    critical = sg.critical_eps(diagram, criterion="lle")
    assert critical.attrs["case_dimension"] == "gamma" and "gamma" in critical.critical.attrs["long_name"]


FIGURES = {
    "time history": lambda r: plotting.plot_time_history(r["sim"]),
    "phase portrait": lambda r: plotting.plot_phase_portrait(r["sim"]),
    "poincare": lambda r: plotting.plot_poincare(r["sim"]),
    "spectrum": lambda r: plotting.plot_spectrum(r["sim"]),
    "overview": lambda r: plotting.plot_overview(r["sim"]),
    "psd": lambda r: plotting.plot_psd(sg.psd(r["sim"])),
    "peak histogram": lambda r: plotting.plot_peak_histogram(r["diagram"]),
    "bifurcation": lambda r: plotting.plot_bifurcation(r["diagram"]),
    "lle": lambda r: plotting.plot_lle(r["diagram"]),
    "bifurcation and lle": lambda r: plotting.plot_bifurcation_lle(r["diagram"]),
    "sweeps": lambda r: plotting.plot_sweeps(r["diagram"], r["diagram"]),
    "noisy beside deterministic": lambda r: plotting.plot_noisy_beside_deterministic(*r["pair"]),
    "density": lambda r: plotting.plot_density(r["stats"]),
    "joint density": lambda r: plotting.plot_joint_density(r["stats"]),
    "pd bifurcation": lambda r: plotting.plot_pd_bifurcation(r["stats"]),
    "continuation": lambda r: plotting.plot_continuation(r["continuation"], diagram=r["diagram"]),
    "continuation overview": lambda r: plotting.plot_continuation_overview(r["continuation"], r["diagram"]),
}


@pytest.mark.parametrize("name", list(FIGURES))
def test_the_figures_of_a_user_model_speak_of_its_own_names(duffing_results, name):
    _reads_as_its_own(FIGURES[name](duffing_results), ("gamma", "x", "v", "forcing"))


@pytest.mark.slow  # the Lorenz system's kernels of its own
def test_a_three_state_system_over_rho_reads_as_its_own():
    from tests.conftest import LORENZ

    model = sg.Model(LORENZ, params=(10.0, 28.0, 8.0 / 3.0), constants=(), period=0.5, x0=[1.0, 1.0, 1.0])
    rho = [14.0, 28.0]
    sim = sg.simulate(model, rho, parameter="rho", run=sg.Run(steps_per_period=100), transient=40, periods=40)
    diagram = sg.bifurcation(
        model, rho, parameter="rho", run=sg.Run(steps_per_period=100), transient=40, record=40, lyapunov=True
    )
    assert sim.attrs["case_dimension"] == "rho" and diagram.lle.dims[0] == "rho"
    # rho = 14: the stable focus (exponent < 0); rho = 28: chaos (0.9056, within this short run's error)
    lle = diagram.lle.values[:, 0]
    assert lle[0] < 0 < lle[1]
    spectrum = sg.psd(sim)
    assert spectrum.dims == ("rho", "frequency")
    for fig in (
        plotting.plot_time_history(sim, 28.0),
        plotting.plot_phase_portrait(sim, 28.0, x="x", y="z"),
        plotting.plot_poincare(sim, 28.0),
        plotting.plot_overview(sim, 28.0),
        plotting.plot_bifurcation_lle(diagram),
        plotting.plot_psd(spectrum, 28.0),
    ):
        _reads_as_its_own(fig, ("rho", "x", "z", "forcing"))


@pytest.mark.slow  # the double well's controlled RK4 and adjoint (the escape tests' composition)
def test_an_escape_on_a_user_model_is_drawn_in_its_own_coordinates():
    from stochgear.models.examples import double_well

    run = sg.Run(noise=WhiteNoise(0.1, target="force"), steps_per_period=8)
    ds = sg.escape(double_well(), run=run, start=[-1.0, 0.0], target=[0.0, 0.0], periods=24)
    assert ds.attrs["response"] == "x" and ds.attrs["period_name"] == "forcing period"
    fig = plotting.plot_escape({"white": ds})
    assert fig.axes[0].get_xlabel() == "x" and fig.axes[0].get_ylabel() == "y"
    _reads_as_its_own(fig, ("x", "y"))
