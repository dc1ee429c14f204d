"""Several noises in one run: white noise on several parameters (a vector Wiener process), an OU parameter
and piecewise redraws beside it, each on its own stream; checked against sdeint, torchsde, closed-form
moments and plain NumPy loops fed the documented draws."""

import dataclasses
import json
import warnings

import numba
import numpy as np
import pytest

import solvers
import stochgear as sg
from solvers import random as rnd
from stochgear.models.gear.forms import HELICAL
from stochgear.noise.combined import Combined
from stochgear.noise.readings import Coloured, ConstantSample, PerCycle, WhiteNoise

PARAMS = sg.GearParams()
T = PARAMS.period
Q = HELICAL.constants(PARAMS)
EPS, FT, FE, Z55 = (HELICAL.system.param_names.index(k) for k in ("eps", "FT", "Fe", "z55"))


def gear_batch(n, eps=0.3):
    return np.tile(HELICAL.equilibrium(PARAMS)[:, None], (1, n)), HELICAL.parameters(PARAMS, np.full(n, eps))


def white(row, sigma, n, seed=1, increments=None, calculus="ito"):
    return solvers.WhiteNoiseParam(
        param=row,
        sigma=np.full(n, sigma),
        realisation=np.arange(n),
        seed=seed,
        calculus=calculus,
        increments=increments,
    )


def _listed(value) -> list:
    return [] if value is None else list(value) if isinstance(value, (list, tuple)) else [value]


def gear_run(method, noise, n, steps, periods=1, perturbation=None, samples=True):
    x0, P = gear_batch(n)
    dt = T / steps
    return solvers.solve(
        HELICAL.system,
        x0,
        P,
        Q,
        t_span=(0, periods * T),
        method=method,
        dt=dt,
        noise=[*_listed(noise), *_listed(perturbation)],
        record=[solvers.Samples(0.0, dt, periods * steps + 1)] if samples else [],
    )


def test_each_white_noise_draws_from_its_rows_stream():
    # two columns drawn in the kernel are the documented streams of their rows: the run equals the same run
    # fed those increments, bit for bit, and the first column's draws do not move when the second is added
    n, steps, dt = 5, 256, T / 256
    drawn = gear_run("em", [white(EPS, 0.2, n), white(FT, 0.05, n)], n, steps).final_state
    dW = [
        rnd.wiener_increments(np.uint64(1), np.arange(n), steps, dt, rnd.target_stream(rnd.STREAM_WIENER, r))
        for r in (EPS, FT)
    ]
    given = gear_run("em", [white(EPS, 0.2, n, increments=dW[0]), white(FT, 0.05, n, increments=dW[1])], n, steps)
    np.testing.assert_array_equal(drawn, given.final_state)
    alone = gear_run("em", white(EPS, 0.2, n), n, steps).final_state
    with_silent_second = gear_run("em", [white(EPS, 0.2, n), white(FT, 0.0, n)], n, steps).final_state
    np.testing.assert_array_equal(alone, with_silent_second)
    assert np.corrcoef(dW[0].ravel(), dW[1].ravel())[0, 1] < 4 / np.sqrt(dW[0].size)


def test_two_white_noises_same_increments_same_paths_as_sdeint_and_torchsde():
    from solvers.reference import sdeint_path, torchsde_paths

    pytest.importorskip("sdeint")
    pytest.importorskip("torchsde")
    n, steps = 3, 512
    dt = T / steps
    dW = np.stack([rnd.wiener_increments(np.uint64(s), np.arange(n), steps, dt) for s in (1, 2)])
    sol = gear_run("em", [white(EPS, 0.2, n, increments=dW[0]), white(FT, 0.05, n, increments=dW[1])], n, steps)
    x0, P = gear_batch(n)
    tspan = np.arange(steps + 1) * dt
    for j in range(n):
        ref = sdeint_path(
            HELICAL.system, x0[:, j], P[:, j], Q, param=(EPS, FT), sigma=(0.2, 0.05), tspan=tspan, dW=dW[:, :, j].T
        )
        np.testing.assert_allclose(sol.samples[0][:, :, j], ref, atol=1e-10, rtol=0)
    tr = torchsde_paths(HELICAL.system, x0, P, Q, param=(EPS, FT), sigma=(0.2, 0.05), ts=tspan, dt=dt, brownian=dW)
    np.testing.assert_allclose(sol.samples[0].transpose(0, 2, 1), tr, atol=1e-10, rtol=0)


