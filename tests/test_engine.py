"""The batch engine on user-defined systems with known solutions."""

import numpy as np
import pytest

from solvers import Maxima, Options, Samples, solve
from tests.conftest import oscillator_exact

X0 = np.array([1.0, 0.0, 1.0])


def run(system, w, t_end, **kw):
    x0 = np.tile(X0[:, None], (1, len(w)))
    return solve(system, x0, np.asarray(w, dtype=float)[None, :], (), t_span=(0.0, t_end), **kw)


def test_rk4_converges_with_order_four(oscillator):
    w = np.array([1.0, 1.7])
    errors, hs = [], []
    for n in (50, 100, 200, 400):
        sol = run(oscillator, w, 5.0, method="rk4", dt=5.0 / n)
        errors.append(np.abs(sol.final_state - oscillator_exact(5.0, w)).max())
        hs.append(5.0 / n)
    slope = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    assert 3.8 < slope < 4.2


def test_dopri5_converges_with_order_five(oscillator):
    w = np.array([1.0, 1.7])
    errors, steps = [], []
    for rtol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9):
        sol = run(oscillator, w, 5.0, method="dopri5", options=Options(rtol=rtol, atol=rtol * 1e-2))
        errors.append(np.abs(sol.final_state - oscillator_exact(5.0, w)).max())
        steps.append(sol.steps.mean())
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert -5.8 < slope < -4.2, slope


@pytest.mark.parametrize("method", ["rk4", "dopri5"])
def test_samples_on_and_off_grid_match_the_exact_solution(oscillator, method):
    w = np.array([0.8, 1.3, 2.1])
    on_grid = Samples(0.5, 0.25, 20)
    off_grid = Samples(0.5 + 0.0137, 0.31, 15)
    tight = Options(rtol=1e-10, atol=1e-12)
    sol = run(oscillator, w, 6.0, method=method, dt=0.01, record=[on_grid, off_grid], options=tight)
    for smp, got in zip((on_grid, off_grid), sol.samples):
        assert got.shape == (smp.count, 3, 3)
        np.testing.assert_allclose(got, oscillator_exact(smp.times, w), atol=1e-7)


@pytest.mark.parametrize("method", ["rk4", "dopri5"])
def test_maxima_are_located_by_interpolation(oscillator, method):
    # x1 = cos(w t): maxima at t = 2 pi k / w with value 1
    w = np.array([1.0, 2.5])
    tight = Options(rtol=1e-9, atol=1e-12)
    sol = run(oscillator, w, 30.0, method=method, dt=0.02, record=[Maxima(0, 1.0, 20)], options=tight)
    for j, wj in enumerate(w):
        k = np.arange(1, int(30.0 * wj / (2 * np.pi)) + 1)
        expected = 2 * np.pi * k / wj
        expected = expected[(expected >= 1.0) & (expected < 30.0)]
        n = sol.maxima_count[j]
        assert n == expected.size
        np.testing.assert_allclose(sol.maxima_times[:n, j], expected, atol=2e-4)
        np.testing.assert_allclose(sol.maxima_values[:n, j], 1.0, atol=1e-6)
        assert np.all(np.isnan(sol.maxima_values[n:, j]))


# the blow-up system's rk4 and dopri5 kernels are compiled for these checks only
@pytest.mark.slow
@pytest.mark.parametrize("method", ["rk4", "dopri5"])
def test_diverging_path_is_flagged_and_the_others_finish(blowup, method):
    p = np.array([0.1, 1.0, 0.2])  # x0 = 1: the second blows up at t = 1, the others survive t <= 2
    x0 = np.ones((1, 3))
    sol = solve(
        blowup,
        x0,
        p[None, :],
        (),
        t_span=(0.0, 2.0),
        method=method,
        dt=1e-3,
        record=[*[Samples(0.0, 0.5, 5)]],
        options=Options(rtol=1e-10, atol=1e-12, bound=1e6),
    )
    assert sol.status[1] != 0 and sol.status[0] == 0 and sol.status[2] == 0
    assert np.all(np.isnan(sol.samples[0][:, :, 1])) and np.all(np.isnan(sol.final_state[:, 1]))
    exact = 1.0 / (1.0 - p[[0, 2]] * 2.0)
    np.testing.assert_allclose(sol.final_state[0, [0, 2]], exact, rtol=1e-8)


