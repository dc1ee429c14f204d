"""The small-noise linear response of periodic orbits against closed forms that share no code with it: the
Ornstein-Uhlenbeck process (white and coloured drive, per-cycle and per-run draws), geometric noise on a
linear rate, the damped oscillator under additive noise; the truncated normal's moments by quadrature; the
gear's monodromy along the linearisation against the engine's variational columns on an orbit that loses
contact; and the refusals. All but the kernel-free checks are in the slow set: the test systems compile
kernels of their own, and the gear's orbits and diagrams take seconds each."""

import math

import numpy as np
import pytest
from numba import njit
from scipy.integrate import quad

import solvers
import stochgear as sg
from solvers.periodic import ArcSteps
from stochgear.analysis.linearisation import OrbitFields, linearise, truncated_moments
from stochgear.analysis.small_noise import level_sigma, linear_response, section_ellipse
from stochgear.noise.readings import Coloured, ConstantSample, PerCycle, WhiteNoise
from tests.conftest import LINEAR

TAU = 0.7  # x' = -x / TAU + c: an OU process in x when c is white
UNTRUNCATED = float("inf")


def _ou_model():
    return sg.Model(LINEAR, params=(-1.0 / TAU, 0.5), constants=(), period=2.0 * np.pi, x0=(0.3,))


def _variance(ds, reading=0):
    return float(ds.covariance.isel(reading=reading, time=0).values[0, 0])


@pytest.mark.parametrize("truncate", [1.0, 2.0, 3.0])
def test_the_truncated_normal_moments_match_quadrature(truncate):
    mass = quad(lambda x: math.exp(-0.5 * x * x), -truncate, truncate)[0]
    m2 = quad(lambda x: x * x * math.exp(-0.5 * x * x), -truncate, truncate)[0] / mass
    m4 = quad(lambda x: x**4 * math.exp(-0.5 * x * x), -truncate, truncate)[0] / mass
    assert truncated_moments(truncate) == pytest.approx((m2, m4), rel=1e-12)
    assert truncated_moments(UNTRUNCATED) == (1.0, 3.0)


@pytest.mark.slow  # the test systems' shooting and linearisation kernels of their own
def test_each_reading_of_a_noise_on_an_ou_process_matches_its_closed_form():
    model, s = _ou_model(), 0.2
    run = lambda noise: sg.Run(noise=noise)  # noqa: E731
    white = linear_response(model, 0.5, run(WhiteNoise(s, target="c")), parameter="c")
    assert _variance(white) == pytest.approx(s**2 * TAU / 2, rel=1e-8)  # the OU variance s^2 tau / 2
    # geometric: d' = -d / tau + x* s xi, x* = c tau
    rate = linear_response(model, 0.5, run(WhiteNoise(s, target="lam")), parameter="c")
    assert _variance(rate) == pytest.approx(s**2 * (0.5 * TAU) ** 2 * TAU / 2, rel=1e-8)
    # an OU drive of correlation time b: var x = s^2 a^2 b / (a + b), a = TAU
    b = 1.3
    coloured = linear_response(model, 0.5, run(Coloured(s, b, target="c")), parameter="c")
    assert _variance(coloured) == pytest.approx(s**2 * TAU**2 * b / (TAU + b), rel=1e-8)
    # a fresh draw each period T: x_{k+1} = m x_k + (1 - m) tau eta_k, m = exp(-T / tau)
    m = math.exp(-2.0 * np.pi / TAU)
    per_cycle = linear_response(model, 0.5, run(PerCycle(s, truncate=UNTRUNCATED, target="c")), parameter="c")
    assert _variance(per_cycle) == pytest.approx((1 - m) ** 2 * TAU**2 * s**2 / (1 - m * m), rel=1e-8)
    # one draw per run moves the fixed point c tau by tau eta; the truncation's variance scales it
    for truncate in (UNTRUNCATED, 3.0):
        constant = linear_response(model, 0.5, run(ConstantSample(s, truncate=truncate, target="c")), parameter="c")
        assert _variance(constant) == pytest.approx(truncated_moments(truncate)[0] * (s * TAU) ** 2, rel=1e-6)
        assert abs(float(constant.mean_shift.isel(reading=0, time=0, state=0))) < 1e-6  # linear in c: no mean shift
    # several at once: the parts add; the total has no one sigma per unit
    both = linear_response(model, 0.5, run([WhiteNoise(s, target="c"), WhiteNoise(s, target="lam")]), parameter="c")
    assert list(both.reading.values) == ["WhiteNoise@c", "WhiteNoise@lam", "total"]
    assert _variance(both, 2) == pytest.approx(_variance(white) + _variance(rate), rel=1e-10)
    assert np.all(np.isnan(both.sd_per_sigma.sel(reading="total")))