def agree(a, b, k=4.5):
    """Means and variances of two independent samples agree within k standard errors."""
    se_mean = np.sqrt(a.var() / a.size + b.var() / b.size)
    assert abs(a.mean() - b.mean()) < k * se_mean
    se_var = np.sqrt(2 * a.var() ** 2 / (a.size - 1) + 2 * b.var() ** 2 / (b.size - 1))
    assert abs(a.var() - b.var()) < k * se_var


@pytest.mark.slow  # the gear's srk kernel for several columns: no other fast test needs it
def test_srk_on_a_commuting_pair_agrees_with_torchsde():
    # eps and FT commute (the FT direction is constant, the eps direction depends on a displacement only):
    # the Milstein substep's cross terms are in play; against torchsde's Euler scheme for general noise
    from solvers.reference import torchsde_paths

    pytest.importorskip("torchsde")
    n, steps = 2000, 1024
    x9 = gear_run("srk", [white(EPS, 0.2, n, seed=3), white(FT, 0.3, n, seed=3)], n, steps, 2, samples=False)
    x0, P = gear_batch(n)
    tr = torchsde_paths(
        HELICAL.system,
        x0,
        P,
        Q,
        param=(EPS, FT),
        sigma=(0.2, 0.3),
        ts=np.array([0.0, 2 * T]),
        dt=T / steps,
        method="euler",
        brownian=4,
    )
    agree(x9.final_state[8], tr[-1, :, 8])


@pytest.mark.slow  # the gear's srk kernel for several columns
def test_srk_on_a_commuting_pair_agrees_with_sdeint_sri2():
    # sdeint's itoSRI2 (Roessler's SRI2, strong order 1 for any noise) with G of two columns, its own draws
    from solvers.reference import sdeint_path

    pytest.importorskip("sdeint")
    n, steps = 300, 256
    x9 = gear_run("srk", [white(EPS, 0.2, 4000, seed=5), white(FT, 0.3, 4000, seed=5)], 4000, steps, samples=False)
    x0, P = gear_batch(1)
    rng = np.random.default_rng(6)
    tspan = np.arange(steps + 1) * T / steps
    theirs = np.array(
        [
            sdeint_path(
                HELICAL.system,
                x0[:, 0],
                P[:, 0],
                Q,
                param=(EPS, FT),
                sigma=(0.2, 0.3),
                tspan=tspan,
                method="itoSRI2",
                generator=rng,
            )[-1, 8]
            for _ in range(n)
        ]
    )
    agree(x9.final_state[8], theirs)


def test_non_commuting_pair_is_refused_by_milstein_and_srk_and_taken_by_em():
    # the damping direction -2 x10 depends on the velocity the stiffness direction acts on: L^c g_d != L^d g_c
    n = 4
    with pytest.raises(ValueError, match="not commutative.*use 'em' \\(Ito\\) or 'heun'"):
        gear_run("srk", [white(EPS, 0.2, n), white(Z55, 0.01, n)], n, 256)
    sol = gear_run("em", [white(EPS, 0.2, n), white(Z55, 0.01, n)], n, 256)
    assert np.all(sol.status == 0)


def declared(structure):
    return dataclasses.replace(HELICAL.system, noise_structure=structure)


@pytest.mark.parametrize(
    "structure, rows, method, match",
    [  # the gear's directions (at t = 0.7, where sin(w t + phi_h) != 0): FT and Fe add a state-independent
        # force to x10; eps acts through f(x9) on the five velocities; z55 acts through -2 x10 on x10 (so it
        # does not commute with eps)
        ("additive", (FT, FE), "srk", None),
        ("additive", (EPS, FT), "em", "the direction of the noise on 'eps' changes with the state"),
        ("diagonal", (FT,), "milstein", None),
        ("diagonal", (FT, FE), "em", "two noises act on the coordinate 'x10'"),
        ("diagonal", (EPS,), "em", "the noise on 'eps' acts on 5 coordinates"),
        ("diagonal", (Z55,), "em", None),
        ("commutative", (EPS, FT), "srk", None),
        ("commutative", (EPS, Z55), "em", "the white noises on 'eps' and 'z55' do not commute"),
        (None, (EPS, FT), "srk", None),
        (None, (EPS, Z55), "milstein", "not commutative .*use 'em' \\(Ito\\) or 'heun'"),
        ("general", (EPS, FT), "em", None),
        ("general", (EPS, FT), "srk", "declares noise_structure='general': method 'srk' assumes commutative"),
        ("general", (EPS,), "srk", None),  # one column always commutes
    ],
)
def test_a_declared_noise_structure_is_checked_at_the_initial_states(structure, rows, method, match):
    x0, P = gear_batch(4)
    x0[8] += np.linspace(-0.5, 0.5, 4)  # in contact and in the backlash gap
    system = declared(structure)
    if match is None:
        system.check_noise_structure(0.7, x0, P, Q, rows, method)
    else:
        with pytest.raises(ValueError, match=match):
            system.check_noise_structure(0.7, x0, P, Q, rows, method)


