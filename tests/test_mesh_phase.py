"""A random mesh frequency: the gear's phase forms and the section on the phase (independent checks:
the time-forced model, scipy's solve_ivp, the laws of Brownian and integrated-OU phase offsets)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import stochgear as sg
from stochgear.models.gear.forms import HELICAL, HELICAL_PHASE, SPUR, SPUR_PHASE
from stochgear.noise.readings import Coloured, ConstantSample, WhiteNoise
from stochgear.runs.sweep import SweepConfig

PARAMS = sg.GearParams()
W = PARAMS.w
T = PARAMS.period


@pytest.mark.slow  # the phase forms' batch functions compile for about a minute
@pytest.mark.parametrize(("phase_form", "model"), [(HELICAL_PHASE, HELICAL), (SPUR_PHASE, SPUR)])
def test_a_phase_form_at_theta_equal_w_t_is_the_time_forced_model(phase_form, model):
    rng = np.random.default_rng(5)
    x = rng.normal(0.0, 0.6, (model.system.dim, 12))
    x[model.response] = np.linspace(-1.8, 1.8, 12)  # both flanks and the gap
    eps = rng.uniform(0.0, 1.0, 12)
    for t in (0.0, 3.7, 41.2):
        xp = np.insert(x, phase_form.phase, W * t, axis=0)
        a = phase_form.system.evaluate_drift(0.0, xp, phase_form.parameters(PARAMS, eps), phase_form.constants(PARAMS))
        b = model.system.evaluate_drift(t, x, model.parameters(PARAMS, eps), model.constants(PARAMS))
        np.testing.assert_allclose(a[: model.system.dim], b, rtol=1e-12, atol=1e-13)
        np.testing.assert_array_equal(a[phase_form.phase], W)  # theta' = w


@pytest.mark.slow  # the kernel above
def test_a_noise_on_w_runs_the_phase_form_from_a_time_forced_x0_with_the_phase_zero():
    x0 = SPUR.equilibrium(PARAMS) + [0.1, 0.0]
    ds = sg.simulate(
        sg.Gear(PARAMS, model="spur", x0=x0), 0.3, periods=2, run=sg.Run(noise=WhiteNoise(1e-14, target="w"))
    )
    assert list(ds.state.values) == ["x", "v", "theta"]
    np.testing.assert_array_equal(ds.x.values[0, 0, 0], np.append(x0, 0.0))
    with pytest.raises(ValueError, match=r"x0 must have shape \(3,\)"):
        sg.simulate(
            sg.Gear(PARAMS, model="spur", x0=[1.0]), 0.3, periods=2, run=sg.Run(noise=WhiteNoise(0.01, target="w"))
        )
    with pytest.raises(ValueError, match="target must be one of"):
        sg.simulate(sg.Gear(PARAMS, model="spur"), 0.3, periods=2, run=sg.Run(noise=WhiteNoise(0.01, target="phase")))
    with pytest.raises(ValueError, match="periodic orbits and continuation are deterministic"):
        sg.periodic_orbit(sg.Gear(PARAMS, model="spur-phase"), 0.3)
    with pytest.raises(ValueError, match="readings with and without one cannot share a sweep"):
        SweepConfig(eps=[0.3], sigmas=(0.01,), readings=("constant@w", "white"), model="spur")


def _section_from_trajectory(x, theta_index, levels):
    """The states where the phase first reaches each level, interpolated linearly between step points."""
    theta = x[:, theta_index]
    out = np.full((len(levels), x.shape[1]), np.nan)
    for i, level in enumerate(levels):
        k = int(np.argmax(theta >= level))
        if theta[k] >= level and k > 0:
            f = (level - theta[k - 1]) / (theta[k] - theta[k - 1])
            out[i] = x[k - 1] + f * (x[k] - x[k - 1])
    return out


@pytest.mark.slow  # a kernel of its own (srk with a phase section: about 75 s to compile)
def test_random_phase_modulation_follows_the_brownian_law_and_the_section_lies_on_the_phase():
    # theta' = w + s xi: theta(t) - w t = s W(t), so E cos(theta - w t) = exp(-s^2 t / 2), Var = s^2 t
    s, R, transient, periods = 0.05, 240, 3, 12
    noise = WhiteNoise(s, target="w")
    ds = sg.simulate(
        sg.Gear(PARAMS, model="spur"),
        0.3,
        periods=periods,
        transient=transient,
        run=sg.Run(noise=noise, realisations=R, seed=4),
    )
    assert ds.sizes["state"] == 3 and (ds.status.values == 0).all()
    x = ds.x.values[0]  # (realisation, time, state)
    t = ds.time.values
    lag = x[:, -1, 2] - W * t[-1]
    se = 1.0 / math.sqrt(R)
    assert abs(np.mean(np.cos(lag)) - math.exp(-(s**2) * t[-1] / 2)) < 4 * se * np.std(np.cos(lag)) + 1e-3
    assert abs(np.var(lag) / (s**2 * t[-1]) - 1.0) < 4 * math.sqrt(2.0 / R)
    # the section: where theta reaches 2 pi (transient + k), found again from the stride-1 trajectory
    levels = 2 * np.pi * (transient + np.arange(periods + 1))
    section = ds.section.values[0]  # (realisation, sample, state)
    np.testing.assert_allclose(section[:, :, 2], np.broadcast_to(levels, section.shape[:2]), rtol=1e-13)
    for r in range(0, R, 37):
        expected = _section_from_trajectory(x[r], 2, levels)
        # the first level can be reached before the recorded trajectory starts, the last after it ends
        found = np.isfinite(expected[:, 0])
        assert found[1:-1].all()
        np.testing.assert_allclose(section[r][found], expected[found], rtol=1e-12, atol=1e-12)
    assert ds.section.attrs["long_name"] == "stroboscopic section where the mesh phase reaches 2 pi (transient + k)"
    assert np.isfinite(ds.lle.values).all() if "lle" in ds else True


@pytest.mark.slow  # the kernel above
def test_a_vanishing_phase_noise_gives_the_time_forced_section():
    # the same kernel at s ~ 0: the phase section is the stroboscopic section t = kT of the time-forced spur
    ds = sg.simulate(
        sg.Gear(PARAMS, model="spur"),
        0.3,
        periods=12,
        transient=3,
        run=sg.Run(noise=WhiteNoise(1e-14, target="w"), realisations=1),
    )
    q, P = SPUR.constants(PARAMS), SPUR.parameters(PARAMS, [0.3])

    def rhs(t, y):
        return SPUR.system.evaluate_drift(t, y[:, None], P, q)[:, 0]

    times = T * (3 + np.arange(13))
    ref = solve_ivp(
        rhs, (0.0, times[-1]), SPUR.equilibrium(PARAMS), t_eval=times, rtol=1e-12, atol=1e-13, method="DOP853"
    )
    np.testing.assert_allclose(ds.section.values[0, 0, :, :2], ref.y.T, atol=1e-6)


@pytest.mark.slow  # a kernel of its own
def test_the_helical_phase_form_without_noise_draws_the_time_forced_diagram_and_exponent():
    eps = [0.3, 0.9, 0.62]  # two periodic responses, then a chaotic one (where rounding differences grow)
    kw = dict(transient=60, record=12, lyapunov=True)
    a = sg.bifurcation(sg.Gear(PARAMS, model="helical"), eps, **kw)
    b = sg.bifurcation(sg.Gear(PARAMS, model="helical-phase"), eps, **kw)
    np.testing.assert_allclose(b.poincare.values[:2], a.poincare.values[:2], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b.lle.values[:2], a.lle.values[:2], rtol=1e-6, atol=1e-9)
    np.testing.assert_array_equal(b.periodicity.values, a.periodicity.values)
    assert (a.lle.values[2] > 0) and (b.lle.values[2] > 0)


@pytest.mark.slow  # a kernel of its own
def test_the_spur_phase_forms_spectrum_is_the_time_forced_spectrum_without_the_neutral_phase():
    a = sg.lyapunov(
        sg.Gear(PARAMS, model="spur"), [0.3, 0.7], spectrum=True, averaging=sg.Averaging(transient=40, periods=60)
    )
    b = sg.lyapunov(
        sg.Gear(PARAMS, model="spur-phase"), [0.3, 0.7], spectrum=True, averaging=sg.Averaging(transient=40, periods=60)
    )
    assert b.sizes["exponent"] == 2
    np.testing.assert_allclose(b.exponents.values, a.exponents.values, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(b.exponents.values.sum(axis=-1), SPUR.jacobian_trace(PARAMS), atol=1e-6)


@pytest.mark.slow  # a kernel of its own
def test_a_coloured_frequency_offsets_the_phase_by_the_integrated_ou_law():
    # theta - w t = int_0^t eta, eta OU(sigma, tau) from its stationary law:
    # Var = 2 sigma^2 tau^2 (t/tau - 1 + e^-t/tau)
    sigma, tau, R = 0.01, 2 * T, 300
    ds = sg.simulate(
        sg.Gear(PARAMS, model="spur"),
        0.3,
        periods=6,
        run=sg.Run(noise=Coloured(sigma, tau, target="w"), realisations=R, seed=9),
    )
    t = ds.time.values
    lag = ds.x.values[0, :, :, 2] - W * t  # (realisation, time)
    expected = 2 * sigma**2 * tau**2 * (t / tau - 1 + np.exp(-t / tau))
    np.testing.assert_allclose(lag[:, 0], 0.0, atol=0)
    for k in (len(t) // 3, len(t) - 1):
        assert abs(np.var(lag[:, k]) / expected[k] - 1.0) < 4 * math.sqrt(2.0 / R)


@pytest.mark.slow  # a kernel of its own
def test_a_per_run_frequency_turns_the_phase_at_its_drawn_rate():
    ds = sg.simulate(
        sg.Gear(PARAMS, model="spur"),
        0.3,
        periods=5,
        run=sg.Run(noise=ConstantSample(0.02, target="w"), realisations=6),
    )
    rate = W + ds.noise_draws.values  # (realisation,)
    theta = ds.x.values[0, :, :, 2]  # (realisation, time)
    np.testing.assert_allclose(theta, rate[:, None] * ds.time.values[None, :], rtol=1e-12, atol=1e-12)
    assert np.isfinite(ds.section.values).all()  # the run went on until the slowest phase reached every level


@pytest.mark.slow  # a kernel of its own
def test_a_continued_diagram_restarts_each_case_from_the_phase_modulo_2_pi():
    kw = dict(transient=10, record=6, model="spur", noise=ConstantSample(0.02, target="w"), realisations=3, seed=2)
    up = sg.bifurcation(PARAMS, [0.3, 0.35, 0.4], initial="continue-up", **kw)
    fixed = sg.bifurcation(PARAMS, [0.3], **kw)
    levels = 2 * np.pi * (10 + np.arange(6))
    np.testing.assert_allclose(up.section.values[..., 2], np.broadcast_to(levels, (3, 3, 6)), rtol=1e-13)
    np.testing.assert_array_equal(up.poincare.values[0], fixed.poincare.values[0])  # the first case starts alike
    assert np.isfinite(up.poincare.values).all()
