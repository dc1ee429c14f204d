"""The minimum-action escape against closed forms that share no code with it: the overdamped double well
(``Delta W = 2 dV = 1/2``) at two resolutions and two horizons, the underdamped double well with noise on the
velocity only (``Delta W = 2 gamma dV``, a rank-deficient noise) at three dampings, the Maier-Stein system at
beta = 1 (gradient, two noises at once), the rocked double well against its logarithmic susceptibility, per-cycle
draws in the white-noise limit, the constant sample's
Gaussian tail; and the refusals. Slow: each system compiles its controlled RK4 and adjoint."""

import math

import numpy as np
import pytest
import scipy.special
import scipy.stats

import stochgear as sg
from solvers.periodic import shoot
from stochgear.analysis.barriers import off_orbit_fraction
from stochgear.analysis.basin import basins
from stochgear.analysis.orbits import period_map
from stochgear.analysis.transitions import arrhenius_fit, switching
from stochgear.models.examples import double_well
from stochgear.noise.readings import ConstantSample, PerCycle, WhiteNoise
from tests.doc_blocks import blocks, run_block
from tests.test_escape_systems import CUBIC_WELL, MAIER_STEIN, ROCKED, ROTATED_CUBIC, UNDERDAMPED, UNDERDAMPED_CUBIC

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


def test_the_overdamped_cubic_well_whose_far_side_runs_away_has_barrier_2_dV():
    """x' = -x + x^2 + s xi: past the saddle at 1 the drift throws a trial path to infinity in finite time; such
    a trial is a step to shorten, and the solve converges on Delta W = 2 (V(1) - V(0)) = 1/3."""
    model = sg.Model(CUBIC_WELL, params=(0.0,), constants=(), period=0.25, x0=[0.0])
    ds = sg.escape(model, run=_white("force"), start=[0.0], target=[1.0], periods=80)
    assert ds.converged == 1, ds.attrs["message"]
    assert float(ds.barrier) == pytest.approx(1 / 3, rel=0.01)
    assert ds.sizes["shift"] == 1  # an autonomous system: no retiming by default


@pytest.mark.parametrize("gamma", [0.5, 1.0, 2.0])
def test_the_underdamped_cubic_well_has_barrier_2_gamma_dV(gamma):
    """x' = v, v' = -gamma v - x + x^2 + s xi, noise on the velocity only: Delta W = 2 gamma dV = gamma / 3."""
    model = sg.Model(UNDERDAMPED_CUBIC, params=(gamma, 0.0), constants=(), period=0.25, x0=[0.0, 0.0])
    ds = sg.escape(model, run=_white("force"), start=[0.0, 0.0], target=[1.0, 0.0], periods=160 if gamma < 1 else 80)
    assert ds.converged == 1, ds.attrs["message"]
    assert float(ds.barrier) == pytest.approx(gamma / 3, rel=0.01)


@pytest.mark.parametrize("alpha", [0.0, 1.0, 3.0])
def test_a_gradient_field_plus_an_orthogonal_rotation_keeps_the_gradient_barrier(alpha):
    """b = -grad V + alpha J grad V with (J grad V) . grad V = 0: the quasi-potential is 2 V for every alpha, so
    Delta W = 2 (V(1, 0) - V(0, 0)) = 1/3, though the escape path spirals out of the focus for alpha > 0."""
    model = sg.Model(ROTATED_CUBIC, params=(alpha, 0.0, 0.0), constants=(), period=0.25, x0=[0.0, 0.0])
    run = sg.Run(noise=[WhiteNoise(0.1, target="fx"), WhiteNoise(0.1, target="fy")], steps_per_period=8)
    ds = sg.escape(model, run=run, start=[0.0, 0.0], target=[1.0, 0.0], periods=80)
    assert ds.converged == 1, ds.attrs["message"]
    assert float(ds.barrier) == pytest.approx(1 / 3, rel=0.01)
    y = ds.path.sel(coordinate="y").values
    assert (np.max(np.abs(y)) > 0.05) == (alpha > 0)  # off the axis only when the field turns


def test_the_descent_backs_off_from_a_trial_past_a_cliff_where_scipys_l_bfgs_b_stops():
    """f = sum(e^x - 2 x), undefined (inf) past x = 0.8 in any entry: the minimum ln 2 lies just before the cliff.
    From the flat side the quasi-Newton steps overshoot into it; L-BFGS-B then reports convergence where it
    stands, far from the minimum (the escape's failure on a well whose far side runs away), and the descent
    shortens the step instead."""
    from scipy.optimize import minimize

    from stochgear.analysis.descent import descend

    def f(x):
        if np.any(x >= 0.8):
            return np.inf, np.zeros_like(x)
        return float(np.sum(np.exp(x) - 2 * x)), np.exp(x) - 2

    start = np.array([-5.0, -4.0, -6.0])
    x, converged, message = descend(f, start)
    assert converged and "converged" in message
    np.testing.assert_allclose(x, math.log(2.0), atol=1e-4)
    stuck = minimize(f, start, jac=True, method="L-BFGS-B")
    assert stuck.success and np.max(np.abs(stuck.x - math.log(2.0))) > 1.0  # the failure the descent mends