def test_a_declaration_is_refused_before_any_work():
    with pytest.raises(ValueError, match="noise_structure must be one of \\('additive', 'diagonal'"):
        declared("scalar")
    x0, P = gear_batch(3)
    noise = [white(EPS, 0.1, 3), white(FT, 0.05, 3)]
    with pytest.raises(ValueError, match="declares noise_structure='general'"):
        solvers.solve(declared("general"), x0, P, Q, t_span=(0, T), method="srk", dt=T / 64, noise=noise)


@pytest.mark.parametrize(
    "noise, match",
    [
        (lambda n: [white(EPS, 0.1, n), white(EPS, 0.2, n)], "two noises on one parameter row"),
        (lambda n: [white(EPS, 0.1, n), white(FT, 0.2, n, calculus="stratonovich")], "share one calculus"),
        (lambda n: [white(EPS, 0.1, n), "FT"], "noise must be WhiteNoiseParam, OUParam or PiecewiseNormal"),
    ],
)
def test_what_cannot_be_composed_is_refused(noise, match):
    with pytest.raises(ValueError, match=match):
        gear_run("em", noise(3), 3, 64)


@pytest.mark.slow  # the linear system's kernel for several columns
def test_em_with_two_noises_has_the_closed_form_moments(linear):
    # dx = lam x dt + b x dW1 + s dW2 (noise on lam and on c, which do not commute):
    # E x_T = x0 e^{lam T}; m2 = E x^2 solves m2' = (2 lam + b^2) m2 + s^2
    n, steps, lam, b, s = 40_000, 400, -0.5, 0.6, 0.4
    noise = [
        solvers.WhiteNoiseParam(0, np.full(n, b), np.arange(n), 9),
        solvers.WhiteNoiseParam(1, np.full(n, s), np.arange(n), 9),
    ]
    P = np.stack([np.full(n, lam), np.zeros(n)])
    xT = solvers.solve(linear, np.ones((1, n)), P, (), t_span=(0.0, 1.0), method="em", dt=1 / steps, noise=noise)
    xT = xT.final_state[0]
    k = 2 * lam + b**2
    m2 = np.exp(k) + s**2 * (np.exp(k) - 1) / k
    assert xT.mean() == pytest.approx(np.exp(lam), abs=4.5 * xT.std() / np.sqrt(n) + 2 / steps)
    assert (xT**2).mean() == pytest.approx(m2, abs=4.5 * (xT**2).std() / np.sqrt(n) + 4 / steps)


@pytest.mark.slow  # the linear system's kernel for several columns with an OU parameter
def test_ou_and_white_noise_in_one_run_follow_their_documented_draws(linear):
    # white noise on c and an OU lam: Euler-Maruyama holds the OU value over each step; a NumPy loop fed
    # the two documented streams gives the same path
    n, steps, dt, seed = 6, 200, 0.01, 5
    noise = [
        solvers.WhiteNoiseParam(1, np.full(n, 0.3), np.arange(n), seed),
        solvers.OUParam(0, np.full(n, 0.5), 0.4, np.arange(n), seed),
    ]
    P = np.stack([np.full(n, -1.0), np.zeros(n)])
    got = solvers.solve(linear, np.ones((1, n)), P, (), t_span=(0.0, steps * dt), method="em", dt=dt, noise=noise)
    dW = rnd.wiener_increments(np.uint64(seed), np.arange(n), steps, dt, rnd.target_stream(rnd.STREAM_WIENER, 1))
    eta = rnd.ou_path(np.uint64(seed), np.arange(n), steps, dt, 0.5, 0.4, rnd.target_stream(rnd.STREAM_OU, 0))
    x = np.ones(n)
    for k in range(steps):
        x = x + dt * (-1.0 + eta[k]) * x + 0.3 * dW[k]
    np.testing.assert_allclose(got.final_state[0], x, rtol=1e-12, atol=1e-12)


