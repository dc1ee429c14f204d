"""The minimum-action escape against closed forms that share no code with it: the overdamped double well
(``Delta W = 2 dV = 1/2``) at two resolutions and two horizons, the underdamped double well with noise on the
velocity only (``Delta W = 2 gamma dV``, a rank-deficient noise) at three dampings, the Maier-Stein system at
beta = 1 (gradient, two noises at once), per-cycle draws in the white-noise limit, the constant sample's
Gaussian tail; and the refusals. Slow: each system compiles its controlled RK4 and adjoint."""

import numpy as np
import pytest
import scipy.stats

import stochgear as sg
from stochgear.analysis.barriers import off_orbit_fraction
from stochgear.models.examples import double_well
from stochgear.noise.readings import ConstantSample, PerCycle, WhiteNoise
from tests.doc_blocks import blocks, run_block
from tests.test_escape_systems import MAIER_STEIN, UNDERDAMPED

pytestmark = pytest.mark.slow

WELL, SADDLE = [-1.0, 0.0], [0.0, 0.0]


def _white(target, steps=8):
    return sg.Run(noise=WhiteNoise(0.1, target=target), steps_per_period=steps)


@pytest.mark.parametrize("steps, periods", [(8, 32), (16, 32), (8, 60)])
def test_the_overdamped_double_wells_barrier_is_twice_its_potential_step(steps, periods):
    """dx = (x - x^3) dt + s dW: Delta W = 2 (V(0) - V(-1)) = 1/2, whatever the resolution and horizon."""
    ds = sg.escape(double_well(), run=_white("force", steps), start=WELL, target=SADDLE, periods=periods)
    assert ds.converged == 1 and float(ds.residual) < 1e-6
    assert float(ds.barrier) == pytest.approx(0.5, rel=0.01)
    assert float(ds.exponent) == pytest.approx(float(ds.barrier) / 0.1**2)
    # the path climbs from the well to the saddle, the time-reversed relaxation x' = -(x - x^3)
    path = ds.path.sel(coordinate="x").values
    assert path[0] == -1.0 and abs(path[-1]) < 1e-6 and np.all(np.diff(path) > -1e-9)


@pytest.mark.parametrize("gamma", [0.5, 1.0, 2.0])
def test_the_underdamped_double_well_with_noise_on_the_velocity_has_barrier_2_gamma_dV(gamma):
    """x' = v, v' = -gamma v + x - x^3 + s xi: the quasi-potential is 2 gamma H, so Delta W = gamma / 2."""
    model = sg.Model(UNDERDAMPED, params=(gamma, 0.0), constants=(), period=0.25, x0=WELL)
    ds = sg.escape(model, run=_white("force"), start=WELL, target=SADDLE, periods=160 if gamma < 1 else 80)
    assert ds.converged == 1
    assert float(ds.barrier) == pytest.approx(gamma / 2, rel=0.01)


def test_the_maier_stein_system_at_beta_1_has_the_gradient_barrier_under_two_noises():
    """beta = 1 is the gradient of V = x^4/4 - x^2/2 + y^2 (1 + x^2) / 2: Delta W = 2 dV = 1/2."""
    model = sg.Model(MAIER_STEIN, params=(1.0, 0.0, 0.0), constants=(), period=0.25, x0=WELL)
    run = sg.Run(noise=[WhiteNoise(0.1, target="fx"), WhiteNoise(0.1, target="fy")], steps_per_period=8)
    ds = sg.escape(model, run=run, start=WELL, target=SADDLE, periods=40)
    assert ds.converged == 1 and ds.noise.size == 2
    assert float(ds.barrier) == pytest.approx(0.5, rel=0.01)


