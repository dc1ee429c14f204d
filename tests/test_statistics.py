"""Streamed moments and densities, P/D-bifurcation, critical eps and the gear indicators.

References: numpy on stored trajectories of the same run, closed forms (OU, GBM,
the pitchfork's stationary law), scipy's gaussian_kde, deterministic runs at
the drawn amplitudes.
"""

import numpy as np
import pytest
from scipy import stats as sps

import solvers
import stochgear
from stochgear.analysis import statistics as st
from stochgear.analysis.indicators import stationary_statistics
from stochgear.analysis.readouts import critical_eps, d_bifurcations, diagram_indicators, p_bifurcations, psd
from stochgear.noise.readings import ConstantSample, WhiteNoise

from conftest import LINEAR, PITCHFORK


def _moments_numpy(y, axis=-1):
    m = y.mean(axis=axis, keepdims=True)
    d = y - m
    v = (d**2).mean(axis=axis)
    return np.stack([m.squeeze(axis), v, (d**3).mean(axis=axis) / v**1.5, (d**4).mean(axis=axis) / v**2])


def test_streamed_statistics_equal_those_of_the_stored_trajectory():
    """Moments, extremes, histogram, joint histogram and gear indicators against numpy on the same paths."""
    params = stochgear.GearParams()
    eps, R, tr, per = [0.2, 0.7], 3, 20, 30
    noise = WhiteNoise(0.02, target="eps")
    run = stochgear.Run(noise=noise, realisations=R, seed=5, steps_per_period=256)
    ds = stationary_statistics(
        params,
        eps,
        run,
        averaging=stochgear.Averaging(transient=tr, periods=per),
        density=stochgear.Density(range=(0.8, 1.25), bins=90),
        joint=stochgear.Joint(range=((0.8, 1.25), (-0.2, 0.2)), bins=30),
    )
    sim = stochgear.simulate(params, eps, run, transient=tr, periods=per)
    stride = ds.attrs["stride"]  # the statistics count every stride-th step: 64 points per period
    assert stride == 4
    x = sim.x.values[:, :, ::stride]  # (eps, R, time, state)
    x9, x10 = x[..., 8], x[..., 9]
    t = sim.time.values[::stride]
    k55 = 1.0 - np.asarray(eps)[:, None, None] * np.cos(params.w * t)
    f = np.maximum(x9 - params.b, 0) + np.minimum(x9 + params.b, 0)
    force = k55 * f + 2 * params.z55 * x10
    for name, y in (("x9", x9), ("x10", x10), ("mesh_force", force)):
        got = ds.moment.sel(quantity=name).values  # (eps, R, statistic)
        np.testing.assert_allclose(got, np.moveaxis(_moments_numpy(y), 0, -1), rtol=1e-10, atol=1e-13)
        # (the kernel's force differs from numpy's in the last bits: fused multiply-adds)
        np.testing.assert_allclose(ds.minimum.sel(quantity=name).values, y.min(axis=-1), rtol=1e-12, atol=1e-16)
        np.testing.assert_allclose(ds.maximum.sel(quantity=name).values, y.max(axis=-1), rtol=1e-12, atol=1e-16)
    edges = np.linspace(0.8, 1.25, 91)
    h9, h10 = x9, x10
    counts = np.apply_along_axis(lambda v: np.histogram(v, edges)[0], -1, h9)
    np.testing.assert_array_equal(ds.counts.values[..., 1:-1], counts)
    np.testing.assert_allclose(
        ds.density.values, counts.mean(axis=1) / (h9.shape[-1] * (edges[1] - edges[0])), rtol=1e-12
    )
    joint = np.array(
        [np.histogram2d(h9[e].ravel(), h10[e].ravel(), [edges[::3], np.linspace(-0.2, 0.2, 31)])[0] for e in range(2)]
    )
    area = (edges[3] - edges[0]) * (0.4 / 30)
    np.testing.assert_allclose(ds.joint_density.values, joint / (R * h9.shape[-1] * area), rtol=1e-12)
    # gear indicators, computed directly
    drive, apart, back = (x9 >= params.b).mean(-1), (np.abs(x9) < params.b).mean(-1), (x9 < -params.b).mean(-1)
    np.testing.assert_allclose(ds.contact_fraction.values, np.stack([drive, apart, back], -1), atol=1e-15)
    np.testing.assert_allclose(ds.contact_loss_fraction.values, apart, atol=1e-15)
    np.testing.assert_allclose(ds.dynamic_load_factor.values, force.max(-1) / force.mean(-1), rtol=1e-10)
    np.testing.assert_allclose(ds.rms_dte.values, x9.std(axis=-1), rtol=1e-9)
    expected = np.where(apart == 0, "no impact", np.where(back > 0, "double-sided impact", "single-sided impact"))
    np.testing.assert_array_equal(ds.impact_regime.values, expected)
    assert set(ds.impact_regime.values[1]) == {"single-sided impact"}  # eps 0.7 loses contact


