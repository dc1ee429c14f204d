"""The guide's Duffing example, run as written: a user system through the gear's analyses, its results checked
against solve_ivp and the brute-force sweeps."""

import dataclasses
import json
import math

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import solve_ivp

import stochgear as sg
from solvers.periodic import ArcSteps
from stochgear.models.examples import duffing
from stochgear.runs.sweep import SweepConfig, run_sweep
from tests.doc_blocks import blocks

# the guide's blocks this file runs (tests/test_readme.py runs the others): the analyses, then the noise readings
MARKER = "from stochgear.models.examples import duffing"
BLOCKS = [code for _, code in blocks(marker=MARKER)]
TRANSIENT, RECORD = 300, 64  # the guide's diagram


def _run(block, name):
    namespace = {}
    exec(compile(block, name, "exec"), namespace)
    return namespace


@pytest.fixture(scope="module")
def example():
    assert len(BLOCKS) == 2
    return _run(BLOCKS[0], "the Duffing block")


@pytest.fixture(scope="module")
def readings_example():
    return _run(BLOCKS[1], "the Duffing readings block")


def _solve_ivp_section(gamma, delta=0.3, alpha=-1.0, beta=1.0, omega=1.2, x0=(1.0, 0.0)):
    """x at t = 2 pi k / omega after the transient, from x'' + delta x' + alpha x + beta x^3 = gamma cos(omega t)
    in physical time (DOP853, rtol 1e-11)."""
    T = 2 * math.pi / omega

    def rhs(t, y):
        return [y[1], gamma * math.cos(omega * t) - delta * y[1] - alpha * y[0] - beta * y[0] ** 3]

    times = (TRANSIENT + np.arange(RECORD)) * T
    sol = solve_ivp(rhs, (0.0, times[-1]), list(x0), method="DOP853", rtol=1e-11, atol=1e-12, t_eval=times)
    return sol.y[0]


def _least_period(points, tol=1e-6, longest=16):
    """The smallest k with points[i + k] == points[i] for every i (to tol), or 0 for none up to ``longest``."""
    for k in range(1, longest + 1):
        if np.max(np.abs(points[k:] - points[:-k])) < tol:
            return k
    return 0


def test_duffing_diagram_regions_agree_with_solve_ivp(example):
    diagram = example["diagram"]
    assert diagram.poincare.dims == ("gamma", "realisation", "sample")
    assert diagram.sizes["sample"] == RECORD
    expected = {0.24: "period-1", 0.32: "irregular", 0.44: "irregular", 0.52: "period-3"}
    for gamma, label in expected.items():
        ours = diagram.sel(gamma=gamma, method="nearest").isel(realisation=0)
        assert float(ours.gamma) == pytest.approx(gamma)
        reference = _solve_ivp_section(float(ours.gamma))
        assert str(ours.periodicity.values) == label
        k = _least_period(reference)
        if label == "irregular":
            assert k == 0 and float(ours.lle) > 0.05  # no period up to 16, and a positive exponent
        else:
            assert k == int(label.split("-")[1])
            # the same orbit: the section points agree up to the shift along the orbit
            n = RECORD - k
            shifts = [np.max(np.abs(ours.poincare.values[:n] - reference[j : n + j])) for j in range(k)]
            assert min(shifts) < 1e-6
            assert float(ours.lle) < -0.05


def test_duffing_continuation_folds_bracketed_by_the_sweeps_up_and_down(example):
    branch, up, down = example["branch"], example["up"], example["down"]
    folds = sorted(r["omega"] for r in sg.analysis.orbits.bifurcation_table(branch) if r["kind"] == "fold")
    assert len(folds) == 2 and branch.attrs["parameter"] == "omega"
    omegas = up.omega.values
    amplitude_up = up.maxima.isel(realisation=0).max("peak").values
    amplitude_down = down.maxima.isel(realisation=0).max("peak").values
    # the sweep up falls off the upper branch just after the upper fold; in increasing omega, the sweep down
    # is on the lower branch above the lower fold and on the upper one below it
    drop = np.argmax(np.diff(amplitude_up) < -0.3)
    rise = np.argmax(np.diff(amplitude_down) < -0.3)
    assert omegas[drop] <= folds[1] <= omegas[drop + 1]
    assert omegas[rise] <= folds[0] <= omegas[rise + 1]
    # between the folds the two sweeps sit on different orbits: the hysteresis
    between = (omegas > folds[0] + 0.01) & (omegas < folds[1] - 0.01)
    assert between.sum() >= 5 and np.all(amplitude_up[between] > amplitude_down[between] + 0.3)


