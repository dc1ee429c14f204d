"""Crossing rates: the Rice estimators against closed forms and sampled densities, the counting recorder against
counting on a stored trajectory, the counted rate of a Gaussian process against its exact Rice rate, and the
bad inputs."""

import math
import warnings

import numpy as np
import pytest
from scipy import stats

import solvers
import stochgear as sg
from stochgear.analysis import statistics as st
from stochgear.noise import Coloured
from tests.linear_systems import OSCILLATOR, oscillator, stationary_covariance

ZETA, SIGMA, TAU = 0.25, 0.5, 2.0


def test_rice_from_a_sampled_gaussian_joint_density_matches_the_closed_form():
    rng = np.random.default_rng(3)
    m0, m2 = 0.8, 0.3
    x, v = rng.normal(0.2, math.sqrt(m0), 2_000_000), rng.normal(0.0, math.sqrt(m2), 2_000_000)
    xe, ve = np.linspace(-4, 4.4, 121), np.linspace(-3, 3, 81)
    counts = np.zeros((122, 82))
    ix, iv = np.digitize(x, xe), np.digitize(v, ve)  # 0 below, 1..bins, bins + 1 above: the engine's cells
    np.add.at(counts, (ix, iv), 1.0)
    levels = np.array([-1.0, 0.2, 1.5])
    closed = (1 / (2 * math.pi)) * math.sqrt(m2 / m0) * np.exp(-((levels - 0.2) ** 2) / (2 * m0))
    np.testing.assert_allclose(st.rice_rate(0.2, m0, m2, levels), closed, rtol=1e-14)
    for direction in ("up", "down"):
        np.testing.assert_allclose(st.rice_rate_from_joint(counts, xe, ve, levels, direction), closed, rtol=0.02)
    assert st.rice_rate_from_joint(counts, xe, ve, [5.0])[0] == 0.0  # beyond the histogram: no crossing


def test_the_joint_reading_is_marked_unresolved_just_beyond_an_orbits_amplitude():
    # x = sin(theta), v = cos(theta) with theta uniform: a unit circle, crossed upward once a period 2 pi at every
    # level inside (-1, 1) and never beyond. Just past the amplitude the interpolation between the dense bin of
    # the turning point and the empty one beyond reads a large rate where there is none; the samples behind the
    # reading say so, and inside the orbit both bins are full and the reading is right
    rng = np.random.default_rng(4)
    theta = rng.uniform(0.0, 2 * math.pi, 1_000_000)
    x, v = np.sin(theta), np.cos(theta)
    xe, ve = np.linspace(-1.2, 1.2, 25), np.linspace(-1.2, 1.2, 241)
    counts = np.zeros((26, 242))
    np.add.at(counts, (np.digitize(x, xe), np.digitize(v, ve)), 1.0)
    inside, beyond = [-0.5, 0.0, 0.6], [1.01, 1.04]
    np.testing.assert_allclose(st.rice_rate_from_joint(counts, xe, ve, inside), 1 / (2 * math.pi), rtol=0.05)
    assert np.all(st.joint_samples_at(counts, xe, inside) > 10_000)
    wrong = st.rice_rate_from_joint(counts, xe, ve, beyond)
    assert np.all(wrong > 0.01)  # the true rate is 0 there
    np.testing.assert_array_equal(st.joint_samples_at(counts, xe, beyond), 0.0)
    assert st.joint_samples_at(counts, xe, [5.0])[0] == 0.0


def test_mean_interval_is_the_t_interval_and_leaves_out_flagged_values():
    rng = np.random.default_rng(0)
    values = rng.normal(size=(3, 9))
    values[1, 4] = np.nan
    mean, low, high = st.mean_interval(values, 1, 0.9)
    for c in range(3):
        v = values[c][np.isfinite(values[c])]
        lo, hi = stats.t.interval(0.9, v.size - 1, loc=v.mean(), scale=stats.sem(v))
        assert mean[c] == pytest.approx(v.mean()) and low[c] == pytest.approx(lo) and high[c] == pytest.approx(hi)


@pytest.mark.parametrize(
    ("keywords", "message"),
    [
        ({"levels": [0.0, math.nan]}, "levels must be one or more finite"),
        ({"levels": []}, "levels must be one or more finite"),
        ({"levels": 0.0, "direction": "sideways"}, "direction must be 'up' or 'down'"),
        ({"levels": 0.0, "bins": 2}, "bins"),
        ({"levels": 0.0, "velocity": "x"}, "is not the time derivative of x"),
        ({}, "levels is required"),
        ({"levels": 0.0, "coordinate": "v"}, "velocity is required"),
    ],
)
def test_bad_inputs_are_refused_before_any_path_runs(keywords, message):
    with pytest.raises(ValueError, match=message):
        sg.crossing_rate(oscillator(ZETA), None, sg.Run(noise=Coloured(SIGMA, TAU, target="F")), **keywords)