def test_piecewise_redraws_on_two_rows_follow_their_streams():
    # PerCycle on eps and on FT: each row redrawn on every period from its own stream; the eps draws are
    # those of eps alone (FT silent), and the FT redraws are those PerCycle.draws documents for its row
    n, steps = 4, 128
    per_cycle = {r: PerCycle(0.05 if r == EPS else 0.0, target="eps" if r == EPS else "FT") for r in (EPS, FT)}
    x0, P = gear_batch(n)
    real = np.arange(n)

    def pieces(rows):
        return [per_cycle[r].prepare(P, real, 3, T, r)[1]["perturbation"] for r in rows]

    alone = gear_run("rk4", None, n, steps, 3, perturbation=pieces([EPS])).final_state
    both = gear_run("rk4", None, n, steps, 3, perturbation=pieces([EPS, FT])).final_state
    np.testing.assert_array_equal(alone, both)
    a, b = (
        PerCycle(1.0, target="eps").draws(real, 3, np.arange(5), EPS),
        PerCycle(1.0, target="eps").draws(real, 3, np.arange(5), FT),
    )
    assert not np.allclose(a, b)
    assert np.array_equal(
        a, PerCycle(1.0, target="eps").draws(real, 3, np.arange(5))
    )  # row 0 keeps the kind's own stream


@pytest.mark.parametrize(
    "noise",
    [
        [ConstantSample(0.03, target="eps"), WhiteNoise(0.02, target="FT")],
        # the srk kernel with an OU parameter: no other fast test needs it
        pytest.param(
            [ConstantSample(0.03, target="eps"), WhiteNoise(0.02, target="FT"), Coloured(0.05, 17.95, target="Fe")],
            marks=pytest.mark.slow,
        ),
    ],
)
def test_combined_readings_in_the_analyses(noise):
    # the paper's constant sample on eps with a white torque fluctuation (and an OU error amplitude)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = sg.bifurcation(PARAMS, [0.3], transient=5, record=4, run=sg.Run(noise=noise, realisations=3, seed=2))
    models = json.loads(ds.attrs["manifest"])["inputs"]["noise"]["models"]
    assert [m["model"] for m in models] == [type(m).__name__ for m in noise]
    alone = sg.bifurcation(
        PARAMS,
        [0.3],
        transient=1,
        record=2,
        run=sg.Run(noise=ConstantSample(0.03, target="eps"), realisations=3, seed=2),
    )
    np.testing.assert_array_equal(ds["noise_draws_eps"].values, alone["noise_draws"].values)
    assert np.isfinite(ds["poincare"].values).all()


@pytest.mark.parametrize(
    "noise, match",
    [
        ([ConstantSample(0.03, target="eps"), WhiteNoise(0.02, target="eps")], "two noise models on one target"),
        ([ConstantSample(0.03, target="eps"), sg.noise.Deterministic(target="FT")], "Deterministic cannot be combined"),
        (
            [WhiteNoise(0.02, target="eps"), WhiteNoise(0.02, target="FT", calculus="stratonovich")],
            "share one calculus",
        ),
        ([], "at least one model"),
    ],
)
def test_combined_readings_refuse_what_cannot_be_composed(noise, match):
    with pytest.raises(ValueError, match=match):
        Combined(noise)


def test_several_noises_are_the_same_whatever_the_batch_and_chunking():
    # a realisation under two white noises is a pure function of (seed, realisation, stream, draw)
    n, steps = 300, 64
    x0, P = gear_batch(n)
    noise = [white(EPS, 0.2, n, seed=13), white(FT, 0.05, n, seed=13)]
    kw = dict(t_span=(0, T), method="em", dt=T / steps)
    whole = solvers.solve(HELICAL.system, x0, P, Q, noise=noise, **kw).final_state
    chunked = solvers.solve(
        HELICAL.system, x0, P, Q, noise=noise, **kw, options=solvers.Options(chunk_size=7)
    ).final_state
    np.testing.assert_array_equal(whole, chunked)
    pick = np.array([7, 150, 299])
    part = [solvers.WhiteNoiseParam(r, np.full(3, s), pick, 13) for r, s in ((EPS, 0.2), (FT, 0.05))]
    few = solvers.solve(HELICAL.system, x0[:, pick], P[:, pick], Q, noise=part, **kw).final_state
    np.testing.assert_array_equal(few, whole[:, pick])
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one_thread = solvers.solve(HELICAL.system, x0, P, Q, noise=noise, **kw).final_state
    finally:
        numba.set_num_threads(threads)
    np.testing.assert_array_equal(one_thread, whole)