@pytest.mark.slow  # the noise kernels (coloured, white) of a system no other fast test runs
def test_duffing_noise_readings_run_on_a_named_parameter(readings_example):
    readings = readings_example["readings"]
    assert list(readings) == ["constant", "per-cycle", "coloured", "white"]
    for name, ds in readings.items():
        assert ds.poincare.shape == (1, 3, 32) and ds.lle.dims == ("gamma", "realisation")
        assert np.all(ds.status.values == 0) and np.all(np.isfinite(ds.lle.values))
        assert float(ds.poincare.std("realisation").max()) > 0  # the realisations differ
        if name != "white":  # a bounded 2 % perturbation: the period-1 orbit stays stable (LLE about -0.1)
            assert np.all(ds.lle.values < 0)
        # the white reading matched to tau = 4 periods forces far harder (s = 0.02 sqrt(8 pi)): its LLE sits
        # near 0, of either sign from one realisation to the next


def test_duffing_names_are_checked_before_any_work():
    model = duffing()
    with pytest.raises(ValueError, match=r"noise target must be one of the parameters \('delta'"):
        sg.bifurcation(model, [0.22], parameter="gamma", run=sg.Run(noise=sg.noise.ConstantSample(0.1, target="eps")))
    with pytest.raises(ValueError, match="parameter must be one of"):
        sg.bifurcation(model, [0.22], parameter="mass")
    with pytest.raises(ValueError, match="system must be a solvers.System; got Model"):
        sg.bifurcation(sg.Model(model, params=[0.3, -1.0, 1.0, 0.3, 1.2]), [0.22], parameter="gamma")
    with pytest.raises(ValueError, match="the gear sweeps eps"):
        sg.bifurcation(sg.GearParams(), [0.2], parameter="gamma")


def test_duffing_figures_draw_against_the_swept_parameter(example):
    # the figures read the case dimension of the Dataset: gamma here, with its own axis label and values
    diagram = example["diagram"]
    fig = sg.plotting.plot_bifurcation_lle(diagram)
    top, bottom = fig.axes
    drawn = np.concatenate([line.get_xdata() for line in top.lines])
    finite = np.isfinite(diagram.poincare.values)
    assert np.allclose(
        np.sort(drawn), np.sort(np.broadcast_to(diagram.gamma.values[:, None, None], finite.shape)[finite])
    )
    assert top.get_xlim() == pytest.approx((diagram.gamma.values.min(), diagram.gamma.values.max()))
    assert bottom.get_xlabel() == diagram.gamma.attrs["long_name"]
    assert np.allclose(bottom.lines[0].get_ydata(), diagram.lle.values[:, 0])
    assert sg.plotting.plot_poincare(diagram, 0.52).axes[0].get_title().endswith("gamma = 0.520")


def test_a_duffing_sweep_over_gamma_in_chunks_and_on_dask_is_bitwise_one_call_per_reading(example):
    # the guide diagram's kernel (rk4 with a tangent vector) serves both readings: no kernel of its own
    distributed = pytest.importorskip("distributed")
    model, gammas = duffing(), np.array([0.24, 0.3, 0.36])
    config = SweepConfig(
        eps=gammas,
        system=model,
        parameter="gamma",
        target="gamma",
        sigmas=(0.02,),
        readings=("constant", "per-cycle"),
        realisations=3,
        transient=20,
        record=16,
        lyapunov=True,
        seed=5,
        eps_chunk=2,
        realisation_chunk=2,
    )
    local = run_sweep(config)
    assert local.dataset.poincare.dims == ("reading", "sigma", "gamma", "realisation", "sample")
    for name in config.readings:
        noise = sg.noise.reading(name, 0.02, 2 * np.pi, target="gamma")
        run = sg.Run(seed=5, noise=noise, realisations=3)
        ref = sg.bifurcation(model, gammas, run, parameter="gamma", transient=20, record=16, lyapunov=True)
        got = local.dataset.sel(reading=name, sigma=0.02)
        for var in ("poincare", "lle", "status", "lle_mean"):
            assert np.array_equal(got[var].values, ref[var].values, equal_nan=ref[var].dtype.kind == "f"), (name, var)
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = run_sweep(config, client=client)
    xr.testing.assert_identical(remote.dataset, local.dataset)
    # a different user system's values make a different sweep: its store would refuse the other's chunks
    assert SweepConfig(**{**_fields(config), "system": duffing(delta=0.31)}).hash != config.hash
    with pytest.raises(ValueError, match="parameter"):
        SweepConfig(eps=gammas, system=model, target="gamma")
    with pytest.raises(ValueError, match="mass"):
        SweepConfig(eps=gammas, system=model, parameter="mass", target="gamma")