def test_the_maier_stein_system_at_beta_1_has_the_gradient_barrier_under_two_noises():
    """beta = 1 is the gradient of V = x^4/4 - x^2/2 + y^2 (1 + x^2) / 2: Delta W = 2 dV = 1/2."""
    model = sg.Model(MAIER_STEIN, params=(1.0, 0.0, 0.0), constants=(), period=0.25, x0=WELL)
    run = sg.Run(noise=[WhiteNoise(0.1, target="fx"), WhiteNoise(0.1, target="fy")], steps_per_period=8)
    ds = sg.escape(model, run=run, start=WELL, target=SADDLE, periods=40)
    assert ds.converged == 1 and ds.noise.size == 2
    assert float(ds.barrier) == pytest.approx(0.5, rel=0.01)


@pytest.mark.parametrize("beta", [3.0, 10.0])
def test_the_non_gradient_maier_stein_path_stays_on_the_axis_below_beta_4_and_leaves_it_above(beta):
    """Maier and Stein: while beta < 4 the least-action path is the x axis (y = 0 is invariant and the drift
    on it the gradient one), so Delta W = 1/2 whatever beta; above 4 the path bows off the axis and the
    barrier is lower. Started off the axis (a guess pushing y), the path returns to it at beta = 3 and leaves
    it at beta = 10."""
    model = sg.Model(MAIER_STEIN, params=(beta, 0.0, 0.0), constants=(), period=0.25, x0=WELL)
    run = sg.Run(noise=[WhiteNoise(0.1, target="fx"), WhiteNoise(0.1, target="fy")], steps_per_period=8)
    steps = 40 * 8
    guess = np.zeros((steps, 2))
    guess[:, 1] = 0.5 * np.sin(np.pi * np.arange(steps) / steps)
    ds = sg.escape(model, run=run, start=WELL, target=SADDLE, periods=40, guess=guess, shifts=0)
    off_axis = float(np.abs(ds.path.sel(coordinate="y")).max())
    assert ds.converged == 1
    if beta < 4:
        assert float(ds.barrier) == pytest.approx(0.5, rel=0.01) and off_axis < 1e-3
    else:
        assert float(ds.barrier) < 0.45 and off_axis > 0.1


def _well(kind, interval):
    """The overdamped double well or the underdamped one (gamma = 1), sampled every ``interval``, and the name
    of its second coordinate."""
    if kind == "overdamped":
        return double_well(interval=interval), "y"
    return sg.Model(UNDERDAMPED, params=(1.0, 0.0), constants=(), period=interval, x0=WELL), "v"


@pytest.mark.parametrize("kind", ["overdamped", "underdamped"])
def test_the_barrier_is_the_arrhenius_slope_of_the_measured_switching(kind):
    """switching's mean residence in a well at s = 0.3, 0.35, 0.4 (100 paths, 4000 time units each), fitted to
    log tau = log C + Delta / s^2: the escape's barrier (1/2 for both wells, gamma = 1) lies in the fit's 95 %
    interval. The overdamped well's exact slope over these s is 0.4965 (its mean first-passage integral)."""
    model, second = _well(kind, 0.25)
    settle = sg.Settle(transient=160, record=8, max_period=4)
    wells = basins(model, x=("x", np.linspace(-2, 2, 8)), y=(second, [-1.0, 1.0]), settle=settle)
    sigmas = (0.3, 0.35, 0.4)
    sw = switching(
        _well(kind, 0.01)[0],
        run=sg.Run(realisations=100, seed=7, method="em", steps_per_period=2),
        attractors=wells,
        start=0,
        noises=[WhiteNoise(s, target="force") for s in sigmas],
        periods=400_000,
        radius=0.2,
    ).isel(attractor=0)
    fit = arrhenius_fit(sigmas, sw.mean_residence, sw.mean_residence_ci_low, sw.mean_residence_ci_high)
    ds = sg.escape(model, run=_white("force"), start=WELL, target=SADDLE, periods=80)
    assert ds.converged == 1 and float(ds.barrier) == pytest.approx(0.5, rel=0.01)
    assert abs(fit["barrier"] - float(ds.barrier)) <= 1.96 * fit["barrier_stderr"], (fit, float(ds.barrier))
    assert fit["barrier_stderr"] < 0.1 * float(ds.barrier), fit  # an interval narrow enough to tell


