"""Run-up and coast-down: speed profiles checked where they enter, the compiled profile against its Python
reading, a linear oscillator swept through resonance against solve_ivp, the normal form's escape against the zero
of Ai, and the lag's exponent."""

import math

import numpy as np
import pytest
from numba import njit
from scipy import integrate, special

import stochgear as sg
from solvers import System
from solvers.profiles import piecewise_linear
from stochgear.analysis.ramps import lag_exponent


@njit(inline="always")
def _constant_speed(t):
    return 0.3, 0.0


def test_a_profile_is_checked_where_it_is_made():
    with pytest.raises(ValueError, match="end != start"):
        sg.Profile.ramp(0.3, 0.3, rate=1e-3)
    with pytest.raises(ValueError, match="one of rate= .* or duration="):
        sg.Profile.ramp(0.2, 0.5)
    with pytest.raises(ValueError, match="rate"):
        sg.Profile.ramp(0.2, 0.5, rate=-1e-3)
    with pytest.raises(ValueError, match="start at 0 and increase strictly"):
        sg.Profile.table([0.0, 2.0, 1.0], [0.2, 0.3, 0.4])
    with pytest.raises(ValueError, match="finite"):
        sg.Profile.table([0.0, 1.0], [0.2, math.nan])
    with pytest.raises(ValueError, match="numba.njit function"):
        sg.Profile.function(lambda t: (0.3, 0.0), 10.0)


def test_a_speed_profile_is_refused_by_a_time_form_and_where_w_would_turn_negative():
    ramp = sg.Profile.ramp(0.2, 0.5, rate=1e-3)
    with pytest.raises(ValueError, match="use model='helical-phase'"):
        sg.Gear(sg.GearParams(), "helical", speed=ramp)
    with pytest.raises(ValueError, match="the mesh frequency w must stay > 0"):
        sg.Gear(sg.GearParams(), "spur-phase", speed=sg.Profile.ramp(0.2, -0.1, rate=1e-3))
    with pytest.raises(ValueError, match="takes noise on"):
        sg.simulate(
            sg.Gear(sg.GearParams(), "spur-phase", speed=ramp), 0.2, sg.Run(noise=sg.noise.WhiteNoise(0.01, target="w"))
        )
    gear = sg.Gear(sg.GearParams(), "spur-phase", speed=sg.Profile.function(_constant_speed, 50.0))
    assert gear.model.system.param_names == ("eps", "FT", "Fe", "z55", "b")


def test_the_compiled_profile_reads_as_the_table():
    profile = sg.Profile.table([0.0, 1.0, 2.5, 4.0], [0.2, 0.5, 0.45, 0.7])

    f = piecewise_linear(4)

    @njit
    def evaluate(times, P):
        out = np.empty((2, times.size))
        for i in range(times.size):
            out[0, i], out[1, i] = f(times[i], P, 0, 0)
        return out

    times = np.linspace(-1.0, 5.0, 601)
    compiled = evaluate(times, profile.rows(1))
    value, slope = profile.evaluate(times)
    np.testing.assert_allclose(compiled[0], value, rtol=1e-14)
    np.testing.assert_array_equal(compiled[1], slope)
    np.testing.assert_allclose(value, np.interp(times, profile.times, profile.values), rtol=1e-14)


def test_lag_exponent_fits_a_power_law():
    rates = np.logspace(-4, -2, 7)
    fit = lag_exponent(rates, 2.3381 * rates ** (2 / 3))
    assert fit["exponent"] == pytest.approx(2 / 3, rel=1e-12) and fit["decades"] == pytest.approx(2.0)
    with pytest.raises(ValueError, match="at least three"):
        lag_exponent([1e-3, 1e-2], [0.1, 0.2])


