"""Recorders with compiled functions of their own (solvers.StepRecorder): the first-passage time.

One kernel serves both checks (the linear test system under white noise on its constant term, Euler-Maruyama):
paths without noise cross at known times; Brownian paths cross with the law of the first passage of a level.
"""

import numpy as np
import pytest
from scipy.special import ndtr

import solvers
from stochgear.core.model import Model
from stochgear.core.run import Run

from conftest import LINEAR

DT = 1.0 / 512


def run(x0, slope, sigma, recorders, t_end=4.0):
    """x' = slope + sigma dW/dt (LINEAR with lam = 0 and white noise on c), Euler-Maruyama with step DT."""
    n = len(x0)
    noise = solvers.WhiteNoiseParam(param=1, sigma=np.asarray(sigma, float), realisation=np.arange(n), seed=11)
    P = np.stack([np.zeros(n), np.asarray(slope, float)])
    return solvers.solve(
        LINEAR,
        np.asarray(x0, float)[None, :],
        P,
        (),
        t_span=(0.0, t_end),
        method="em",
        dt=DT,
        noise=noise,
        record=recorders,
    )


def test_straight_paths_cross_at_their_exact_times_in_each_direction():
    # without noise x = x0 + slope t exactly (Euler is exact for a constant drift), and the crossing of a level
    # between two step points, found by linear interpolation, is exact too
    x0 = np.array([0.0, 0.0, 1.0, 1.0, 0.0])
    slope = np.array([1.0, 1.0, -1.0, -0.25, 0.1])
    level = np.array([0.3001, 2.5, 0.2, 0.9, 1.0])  # the last is never reached by t = 4: censored
    up = solvers.FirstPassage(0, level, "up")
    down = solvers.FirstPassage(0, 0.5, "down")
    late = solvers.FirstPassage(0, level, "up", start=1.0)  # crossings in steps before t = 1 are not counted
    sol = run(x0, slope, np.zeros(5), [up, down, late])
    t_up, t_down, t_late = sol.recorded
    rising = slope > 0
    np.testing.assert_allclose(t_up[rising][:-1], ((level - x0) / slope)[rising][:-1], rtol=1e-12)
    assert np.all(np.isnan(t_up[~rising])) and np.isnan(t_up[-1])
    np.testing.assert_allclose(t_down[~rising], ((0.5 - x0) / slope)[~rising], rtol=1e-12)
    assert np.all(np.isnan(t_down[rising]))
    assert np.isnan(t_late[0]) and t_late[1] == pytest.approx(2.5)


