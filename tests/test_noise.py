"""Noise readings: draws, reproducibility, and runs checked against independent references."""
import json

import numpy as np
import pytest
from scipy import stats

import stochgear as sg
from solvers import solve_ivp_path
from stochgear.models import HELICAL
from stochgear.noise import ConstantSample, Deterministic, NegativeStiffnessWarning, PerCycle

PARAMS = sg.GearParams()
T = PARAMS.period


def test_constant_sample_equals_deterministic_runs_at_the_drawn_amplitudes():
    noise = ConstantSample(0.03)
    ds = sg.bifurcation(PARAMS, [0.2, 0.5], transient=40, record=10, noise=noise, realisations=4, seed=11)
    drawn = ds.noise_draws.values
    np.testing.assert_array_equal(drawn, noise.draws(np.arange(4), 11))
    for e_i, e in enumerate([0.2, 0.5]):
        ref = sg.bifurcation(PARAMS, e + drawn, transient=40, record=10)
        np.testing.assert_array_equal(ds.poincare.values[e_i], ref.poincare.values[:, 0])


def test_constant_sample_draws_have_the_truncated_law():
    d = ConstantSample(0.04).draws(np.arange(20000), seed=5)
    assert np.abs(d).max() <= 0.12
    sd = 0.04 * stats.truncnorm(-3, 3).std()
    assert d.std() == pytest.approx(sd, abs=4 * sd / np.sqrt(2 * d.size))


# RK4 at 256 steps per period is accurate to ~1e-6 here (the backlash kink lowers its order);
# a redraw misplaced by one step would show as ~1e-3
@pytest.mark.parametrize("method, atol", [("rk4", 2e-5), ("dopri5", 1e-8)])
def test_per_cycle_matches_solve_ivp_integrated_cycle_by_cycle(method, atol):
    noise = PerCycle(0.05)
    n_cycles, eps, seed = 6, 0.3, 2
    ds = sg.simulate(PARAMS, eps, periods=n_cycles, noise=noise, realisations=2, seed=seed, method=method,
                     rtol=1e-11, atol=1e-13)
    drawn = noise.draws(np.arange(2), seed, np.arange(n_cycles))  # (cycle, realisation)
    np.testing.assert_array_equal(ds.noise_draws.values, drawn)
    for r in range(2):
        x = HELICAL.equilibrium(PARAMS)
        ends = [x]
        for c in range(n_cycles):
            res = solve_ivp_path(HELICAL.system, x, HELICAL.parameters(PARAMS, [eps + drawn[c, r]])[:, 0],
                                 HELICAL.constants(PARAMS), (c * T, (c + 1) * T), method="DOP853",
                                 rtol=1e-11, atol=1e-13)
            x = res.y[:, -1]
            ends.append(x)
        np.testing.assert_allclose(ds.section.values[0, r], np.array(ends), atol=atol)


def test_realisation_is_bitwise_identical_whatever_the_batch():
    noise = PerCycle(0.03)
    kw = dict(transient=20, record=10, noise=noise, seed=9)
    small = sg.bifurcation(PARAMS, [0.3, 0.6], realisations=3, **kw)
    large = sg.bifurcation(PARAMS, [0.3, 0.6], realisations=7, **kw)
    np.testing.assert_array_equal(small.poincare.values, large.poincare.values[:, :3])
    single_eps = sg.bifurcation(PARAMS, [0.6], realisations=7, **kw)
    np.testing.assert_array_equal(single_eps.poincare.values[0], large.poincare.values[1])
    import numba
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one_thread = sg.bifurcation(PARAMS, [0.3, 0.6], realisations=7, **kw)
    finally:
        numba.set_num_threads(threads)
    np.testing.assert_array_equal(one_thread.poincare.values, large.poincare.values)
    other_seed = sg.bifurcation(PARAMS, [0.3, 0.6], realisations=3, **dict(kw, seed=10))
    assert not np.array_equal(other_seed.poincare.values, small.poincare.values)


def test_noise_is_recorded_in_the_manifest_and_dims():
    ds = sg.bifurcation(PARAMS, [0.2], transient=10, record=5, noise=ConstantSample(0.02, target="FT"),
                        realisations=3, seed=4)
    manifest = json.loads(ds.attrs["manifest"])["inputs"]
    assert manifest["noise"] == {"model": "ConstantSample", "target": "FT", "sigma": 0.02, "truncate": 3.0}
    assert manifest["seed"] == 4 and manifest["realisations"] == 3
    assert ds.poincare.shape == (1, 3, 5) and ds.sizes["realisation"] == 3


def test_paper_claim_eps_02_stays_period_one_under_constant_sample():
    ds = sg.bifurcation(PARAMS, [0.2], transient=600, record=100, noise=ConstantSample(0.03), realisations=8, seed=1)
    assert np.all(ds.periodicity.values == "period-1")
    assert float(ds.poincare.std("realisation").max()) > 0  # realisations differ: the diagram is smeared


@pytest.mark.parametrize("make, match", [
    (lambda: ConstantSample(-0.1), "sigma must be finite and >= 0"),
    (lambda: PerCycle(0.1, truncate=0), "truncate must be > 0"),
    (lambda: ConstantSample(0.1, target="mass"), "noise target must be one of"),
    (lambda: sg.bifurcation(PARAMS, [0.2], noise="white"), "noise must be a NoiseModel"),
    (lambda: sg.bifurcation(PARAMS, [0.2], noise=PerCycle(0.1), realisations=0), "realisations must be"),
    (lambda: sg.bifurcation(PARAMS, [0.2], noise=PerCycle(0.1), seed=-3), "seed must be an integer"),
])
def test_bad_noise_input_is_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_negative_stiffness_is_allowed_but_warned():
    with pytest.warns(NegativeStiffnessWarning, match="eps \\+ epsD reaches"):
        ds = sg.bifurcation(PARAMS, [0.98], transient=5, record=4, noise=PerCycle(0.05), realisations=2)
    assert ds.sizes["realisation"] == 2
    assert Deterministic().prepare(np.ones((4, 2)), np.arange(2), 0, T)[1] is None
