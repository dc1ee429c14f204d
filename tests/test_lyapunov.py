"""Lyapunov exponents and the 0-1 test against published values, closed forms and independent estimates."""

import numpy as np
import pytest

import solvers
import stochgear as sg
from stochgear.noise.readings import ConstantSample, WhiteNoise

from conftest import LINEAR, LORENZ

LORENZ_SPECTRUM = (0.9056, 0.0, -14.5723)  # sigma, rho, beta = 10, 28, 8/3


@pytest.mark.slow  # rk4 with three tangent vectors for Lorenz: a kernel no fast check needs
def test_lorenz_spectrum_and_its_sum():
    # two starting points, 1000 time units after 100, QR every 0.1 (dt = 0.0025), through the Jacobian
    ds = sg.lyapunov(
        sg.Model(
            LORENZ, x0=[[1.0, 1.0, 20.0], [-3.0, 2.0, 25.0]], params=[10.0, 28.0, 8.0 / 3.0], constants=(), period=0.1
        ),
        spectrum=True,
        zero_one=False,
        run=sg.Run(steps_per_period=40),
        averaging=sg.Averaging(transient=1000, periods=10000),
    )
    spectrum = ds.exponents.mean(("case", "realisation")).values
    assert spectrum[0] == pytest.approx(LORENZ_SPECTRUM[0], rel=0.02)
    assert abs(spectrum[1]) < 0.02 * LORENZ_SPECTRUM[0]
    assert spectrum[2] == pytest.approx(LORENZ_SPECTRUM[2], rel=0.02)
    # the sum is the mean divergence -(sigma + 1 + beta), whatever the path
    np.testing.assert_allclose(ds.exponent_sum.values, -(10.0 + 1.0 + 8.0 / 3.0), atol=1e-6)


@pytest.mark.parametrize(
    "method, calculus",
    [  # one kernel each, of its own: in the slow set (the fast set's white-noise exponent is the pitchfork's)
        pytest.param(*case, marks=pytest.mark.slow)
        for case in (
            ("srk", "ito"),
            ("em", "ito"),
            ("milstein", "ito"),
            ("srk", "stratonovich"),
            ("heun", "stratonovich"),
        )
    ],
)
def test_geometric_brownian_motion_exponent(method, calculus):
    # dx = lam x dt + mu x dW: exponent lam - mu^2 / 2 (Ito), lam (Stratonovich)
    lam, mu = 0.3, 0.8
    ds = sg.lyapunov(
        sg.Model(LINEAR, x0=[1.0], params=[lam, 0.0], constants=(), period=1.0),
        zero_one=False,
        run=sg.Run(
            noise=WhiteNoise(mu, calculus=calculus, target=0),
            realisations=24,
            seed=4,
            method=method,
            steps_per_period=200,
            bound=1e300,
        ),
        averaging=sg.Averaging(transient=5, periods=300),
    )
    expected = lam - mu**2 / 2 if calculus == "ito" else lam
    lle = ds.lle.values[0]
    sem = lle.std(ddof=1) / np.sqrt(lle.size)
    assert abs(lle.mean() - expected) < 4 * sem
    assert ds.lle_ci_low.item() < lle.mean() < ds.lle_ci_high.item()
    # the per-path batch-means error matches the spread across realisations (mu / sqrt(time))
    assert np.median(ds.lle_stderr.values) == pytest.approx(mu / np.sqrt(300), rel=0.35)


@pytest.mark.slow  # a tangent kernel of its own (the additive row)
def test_ornstein_uhlenbeck_exponent_is_minus_theta():
    theta = 0.5
    ds = sg.lyapunov(
        sg.Model(LINEAR, x0=[0.0], params=[-theta, 0.0], constants=(), period=1.0),
        zero_one=False,
        run=sg.Run(noise=WhiteNoise(0.7, target=1), realisations=4, steps_per_period=50),
        averaging=sg.Averaging(transient=2, periods=100),
    )
    np.testing.assert_allclose(ds.lle.values, -theta, atol=1e-8)  # additive noise: the tangent sees none


@pytest.mark.slow  # a six-vector tangent kernel of its own
def test_gear_spectrum_sums_to_the_trace():
    ds = sg.lyapunov(
        sg.GearParams(), [0.2, 0.7], spectrum=True, zero_one=False, averaging=sg.Averaging(transient=50, periods=100)
    )
    trace = sg.HELICAL.jacobian_trace(sg.GearParams())
    assert trace == pytest.approx(-0.228)
    assert ds.attrs["jacobian_trace"] == trace
    np.testing.assert_allclose(ds.exponent_sum.values, trace, atol=1e-6)


@pytest.fixture(scope="module")
def regimes():
    eps = [0.2, 0.4, 0.45, 0.7, 0.8, 0.95]
    params = sg.GearParams()
    ds = sg.lyapunov(params, eps, averaging=sg.Averaging(transient=300, periods=600))
    classes = sg.bifurcation(params, eps, transient=300, record=300).periodicity.values[:, 0]
    return ds, classes


