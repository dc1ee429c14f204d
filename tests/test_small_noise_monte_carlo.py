"""The small-noise prediction against Monte Carlo with the engine, which shares no code with it: the
Duffing period-1 orbit under each reading, the gear's quiet orbit at eps = 0.2 and 0.3 over sigma, and a
forced oscillator under parametric (Mathieu-type) noise on its stiffness. Slow: each reading compiles kernels
of its own and the Monte Carlo runs thousands of paths."""

import numpy as np
import pytest

import stochgear as sg
from stochgear.analysis.small_noise import linear_response
from stochgear.models.examples import duffing
from stochgear.noise.readings import Coloured, ConstantSample, PerCycle, WhiteNoise
from tests.test_small_noise import FORCED

pytestmark = pytest.mark.slow

READINGS = {
    "constant": lambda s, target: ConstantSample(s, target=target),
    "per-cycle": lambda s, target: PerCycle(s, target=target),
    "white": lambda s, target: WhiteNoise(s, target=target),
    "coloured": lambda s, target: Coloured(s, 2 * np.pi, target=target),
}


def _section_covariance(model, value, noise, realisations, parameter=None, record=50):
    """The covariance of the Monte Carlo section cloud about the deterministic section point."""
    kw = dict(parameter=parameter) if parameter else {}
    point = sg.bifurcation(model, [value], transient=200, record=2, **kw).section.values[0, 0, 0]
    run = sg.Run(noise=noise, realisations=realisations, seed=3)
    cloud = sg.bifurcation(model, [value], run, transient=100, record=record, **kw).section.values[0]
    d = cloud.reshape(-1, cloud.shape[-1]) - point
    return d.T @ d / d.shape[0]


@pytest.mark.parametrize("name", list(READINGS))
def test_the_duffing_orbits_section_spread_is_the_predicted_one_at_small_sigma(name):
    model, gamma = duffing(), 0.2  # period 1, multipliers 0.456
    ratios = {}
    for sigma in (1e-3, 1e-2):
        noise = READINGS[name](sigma, "gamma")
        predicted = linear_response(model, gamma, sg.Run(noise=noise), parameter="gamma")
        C = predicted.section_covariance.isel(reading=0, point=0).values
        # a constant sample draws once a run: many runs; the others decorrelate along each path
        realisations = 2000 if name == "constant" else 400
        measured = _section_covariance(model, gamma, noise, realisations, parameter="gamma")
        ratios[sigma] = np.sqrt(np.diag(measured) / np.diag(C))
    assert np.all(np.abs(ratios[1e-3] - 1) < 0.05), ratios
    # at 1e-2 the departure is the nonlinearity's (about 1-2 % here), reported by the assertion's text
    assert np.all(np.abs(ratios[1e-2] - 1) < 0.1), ratios


@pytest.mark.parametrize("eps", [0.2, 0.3])
@pytest.mark.parametrize("name", ["constant", "white"])
def test_the_gears_poincare_spread_grows_as_predicted_with_sigma(eps, name):
    params = sg.GearParams()
    sigmas = np.array([0.01, 0.02, 0.03, 0.04, 0.05])
    unit = float(linear_response(params, eps, sg.Run(noise=READINGS[name](0.01, "eps"))).poincare_spread[0]) / 0.01
    x9 = sg.bifurcation(params, [eps], transient=300, record=2).poincare.values[0, 0, 0]
    spreads = []
    for sigma in sigmas:
        run = sg.Run(noise=READINGS[name](sigma, "eps"), realisations=200, seed=5)
        d = sg.bifurcation(params, [eps], run, transient=300, record=20).poincare.values[0] - x9
        spreads.append(np.sqrt(np.mean(d**2)))
    ratio = np.array(spreads) / (unit * sigmas)
    # a per-run draw reaches the jump near eps = 0.36 once eps + 3 sigma does: at 0.3 the cloud then holds
    # realisations on the rattling orbit and leaves the small-noise regime (the prediction's contact sigma
    # and the branch's end say where)
    small = sigmas <= (0.02 if (name, eps) == ("constant", 0.3) else 0.05)
    assert np.all(np.abs(ratio[small] - 1) < 0.1), ratio
    slope = np.polyfit(np.log(sigmas[small]), np.log(np.array(spreads)[small]), 1)[0]
    assert abs(slope - 1) < 0.05, (slope, ratio)
    if not small.all():
        assert ratio[~small].min() > 2, ratio  # beyond, far from the prediction: the cloud jumped branches


def test_parametric_noise_on_a_forced_oscillators_stiffness_matches_monte_carlo():
    w, z, W, s = 1.3, 0.15, 0.8, 0.02
    model = sg.Model(FORCED, params=(w, z, 0.4, 0.0), constants=(W,), period=2 * np.pi / W, x0=(0.0, 0.0))
    noise = WhiteNoise(s, target="w")  # g = (0, -2 w x - 2 z v): the deviation is driven by the orbit itself
    predicted = linear_response(model, w, sg.Run(noise=noise), parameter="w").section_covariance
    measured = _section_covariance(model, w, noise, 100_000, parameter="w", record=2)  # 10^5 independent paths
    C = predicted.isel(reading=0, point=0).values
    np.testing.assert_allclose(np.diag(measured), np.diag(C), rtol=0.03)
