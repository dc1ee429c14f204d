"""Gear bifurcation and simulation: scipy reference, the paper's regimes, hysteresis, failures, output."""

import json

import numpy as np
import pytest
import xarray as xr

import stochgear as sg
from solvers import solve_ivp_path
from stochgear.models.gear.forms import HELICAL

PARAMS = sg.GearParams()
T = PARAMS.period


@pytest.mark.parametrize("eps", [0.1, 0.2, 0.55])
def test_poincare_samples_of_periodic_eps_agree_with_solve_ivp(eps):
    ds = sg.bifurcation(PARAMS, [eps], transient=300, record=10)
    assert ds.periodicity.item() == "period-1"
    ref = solve_ivp_path(
        HELICAL.system,
        HELICAL.equilibrium(PARAMS),
        HELICAL.parameters(PARAMS, [eps])[:, 0],
        HELICAL.constants(PARAMS),
        (0.0, 310 * T),
        t_eval=np.arange(300, 310) * T,
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
    )
    np.testing.assert_allclose(ds.section.values[0, 0], ref.y.T, atol=1e-6)
    np.testing.assert_allclose(ds.poincare.values[0, 0], ref.y[8], atol=1e-6)


def test_dopri5_and_rk4_agree_on_a_periodic_orbit():
    kw = dict(transient=200, record=5)
    rk = sg.bifurcation(PARAMS, [0.2, 0.55], **kw)
    dp = sg.bifurcation(PARAMS, [0.2, 0.55], run=sg.Run(method="dopri5", rtol=1e-10, atol=1e-12), **kw)
    np.testing.assert_allclose(rk.section.values, dp.section.values, atol=1e-6)


# (eps, accepted classes) along the paper's sequence: period-1, jump near 0.32 into a quasi-periodic
# band, periodic again, irregular beyond the period-doubling, chaos at the top of the range.
PAPER_REGIMES = [
    (0.20, {"period-1"}),
    (0.30, {"period-1"}),
    (0.40, {"quasi-periodic"}),
    (0.42, {"quasi-periodic"}),
    (0.52, {"period-1"}),
    (0.56, {"period-1"}),
    (0.65, {"irregular"}),
    (0.97, {"irregular"}),
]


def test_regime_sequence_of_the_paper():
    eps = [e for e, _ in PAPER_REGIMES]
    ds = sg.bifurcation(PARAMS, eps, transient=600, record=100)
    for (e, accepted), label in zip(PAPER_REGIMES, ds.periodicity.values[:, 0]):
        assert label in accepted, (e, label)


def test_continuation_shows_the_hysteresis_of_the_jump():
    # the sweep down starts inside the quasi-periodic band and leaves it on the lower branch
    eps = np.linspace(0.28, 0.40, 13)
    up, down = sg.hysteresis(PARAMS, eps, transient=400, record=20)
    below = up.eps <= 0.34
    up_b, down_b = up.sel(eps=below), down.sel(eps=below)
    assert np.all(up_b.periodicity.values == "period-1") and np.all(down_b.periodicity.values == "period-1")
    # two coexisting period-1 attractors: the sweep up stays on the upper branch, the sweep down on the lower
    gap = up_b.poincare.mean("sample") - down_b.poincare.mean("sample")
    assert float(gap.min()) > 0.005
    # each branch is an attractor in its own right: restarting from its end state stays on it
    again = sg.bifurcation(
        sg.Gear(PARAMS, x0=down_b.final_state.values[:, 0]), up_b.eps.values, transient=100, record=20
    )
    np.testing.assert_allclose(again.poincare.values, down_b.poincare.values, atol=1e-5)
    single = sg.bifurcation(PARAMS, eps, transient=400, record=20, initial="continue-up")
    np.testing.assert_array_equal(single.poincare.values, up.poincare.values)


def test_simulate_returns_trajectory_section_and_maxima():
    sim = sg.simulate(PARAMS, [0.2, 0.5], periods=10, transient=50, stride=4)
    assert sim.x.dims == ("eps", "realisation", "time", "state")
    assert sim.x.shape == (2, 1, 10 * 256 // 4 + 1, 10)
    np.testing.assert_allclose(np.diff(sim.time), 4 * T / 256)
    # the trajectory passes through the section at t = kT
    at_kT = sim.x.sel(time=sim.time[::64]).values
    np.testing.assert_array_equal(at_kT, sim.section.values)
    fine = sg.simulate(PARAMS, [0.2, 0.5], periods=10, transient=50)
    x9 = fine.x.sel(state="x9")
    for i in range(2):
        n = int(sim.maxima_count[i, 0])
        # the refined maximum lies above the grid's largest value, by less than h^2 |x''| / 2
        excess = float(sim.maxima[i, 0, :n].max()) - float(x9[i, 0].max())
        assert n > 0 and -1e-12 <= excess < 2e-4


def test_diverging_paths_are_flagged_and_the_rest_finish():
    ds = sg.bifurcation(PARAMS, [0.2, 0.9], transient=20, record=10, run=sg.Run(bound=1.05))
    # at eps = 0.9 the response exceeds the bound, at 0.2 it stays near x9 = 1.01
    assert list(ds.status.values[:, 0]) == [0, 2]
    assert np.all(np.isnan(ds.poincare.values[1])) and np.all(np.isfinite(ds.poincare.values[0]))
    assert ds.periodicity.values[1, 0] == "diverged"


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: sg.bifurcation(PARAMS, [0.2, np.nan]), "eps must be finite"),
        (lambda: sg.bifurcation(PARAMS, [1.2]), r"eps must lie in \[0.0, 1.0\]"),
        (
            lambda: sg.bifurcation(PARAMS, [0.2], sg.Run(steps_per_period=4)),
            "steps_per_period=4 is beyond the stability limit .* use at least",
        ),
        (lambda: sg.bifurcation(PARAMS, [0.2], sg.Run(method="euler")), "method must be one of"),
        (lambda: sg.bifurcation(PARAMS, [0.2], initial="sideways"), "initial must be one of"),
        (lambda: sg.bifurcation(sg.Gear(PARAMS, x0=np.zeros(3)), [0.2]), "x0 must have shape"),
        (lambda: sg.bifurcation(PARAMS, [0.2], transient=-1), "transient must be an integer >= 0"),
        (lambda: sg.bifurcation(sg.Gear(PARAMS, model="worm"), [0.2]), "model must be one of"),
    ],
)
def test_bad_input_is_refused_before_any_work(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_dataset_has_metadata_manifest_and_survives_netcdf(tmp_path):
    ds = sg.bifurcation(PARAMS, [0.2, 0.4], transient=50, record=40)
    assert ds.poincare.dims == ("eps", "realisation", "sample")
    assert ds.eps.attrs["long_name"] and ds.poincare.attrs["units"] == "1"
    manifest = json.loads(ds.attrs["manifest"])
    assert manifest["inputs"]["transient"] == 50 and manifest["inputs"]["params"]["w"] == 0.35
    assert manifest["inputs"]["initial"] == "fixed" and "numba" in manifest["versions"]
    path = tmp_path / "bif.nc"
    ds.to_netcdf(path)
    back = xr.open_dataset(path)
    xr.testing.assert_identical(back.load(), ds)