def test_per_cycle_draws_on_a_short_interval_approach_the_white_noise_barrier():
    """A draw of variance sigma^2 held over dt adds sigma^2 dt^2 of variance, white noise of intensity^2
    sigma^2 dt: the per-cycle barrier times dt tends to the white one, 1/2."""
    dt = 0.25
    run = sg.Run(noise=PerCycle(0.1, target="force"), steps_per_period=8)
    ds = sg.escape(double_well(interval=dt), 0.0, run, parameter="force", start=WELL, target=SADDLE, periods=40)
    assert ds.converged == 1
    assert float(ds.barrier) * dt == pytest.approx(0.5, rel=0.01)


def test_the_constant_samples_barrier_and_off_orbit_fraction_are_its_gaussian_tail():
    ds = sg.escape(
        double_well(),
        0.1,
        sg.Run(noise=ConstantSample(0.05, target="force")),
        parameter="force",
        start=WELL,
        fold=0.3849,
    )
    assert float(ds.eta_star) == pytest.approx(0.2849) and float(ds.barrier) == pytest.approx(0.2849**2 / 2)
    sigmas = np.array([0.02, 0.05, 0.1, 0.2])
    tail = scipy.stats.truncnorm(-3, 3).sf(0.2849 / sigmas)
    np.testing.assert_allclose(off_orbit_fraction(0.2849, sigmas, 3.0), tail, rtol=1e-9, atol=1e-15)
    assert off_orbit_fraction(0.2849, 0.05, np.inf) == pytest.approx(scipy.stats.norm.sf(0.2849 / 0.05))


def test_a_stored_escape_reruns_bitwise_from_its_manifest():
    ds = sg.escape(double_well(), run=_white("force"), start=WELL, target=SADDLE, periods=24)
    again = sg.rerun(ds)
    assert again.bitwise, str(again.comparison)


def test_bad_inputs_are_refused_before_any_work():
    model, run = double_well(), _white("force")
    with pytest.raises(ValueError, match="run.noise is needed"):
        sg.escape(model, run=sg.Run(), start=WELL, target=SADDLE)
    with pytest.raises(ValueError, match="target is start"):
        sg.escape(model, run=run, start=WELL, target=WELL)
    with pytest.raises(ValueError, match=r"start must be .* of shape \(2,\)"):
        sg.escape(model, run=run, start=[1.0], target=SADDLE)
    with pytest.raises(ValueError, match="periods must be an integer >= 1"):
        sg.escape(model, run=run, start=WELL, target=SADDLE, periods=0)
    with pytest.raises(ValueError, match="fold="):
        sg.escape(model, run=sg.Run(noise=ConstantSample(0.1, target="force")), start=WELL)
    stable = sg.periodic_orbit(model, 0.0, parameter="force", transient=20)
    with pytest.raises(ValueError, match="target must be the saddle-type orbit"):
        sg.escape(model, 0.0, run, parameter="force", start=WELL, target=stable)


def test_the_guides_example_prints_the_barrier_it_states():
    (name, code), *_ = [(n, c) for n, c in blocks(marker="sg.escape(") if n.startswith("docs/guide/escape.md")]
    run_block(code, name)


def test_the_gears_white_noise_barrier_is_resolution_free_and_vanishes_at_the_upper_fold():
    """The study's section at eps = 0.35: the white barrier at two horizons and two resolutions within 1 %,
    falling towards zero across the band as the quiet orbit's fold nears; the constant sample's fold is the
    continuation's and its predicted share off the orbit the truncated tail."""
    from stochgear.paper.escape_study import escape_section

    result = escape_section(sg.GearParams())
    values = [r["barrier"] for r in result.checks]
    assert np.ptp(values) < 0.01 * np.mean(values)
    band = np.array([b for _, b in result.band])
    assert np.all(np.diff(band) < 0) and band[-1] < 0.02 * band[0]
    assert 0.41 < result.fold < 0.43
    eta = float(result.barriers["constant"].eta_star)
    assert eta == pytest.approx(result.fold - 0.35)
    assert "| 0.06 | " in result.report and "## Why and how fast noise" in result.report