def _rocked_barrier(amplitude, shifts):
    """The rocked well's escape over 4 forcing periods (omega = 1) between its stable and saddle orbits."""
    model = sg.Model(ROCKED, params=(amplitude, 0.0), constants=(1.0,), period=2 * math.pi, x0=WELL[:1])
    stable = sg.periodic_orbit(model, amplitude, parameter="amplitude", transient=20)
    # the saddle orbit of x' = x + A cos t is -A (cos t - sin t) / 2: Newton from its value at t = 0
    saddle = shoot(period_map(model, parameter="amplitude"), [-amplitude / 2], amplitude)
    run = sg.Run(noise=WhiteNoise(0.1, target="force"), steps_per_period=64)
    return sg.escape(
        model, amplitude, run, parameter="amplitude", start=stable, target=saddle, periods=4, shifts=shifts
    )


def test_the_rocked_double_wells_barrier_falls_by_its_logarithmic_susceptibility():
    """x' = x - x^3 + A cos(t) + s xi. To first order in A the barrier is 1/2 - A |chi|, chi the Fourier
    transform of the unforced escape's noise history u0 = 2 x0', x0 = -(1 + e^(2t))^(-1/2):
    chi(omega) = Gamma(1 + i omega / 2) Gamma(1 / 2 - i omega / 2) / Gamma(3 / 2), |chi(1)| = 1.0431. The
    least action is at the best crossing phase, which the shifted timings find."""
    chi = abs(scipy.special.gamma(1 + 0.5j) * scipy.special.gamma(0.5 - 0.5j) / scipy.special.gamma(1.5))
    amplitude = 0.01
    unforced, forced = _rocked_barrier(0.0, 0), _rocked_barrier(amplitude, 4)
    assert unforced.converged == 1 and forced.converged == 1
    assert float(unforced.barrier) == pytest.approx(0.5, rel=0.01)
    assert float(forced.barrier) == pytest.approx(0.5 - amplitude * chi, rel=0.01)
    drop = (float(unforced.barrier) - float(forced.barrier)) / amplitude
    assert drop == pytest.approx(chi, rel=0.01)
    assert forced.trial_action.size == 5 and float(forced.barrier) == float(forced.trial_action.min())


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


def test_a_warm_start_from_a_shorter_horizon_keeps_its_barrier_and_reruns_bitwise():
    """The 24-period path, rested a further 8 periods on the well and 2x finer, starts the 32-period escape at
    its answer: the same barrier (1/2) in fewer evaluations; the manifest's record of the guess reruns it."""
    short = sg.escape(double_well(), run=_white("force"), start=WELL, target=SADDLE, periods=24)
    cold = sg.escape(double_well(), run=_white("force", 16), start=WELL, target=SADDLE, periods=32, shifts=0)
    warm = sg.escape(
        double_well(), run=_white("force", 16), start=WELL, target=SADDLE, periods=32, shifts=0, guess=short
    )
    assert warm.converged == 1 and float(warm.barrier) == pytest.approx(float(cold.barrier), rel=1e-3)
    assert int(warm.iterations) < int(cold.iterations)
    assert sg.rerun(warm).bitwise
    with pytest.raises(ValueError, match=r"guess must be a finite noise history of shape \(steps, 1\)"):
        sg.escape(double_well(), run=_white("force"), start=WELL, target=SADDLE, guess=np.zeros((4, 3)))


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


def test_the_gears_barriers_are_resolution_free_and_the_white_one_vanishes_at_the_upper_fold():
    """The study's section at eps = 0.35: each reading's barrier at two horizons and two resolutions within 2 %
    (white within 1 %), the white one falling towards zero across the band as the quiet orbit's fold nears;
    the per-cycle path ends near the saddle and reruns bitwise from its manifest (the saddle's monodromy
    kept); the constant sample's fold is the continuation's."""
    from stochgear.paper.escape_study import escape_section

    result = escape_section(sg.GearParams())
    for name in ("white (matched)", "coloured", "per-cycle"):
        rows = [r for r in result.checks if r["reading"] == name]
        values = np.array([r["barrier"] for r in rows])
        assert len(rows) == 4 and all(r["converged"] for r in rows), rows
        assert np.ptp(values) < (0.01 if name.startswith("white") else 0.02) * np.mean(values), (name, values)
    band = np.array([b for _, b in result.band])
    assert np.all(np.diff(band) < 0) and band[-1] < 0.02 * band[0]
    per_cycle = result.barriers["per-cycle"]
    assert float(per_cycle.end_distance) < 0.02 and sg.rerun(per_cycle).bitwise
    assert 0.41 < result.fold < 0.43
    eta = float(result.barriers["constant"].eta_star)
    assert eta == pytest.approx(result.fold - 0.35)
    assert "| 0.06 | " in result.report and "## Why and how fast noise" in result.report