@njit(inline="always")
def _oscillator_terms(t, q):
    return (math.cos(q[0] * t),)


@njit(inline="always")
def _oscillator_drift(t, tt, q, P, X, D, j):
    # x'' + 2 z w x' + w^2 x = F cos(W t) + f
    w, z = P[0, j], P[1, j]
    D[0, j] = X[1, j]
    D[1, j] = -w * w * X[0, j] - 2.0 * z * w * X[1, j] + P[2, j] * tt[0] + P[3, j]


@njit(inline="always")
def _oscillator_jacobian(t, tt, q, P, X, J, j):
    w, z = P[0, j], P[1, j]
    J[0, 1, j] = 1.0
    J[1, 0, j] = -w * w
    J[1, 1, j] = -2.0 * z * w


@njit(inline="always")
def _oscillator_direction(t, tt, q, P, X, G, j, k):
    # w: parametric (the stiffness w^2 and the damping 2 z w), F: the forcing, f: additive
    w, z = P[0, j], P[1, j]
    G[0, j] = 0.0
    if k == 0:
        G[1, j] = -2.0 * w * X[0, j] - 2.0 * z * X[1, j]
    else:
        G[1, j] = tt[0] if k == 2 else (1.0 if k == 3 else 0.0)


@njit(inline="always")
def _oscillator_direction_jvp(t, tt, q, P, X, V, out, j, k):
    out[0, j] = 0.0
    out[1, j] = -2.0 * P[0, j] * V[0, j] - 2.0 * P[1, j] * V[1, j] if k == 0 else 0.0


FORCED = solvers.System(
    name="test-forced-oscillator",
    state_names=("x", "v"),
    param_names=("w", "z", "F", "f"),
    constant_names=("W",),
    drift=_oscillator_drift,
    time_terms=_oscillator_terms,
    jacobian=_oscillator_jacobian,
    noise_direction=_oscillator_direction,
    noise_direction_jvp=_oscillator_direction_jvp,
)


@pytest.mark.slow  # the test systems' shooting and linearisation kernels of their own
def test_the_forced_damped_oscillator_under_additive_noise_has_its_stationary_covariance():
    w, z, W, s = 1.3, 0.15, 0.8, 0.05
    model = sg.Model(FORCED, params=(w, z, 0.4, 0.0), constants=(W,), period=2 * np.pi / W, x0=(0.0, 0.0))
    ds = linear_response(model, 0.0, sg.Run(noise=WhiteNoise(s, target="f")), parameter="f", points=64)
    C = ds.covariance.isel(reading=0).values  # (time, 2, 2): stationary, whatever the forcing
    expected = np.diag([s**2 / (4 * z * w**3), s**2 / (4 * z * w)])
    np.testing.assert_allclose(C, np.broadcast_to(expected, C.shape), rtol=1e-7, atol=1e-12)
    # the section ellipses: k-sigma around the section point, with the axes of the covariance
    ellipse = section_ellipse(ds.isel(reading=0), ("x", "v"))
    centre = ds.orbit.isel(time=0).values
    radii = np.sqrt(np.diag(expected))
    for k, curve in zip((1, 2, 3), ellipse):
        np.testing.assert_allclose(np.sum(((curve - centre) / (k * radii)) ** 2, axis=1), 1.0, rtol=1e-6)
    # the band of x reaches a level L at sigma = min |x* - L| / (3 sd per sigma)
    level = float(ds.orbit.sel(state="x").max()) + 0.1
    sd = ds.sd_per_sigma.isel(reading=0).sel(state="x").values
    expected_sigma = np.min((level - ds.orbit.sel(state="x").values) / (3 * sd))
    assert level_sigma(ds.isel(reading=0), "x", level) == pytest.approx(expected_sigma)
    assert level_sigma(ds.isel(reading=0), "x", 0.0) == 0.0  # the orbit itself crosses 0