def test_binned_kernel_density_matches_scipy_gaussian_kde():
    rng = np.random.default_rng(3)
    y = np.concatenate([rng.normal(-1, 0.4, 20000), rng.normal(1.2, 0.3, 10000)])
    edges = np.linspace(-4, 4, 801)
    counts = np.concatenate([[0], np.histogram(y, edges)[0], [0]])
    dens, outside = st.density_from_counts(counts, edges)
    kde = st.kernel_density(dens, edges[1] - edges[0], 0.15)
    centres = 0.5 * (edges[1:] + edges[:-1])
    ref = sps.gaussian_kde(y, bw_method=0.15 / y.std(ddof=1))(centres)
    assert outside == 0
    assert np.max(np.abs(kde - ref)) < 2e-3 * ref.max()
    assert st.count_modes(kde)[0] == 2


@pytest.mark.parametrize("mu, modes", [(0.0, 1), (0.9, 1), (1.2, 2), (2.0, 2)])
def test_mode_count_of_a_two_normal_mixture(mu, modes):
    """0.5 N(-mu, 1) + 0.5 N(mu, 1) is bimodal exactly when mu > 1."""
    x = np.linspace(-6, 6, 1201)
    f = sps.norm.pdf(x, -mu) + sps.norm.pdf(x, mu)
    assert st.count_modes(f / 2)[0] == modes


def test_ou_time_averages_match_closed_forms_and_intervals_cover_at_their_rate():
    """Euler-Maruyama OU (an exact AR(1): stationary variance s^2 h / (1 - (1 - theta h)^2)), 400 paths."""
    theta, s, h, R = 1.0, 1.0, 0.01, 400
    ds = stationary_statistics(
        stochgear.Model(LINEAR, x0=[0.0], params=[-theta, 0.0], constants=(), period=1.0),
        run=stochgear.Run(
            noise=WhiteNoise(s, target=1), realisations=R, seed=11, method="em", steps_per_period=int(1 / h)
        ),
        averaging=stochgear.Averaging(transient=10, periods=2000),
        density=stochgear.Density(range=(-4, 4), bins=80),
    )
    var = s * s * h / (1 - (1 - theta * h) ** 2)
    truth = np.array([0.0, var, 0.0, 3.0])
    low, high = ds.moment_low.values[0, :, 0], ds.moment_high.values[0, :, 0]  # (R, statistic)
    cover = ((low <= truth) & (truth <= high)).mean(axis=0)
    assert np.all((cover > 0.90) & (cover < 0.99)), cover  # nominal 0.95; binomial sd 0.011
    # the mean over realisations is sharp: within its own interval
    lo, hi = ds.moment_mean_low.values[0, 0], ds.moment_mean_high.values[0, 0]
    assert np.all((lo <= truth) & (truth <= hi)), (lo, hi)
    # the stationary density is the normal law N(0, var)
    x = ds.bin_centre.values[0]
    assert np.max(np.abs(ds.density.values[0] - sps.norm.pdf(x, scale=np.sqrt(var)))) < 0.02


def _ensemble(system, x0, params, noise, t, R, dt, seed=0):
    n = R
    P, engine = noise.prepare(
        np.tile(np.asarray(params, float)[:, None], (1, n)), np.arange(n), seed, 1.0, row=noise.target_row(system)
    )
    sol = solvers.solve(
        system,
        np.full((1, n), x0),
        P,
        (),
        t_span=(0.0, t),
        method="srk",
        dt=dt,
        **engine,
        record=[*[solvers.Samples(t, 1.0, 1)]],
    )
    return sol.samples[0][0, 0]  # (n,)


