"""Noise readings: draws, reproducibility, and runs checked against independent references."""

import json

import numpy as np
import pytest
from scipy import stats

import stochgear as sg
from solvers import solve_ivp_path
from stochgear.models.gear.checks import NegativeStiffnessWarning
from stochgear.models.gear.forms import HELICAL, HELICAL_PHASE, SPUR_PHASE
from stochgear.noise.base import Deterministic
from stochgear.noise.readings import ConstantSample, PerCycle

PARAMS = sg.GearParams()
T = PARAMS.period


def test_constant_sample_equals_deterministic_runs_at_the_drawn_amplitudes():
    noise = ConstantSample(0.03, target="eps")
    ds = sg.bifurcation(PARAMS, [0.2, 0.5], transient=40, record=10, run=sg.Run(noise=noise, realisations=4, seed=11))
    drawn = ds.noise_draws.values
    np.testing.assert_array_equal(drawn, noise.draws(np.arange(4), 11))
    for e_i, e in enumerate([0.2, 0.5]):
        ref = sg.bifurcation(PARAMS, e + drawn, transient=40, record=10)
        np.testing.assert_array_equal(ds.poincare.values[e_i], ref.poincare.values[:, 0])


def test_a_random_backlash_equals_deterministic_runs_at_the_drawn_backlash():
    # the backlash b is a per-path parameter and a noise target like eps
    noise, x0 = ConstantSample(0.05, target="b"), HELICAL.equilibrium(PARAMS)  # one start for every b
    ds = sg.bifurcation(
        sg.Gear(PARAMS, x0=x0), [0.5], transient=40, record=10, run=sg.Run(noise=noise, realisations=3, seed=4)
    )
    drawn = noise.draws(np.arange(3), 4, row=HELICAL.system.param_names.index("b"))
    np.testing.assert_array_equal(ds.noise_draws.values, drawn)
    for r, d in enumerate(drawn):
        ref = sg.bifurcation(sg.Gear(PARAMS.replace(b=PARAMS.b + d), x0=x0), [0.5], transient=40, record=10)
        np.testing.assert_array_equal(ds.poincare.values[0, r], ref.poincare.values[0, 0])


def test_constant_sample_draws_have_the_truncated_law():
    d = ConstantSample(0.04, target="eps").draws(np.arange(20000), seed=5)
    assert np.abs(d).max() <= 0.12
    sd = 0.04 * stats.truncnorm(-3, 3).std()
    assert d.std() == pytest.approx(sd, abs=4 * sd / np.sqrt(2 * d.size))


# RK4 at 256 steps per period is accurate to ~1e-6 here (the backlash kink lowers its order);
# a redraw misplaced by one step would show as ~1e-3
@pytest.mark.parametrize(
    "method, atol",
    [("rk4", 2e-5), pytest.param("dopri5", 1e-8, marks=pytest.mark.slow)],  # the gear's plain dopri5 kernel
)
def test_per_cycle_matches_solve_ivp_integrated_cycle_by_cycle(method, atol):
    noise = PerCycle(0.05, target="eps")
    n_cycles, eps, seed = 6, 0.3, 2
    ds = sg.simulate(
        PARAMS,
        eps,
        periods=n_cycles,
        run=sg.Run(noise=noise, realisations=2, seed=seed, method=method, rtol=1e-11, atol=1e-13),
    )
    drawn = noise.draws(np.arange(2), seed, np.arange(n_cycles))  # (cycle, realisation)
    np.testing.assert_array_equal(ds.noise_draws.values, drawn)
    for r in range(2):
        x = HELICAL.equilibrium(PARAMS)
        ends = [x]
        for c in range(n_cycles):
            res = solve_ivp_path(
                HELICAL.system,
                x,
                HELICAL.parameters(PARAMS, [eps + drawn[c, r]])[:, 0],
                HELICAL.constants(PARAMS),
                (c * T, (c + 1) * T),
                method="DOP853",
                rtol=1e-11,
                atol=1e-13,
            )
            x = res.y[:, -1]
            ends.append(x)
        np.testing.assert_allclose(ds.section.values[0, r], np.array(ends), atol=atol)