@pytest.mark.slow  # the gear's orbits and diagrams: seconds each, kept out of the fast set
def test_the_gear_linearisation_through_contact_loss_has_the_engines_monodromy():
    """At eps = 0.45 the quiet orbit loses contact every period: the Jacobian jumps, the vector field does
    not (no saltation), and the monodromy integrated through the kinks is the engine's variational one."""
    params = sg.GearParams()
    orbit = sg.periodic_orbit(params, 0.45)
    problem = sg.core.problem.build_problem(params, [0.45])
    fields = OrbitFields(problem.system, problem.params[:, 0], problem.constants, 0)
    lin = linearise(fields, orbit.x, 0.0, problem.period, 1, 64, (1e-10, 1e-12))
    assert np.min(lin.state[:, 8]) < params.b < np.max(lin.state[:, 8])  # x9 crosses the backlash
    np.testing.assert_allclose(lin.monodromy, orbit.monodromy, atol=2e-6 * np.abs(orbit.monodromy).max())
    np.testing.assert_allclose(lin.b[-1], orbit.d_parameter, atol=2e-6 * np.abs(orbit.d_parameter).max())


@pytest.mark.slow  # the test systems' shooting and linearisation kernels of their own
def test_bad_inputs_are_refused_before_any_integration():
    model = _ou_model()
    with pytest.raises(ValueError, match="run.noise is needed"):
        linear_response(model, 0.5, sg.Run(), parameter="c")
    unstable = sg.Model(LINEAR, params=(0.4, 0.5), constants=(), period=2.0 * np.pi, x0=(-1.25,))
    with pytest.raises(ValueError, match="the orbit is unstable"):
        linear_response(unstable, 0.5, sg.Run(noise=WhiteNoise(0.1, target="c")), parameter="c", transient=0)
    neutral = sg.Model(LINEAR, params=(-1e-9, 0.0), constants=(), period=2.0 * np.pi, x0=(0.0,))
    with pytest.raises(ValueError, match="within 1e-06 of the unit circle"):
        linear_response(neutral, 0.0, sg.Run(noise=WhiteNoise(0.1, target="c")), parameter="c", transient=0)
    with pytest.raises(ValueError, match="points must be an integer >= 8"):
        linear_response(model, 0.5, sg.Run(noise=WhiteNoise(0.1, target="c")), parameter="c", points=4)
    with pytest.raises(ValueError, match="orbit must be a solvers.periodic.Orbit"):
        linear_response(model, 0.5, sg.Run(noise=WhiteNoise(0.1, target="c")), parameter="c", orbit="x")


@pytest.mark.slow  # the test systems' shooting and linearisation kernels of their own
def test_a_stored_prediction_reruns_bitwise_from_its_manifest():
    ds = linear_response(_ou_model(), 0.5, sg.Run(noise=PerCycle(0.2, target="c")), parameter="c", points=16)
    again = sg.rerun(ds)
    assert again.bitwise, str(again.comparison)


@pytest.mark.slow  # the test systems' shooting and linearisation kernels of their own
def test_along_a_branch_the_prediction_grows_as_the_multiplier_nears_the_unit_circle_and_stops_past_it():
    """x' = lam x + c under white noise on c: var = s^2 / (2 |lam|), multiplier exp(lam T); past lam = 0 the
    fixed point is unstable and the cases are NaN."""
    s, T = 0.1, 2.0 * np.pi
    model = sg.Model(LINEAR, params=(-1.0, 0.5), constants=(), period=T, x0=(0.5,))
    lam = np.array([-2.0, -1.0, -0.5, -0.1, -0.02, 0.05, 0.1])
    along = sg.analysis.small_noise.linear_response_along(
        model, lam, sg.Run(noise=WhiteNoise(s, target="c")), parameter="lam", points=16, transient=0
    )
    stable = lam < 0
    np.testing.assert_allclose(along.spread_per_sigma.values[stable, 0], np.sqrt(1 / (2 * -lam[stable])), rtol=1e-7)
    np.testing.assert_allclose(along.largest_multiplier.values[stable], np.exp(lam[stable] * T), rtol=1e-6, atol=1e-9)
    assert np.all(np.isnan(along.poincare_spread.values[~stable]))
    np.testing.assert_allclose(along.section.values[stable, 0], -0.5 / lam[stable], rtol=1e-8)