@pytest.mark.slow  # two moment kernels of its own
def test_ensemble_moments_of_gbm_and_ou_match_closed_forms_with_jackknife_coverage():
    mu, sig, t = 0.5, 0.3, 1.0
    x = _ensemble(LINEAR, 1.0, [mu, 0.0], WhiteNoise(sig, target=0), t, 20000, 1 / 256)
    a = np.exp(sig * sig * t)
    gbm = np.array(
        [np.exp(mu * t), np.exp(2 * mu * t) * (a - 1), (a + 2) * np.sqrt(a - 1), a**4 + 2 * a**3 + 3 * a**2 - 3]
    )
    whole = st.ensemble_moments(x)
    assert np.all((whole["low"] <= gbm) & (gbm <= whole["high"])), (whole["estimate"], gbm)
    groups = st.ensemble_moments(x.reshape(200, 100), axis=1)
    cover = ((groups["low"] <= gbm[:, None]) & (gbm[:, None] <= groups["high"])).mean(axis=1)
    assert np.all((cover[:2] > 0.89) & (cover[:2] < 0.995)), cover  # mean, variance: nominal 0.95
    # OU after 8 correlation times: N(0, s^2 / 2 theta) (srk at h = 1/64, bias < 0.1 %). The jackknife
    # interval of the kurtosis covers at its rate only for larger groups (measured: 0.85 with 100 per group)
    y = _ensemble(LINEAR, 0.0, [-1.0, 0.0], WhiteNoise(1.0, target=1), 8.0, 200000, 1 / 64)
    ou = np.array([0.0, 0.5, 0.0, 3.0])
    for size, checked in ((100, slice(0, 3)), (1000, slice(0, 4))):
        groups = st.ensemble_moments(y[: 200 * size].reshape(200, size), axis=1)
        cover = ((groups["low"] <= ou[:, None]) & (ou[:, None] <= groups["high"])).mean(axis=1)[checked]
        assert np.all((cover > 0.89) & (cover < 0.995)), (size, cover)


@pytest.mark.slow  # compiles a kernel of its own (em with a tangent vector for the pitchfork)
def test_additive_pitchfork_has_a_p_bifurcation_at_zero_and_no_d_bifurcation():
    """dx = (a x - x^3) dt + s dW: stationary density ~ exp((a x^2 / 2 - x^4 / 4) 2 / s^2), bimodal iff a > 0;
    the top exponent E[a - 3 x^2] stays negative (Crauel-Flandoli)."""
    a = np.round(np.arange(-0.5, 0.51, 0.1), 10)
    ds = stationary_statistics(
        stochgear.Model(PITCHFORK, x0=[0.0], params=np.stack([a, 0 * a], 1), constants=(), period=1.0),
        lyapunov=True,
        run=stochgear.Run(noise=WhiteNoise(0.15, target=1), realisations=8, seed=1, method="em", steps_per_period=50),
        averaging=stochgear.Averaging(transient=50, periods=2000),
        density=stochgear.Density(range=(-2, 2), bins=400),
    )
    expected = np.where(a > 0, 2, 1)
    np.testing.assert_array_equal(ds.modes.values, expected)
    (change,) = p_bifurcations(ds)
    location = np.interp(change[0], np.arange(a.size), a)
    assert abs(location) <= 0.1  # one grid step
    assert np.all(ds.lle_ci_high.values < 0)
    assert d_bifurcations(ds) == []


def test_d_bifurcation_rule_on_a_known_sign_change():
    param = np.linspace(0, 1, 11)
    mean = param - 0.43
    found = st.d_bifurcations(mean, mean - 0.05, mean + 0.05, param)
    assert len(found) == 1 and abs(found[0]["location"] - 0.43) < 1e-12 and found[0]["direction"] == 1
    assert 0.3 <= found[0]["left"] < 0.43 < found[0]["right"] <= 0.6