def test_realisation_is_bitwise_identical_whatever_the_batch():
    noise = PerCycle(0.03, target="eps")
    kw = dict(transient=20, record=10)
    small = sg.bifurcation(PARAMS, [0.3, 0.6], run=sg.Run(noise=noise, seed=9, realisations=3), **kw)
    large = sg.bifurcation(PARAMS, [0.3, 0.6], run=sg.Run(noise=noise, seed=9, realisations=7), **kw)
    np.testing.assert_array_equal(small.poincare.values, large.poincare.values[:, :3])
    single_eps = sg.bifurcation(PARAMS, [0.6], run=sg.Run(noise=noise, seed=9, realisations=7), **kw)
    np.testing.assert_array_equal(single_eps.poincare.values[0], large.poincare.values[1])
    import numba

    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one_thread = sg.bifurcation(PARAMS, [0.3, 0.6], run=sg.Run(noise=noise, seed=9, realisations=7), **kw)
    finally:
        numba.set_num_threads(threads)
    np.testing.assert_array_equal(one_thread.poincare.values, large.poincare.values)
    other_seed = sg.bifurcation(PARAMS, [0.3, 0.6], run=sg.Run(noise=noise, seed=10, realisations=3), **kw)
    assert not np.array_equal(other_seed.poincare.values, small.poincare.values)


def test_noise_is_recorded_in_the_manifest_and_dims():
    ds = sg.bifurcation(
        PARAMS,
        [0.2],
        transient=10,
        record=5,
        run=sg.Run(noise=ConstantSample(0.02, target="FT"), realisations=3, seed=4),
    )
    manifest = json.loads(ds.attrs["manifest"])["inputs"]
    assert manifest["noise"] == {"model": "ConstantSample", "target": "FT", "sigma": 0.02, "truncate": 3.0}
    assert manifest["seed"] == 4 and manifest["realisations"] == 3
    assert ds.poincare.shape == (1, 3, 5) and ds.sizes["realisation"] == 3


def test_paper_claim_eps_02_stays_period_one_under_constant_sample():
    ds = sg.bifurcation(
        PARAMS,
        [0.2],
        transient=600,
        record=100,
        run=sg.Run(noise=ConstantSample(0.03, target="eps"), realisations=8, seed=1),
    )
    assert np.all(ds.periodicity.values == "period-1")
    assert float(ds.poincare.std("realisation").max()) > 0  # realisations differ: the diagram is smeared


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: ConstantSample(-0.1, target="eps"), "sigma must be finite and >= 0"),
        (lambda: PerCycle(0.1, truncate=0, target="eps"), "truncate must be > 0"),
        (lambda: ConstantSample(0.1, target="2 x"), "noise target must be a parameter name"),
        (
            lambda: sg.bifurcation(PARAMS, [0.2], run=sg.Run(noise=ConstantSample(0.1, target="mass"))),
            r"noise target must be one of the parameters \('eps', 'FT', 'Fe', 'z55', 'b'\)",
        ),
        (lambda: sg.bifurcation(PARAMS, [0.2], run=sg.Run(noise="white")), "noise must be a NoiseModel"),
        (
            lambda: sg.bifurcation(PARAMS, [0.2], run=sg.Run(noise=PerCycle(0.1, target="eps"), realisations=0)),
            "realisations must be",
        ),
        (
            lambda: sg.bifurcation(PARAMS, [0.2], run=sg.Run(noise=PerCycle(0.1, target="eps"), seed=-3)),
            "seed must be an integer",
        ),
    ],
)
def test_bad_noise_input_is_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_negative_stiffness_is_allowed_but_warned():
    with pytest.warns(NegativeStiffnessWarning, match="eps \\+ epsD reaches"):
        ds = sg.bifurcation(
            PARAMS, [0.98], transient=5, record=4, run=sg.Run(noise=PerCycle(0.05, target="eps"), realisations=2)
        )
    assert ds.sizes["realisation"] == 2
    assert Deterministic().prepare(np.ones((4, 2)), np.arange(2), 0, T, row=0)[1] == {}


# --- white and coloured readings on the gear ---------------------------------------------------

from stochgear.noise.readings import Coloured, WhiteNoise  # noqa: E402


def finite_difference_direction(model, params, t, x, k, eps):
    P = model.parameters(params, [eps])
    q = model.constants(params)
    d = 1e-6
    Pp, Pm = P.copy(), P.copy()
    Pp[k] += d
    Pm[k] -= d
    return (model.system.evaluate_drift(t, x, Pp, q) - model.system.evaluate_drift(t, x, Pm, q)) / (2 * d)


@pytest.mark.parametrize(
    ("model", "k"),
    [
        pytest.param(m, k, marks=[pytest.mark.slow] if m.phase is not None else [])  # the phase forms compile long
        for m in (HELICAL, sg.SPUR, HELICAL_PHASE, SPUR_PHASE)
        for k in range(len(m.system.param_names))
    ],
)
@pytest.mark.parametrize("response", [1.4, -1.4])  # in contact on the drive and on the back flank
def test_noise_directions_are_the_parameter_derivatives_of_the_drift(model, k, response):
    rng = np.random.default_rng(k)
    x = rng.normal(0, 0.5, (model.system.dim, 1))
    x[model.response] = response
    P = model.parameters(PARAMS, [0.4])
    q = model.constants(PARAMS)
    g = model.system.evaluate_noise_direction(2.1, x, P, q, k)
    np.testing.assert_allclose(g, finite_difference_direction(model, PARAMS, 2.1, x, k, 0.4), atol=1e-8)
    v = rng.normal(size=x.shape)
    h = 1e-6
    fd = (
        model.system.evaluate_noise_direction(2.1, x + h * v, P, q, k)
        - model.system.evaluate_noise_direction(2.1, x - h * v, P, q, k)
    ) / (2 * h)
    np.testing.assert_allclose(model.system.evaluate_noise_direction(2.1, x, P, q, k, along=v), fd, atol=1e-7)