@pytest.mark.slow  # the test systems' shooting and linearisation kernels of their own
def test_an_orbit_taken_from_a_continuation_point_gives_the_closed_form_spread():
    """x' = lam x + c continued in lam: each point's orbit, re-shot from the stored fixed point, is the
    fixed point -c / lam, and its white-noise variance is s^2 / (2 |lam|)."""
    s, T = 0.1, 2.0 * np.pi
    model = sg.Model(LINEAR, params=(-1.0, 0.5), constants=(), period=T, x0=(0.5,))
    cont = sg.continuation(model, (-2.0, -0.2), parameter="lam", max_period=1, steps=ArcSteps(ds_max=0.2), transient=0)
    run = sg.Run(noise=WhiteNoise(s, target="c"))
    for point in (0, cont.sizes["point"] // 2, cont.sizes["point"] - 1):
        lam = float(cont.lam[point])
        orbit = sg.continued_orbit(model, cont, point)
        assert orbit.p == lam and orbit.k == 1
        np.testing.assert_allclose(orbit.x, [-0.5 / lam], rtol=1e-9)
        ds = linear_response(model, run=run, parameter="lam", orbit=orbit, points=16)
        np.testing.assert_allclose(float(ds.sd_per_sigma[0, 0, 0]), math.sqrt(1 / (2 * -lam)), rtol=1e-7)
    with pytest.raises(ValueError, match="continued must be a stochgear.continuation result"):
        sg.continued_orbit(model, ds, 0)
    with pytest.raises(ValueError, match="point"):
        sg.continued_orbit(model, cont, cont.sizes["point"])


def test_early_warning_finds_where_a_cloud_leaves_the_prediction_for_good():
    import xarray as xr

    grid = np.linspace(0.0, 1.0, 11)
    predicted = np.full(grid.size, 0.01)
    predicted[-2:] = np.nan  # the branch ends at 0.8
    along = xr.Dataset(
        {"poincare_spread": (("eps", "reading"), predicted[:, None])}, coords={"eps": grid, "reading": ["x"]}
    )
    clean = xr.Dataset({"poincare": (("eps", "realisation", "sample"), np.zeros((grid.size, 1, 1)))}, {"eps": grid})
    factor = np.ones(grid.size)
    factor[3] = 1.5  # a single excursion, back within 20 % after it
    factor[6:] = [1.3, 1.6, 2.0, 3.0, 3.0]  # off for good from 0.6
    rng = np.random.default_rng(1)
    cloud = rng.choice([-1.0, 1.0], size=(grid.size, 50, 4)) * (0.01 * factor)[:, None, None]  # RMS = 0.01 f
    noisy = xr.Dataset({"poincare": (("eps", "realisation", "sample"), cloud)}, {"eps": grid})
    found = sg.analysis.small_noise.early_warning(along, clean, noisy)
    np.testing.assert_allclose(found["ratio"][:9], factor[:9])
    assert found["departure"] == pytest.approx(0.6) and found["end"] == pytest.approx(0.8)
    assert found["ahead"] == pytest.approx(0.2)


@pytest.mark.slow  # the gear's orbits and diagrams: seconds each, kept out of the fast set
def test_the_studys_section_puts_the_prediction_beside_the_diagrams_spread():
    from stochgear.paper.small_noise_study import small_noise_section

    params = sg.GearParams()
    eps = np.round(np.linspace(0.0, 0.6, 121), 4)  # the quiet branch and the jump near 0.36
    diagram = sg.bifurcation(params, eps, transient=300, record=4)
    run = sg.Run(noise=ConstantSample(0.01, target="eps"), realisations=64, seed=4)
    noisy = {0.01: sg.bifurcation(params, eps, run, transient=300, record=4)}
    result = small_noise_section(params, diagram, noisy)
    (row,) = result.rows
    assert row["measured"] / row["predicted"] == pytest.approx(1.0, abs=0.25)  # 64 draws: about 9 % error
    # the cloud leaves the quiet orbit at the jump, ahead of the branch's end near the upper fold
    assert row["departure"] < row["end"] and 0.3 < row["departure"] < 0.45
    assert "| 0.01 |" in result.report and "Predicted contact loss at eps = 0.2" in result.report
