"""The readouts and figures on a researcher's own model swept over a parameter other than eps: the case
dimension and the period's name come from the result, never the gear's (Duffing over its forcing amplitude
gamma, and the 3-state Lorenz-like system is left to the slow set's figures)."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

import stochgear as sg
from stochgear import plotting
from stochgear.models.examples import duffing
from tests.readability import problems

GEAR_WORDS = ("mesh", "eps", "dimensionless time")


@pytest.fixture(scope="module")
def trajectory():
    """Duffing's trajectory at two forcing amplitudes (the kernel the Duffing tests use)."""
    return sg.simulate(duffing(), [0.2, 0.3], parameter="gamma", transient=10, periods=20)


def _texts(fig) -> str:
    parts = [fig.texts[i].get_text() for i in range(len(fig.texts))]
    for ax in fig.axes:
        parts += [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()]
    return " ".join(parts)


def test_a_result_names_its_case_dimension_and_its_forcing_period(trajectory):
    assert trajectory.attrs["case_dimension"] == "gamma" and "gamma" in trajectory.dims
    assert trajectory.attrs["period_name"] == "forcing period"
    assert trajectory.attrs["forcing_period"] == pytest.approx(2 * np.pi)
    gear = sg.Gear(sg.GearParams())
    assert gear.period_name == "mesh period" and duffing().period_name == "forcing period"


def test_the_spectrum_is_over_the_swept_parameter_with_the_forcing_frequency(trajectory):
    spectrum = sg.psd(trajectory)
    assert spectrum.dims == ("gamma", "frequency")
    np.testing.assert_array_equal(spectrum.gamma.values, [0.2, 0.3])
    assert spectrum.attrs["forcing_frequency"] == pytest.approx(1 / (2 * np.pi))
    # Welch's estimate of the response: its largest peak at the forcing frequency (period-1 response at 0.2)
    peak = float(spectrum.frequency[int(np.argmax(spectrum.isel(gamma=0).values))])
    assert abs(peak - 1 / (2 * np.pi)) < 2 * float(spectrum.frequency[1])


@pytest.mark.parametrize(
    "draw",
    [
        lambda sim: plotting.plot_time_history(sim),
        lambda sim: plotting.plot_phase_portrait(sim),
        lambda sim: plotting.plot_poincare(sim),
        lambda sim: plotting.plot_spectrum(sim),
        lambda sim: plotting.plot_overview(sim),
    ],
    ids=["time_history", "phase_portrait", "poincare", "spectrum", "overview"],
)
def test_the_figures_of_a_user_model_speak_of_its_own_names(trajectory, draw):
    fig = draw(trajectory)
    try:
        text = _texts(fig)
        assert not any(word in text for word in GEAR_WORDS), text
        assert problems(fig) == []
    finally:
        plt.close(fig)