def _fields(config):
    return {f.name: getattr(config, f.name) for f in dataclasses.fields(config)}


def _at(cont, name, value):
    """The branch's fixed point at ``value`` of its parameter, interpolated between the points about it."""
    g, x = cont[name].values, cont.fixed_point.values
    i = int(np.flatnonzero(np.diff(np.sign(g - value)) != 0)[0])
    f = (value - g[i]) / (g[i + 1] - g[i])
    return x[i] + f * (x[i + 1] - x[i])


def test_continuation_starts_at_either_end_or_from_a_given_orbit_and_runs_either_way():
    # Duffing over its forcing amplitude gamma: the period-1 branch continued up from 0.1, down from 0.3, and
    # down from the orbit Newton finds at 0.2, each passes through that orbit (to the chords' O(ds^2))
    span = (0.1, 0.3)
    orbit = sg.periodic_orbit(duffing(), 0.2, parameter="gamma")
    up = sg.continuation(duffing(), span, parameter="gamma", max_period=1)
    down = sg.continuation(duffing(), span, parameter="gamma", max_period=1, start="high")
    middle = sg.continuation(duffing(), span, parameter="gamma", max_period=1, start=orbit, direction=-1)
    assert up.gamma.values[0] == 0.1 and up.gamma.values[1] > 0.1
    assert down.gamma.values[0] == 0.3 and down.gamma.values[1] < 0.3
    assert middle.gamma.values[0] == 0.2 and np.all(np.diff(middle.gamma.values) < 0)
    for cont in (up, down):
        np.testing.assert_allclose(_at(cont, "gamma", 0.2), orbit.x, atol=2e-3)
    np.testing.assert_allclose(middle.fixed_point.values[0], orbit.x, atol=1e-9)
    # the manifest records the start, so that each reruns
    assert sg.rerun(middle).bitwise and sg.rerun(down).bitwise


def test_a_continuation_that_cannot_start_says_what_to_try():
    far = duffing(x0=(40.0, 40.0))  # Newton from a state far off the orbit, no simulation first
    with pytest.raises(ValueError, match=r"could not start: Newton .* Try start='high' .*a longer transient"):
        sg.continuation(far, (0.1, 0.3), parameter="gamma", max_period=1, transient=0)
    with pytest.raises(ValueError, match="direction must be 1"):
        sg.continuation(duffing(), (0.1, 0.3), parameter="gamma", direction=0)
    with pytest.raises(ValueError, match="start must be 'low', 'high'"):
        sg.continuation(duffing(), (0.1, 0.3), parameter="gamma", start="middle")
    with pytest.raises(ValueError, match="start must be a state of 2 finite numbers"):
        sg.continuation(duffing(), (0.1, 0.3), parameter="gamma", start=[1.0, 2.0, 3.0])


def test_a_continuation_with_its_own_steps_reruns_from_its_manifest():
    steps = ArcSteps(ds=0.02, ds_min=1e-5, ds_max=0.04, max_points=50)
    cont = sg.continuation(duffing(), (0.1, 0.3), parameter="gamma", max_period=1, steps=steps)
    assert json.loads(cont.attrs["manifest"])["inputs"]["ds_min"] == 1e-5
    assert sg.rerun(cont).bitwise