@pytest.mark.slow
def test_a_linear_oscillator_swept_through_resonance_matches_solve_ivp():
    # the spur pair held in contact (a large mean force, small error): x'' + 2 z x' + (x - b) = FT + forcing
    params = sg.GearParams(FT=2.0, Fe=0.05, z55=0.05)
    ramp = sg.Profile.ramp(0.6, 1.4, rate=2e-3)
    gear = sg.Gear(params, "spur-phase", speed=ramp)
    ds = sg.simulate(gear, 0.0, sg.Run(steps_per_period=512), periods=int(ramp.duration / gear.period))
    t, x = ds.time.values, ds.x.values[0, 0]

    def rhs(time, y):
        w, dw = 0.6 + 2e-3 * time, 2e-3
        forcing = params.Fe * (w * w * math.sin(y[2] + params.phi_h) - dw * math.cos(y[2] + params.phi_h))
        return [y[1], -2 * params.z55 * y[1] - (y[0] - params.b) + params.FT + forcing, w]

    ref = integrate.solve_ivp(rhs, (0, t[-1]), x[0], method="DOP853", t_eval=t, rtol=1e-12, atol=1e-13)
    assert np.all(x[:, 0] > params.b)  # in contact throughout: the linear oscillator
    np.testing.assert_allclose(x[:, 0], ref.y[0], rtol=1e-6)
    np.testing.assert_allclose(x[:, 2], ref.y[2], rtol=1e-9)


@njit(inline="always")
def _no_terms(t, q):
    return ()


@njit(inline="always")
def _saddle_node(t, tt, q, P, X, D, j):
    D[0, j] = X[0, j] * X[0, j] + P[0, j]


SADDLE_NODE = System(
    name="saddle_node_normal_form",
    state_names=("x",),
    param_names=("mu",),
    constant_names=(),
    drift=_saddle_node,
    time_terms=_no_terms,
)


@pytest.mark.slow
def test_the_normal_forms_escape_is_at_the_zero_of_airy():
    # x' = x^2 + mu, mu = r (t - t0): from the slow branch x = -sqrt(-mu), x escapes at r^(1/3) (t - t0) = 2.3381
    zero = -special.ai_zeros(1)[0][0]
    rates = np.logspace(-4, -2, 5)
    mu0 = 0.25
    lags, times = [], []
    for r in rates:
        profile = sg.Profile.ramp(-mu0, 1.0, rate=r)
        model = sg.Model(SADDLE_NODE, params=[-mu0], period=1.0, x0=[-math.sqrt(mu0)])
        run = sg.Run(steps_per_period=int(math.ceil(20 / r ** (1 / 3))), bound=1e8)
        ds = sg.run_up(model, None, run, profiles=profile, driven="mu", level=1e4, direction="up")
        escape = float(ds.jump_time.values[0, 0, 0]) - mu0 / r
        times.append(r ** (1 / 3) * escape)
        lags.append(float(ds.jump_value.values[0, 0, 0]))  # mu at the escape: the lag past the fold mu = 0
    np.testing.assert_allclose(times, zero, rtol=5e-3)
    fit = lag_exponent(rates, lags)
    assert fit["exponent"] == pytest.approx(2 / 3, abs=0.01) and fit["decades"] == pytest.approx(2.0)


@njit(inline="always")
def _ramp_speed(t):
    # the ramp from 0.6 to 1.0 at 1e-3 as a compiled function of time
    return 0.6 + 1e-3 * min(max(t, 0.0), 400.0), (1e-3 if 0.0 <= t < 400.0 else 0.0)


@pytest.mark.slow
def test_a_compiled_speed_function_runs_as_the_ramp_it_writes():
    gear = sg.Gear(sg.GearParams(FT=0.1), "spur-phase")
    ramp = sg.run_up(gear, [0.2], profiles=sg.Profile.ramp(0.6, 1.0, rate=1e-3))
    function = sg.run_up(gear, [0.2], profiles=sg.Profile.function(_ramp_speed, 400.0))
    np.testing.assert_allclose(function.envelope_high.values, ramp.envelope_high.values, rtol=1e-9)
    assert float(function.swing_jump_value[0, 0, 0]) == pytest.approx(float(ramp.swing_jump_value[0, 0, 0]))
