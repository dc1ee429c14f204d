"""Fatigue damage: rainflow and Miner against loads whose cycles are known, the spectral methods and rainflow
against the narrow-band closed form on a Gaussian process, the gear's streamed load against the force computed
from its stored states, the physical units, and the bad inputs."""

import math

import numpy as np
import pytest
from scipy.special import gamma

import stochgear as sg
from stochgear.analysis.damage import SNCurve, fatigue, rainflow_damage, spectral_damage
from stochgear.models.gear.params import Mesh, Wheel
from stochgear.noise import Coloured
from tests.linear_systems import oscillator, stationary_covariance


def narrow_band_closed_form(m0: float, m2: float, sn: SNCurve) -> float:
    """``D / T = nu0 (sqrt(2 m0))^k Gamma(1 + k/2) / C``, ``nu0 = sqrt(m2 / m0) / 2 pi``."""
    nu0 = math.sqrt(m2 / m0) / (2.0 * math.pi)
    return nu0 * math.sqrt(2.0 * m0) ** sn.exponent * gamma(1.0 + sn.exponent / 2.0) / sn.intercept


@pytest.mark.parametrize("field", ["exponent", "knee_cycles", "knee_amplitude"])
@pytest.mark.parametrize("value", [0.0, -2.0, math.nan, math.inf])
def test_an_sn_curve_needs_positive_finite_values(field, value):
    with pytest.raises(ValueError, match=f"SNCurve.{field}"):
        SNCurve(**{field: value})


def test_rainflow_counts_a_sine_as_its_cycles_of_one_amplitude():
    sn = SNCurve(exponent=5.0, knee_cycles=1e6, knee_amplitude=2.0)
    dt, cycles, amplitude = 0.01, 40, 1.7
    t = np.arange(int(cycles / dt) + 1) * dt
    counted = rainflow_damage(3.0 + amplitude * np.sin(2 * np.pi * t), dt, sn)
    assert counted["cycles"] == cycles
    expected = cycles * amplitude**5 / (1e6 * 2.0**5) / (t[-1])
    assert counted["damage_rate"] == pytest.approx(expected, rel=1e-3)  # the 4096 load classes round the range


def test_rainflow_of_a_block_load_sums_each_blocks_miner_damage():
    sn = SNCurve(exponent=3.0, knee_cycles=1e5, knee_amplitude=1.0)
    dt = 0.01
    t = np.arange(2000) * dt
    small, large = 0.5 * np.sin(2 * np.pi * t), 2.0 * np.sin(2 * np.pi * t)  # 20 cycles each
    history = np.concatenate([small, large[1:]])
    counted = rainflow_damage(history, dt, sn)
    expected = (20 * 0.5**3 + 20 * 2.0**3) / 1e5 / ((history.size - 1) * dt)
    assert counted["damage_rate"] == pytest.approx(expected, rel=0.02)  # the block joint closes one mixed cycle


def test_the_spectral_methods_give_the_closed_form_on_a_sampled_narrow_band_process():
    rng = np.random.default_rng(2)
    dt, n = 0.05, 2**20
    t = np.arange(n) * dt
    frequencies = rng.uniform(0.99, 1.01, 200)  # a narrow band about 1 (per unit time)
    amplitudes = np.full(200, math.sqrt(2.0 / 200))  # variance 1
    phases = rng.uniform(0, 2 * np.pi, 200)
    arguments = 2 * np.pi * frequencies[:, None] * t + phases[:, None]
    y = (amplitudes[:, None] * np.cos(arguments)).sum(axis=0)
    dy = -(amplitudes[:, None] * 2 * np.pi * frequencies[:, None] * np.sin(arguments)).sum(axis=0)
    sn = SNCurve(exponent=4.0, knee_cycles=1e6, knee_amplitude=1.0)
    m0, m2 = y.var(), dy.var()  # this record's moments (its variance beats about 1 over the record)
    closed = narrow_band_closed_form(m0, m2, sn)
    estimated = spectral_damage(y, dt, sn, segment=2**14)
    for method in ("narrowband", "dirlik", "tovo_benasciutti"):
        assert estimated[method] == pytest.approx(closed, rel=0.05), method
    assert estimated["bandwidth"] > 0.99


def test_a_load_in_newtons_is_a_scaled_sn_curve_and_a_time_in_seconds_a_scaled_rate():
    rng = np.random.default_rng(1)
    y = np.cumsum(rng.normal(size=5000)) * 0.1
    sn = SNCurve(exponent=6.0, knee_cycles=3e6, knee_amplitude=500.0)
    force, time = 2e4, 1e-3
    physical = rainflow_damage(y * force, 0.01 * time, sn)["damage_rate"]
    dimensionless = rainflow_damage(y, 0.01, sn.scaled(force))["damage_rate"] / time
    assert physical == pytest.approx(dimensionless, rel=1e-9)


def test_physical_scales_are_the_mesh_force_and_natural_time():
    m, r, k = 2.0, 0.05, 2e8
    wheel = Wheel(mass=m, inertia=m * r**2 / 2, base_radius=r)
    scales = sg.GearParams.physical_scales(pinion=wheel, gear=wheel, mesh=Mesh(k, 0.3 * k, 500.0, 2e-4, 5e-6))
    assert scales.force == pytest.approx(k * 1e-4) and scales.time == pytest.approx(1.0 / math.sqrt(k / (m / 4)))
    with pytest.raises(ValueError, match="backlash must be > 0"):
        sg.GearParams.physical_scales(pinion=wheel, gear=wheel, mesh=Mesh(k, 0.0, 0.0, 0.0, 0.0))


