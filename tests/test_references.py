"""Our SDE schemes against sdeint and torchsde on the gear: same increments, and ensembles."""

import numpy as np
import pytest

import solvers
import stochgear as sg
from solvers import random as rnd
from solvers.reference import sdeint_path, torchsde_paths
from stochgear.models.gear.forms import HELICAL

pytest.importorskip("sdeint")
pytest.importorskip("torchsde")

PARAMS = sg.GearParams()
T = PARAMS.period
Q = HELICAL.constants(PARAMS)
SIGMA = 0.2


def gear_batch(n, eps=0.3):
    return np.tile(HELICAL.equilibrium(PARAMS)[:, None], (1, n)), HELICAL.parameters(PARAMS, np.full(n, eps))


def ours(method, n, steps, periods=1, increments=None, seed=0):
    x0, P = gear_batch(n)
    noise = solvers.WhiteNoiseParam(
        param=0, sigma=np.full(n, SIGMA), realisation=np.arange(n), seed=seed, increments=increments
    )
    dt = T / steps
    return solvers.solve(
        HELICAL.system,
        x0,
        P,
        Q,
        t_span=(0, periods * T),
        method=method,
        dt=dt,
        noise=noise,
        record=[*[solvers.Samples(0.0, dt, periods * steps + 1)]],
    )


def test_same_increments_same_paths_as_sdeint_and_torchsde():
    n, steps = 3, 512
    dt = T / steps
    dW = rnd.wiener_increments(np.uint64(1), np.arange(n), steps, dt)
    sol = ours("em", n, steps, increments=dW)
    x0, P = gear_batch(n)
    tspan = np.arange(steps + 1) * dt
    for j in range(n):
        ref = sdeint_path(HELICAL.system, x0[:, j], P[:, j], Q, param=0, sigma=SIGMA, tspan=tspan, dW=dW[:, j : j + 1])
        np.testing.assert_allclose(sol.samples[0][:, :, j], ref, atol=1e-10, rtol=0)
    tr = torchsde_paths(HELICAL.system, x0, P, Q, param=0, sigma=SIGMA, ts=tspan, dt=dt, brownian=dW)
    np.testing.assert_allclose(sol.samples[0].transpose(0, 2, 1), tr, atol=1e-10, rtol=0)


def agree(a, b, k=4.5):
    """Means and variances of two independent samples agree within k standard errors."""
    se_mean = np.sqrt(a.var() / a.size + b.var() / b.size)
    assert abs(a.mean() - b.mean()) < k * se_mean
    se_var = np.sqrt(2 * a.var() ** 2 / (a.size - 1) + 2 * b.var() ** 2 / (b.size - 1))
    assert abs(a.var() - b.var()) < k * se_var


@pytest.mark.parametrize(
    "our_method, their_method",
    [("em", "euler"), pytest.param("milstein", "milstein", marks=pytest.mark.slow), ("srk", "srk")],
)
def test_ensembles_agree_with_torchsde_own_streams(our_method, their_method):
    n, steps = 2000, 1024
    x9 = ours(our_method, n, steps, periods=2, seed=3).final_state[8]
    x0, P = gear_batch(n)
    tr = torchsde_paths(
        HELICAL.system,
        x0,
        P,
        Q,
        param=0,
        sigma=SIGMA,
        ts=np.array([0.0, 2 * T]),
        dt=T / steps,
        method=their_method,
        brownian=4,
    )
    agree(x9, tr[-1, :, 8])


@pytest.mark.parametrize("our_method, their_method", [("em", "itoEuler"), ("srk", "itoSRI2")])
def test_ensembles_agree_with_sdeint_own_streams(our_method, their_method):
    n, steps = 300, 256
    x9 = ours(our_method, 4000, steps, seed=5).final_state[8]
    x0, P = gear_batch(1)
    rng = np.random.default_rng(6)
    theirs = np.array(
        [
            sdeint_path(
                HELICAL.system,
                x0[:, 0],
                P[:, 0],
                Q,
                param=0,
                sigma=SIGMA,
                tspan=np.arange(steps + 1) * T / steps,
                method=their_method,
                generator=rng,
            )[-1, 8]
            for _ in range(n)
        ]
    )
    agree(x9, theirs)