def test_ito_stratonovich_correction_zero_for_stiffness_nonzero_for_damping():
    rng = np.random.default_rng(0)
    x = rng.normal(0, 0.5, (10, 50))
    x[8] = rng.uniform(-2, 2, 50)
    zero = WhiteNoise(0.1, target="eps").correction_drift(HELICAL, PARAMS, x, t=1.3)
    assert np.all(zero == 0.0)
    damping = WhiteNoise(0.1, target="z55").correction_drift(HELICAL, PARAMS, x)
    # 1/2 s^2 (d/dx10 of -2 x10) (-2 x10) = 2 s^2 x10 on x10', nothing elsewhere
    np.testing.assert_allclose(damping[9], 2 * 0.1**2 * x[9], rtol=1e-14)
    assert np.all(damping[:9] == 0.0)


@pytest.mark.slow  # four kernels of their own (two targets x two calculi)
def test_calculi_agree_where_the_correction_vanishes():
    kw = dict(transient=20, record=10, realisations=3, seed=2)
    ito = sg.bifurcation(PARAMS, [0.3], run=sg.Run(noise=WhiteNoise(0.05, target="eps")), **kw)
    strat = sg.bifurcation(
        PARAMS, [0.3], run=sg.Run(noise=WhiteNoise(0.05, calculus="stratonovich", target="eps")), **kw
    )
    np.testing.assert_array_equal(ito.poincare.values, strat.poincare.values)
    ito_d = sg.bifurcation(PARAMS, [0.3], run=sg.Run(noise=WhiteNoise(0.05, target="z55")), **kw)
    strat_d = sg.bifurcation(
        PARAMS, [0.3], run=sg.Run(noise=WhiteNoise(0.05, target="z55", calculus="stratonovich")), **kw
    )
    assert np.abs(ito_d.poincare.values - strat_d.poincare.values).max() > 1e-8


def test_euler_maruyama_refused_beyond_its_stability_limit():
    with pytest.raises(ValueError, match=r"beyond the stability limit of 'em' .* use at least 13\d\d"):
        sg.bifurcation(PARAMS, [0.2], run=sg.Run(noise=WhiteNoise(0.03, target="eps"), method="em"))
    ds = sg.bifurcation(
        PARAMS,
        [0.2],
        transient=5,
        record=3,
        run=sg.Run(noise=WhiteNoise(0.03, target="eps"), method="em", steps_per_period=1400),
    )
    assert np.all(ds.status.values == 0)


def test_white_and_coloured_readings_run_and_record_their_inputs():
    for noise in (
        WhiteNoise(0.02, target="eps"),
        Coloured(0.03, tau=5.0, target="eps"),
        WhiteNoise.matched(0.03, 5.0, target="eps"),
    ):
        ds = sg.bifurcation(
            PARAMS, [0.2, 0.5], transient=30, record=10, run=sg.Run(noise=noise, realisations=4, seed=1)
        )
        assert ds.poincare.shape == (2, 4, 10) and np.all(ds.status.values == 0)
        manifest = json.loads(ds.attrs["manifest"])["inputs"]
        assert manifest["noise"]["model"] == type(noise).__name__
        assert manifest["method"] == ("srk" if isinstance(noise, WhiteNoise) else "rk4")
    assert WhiteNoise.matched(0.03, 5.0, target="eps").intensity == pytest.approx(0.03 * np.sqrt(10.0))


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Coloured(0.03, tau=0.0, target="eps"), "tau must be > 0"),
        (lambda: WhiteNoise(-0.1, target="eps"), "intensity must be finite and >= 0"),
        (lambda: WhiteNoise(0.1, calculus="weird", target="eps"), "calculus must be one of"),
        (
            lambda: sg.bifurcation(PARAMS, [0.2], run=sg.Run(noise=WhiteNoise(0.1, target="eps"), method="dopri5")),
            "does not integrate 'white'",
        ),
        (
            lambda: sg.bifurcation(PARAMS, [0.2], run=sg.Run(noise=Coloured(0.1, 2.0, target="eps"), method="srk")),
            "does not integrate 'ou'",
        ),
    ],
)
def test_bad_sde_input_is_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()