@pytest.mark.slow
def test_adaptive_step_failures_have_their_own_status(blowup):
    # x' = p x^2 from 1 blows up at t = 1/p. With no practical bound the step must shrink with 1 - p t until it
    # underflows (status 3, x then about 1e13); a path given too few steps stops with max_steps (status 4).
    from solvers import STATUS_MEANINGS

    p = np.array([0.1, 1.0, 0.2])
    sol = solve(
        blowup,
        np.ones((1, 3)),
        p[None, :],
        (),
        t_span=(0.0, 2.0),
        method="dopri5",
        dt=1e-3,
        options=Options(rtol=1e-10, atol=1e-12, bound=1e300),
    )
    assert list(sol.status) == [0, 3, 0]
    assert STATUS_MEANINGS.split()[3] == "step_underflow" and np.isnan(sol.final_state[0, 1])
    few = solve(
        blowup,
        np.ones((1, 3)),
        p[None, :],
        (),
        t_span=(0.0, 2.0),
        method="dopri5",
        dt=1e-3,
        options=Options(rtol=1e-10, atol=1e-12, max_steps=int(sol.steps[0])),
    )
    assert sol.steps[2] > sol.steps[0]  # the path that finishes on its last allowed step is ok
    assert list(few.status) == [0, 3 if sol.steps[1] < sol.steps[0] else 4, 4]
    assert STATUS_MEANINGS.split()[4] == "max_steps" and np.all(np.isnan(few.final_state[:, 1:]))
    assert few.final_state[0, 0] == sol.final_state[0, 0]


def test_results_do_not_depend_on_chunking_or_batching(oscillator):
    w = np.linspace(0.5, 2.0, 37)
    kw = dict(method="rk4", dt=0.01, record=[Samples(1.0, 0.37, 10), Maxima(0, 0.0, 8)])
    ref = run(oscillator, w, 5.0, **kw)
    chunked = run(oscillator, w, 5.0, options=Options(chunk_size=5), **kw)
    for other in (chunked, run(oscillator, w, 5.0, progress=lambda n: None, **kw)):
        np.testing.assert_array_equal(other.samples[0], ref.samples[0])
        np.testing.assert_array_equal(other.maxima_values, ref.maxima_values)
        np.testing.assert_array_equal(other.final_state, ref.final_state)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(method="euler"), "method must be one of"),
        (dict(method="rk4", dt=-0.1), r"dt must be a finite number > 0\.0; got -0\.1"),
        (dict(method="rk4", dt=None), "dt must be a real number > 0.0; got None"),
        (dict(method="dopri5", options=dict(bound="big")), "bound must be a real number > 0.0"),
        (dict(method="dopri5", options=dict(max_steps=0)), "max_steps must be an integer >= 1"),
        (dict(method="rk4", dt=0.3), "whole number of steps"),
        (dict(method="dopri5", options=dict(rtol=0.0)), r"rtol must be a finite number > 0\.0"),
        (dict(method="rk4", dt=0.1, record=[Samples(0.0, 1.0, 10)]), "samples must lie in t_span"),
        (dict(method="rk4", dt=0.1, record=[Maxima(5, 0.0, 3)]), "maxima.coordinate must be < dim"),
    ],
)
def test_bad_engine_input_is_refused(oscillator, kwargs, match):
    with pytest.raises(ValueError, match=match):  # Options checks its fields when made
        if "options" in kwargs:
            kwargs = dict(kwargs, options=Options(**kwargs["options"]))
        run(oscillator, [1.0], 1.0, **kwargs)


def test_bad_shapes_and_nan_are_refused(oscillator):
    with pytest.raises(ValueError, match="x0 must have shape"):
        solve(oscillator, np.zeros((2, 1)), np.ones((1, 1)), (), t_span=(0, 1), dt=0.1)
    with pytest.raises(ValueError, match="params must be finite"):
        solve(oscillator, np.zeros((3, 1)), np.full((1, 1), np.nan), (), t_span=(0, 1), dt=0.1)
    with pytest.raises(ValueError, match="Samples.interval"):
        Samples(0.0, 0.0, 3)


def test_the_earlier_solve_keywords_give_the_same_bits_with_a_warning_naming_the_new_form(oscillator):
    w = np.array([1.0, 2.0])
    new = run(oscillator, w, 3.0, method="rk4", dt=0.01, record=[Samples(0.5, 0.25, 4), Maxima(0, 0.0, 8)])
    with pytest.warns(DeprecationWarning, match=r"solve\(samples=, maxima=, bound=\) is deprecated: .*record="):
        old = run(
            oscillator,
            w,
            3.0,
            method="rk4",
            dt=0.01,
            samples=[Samples(0.5, 0.25, 4)],
            maxima=Maxima(0, 0.0, 8),
            bound=1e6,
        )
    np.testing.assert_array_equal(new.samples[0], old.samples[0])
    np.testing.assert_array_equal(new.maxima_values, old.maxima_values)
    np.testing.assert_array_equal(new.final_state, old.final_state)
    with pytest.raises(TypeError, match=r"unexpected keyword arguments \['sample'\]"):
        run(oscillator, w, 3.0, method="rk4", dt=0.01, sample=[Samples(0.5, 0.25, 4)])


def test_options_must_be_an_options_object(oscillator):
    with pytest.raises(ValueError, match="options must be a solvers.Options or None; got dict"):
        run(oscillator, np.array([1.0]), 1.0, method="rk4", dt=0.01, options={"bound": 1e3})
