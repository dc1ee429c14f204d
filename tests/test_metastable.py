"""First events read from paths that diverge afterwards: the overdamped cubic well ``x' = -x + x^2 + s xi``, whose
escaped paths run away to infinity in finite time past the saddle at 1, against the exact mean first-passage time
by quadrature of the standard double integral (no code shared with the engine)."""

import math

import numpy as np
import pytest
from scipy import integrate

import stochgear as sg
from stochgear.core.status import DivergedBeforeEventWarning
from stochgear.noise.readings import WhiteNoise
from tests.test_escape_systems import CUBIC_WELL

S = 0.45  # the noise intensity: D = s^2 / 2, a barrier 1/6 = 1.65 D


def cubic_well() -> sg.Model:
    """The particle at the bottom of the well, sampled every unit of time."""
    return sg.Model(CUBIC_WELL, params=(0.0,), constants=(), period=1.0, x0=[0.0])


def exact_mean_first_passage(level: float, s: float = S) -> float:
    """``T(0 -> L) = (1/D) int_0^L e^{V(y)/D} int_{-inf}^y e^{-V(z)/D} dz dy`` for ``V = x^2/2 - x^3/3``."""
    D = s * s / 2

    def V(x):
        return x**2 / 2 - x**3 / 3

    def inner(y):
        return integrate.quad(lambda z: math.exp(-V(z) / D), -np.inf, y)[0]

    return integrate.quad(lambda y: math.exp(V(y) / D) * inner(y), 0.0, level)[0] / D


def _passage(steps, realisations=4000, periods=500, level=2.0):
    run = sg.Run(
        noise=WhiteNoise(S, target="force"), realisations=realisations, seed=5, method="em", steps_per_period=steps
    )
    return sg.first_passage(cubic_well(), run=run, level=level, direction="up", periods=periods)


def test_escapes_that_run_away_afterwards_count_and_match_the_exact_mean_first_passage_time():
    # level 2, well past the saddle: there T'(L) = 0.56 (against 10 at L = 1.5), so the late sighting of a
    # crossing between step points (a level shift of about 0.58 s sqrt(h) = 0.026 at h = 0.01) moves T by
    # about 0.015 (0.04 %): the step's bias is Euler-Maruyama's weak error, measured by a step halving
    exact = exact_mean_first_passage(2.0)
    coarse, fine = _passage(100), _passage(200)
    for fp in (coarse, fine):
        assert int(fp.diverged_before[0]) == 0
        assert float(fp.crossed[0]) == 1.0  # every path escaped within 500 units (P(T > 500) = e^-13.6)
        assert np.all(fp.status.values != 0)  # ... and ran away to infinity afterwards: each one flagged
        assert float(fp.survival[0, -1]) == 0.0
    means = [float(fp.time.mean()) for fp in (coarse, fine)]
    stderr = float(fine.time.std()) / math.sqrt(fine.sizes["realisation"])
    bias = abs(means[0] - means[1])  # first-order weak error: the finer step's is about this difference
    assert abs(means[1] - exact) < 3.0 * stderr + bias, (means, exact, stderr, bias)
    assert stderr < 0.03 * exact and bias < 0.05 * exact  # the check is tight: 2 % sampling, a small step bias
    # the survival curve is that of the times it reads (Kaplan-Meier without censoring: the empirical one)
    elapsed = fine.elapsed.values
    empirical = (fine.time.values[0][:, None] > elapsed[None, :]).mean(axis=0)
    np.testing.assert_allclose(fine.survival.values[0], empirical, rtol=1e-12)


def test_a_path_flagged_before_it_crossed_is_reported_apart_with_a_warning():
    # a level beyond the point of no return: a path that diverges within one step from below it (past the
    # bound) never gets there finite; with the bound at 3, every escaped path is stopped before reaching 5
    run = sg.Run(noise=WhiteNoise(S, target="force"), realisations=200, seed=5, method="em", steps_per_period=100)
    with pytest.warns(DivergedBeforeEventWarning, match=r"first_passage: \d+ of 200 paths diverged"):
        fp = sg.first_passage(cubic_well(), run=run.replace(bound=3.0), level=5.0, direction="up", periods=100)
    stopped = fp.status.values[0] != 0
    assert int(fp.diverged_before[0]) == stopped.sum() > 100
    assert np.all(np.isnan(fp.time.values[0]))
    # the fractions are of the paths watched to the end, none of which crossed
    assert float(fp.crossed[0]) == 0.0 and float(fp.crossed_ci_high[0]) < 0.5


@pytest.mark.slow  # the underdamped cubic well's basins and switching kernels
def test_stays_up_to_a_divergence_count_and_are_censored_there():
    # x' = v, v' = -v - x + x^2 + s xi: one attractor, the rest point; every realisation stays on it until it
    # escapes over the saddle and runs away. Before, a diverged path lost every sample, so no stay was seen
    from stochgear.analysis.basin import Settle, basins
    from stochgear.analysis.transitions import switching
    from tests.test_escape_systems import UNDERDAMPED_CUBIC

    model = sg.Model(UNDERDAMPED_CUBIC, params=(1.0, 0.0), constants=(), period=0.5, x0=[0.0, 0.0])
    grid = basins(
        model, x=("x", np.linspace(-0.3, 0.3, 3)), y=("v", np.linspace(-0.3, 0.3, 3)), settle=Settle(transient=40)
    )
    assert grid.sizes["attractor"] == 1
    run = sg.Run(realisations=100, seed=3, method="em", steps_per_period=25)
    noise = WhiteNoise(0.5, target="force")
    with pytest.warns(DivergedBeforeEventWarning, match=r"switching: \d+ of 100 paths diverged"):
        sw = switching(model, run=run, attractors=grid, start=0, noises=noise, periods=400, radius=0.5)
    diverged = sw.status.values[0] != 0
    assert int(sw.diverged[0]) == diverged.sum() > 50
    assert int(sw.switches[0, 0]) == 0  # nowhere to switch to: every stay is censored, none is lost
    # each path's stay lasts until it runs away: the first passage far past the saddle, on the same noise path,
    # less the short run from there to infinity (under 2 time units from x = 3 at this damping) and a sample
    fp = sg.first_passage(model, run=run.replace(noise=noise), level=3.0, coordinate="x", direction="up", periods=400)
    passage = np.where(np.isfinite(fp.time.values[0]), fp.time.values[0], 400 * 0.5)
    exposure = float(sw.exposure[0, 0])
    assert passage.sum() - 0.5 * 100 <= exposure <= passage.sum() + 2.5 * 100, (exposure, passage.sum())