def test_gear_lle_matches_the_periodicity_classification(regimes):
    ds, classes = regimes
    lle, err = ds.lle.values[:, 0], ds.lle_stderr.values[:, 0]
    K = ds.zero_one_K.values[:, 0]
    assert classes[0] == "period-1" and "irregular" in classes and "quasi-periodic" in classes
    for cls, value, se, k in zip(classes, lle, err, K):
        if cls.startswith("period-"):
            assert value < 0 and value < -4 * se, (cls, value, se)
            assert k < 0.1
        elif cls == "quasi-periodic":
            assert abs(value) < max(4 * se, 1e-3), (cls, value, se)
            assert k < 0.1
        else:
            assert cls == "irregular"
            assert value > 4 * se, (cls, value, se)
            assert k > 0.8
    # the running estimate converges to the final value
    running = ds.lle_running.values[:, 0]
    np.testing.assert_allclose(running[:, -1], lle, rtol=1e-12)


def test_tangent_and_two_trajectory_estimates_agree_on_a_chaotic_eps(regimes):
    ds, classes = regimes
    i = list(classes).index("irregular")
    eps = ds.eps.values[i]
    two = sg.two_trajectory_lle(sg.GearParams(), [eps], transient=300, periods=600)
    a, sa = ds.lle.values[i, 0], ds.lle_stderr.values[i, 0]
    b, sb = two["lle"][0], two["stderr"][0]
    assert b > 0
    assert abs(a - b) < 3 * np.hypot(sa, sb)


def test_constant_sample_keeps_the_lle_negative_at_eps_02():
    ds = sg.lyapunov(
        sg.GearParams(),
        0.2,
        zero_one=False,
        run=sg.Run(noise=ConstantSample(0.03, target="eps"), realisations=12),
        averaging=sg.Averaging(transient=100, periods=200),
    )
    assert np.all(ds.lle.values < 0)
    assert ds.lle_ci_high.item() < 0


def test_bifurcation_carries_the_same_lle():
    params = sg.GearParams()
    eps = [0.3, 0.7]
    diagram = sg.bifurcation(params, eps, transient=40, record=60, lyapunov=True)
    direct = sg.lyapunov(params, eps, zero_one=False, averaging=sg.Averaging(transient=40, periods=60))
    np.testing.assert_array_equal(diagram.lle.values, direct.lle.values)
    assert "lle_stderr" in diagram and diagram.lle.dims == ("eps", "realisation")


def _logistic(r, n, x=0.3, skip=500):
    out = np.empty(n)
    for i in range(skip + n):
        x = r * x * (1 - x)
        if i >= skip:
            out[i - skip] = x
    return out


def test_zero_one_test_on_known_series():
    assert sg.zero_one_test(_logistic(4.0, 2000)) > 0.9  # chaotic
    assert sg.zero_one_test(_logistic(3.5, 2000)) < 0.1  # period 4
    j = np.arange(2000)
    assert sg.zero_one_test(np.sin(j * np.sqrt(2)) + 0.5 * np.sin(j * np.sqrt(3))) < 0.1  # quasi-periodic
    assert sg.zero_one_test(np.full(500, 0.7)) == 0.0  # a fixed point on the section
    both = sg.zero_one_test(np.stack([_logistic(4.0, 1000), _logistic(3.5, 1000)]))
    assert both.shape == (2,) and both[0] > 0.9 > 0.1 > both[1]
    with pytest.raises(ValueError, match="at least 20"):
        sg.zero_one_test(np.ones(5))


def test_bad_input_is_refused_before_work():
    with pytest.raises(ValueError, match="spectrum must be <= dim=10"):
        sg.lyapunov(sg.GearParams(), 0.2, spectrum=11)
    with pytest.raises(ValueError, match="periods must be an integer >= 2"):
        sg.lyapunov(sg.GearParams(), 0.2, averaging=sg.Averaging(periods=1))
    with pytest.raises(ValueError, match="a solvers.System needs its parameters, constants"):
        sg.lyapunov(LORENZ)
    with pytest.raises(ValueError, match="system must be a stochgear.Model"):
        sg.lyapunov("helical")
    with pytest.raises(ValueError, match="noise target row 5"):
        sg.lyapunov(
            sg.Model(LINEAR, x0=[1.0], params=[0.1, 0.0], constants=()), run=sg.Run(noise=WhiteNoise(0.1, target=5))
        )
    x0 = np.ones((3, 1))
    with pytest.raises(ValueError, match="tangent needs a fixed-step method"):
        solvers.solve(
            LORENZ,
            x0,
            np.array([[10.0], [28.0], [8 / 3]]),
            (),
            t_span=(0, 1),
            method="dopri5",
            record=[solvers.Tangent(1, 0.5, 0.0, 2)],
        )
    with pytest.raises(ValueError, match="Tangent.interval must be a whole number of steps"):
        solvers.solve(
            LORENZ,
            x0,
            np.array([[10.0], [28.0], [8 / 3]]),
            (),
            t_span=(0, 1),
            dt=0.01,
            record=[solvers.Tangent(1, 0.015, 0.0, 2)],
        )
    with pytest.raises(ValueError, match="Tangent records 200 intervals"):
        solvers.solve(
            LORENZ,
            x0,
            np.array([[10.0], [28.0], [8 / 3]]),
            (),
            t_span=(0, 1),
            dt=0.01,
            record=[solvers.Tangent(1, 0.1, 0.0, 200)],
        )
