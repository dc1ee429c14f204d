"""SDE schemes and streams against closed forms (GBM, OU) and on nested Brownian paths."""

import numpy as np
import pytest

import solvers
from solvers import random as rnd

T_END = 1.0


def run_linear(
    system, lam, c, *, method, n_steps, sigma, param, increments=None, calculus="ito", seed=0, x0=1.0, realisation=None
):
    n = len(lam)
    noise = solvers.WhiteNoiseParam(
        param=param,
        sigma=np.full(n, sigma),
        realisation=np.arange(n) if realisation is None else realisation,
        seed=seed,
        calculus=calculus,
        increments=increments,
    )
    P = np.stack([np.asarray(lam, float), np.full(n, c)])
    return solvers.solve(
        system, np.full((1, n), x0), P, (), t_span=(0.0, T_END), method=method, dt=T_END / n_steps, noise=noise
    ).final_state[0]


def coarsen(dW, factor):
    return dW.reshape(dW.shape[0] // factor, factor, dW.shape[1]).sum(axis=1)


def test_kernel_increments_are_the_documented_stream(linear):
    # dx = dW (lam = c = 0, additive noise on c): Euler-Maruyama is exact, x_T - x_0 = W_T
    n, steps = 500, 64
    xT = run_linear(linear, np.zeros(n), 0.0, method="em", n_steps=steps, sigma=1.0, param=1, seed=21)
    # white noise on row 1 draws from that row's stream
    stream = rnd.target_stream(rnd.STREAM_WIENER, 1)
    dW = rnd.wiener_increments(np.uint64(21), np.arange(n), steps, T_END / steps, stream)
    np.testing.assert_allclose(xT - 1.0, dW.sum(axis=0), atol=1e-12)
    assert dW.var() == pytest.approx(T_END / steps, rel=4 * np.sqrt(2 / dW.size))
    assert abs(np.corrcoef(dW[:-1].ravel(), dW[1:].ravel())[0, 1]) < 4 / np.sqrt(dW.size)


# (scheme, calculus, strong order expected) on geometric Brownian motion dx = lam x dt + mu x dW
# each scheme and calculus is a kernel of its own (about 30 s to compile on a new machine): em (which other fast
# checks use) in `make test`, the rest in the slow set that CI also runs
GBM_STRONG = [
    ("em", "ito", 0.5),
    *(
        pytest.param(*case, marks=pytest.mark.slow)
        for case in (
            ("srk", "ito", 1.0),
            ("milstein", "ito", 1.0),
            ("heun", "stratonovich", 1.0),
            ("srk", "stratonovich", 1.0),
            ("milstein", "stratonovich", 1.0),
        )
    ),
]


@pytest.mark.parametrize("method, calculus, order", GBM_STRONG)
def test_strong_order_on_gbm_with_nested_paths(linear, method, calculus, order):
    lam, mu, n = 1.0, 0.8, 3000
    fine = 1024
    dW = rnd.wiener_increments(np.uint64(5), np.arange(n), fine, T_END / fine)
    W = dW.sum(axis=0)
    drift = lam - 0.5 * mu**2 if calculus == "ito" else lam
    exact = np.exp(drift * T_END + mu * W)
    errors, hs = [], []
    for steps in (16, 32, 64, 128, 256):
        xT = run_linear(
            linear,
            np.full(n, lam),
            0.0,
            method=method,
            n_steps=steps,
            sigma=mu,
            param=0,
            increments=coarsen(dW, fine // steps),
            calculus=calculus,
        )
        errors.append(np.mean(np.abs(xT - exact)))
        hs.append(T_END / steps)
    slope = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    assert abs(slope - order) < 0.15, (method, calculus, slope)


def test_weak_order_one_of_euler_maruyama_on_gbm(linear):
    lam, mu, n = 1.5, 0.1, 200_000
    errors, hs = [], []
    for steps in (4, 8, 16, 32):
        xT = run_linear(linear, np.full(n, lam), 0.0, method="em", n_steps=steps, sigma=mu, param=0, seed=3)
        errors.append(abs(xT.mean() - np.exp(lam * T_END)))
        hs.append(T_END / steps)
        assert xT.std() / np.sqrt(n) < 0.1 * errors[-1]  # Monte-Carlo error well below the bias
    slope = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    assert abs(slope - 1.0) < 0.15, slope


def test_strong_order_one_of_euler_maruyama_for_additive_noise(linear):
    # Ornstein-Uhlenbeck dx = -theta x dt + s dW: reference is the exact discretisation on the fine grid
    theta, s, n, fine = 2.0, 0.5, 2000, 2048
    dW = rnd.wiener_increments(np.uint64(8), np.arange(n), fine, T_END / fine)
    ref = run_linear(linear, np.full(n, -theta), 0.0, method="em", n_steps=fine, sigma=s, param=1, increments=dW)
    errors, hs = [], []
    for steps in (16, 32, 64, 128):
        xT = run_linear(
            linear,
            np.full(n, -theta),
            0.0,
            method="em",
            n_steps=steps,
            sigma=s,
            param=1,
            increments=coarsen(dW, fine // steps),
        )
        errors.append(np.mean(np.abs(xT - ref)))
        hs.append(T_END / steps)
    slope = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    assert abs(slope - 1.0) < 0.15, slope


def test_ou_moments_match_the_closed_form(linear):
    # mean x0 e^{-theta T}, variance s^2 (1 - e^{-2 theta T}) / (2 theta)
    theta, s, n = 1.3, 0.7, 100_000
    xT = run_linear(linear, np.full(n, -theta), 0.0, method="srk", n_steps=128, sigma=s, param=1, seed=2)
    var = s**2 * (1 - np.exp(-2 * theta)) / (2 * theta)
    assert xT.mean() == pytest.approx(np.exp(-theta), abs=4 * np.sqrt(var / n))
    assert xT.var() == pytest.approx(var, rel=4 * np.sqrt(2 / n) + 2e-3)


@pytest.mark.slow  # an OU kernel and the OU path function of its own
def test_ou_parameter_has_the_stationary_law_and_correlation(linear):
    sigma, tau, dt, steps = 0.3, 2.0, 0.05, 4000
    eta = rnd.ou_path(np.uint64(4), np.arange(400), steps, dt, sigma, tau, rnd.target_stream(rnd.STREAM_OU, 1))
    assert eta.std() == pytest.approx(sigma, rel=0.03)
    for lag in (1, 10, 40):
        rho = np.mean(eta[lag:] * eta[:-lag]) / np.mean(eta * eta)
        assert rho == pytest.approx(np.exp(-lag * dt / tau), abs=0.02)
    # the kernel uses that path: x' = eta (lam = 0), RK4 with eta linear in a step is the trapezoid rule
    n = 50
    noise = solvers.OUParam(param=1, sigma=np.full(n, sigma), tau=tau, realisation=np.arange(n), seed=4)
    sol = solvers.solve(
        linear, np.zeros((1, n)), np.zeros((2, n)), (), t_span=(0.0, steps * dt), method="rk4", dt=dt, noise=noise
    )
    eta = eta[:, :n]
    np.testing.assert_allclose(sol.final_state[0], dt * (eta[1:] + eta[:-1]).sum(axis=0) / 2, atol=1e-10)


def test_white_noise_realisation_is_identical_whatever_the_batch(linear):
    kw = dict(method="srk", n_steps=50, sigma=0.4, param=0, seed=13)
    big = run_linear(linear, np.full(300, 0.5), 0.0, **kw)
    part = run_linear(linear, np.full(3, 0.5), 0.0, realisation=np.array([7, 150, 299]), **kw)
    np.testing.assert_array_equal(part, big[[7, 150, 299]])


@pytest.mark.parametrize(
    "method, calculus, match",
    [
        ("rk4", "ito", "does not integrate 'white' noise; use one of"),
        ("em", "stratonovich", "solves ito SDEs, not stratonovich; use one of"),
        ("heun", "ito", "solves stratonovich SDEs, not ito"),
    ],
)
def test_scheme_mismatch_is_refused(linear, method, calculus, match):
    with pytest.raises(ValueError, match=match):
        run_linear(linear, [1.0], 0.0, method=method, n_steps=10, sigma=0.1, param=0, calculus=calculus)


def test_method_capabilities_are_declared():
    table = solvers.METHOD_TABLE
    assert table["em"].strong_order == 0.5 and table["em"].weak_order == 1.0
    assert table["milstein"].strong_order == 1.0 and table["srk"].tableau is solvers.RK4
    assert "stratonovich" in table["heun"].calculi and "ito" not in table["heun"].calculi