def test_brownian_first_passage_times_follow_the_law_of_the_level():
    # x = s W from 0: P(T_a <= t) = 2 (1 - Phi(a / (s sqrt t))), for a level a above and, by symmetry, -a below.
    # Watched only at the step points, the path is seen to cross later; to first order that is the law of the
    # level a + 0.5826 s sqrt(h) (Broadie, Glasserman and Kou's continuity correction, 0.5826 = -zeta(1/2) /
    # sqrt(2 pi)). Three recorders, as in the straight-path test (one kernel for both).
    n, s = 20000, 1.0
    levels = (1.0, -1.0, 0.5)
    recorders = [solvers.FirstPassage(0, a, "up" if a > 0 else "down") for a in levels]
    sol = run(np.zeros(n), np.zeros(n), np.full(n, s), recorders)
    for a, times in zip(levels, sol.recorded):
        shifted = abs(a) + 0.5826 * s * np.sqrt(DT)
        for t in (0.25, 0.5, 1.0, 2.0, 4.0 - DT):
            expected = 2.0 * (1.0 - ndtr(shifted / (s * np.sqrt(t))))
            observed = np.mean(times <= t)  # a censored path (NaN) has not crossed by t
            bound = 4.0 * np.sqrt(expected * (1 - expected) / n)
            assert abs(observed - expected) < bound, (a, t, observed, expected)
            # the discrete watching is seen: the law of the level itself fits worse from t = 1 on
            plain = 2.0 * (1.0 - ndtr(abs(a) / (s * np.sqrt(t))))
            assert t < 1.0 or abs(observed - plain) > abs(observed - expected), (a, t)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: solvers.FirstPassage(-1, 0.0), "FirstPassage.coordinate must be a state index >= 0"),
        (lambda: solvers.FirstPassage(0, 0.0, "sideways"), "FirstPassage.direction must be 'up' or 'down'"),
        (lambda: solvers.FirstPassage(0, np.nan), "FirstPassage.level must be finite"),
    ],
)
def test_bad_settings_are_refused_by_name(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_bad_uses_are_refused_before_any_work():
    with pytest.raises(ValueError, match="FirstPassage.coordinate must be < dim=1"):
        run([0.0], [1.0], [0.0], [solvers.FirstPassage(1, 0.0)])
    with pytest.raises(ValueError, match=r"FirstPassage.level must have one entry per path \(2\)"):
        run([0.0, 0.0], [1.0, 1.0], [0.0, 0.0], [solvers.FirstPassage(0, np.zeros(3))])
    with pytest.raises(ValueError, match="record must hold Samples, .*StepRecorder objects; got int"):
        run([0.0], [1.0], [0.0], [3])
    with pytest.raises(ValueError, match="record holds 2 Maxima recorders; a run takes at most one"):
        run([0.0], [1.0], [0.0], [solvers.Maxima(0, 0.0, 4), solvers.Maxima(0, 0.0, 4)])
    with pytest.raises(ValueError, match="recorders need a fixed-step method"):
        solvers.solve(
            LINEAR,
            np.zeros((1, 1)),
            np.zeros((2, 1)),
            (),
            t_span=(0.0, 1.0),
            method="dopri5",
            record=[*[solvers.FirstPassage(0, 1.0)]],
        )


@pytest.mark.slow  # the gear's kernel with the recorder: a composition no fast test needs
def test_gear_contact_loss_times_match_the_trajectory_and_their_distribution():
    import stochgear as sg

    # eps = 0.5: the gear rattles; with a random stiffness amplitude (3 %) each realisation loses contact at its
    # own time. Reference: the first step of the stride-1 trajectory at or below b, interpolated linearly
    noise = sg.noise.ConstantSample(0.03, target="eps")
    common = dict(periods=30, transient=10, noise=noise, realisations=12, seed=4)
    fp = sg.first_passage(sg.GearParams(), [0.2, 0.5], **common)
    traj = sg.simulate(sg.GearParams(), [0.2, 0.5], **common)
    b = sg.GearParams().b
    assert fp.attrs["coordinate"] == "x9" and fp.attrs["level"] == b
    x9 = traj.x.sel(state="x9").values  # (eps, realisation, time)
    t = traj.time.values - traj.time.values[0]
    for e in range(2):
        for r in range(12):
            d = b - x9[e, r]  # >= 0: out of drive-side contact
            hit = np.flatnonzero((d[1:] >= 0) & (d[:-1] < 0))
            if hit.size == 0:
                assert np.isnan(fp.time.values[e, r])
                continue
            i = hit[0]
            expected = t[i + 1] - (t[i + 1] - t[i]) * d[i + 1] / (d[i + 1] - d[i])
            assert fp.time.values[e, r] == pytest.approx(expected, abs=1e-9)
    times = fp.time.values
    assert np.all(np.isnan(times[0])) and np.all(np.isfinite(times[1]))  # 0.2 keeps contact, 0.5 loses it
    np.testing.assert_array_equal(fp.crossed.values, [0.0, 1.0])
    assert fp.crossed_ci_low[1] < 1.0 and fp.crossed_ci_high[0] > 0.0
    survival = (times[1][:, None] > fp.elapsed.values[None, :]).mean(axis=0)
    np.testing.assert_array_equal(fp.survival.values[1], survival)
    assert fp.median_time.values[1] == np.sort(times[1])[5] and np.isnan(fp.median_time.values[0])


def test_first_passage_refuses_bad_input_by_name():
    import stochgear as sg

    with pytest.raises(ValueError, match="coordinate must be one of"):
        sg.first_passage(sg.GearParams(), 0.3, coordinate="x42")
    with pytest.raises(ValueError, match="level is required: test-linear has no contact level"):
        sg.first_passage(
            Model(LINEAR, x0=[0.0], params=[0.0, 1.0], constants=(), period=1.0), None, run=Run(method="rk4")
        )
    with pytest.raises(ValueError, match="first_passage needs a fixed-step method"):
        sg.first_passage(sg.GearParams(), 0.3, run=Run(method="dopri5"))