def test_critical_eps_of_constant_sample_equals_deterministic_runs_at_the_drawn_amplitudes():
    params = stochgear.GearParams()
    eps = np.round(np.arange(0.55, 0.80, 0.01), 10)
    noise, R, seed = ConstantSample(0.03, target="eps"), 4, 2
    averaging = stochgear.Averaging(transient=200, periods=200)
    ds = stochgear.lyapunov(params, eps, stochgear.Run(noise=noise, realisations=R, seed=seed), averaging=averaging)
    crit = critical_eps(ds)
    draws = noise.draws(np.arange(R), seed)
    det = stochgear.lyapunov(
        params, (eps[:, None] + draws[None, :]).ravel(), stochgear.Run(seed=seed), averaging=averaging
    )
    lle = det.lle.values.reshape(eps.size, R)
    se = det.lle_stderr.values.reshape(eps.size, R)
    K = det.zero_one_K.values.reshape(eps.size, R)
    chaotic = (lle - 2 * se > 0) & (K > 0.5)
    expected = np.array([eps[np.argmax(chaotic[:, r])] if chaotic[:, r].any() else np.inf for r in range(R)])
    np.testing.assert_array_equal(crit.critical.values, expected)
    assert np.isfinite(expected).all()
    srt = np.sort(expected)
    assert float(crit.critical_eps) == srt[(R - 1) // 2]  # the sample median (inverted CDF)
    assert float(crit.ci_low) <= float(crit.critical_eps) <= float(crit.ci_high)


def test_diagram_indicators_count_the_period_and_measure_the_spread():
    params = stochgear.GearParams()
    det = stochgear.bifurcation(params, [0.2, 0.8], transient=300, record=64)
    assert list(det.period.values[:, 0]) == [1, 4]
    ind = diagram_indicators(det, det)
    np.testing.assert_array_equal(ind.clusters.values[:, 0], [1, 4])
    np.testing.assert_array_equal(ind.spread.values, [0.0, 0.0])
    noisy = stochgear.bifurcation(
        params,
        [0.2, 0.8],
        transient=300,
        record=64,
        run=stochgear.Run(noise=ConstantSample(0.02, target="eps"), realisations=4),
    )
    spread = diagram_indicators(noisy, det).spread.values
    ref = np.sort(det.poincare.values[0, 0])
    assert spread[0] > 0
    d = np.abs(noisy.poincare.values[0].ravel()[:, None] - ref[None, :]).min(axis=1)
    assert spread[0] == pytest.approx(np.sqrt(np.mean(d * d)), rel=1e-12)


def test_psd_of_the_period_one_response_peaks_at_a_mesh_harmonic():
    params = stochgear.GearParams()
    sim = stochgear.simulate(params, [0.2], transient=200, periods=64, stride=4)
    p = psd(sim)
    f = p.frequency.values
    fmesh = p.attrs["forcing_frequency"]
    peak = f[np.argmax(p.values[0, 1:]) + 1]
    k = round(peak / fmesh)
    assert k >= 1 and abs(peak - k * fmesh) <= f[1]


@pytest.mark.slow  # the spur model's RK4 kernel: no other fast test needs it
def test_spur_model_statistics_use_its_own_coordinates():
    ds = stationary_statistics(
        stochgear.Gear(model="spur"), [0.2], averaging=stochgear.Averaging(transient=50, periods=20)
    )
    assert list(ds.quantity.values[:2]) == ["x", "v"] and ds.attrs["density_quantity"] == "x"
    assert ds.impact_regime.values[0, 0] in ("no impact", "single-sided impact", "double-sided impact")
    np.testing.assert_allclose(ds.contact_fraction.sum("zone").values, 1.0, atol=1e-12)


def test_bad_inputs_are_refused_by_name():
    with pytest.raises(ValueError, match="quantity must be one of"):
        stationary_statistics(
            stochgear.GearParams(), [0.2], quantities=["x99"], averaging=stochgear.Averaging(transient=0, periods=10)
        )
    with pytest.raises(ValueError, match="range of 'x9'"):
        stationary_statistics(
            stochgear.GearParams(),
            [0.2],
            averaging=stochgear.Averaging(transient=0, periods=10),
            density=stochgear.Density(range=(1.0, 0.5)),
        )
    with pytest.raises(ValueError, match="ensemble_times needs realisations >= 3"):
        stationary_statistics(
            stochgear.GearParams(), [0.2], ensemble_times=[1], averaging=stochgear.Averaging(transient=0, periods=10)
        )
    with pytest.raises(ValueError, match="Histogram.bins"):
        solvers.Histogram((0,), (0.0,), (1.0,), (0,), 0.0)
    with pytest.raises(ValueError, match="fewer than batches"):
        solvers.solve(
            LINEAR,
            np.zeros((1, 1)),
            np.array([[-1.0], [0.0]]),
            (),
            t_span=(0, 1),
            dt=0.5,
            record=[solvers.Moments((0,), 0.0, batches=10)],
        )
    with pytest.raises(ValueError, match="fixed-step method"):
        solvers.solve(
            LINEAR,
            np.zeros((1, 1)),
            np.array([[-1.0], [0.0]]),
            (),
            t_span=(0, 1),
            method="dopri5",
            record=[*[solvers.Histogram((0,), (0.0,), (1.0,), (4,), 0.0)]],
        )
    ds = stochgear.lyapunov(stochgear.GearParams(), [0.2], averaging=stochgear.Averaging(transient=10, periods=20))
    with pytest.raises(ValueError, match="criterion must be one of"):
        critical_eps(ds, criterion="largest")