def test_an_adaptive_method_is_refused():
    with pytest.raises(ValueError, match="fixed-step method"):
        sg.crossing_rate(sg.GearParams(), 0.1, sg.Run(method="dopri5"), direction="down")


@pytest.fixture(scope="module")
def gaussian_rates():
    """The counted and predicted rates of the oscillator driven by an OU force, with its exact moments."""
    S = stationary_covariance(ZETA, SIGMA, TAU)
    levels = np.array([-1.0, 0.0, 0.5, 1.0, 8.0]) * math.sqrt(S[0, 0])  # the last beyond any excursion
    run = sg.Run(noise=Coloured(SIGMA, TAU, target="F"), realisations=256, seed=1, steps_per_period=64)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = sg.crossing_rate(
            oscillator(ZETA), None, run, levels=levels, velocity="v", averaging=sg.Averaging(transient=10, periods=600)
        )
    return ds, S, caught


@pytest.mark.slow
def test_the_counted_rate_of_a_gaussian_process_is_rices_within_3_percent(gaussian_rates):
    ds, S, _ = gaussian_rates
    exact = st.rice_rate(0.0, S[0, 0], S[1, 1], ds.level.values)
    counted = ds.rate_mean.values[0]
    np.testing.assert_allclose(counted[:4], exact[:4], rtol=0.03)
    np.testing.assert_allclose(ds.rice_gaussian.values[0, :4], exact[:4], rtol=0.03)
    np.testing.assert_allclose(ds.rice_joint.values[0, :4], exact[:4], rtol=0.03)
    assert ds.variance.values[0] == pytest.approx(S[0, 0], rel=0.02)
    assert ds.velocity_variance.values[0] == pytest.approx(S[1, 1], rel=0.02)


@pytest.mark.slow
def test_a_level_beyond_the_range_warns_and_counts_zero(gaussian_rates):
    ds, _, caught = gaussian_rates
    assert np.all(ds["count"].values[..., 4] == 0) and ds.rate_mean.values[0, 4] == 0.0
    assert ds.rice_joint.values[0, 4] == 0.0
    assert any("outside the range of x" in str(w.message) for w in caught)
    # inside the range every level is read from full bins: no unresolved warning for them
    assert np.all(ds.rice_joint_samples.values[0, :4] >= 100)
    assert not any("joint density is read from bins" in str(w.message) for w in caught)
    assert np.all(np.isnan(ds.passage_time.values[..., 4])) and np.all(ds.survival.values[0, 4] == 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("direction", ["up", "down"])
def test_the_counting_recorder_counts_what_a_stored_trajectory_shows(direction):
    n_steps, dt, levels = 4000, 0.05, (-0.3, 0.0, 0.41)
    rng = np.random.default_rng(5)
    x0 = rng.normal(0.0, 0.5, (2, 16))
    P = np.vstack([np.full(16, 0.05), np.zeros(16)])
    record = [solvers.Samples(0.0, dt, n_steps + 1), solvers.Crossings(0, levels, direction, start=20 * dt)]
    sol = solvers.solve(OSCILLATOR, x0, P, (), t_span=(0.0, n_steps * dt), method="rk4", dt=dt, record=record)
    x = sol.samples[0][:, 0, :]  # (steps + 1, paths): the states on the grid
    count, first, last = sol.recorded[0]
    sign = 1.0 if direction == "up" else -1.0
    for i, a in enumerate(levels):
        d = sign * (x - a)
        crossed = (d[:-1] < 0) & (d[1:] >= 0)
        crossed[:20] = False  # steps that begin before the start
        np.testing.assert_array_equal(count[i], crossed.sum(axis=0))
        steps = [np.flatnonzero(crossed[:, p]) for p in range(16)]
        interpolated = [
            (s + 1) * dt - dt * d[s + 1, p] / (d[s + 1, p] - d[s, p]) if s.size else np.array([np.nan])
            for p, s in enumerate(steps)
        ]
        np.testing.assert_allclose(first[i], [v[0] for v in interpolated], rtol=1e-12)
        np.testing.assert_allclose(last[i], [v[-1] for v in interpolated], rtol=1e-12)


@pytest.mark.slow
def test_the_first_crossings_are_first_passages_times(gaussian_rates):
    ds, _, _ = gaussian_rates
    level = float(ds.level.values[3])
    run = sg.Run(noise=Coloured(SIGMA, TAU, target="F"), realisations=256, seed=1, steps_per_period=64)
    passage = sg.first_passage(
        oscillator(ZETA), None, run, level=level, coordinate="x", direction="up", periods=600, transient=10
    )
    np.testing.assert_allclose(ds.passage_time.values[0, :, 3], passage.time.values[0], rtol=1e-12, equal_nan=True)
    np.testing.assert_array_equal(ds.survival.values[0, 3], passage.survival.values[0])