@pytest.mark.parametrize(
    ("keywords", "message"),
    [
        ({"quantity": "x", "sn": 3.0}, "sn must be a stochgear.analysis.damage.SNCurve"),
        ({"quantity": "x", "methods": ("palmgren",)}, "methods must be among"),
        ({"quantity": "x", "averaging": (10, 100)}, "averaging must be a stochgear.Averaging"),
        ({"quantity": "x", "scales": (1.0, 1.0)}, "scales must be"),
        ({}, "quantity is required"),
        ({"quantity": "stress"}, "stress"),
    ],
)
def test_bad_inputs_are_refused_before_any_path_runs(keywords, message):
    with pytest.raises(ValueError, match=message):
        fatigue(oscillator(0.05), None, sg.Run(noise=Coloured(0.5, 2.0, target="F")), **keywords)


@pytest.mark.slow
def test_rainflow_and_the_narrow_band_form_agree_on_a_gaussian_narrow_band_process():
    zeta, sigma, tau = 0.02, 0.5, 2.0
    S = stationary_covariance(zeta, sigma, tau)
    sn = SNCurve(exponent=3.0, knee_cycles=1e6, knee_amplitude=1.0)
    run = sg.Run(noise=Coloured(sigma, tau, target="F"), realisations=128, seed=4, steps_per_period=64)
    averaging = sg.Averaging(transient=30, periods=400)
    ds = fatigue(oscillator(zeta), None, run, quantity="x", sn=sn, averaging=averaging, segment_periods=64)
    closed = narrow_band_closed_form(S[0, 0], S[1, 1], sn)
    rates = ds.damage_rate_mean.sel(estimate=["rainflow", "narrowband", "dirlik", "tovo_benasciutti"]).values[0]
    np.testing.assert_allclose(rates, closed, rtol=0.05)


@pytest.mark.slow
def test_the_gears_streamed_load_is_the_mesh_force_of_its_stored_states():
    from stochgear.analysis.damage import load_history
    from stochgear.core.problem import build_problem

    gear, eps = sg.Gear(sg.GearParams()), [0.2, 0.5]
    problem = build_problem(gear, eps, sg.Run())
    force, _ = load_history(problem, problem.system.quantity_index("mesh_force"), 3 * problem.period, 1, 513, False)
    ds = sg.simulate(gear, eps, periods=2, transient=3)
    P, _ = problem.path_parameters()
    for c in range(2):
        x = ds.x.values[c, 0]  # (time, state)
        expected = [
            problem.system.evaluate_observables(t, x[i][:, None], P[:, c : c + 1], problem.constants)[0, 0]
            for i, t in enumerate(ds.time.values)
        ]
        np.testing.assert_allclose(force[:, c], expected, rtol=1e-12, atol=1e-15)


def test_the_spectral_methods_take_a_psd_and_its_narrow_band_form_is_the_closed_form():
    f = np.linspace(0.0, 5.0, 5001)
    psd = np.exp(-0.5 * ((f - 1.2) / 0.01) ** 2)  # a narrow band about 1.2 cycles per unit time
    m0, m2 = np.trapezoid(psd, f), np.trapezoid(f**2 * psd, f)
    sn = SNCurve(exponent=5.0, knee_cycles=2e6, knee_amplitude=0.5)
    closed = math.sqrt(m2 / m0) * math.sqrt(2.0 * m0) ** 5 * gamma(3.5) / sn.intercept  # nu0 in cycles per unit time
    estimated = spectral_damage(sn=sn, psd=psd, frequency=f)
    assert estimated["narrowband"] == pytest.approx(closed, rel=1e-3)
    assert estimated["dirlik"] == pytest.approx(closed, rel=0.03)
    with pytest.raises(ValueError, match="a history with dt, or a psd"):
        spectral_damage(np.zeros(10), sn=sn)
    with pytest.raises(ValueError, match="methods must be among"):
        spectral_damage(sn=sn, psd=psd, frequency=f, methods=("palmgren",))


@pytest.mark.slow
def test_physical_scales_count_newtons_and_give_hours():
    from stochgear.analysis.damage import Scales

    run = sg.Run(noise=Coloured(0.5, 2.0, target="F"), realisations=4, seed=2, steps_per_period=64)
    sn = SNCurve(exponent=4.0, knee_cycles=1e6, knee_amplitude=300.0)  # in newtons
    scales = Scales(force=800.0, time=2e-3)
    common = dict(quantity="x", averaging=sg.Averaging(transient=10, periods=50), methods=("narrowband",))
    physical = fatigue(oscillator(0.05), None, run, sn=sn, scales=scales, **common)
    units = fatigue(oscillator(0.05), None, run, sn=sn.scaled(800.0), **common)
    np.testing.assert_allclose(physical.damage_rate.values, units.damage_rate.values / 2e-3, rtol=1e-9)
    np.testing.assert_allclose(physical.life.values, 1.0 / physical.damage_rate_mean.values / 3600.0, rtol=1e-12)
    assert physical.life.attrs["units"] == "h" and physical.attrs["rate_unit"] == "1/s"
