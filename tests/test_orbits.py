"""Periodic orbits, Floquet multipliers and continuation (solvers.periodic, stochgear.analysis.orbits).

References independent of the code under test: the Mathieu characteristic values of
scipy.special, finite differences of scipy's solve_ivp flow, Liouville's formula
det M = exp(trace J * kT), the decay of a perturbation simulated by the fixed-step
engine, and the regime of the brute-force diagram on either side of each point.
"""

import math

import numpy as np
import pytest
import scipy.special
from numba import njit

import solvers
import stochgear as sg
from solvers.periodic import ArcSteps, PeriodMap, ShootingError, continue_branch, shoot
from solvers.reference import scipy_rhs
from stochgear.analysis.orbits import bifurcation_table, continuation, period_map, periodic_orbit
from stochgear.models.gear.forms import HELICAL

# --- the linear Mathieu equation y'' + (a - 2 q cos 2t) y = 0 (period pi) -------------------------


@njit(inline="always")
def _mathieu_terms(t, q):
    return (math.cos(2.0 * t),)


@njit(inline="always")
def _mathieu_drift(t, tt, q, P, X, D, j):
    D[0, j] = X[1, j]
    D[1, j] = -(P[0, j] - 2.0 * P[1, j] * tt[0]) * X[0, j]


@njit(inline="always")
def _mathieu_tangent(t, tt, q, P, X, V, out, j):
    out[0, j] = V[1, j]
    out[1, j] = -(P[0, j] - 2.0 * P[1, j] * tt[0]) * V[0, j]


@njit(inline="always")
def _mathieu_direction(t, tt, q, P, X, G, j, k):
    G[0, j] = 0.0
    G[1, j] = -X[0, j] if k == 0 else 2.0 * tt[0] * X[0, j]


MATHIEU = solvers.System(
    name="mathieu",
    state_names=("y", "v"),
    param_names=("a", "q"),
    constant_names=("unused",),
    drift=_mathieu_drift,
    time_terms=_mathieu_terms,
    tangent=_mathieu_tangent,
    noise_direction=_mathieu_direction,
)


# both compile kernels of their own (the Duffing continuation checks a user system in the fast set)
@pytest.mark.slow
@pytest.mark.parametrize("method", ["rk4", "dopri5"])
def test_mathieu_first_tongue_located_to_1e4(method):
    """y = 0 loses stability where a period-2pi solution exists: the pi-map has the multiplier -1 at
    a = b1(q) and a = a1(q), the boundaries of the first instability tongue."""
    q = 1.0
    pmap = PeriodMap(MATHIEU, np.array([0.0, q]), (0.0,), 0, math.pi, steps_per_period=512, method=method)
    start = shoot(pmap, np.zeros(2), -0.3)
    branch = continue_branch(pmap, start, (-0.3, 2.2), steps=ArcSteps(ds_max=0.05), tests=("period-doubling",))
    located = sorted(b.p for b in branch.bifurcations)
    expected = [scipy.special.mathieu_b(1, q), scipy.special.mathieu_a(1, q)]  # -0.1102, 1.8591
    assert len(located) == 2
    assert np.allclose(located, expected, atol=1e-4), (located, expected)
    # the two multipliers meet at -1 there (det M = 1): a double root, so its error is the square root
    # of the test function's, about 1e-5
    assert all(abs(b.critical + 1) < 1e-4 for b in branch.bifurcations), [b.critical for b in branch.bifurcations]
    # inside the tongue the trivial orbit is unstable, outside it is stable (neutral: |mu| = 1)
    inside = [o for o in branch.orbits if expected[0] + 0.05 < o.p < expected[1] - 0.05]
    assert inside and all(np.max(np.abs(o.multipliers)) > 1 + 1e-6 for o in inside)


# --- the gear ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tree():
    return continuation(sg.GearParams(), (0.0, 1.0), max_period=2)


def _bif(tree, kind, lo, hi, period=1):
    rows = [r for r in bifurcation_table(tree) if r["kind"] == kind and lo < r["eps"] < hi and r["period"] == period]
    assert len(rows) == 1, (kind, lo, hi, bifurcation_table(tree))
    i = int(np.nonzero(np.isclose(tree.bifurcation_eps.values, rows[0]["eps"], rtol=0, atol=0))[0][0])
    return rows[0], tree.bifurcation_state.values[i]


def test_monodromy_matches_finite_differences_of_scipy_flow():
    """At eps = 0.45 the period-1 orbit loses contact in every period (the Jacobian jumps): the monodromy
    and d/d eps from the variational equations equal central differences of solve_ivp's flow."""
    params = sg.GearParams()
    orbit = periodic_orbit(params, 0.45)
    pmap = period_map(params)
    assert orbit.section[0, 8] > 0 and min(pmap(orbit.x, 0.45, 1).section[:, 8]) > 0
    from scipy.integrate import solve_ivp

    T = params.period

    def flow(x, eps):
        rhs = scipy_rhs(HELICAL.system, HELICAL.parameters(params, eps)[:, 0], HELICAL.constants(params))
        return solve_ivp(rhs, (0.0, T), x, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]

    d = 1e-5  # smaller steps drown in the adaptive step pattern's noise near the contact kinks
    fd = np.column_stack([(flow(orbit.x + d * e, 0.45) - flow(orbit.x - d * e, 0.45)) / (2 * d) for e in np.eye(10)])
    dp = (flow(orbit.x, 0.45 + d) - flow(orbit.x, 0.45 - d)) / (2 * d)
    # the differences are good to about 2e-5: near the contact kinks the reference's step pattern differs
    # between x + d e and x - d e (scipy 1.17: 6e-6 at d = 3e-6, 2e-5 at 1e-5 and 1.5e-5 at 3e-5; the median
    # entry to 5e-8); entries are up to 2.2, and a wrong jump of the Jacobian at contact is off by 1e-2 or more
    assert np.max(np.abs(fd - orbit.monodromy)) < 5e-5
    assert np.max(np.abs(dp - orbit.d_parameter)) < 5e-5
    assert np.median(np.abs(fd - orbit.monodromy)) < 1e-6
    # the simulated orbit's own minimum of x9 over the period: contact is lost (x9 < 1)
    sol = solvers.solve(
        HELICAL.system,
        orbit.x[:, None],
        HELICAL.parameters(params, 0.45),
        HELICAL.constants(params),
        t_span=(0, T),
        dt=T / 512,
        record=[*(solvers.Samples(0, T / 512, 512),)],
    )
    assert sol.samples[0][:, 8, 0].min() < 1.0


def test_liouville_on_every_continuation_point(tree):
    """det M = exp(trace J * k T) (trace J constant), on every point of every branch, stable or not."""
    trace = HELICAL.jacobian_trace(sg.GearParams())
    mu = tree.multiplier_real.values + 1j * tree.multiplier_imag.values
    log_det = np.sum(np.log(np.abs(mu)), axis=1)
    expected = trace * tree.period.values * sg.GearParams().period
    assert np.max(np.abs(log_det - expected)) < 1e-6


def test_eps02_multipliers_inside_and_match_simulated_decay():
    """At eps = 0.2 every multiplier lies inside the unit circle, and a perturbed orbit simulated by
    the fixed-step engine returns at the rate |mu_1| per mesh period."""
    params = sg.GearParams()
    orbit = periodic_orbit(params, 0.2)
    assert orbit.stable and np.max(np.abs(orbit.multipliers)) < 1
    rng = np.random.default_rng(3)
    x0 = orbit.x + 1e-3 * rng.standard_normal(10)
    T = params.period
    sol = solvers.solve(
        HELICAL.system,
        x0[:, None],
        HELICAL.parameters(params, 0.2),
        HELICAL.constants(params),
        t_span=(0, 60 * T),
        dt=T / 256,
        record=[*(solvers.Samples(0, T, 61),)],
    )
    dist = np.linalg.norm(sol.samples[0][:, :, 0] - orbit.x, axis=1)
    n = np.arange(15, 56)
    rate = math.exp(np.polyfit(n, np.log(dist[n]), 1)[0])
    assert abs(rate - abs(orbit.multipliers[0])) < 3e-3, (rate, orbit.multipliers[0])


def test_gear_bifurcations_typed_and_located(tree):
    """The fold pair of the jump, the Neimark-Sacker points of the quasi-periodic window and the
    period-doublings are found, each with its multiplier on the unit circle; shooting at fixed eps
    2e-6 either side (no continuation involved) sees the stability change there."""
    params = sg.GearParams()
    pmap = period_map(params)
    for kind, lo, hi in (
        ("fold", 0.25, 0.30),
        ("fold", 0.40, 0.45),
        ("neimark-sacker", 0.33, 0.38),
        ("neimark-sacker", 0.44, 0.50),
        ("period-doubling", 0.55, 0.65),
    ):
        row, x = _bif(tree, kind, lo, hi)
        c = row["critical"]
        assert abs(abs(c) - 1) < 1e-6
        target = {"fold": 1.0, "period-doubling": -1.0}.get(kind)
        if target is not None:
            assert abs(c - target) < 1e-6
        else:
            assert abs(c.imag) > 0.1
        if kind == "fold":
            # eps turns at the fold: the branch's points next to it (in eps and in state) lie on one side
            near = (
                (np.abs(tree.eps.values - row["eps"]) < 0.02)
                & (tree.on_branch.values == 0)
                & (np.max(np.abs(tree.fixed_point.values - x), axis=1) < 5e-3)
            )
            side = np.sign(tree.eps.values[near] - row["eps"])
            assert near.sum() >= 2 and (np.all(side <= 0) or np.all(side >= 0)), (row, side)
            continue
        below, above = (shoot(pmap, x, row["eps"] + s * 2e-6) for s in (-1, 1))
        if kind == "neimark-sacker":
            assert below.stable != above.stable or below.unstable_count != above.unstable_count
        else:
            assert np.sum(below.multipliers.real < -1) != np.sum(above.multipliers.real < -1)
    row, _ = _bif(tree, "period-doubling", 0.58, 0.59, period=2)  # the period-2 orbit doubles again
    assert abs(row["critical"] + 1) < 1e-6


def test_brute_force_diagram_changes_regime_at_the_located_points(tree):
    """The brute-force diagram started on the continued orbit: period-1 below the Neimark-Sacker point and
    not above; the non-impact period-1 orbit followed up to the fold, gone after it (the jump); period-2
    below the doubling of the period-2 orbit and period-4 above."""
    params = sg.GearParams()
    ns, x_ns = _bif(tree, "neimark-sacker", 0.33, 0.38)
    fold, x_fold = _bif(tree, "fold", 0.40, 0.45)
    pd2, x_pd2 = _bif(tree, "period-doubling", 0.58, 0.59, period=2)
    for point, x, delta, below, above in (
        (ns, x_ns, 0.006, "period-1", None),
        (fold, x_fold, 0.004, "period-1", None),
        (pd2, x_pd2, 0.0006, "period-2", "period-4"),
    ):
        eps = [point["eps"] - delta, point["eps"] + delta]
        d = sg.bifurcation(sg.Gear(params, x0=x), eps, transient=2500, record=64, tol=1e-5)
        labels = [str(v) for v in d.periodicity.values[:, 0]]
        assert labels[0] == below, (point, labels)
        assert labels[1] != below and (above is None or labels[1] == above), (point, labels)
    # after the fold the section point is far from the non-impact orbit (x9 about 1.019 there)
    d = sg.bifurcation(sg.Gear(params, x0=x_fold), [fold["eps"] + 0.004], transient=600, record=64)
    assert np.max(np.abs(d.poincare.values - x_fold[8])) > 1e-2


def test_continuation_dataset_and_figure(tree, tmp_path):
    import xarray as xr

    from stochgear import plotting as figures

    path = tmp_path / "c.nc"
    tree.to_netcdf(path)
    back = xr.open_dataset(path)
    assert back.sizes["bifurcation"] == tree.sizes["bifurcation"] and back.attrs["map_evaluations"] > 0
    assert set(back.branch_period.values) == {1, 2}
    assert back.eps.min() >= 0 and back.eps.max() <= 1
    fig = figures.plot_continuation(tree)
    styles = {line.get_linestyle() for line in fig.axes[0].get_lines()}
    assert {"-", "--"} <= styles
    texts = [t.get_text().split()[0] for t in fig.axes[0].texts]
    assert {"F", "PD", "NS"} <= set(texts)


def test_bad_inputs_are_refused_before_work():
    params = sg.GearParams()
    with pytest.raises(ValueError, match="span must be"):
        continuation(params, (0.6, 0.2))
    with pytest.raises(ValueError, match="max_period"):
        continuation(params, (0.0, 1.0), max_period=0)
    with pytest.raises(ValueError, match="eps"):
        periodic_orbit(params, 1.5)
    with pytest.raises(ValueError, match="x_guess"):
        shoot(period_map(params), np.zeros(3), 0.2)
    with pytest.raises(ValueError, match="tests"):
        continue_branch(period_map(params), periodic_orbit(params, 0.2, transient=50), (0.0, 1.0), tests=("cusp",))
    with pytest.raises(ValueError, match="tangent or variational"):
        solvers.solve(
            HELICAL.system,
            np.zeros((10, 1)),
            HELICAL.parameters(params, 0.2),
            HELICAL.constants(params),
            t_span=(0, 1),
            dt=0.1,
            record=[solvers.Tangent(1, 0.1, 0.0, 1), solvers.Variational()],
        )
    with pytest.raises(ValueError, match="Variational.parameter"):
        solvers.Variational(parameter=-1)
    with pytest.raises(ShootingError):
        shoot(period_map(params), np.full(10, 1e3), 0.2, max_iter=1)


def test_report_lists_the_located_points_beside_the_landmarks(tree):
    from stochgear.paper.landmarks import PAPER_LANDMARKS, located_points_report

    text = located_points_report(tree)
    rows = bifurcation_table(tree)
    for eps, _, kind in PAPER_LANDMARKS:
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| {eps} "))
        near = [r for r in rows if r["kind"] == kind and abs(r["eps"] - eps) <= 0.15]
        best = min(near, key=lambda r: abs(r["eps"] - eps))
        assert all(f"{r['eps']:.6f}" in line for r in near), line
        assert line.endswith(f"{best['eps']:.6f}, {best['eps'] - eps:+.3f} |"), line
    for r in rows:
        assert f"| {r['kind']} | {r['period']} | {r['eps']:.6f} |" in text


def test_continuation_experiment_quick(capsys, tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "experiments" / "continuation.py"
    spec = importlib.util.spec_from_file_location("continuation_experiment", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    result = module.main(["--quick", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert "period-1 continuation / brute force" in out and (tmp_path / "continuation.png").exists()
    # the period-1 branch alone is the tree's first branch, point for point
    one, tree = result["period1"], result["continuation"]
    n = one.sizes["point"]
    assert np.array_equal(one.fixed_point.values, tree.fixed_point.values[:n])


def test_reproduce_report_has_the_located_points(tmp_path):
    """The study's report lists the continuation's points (a tiny study; --quick leaves continuation out)."""
    import dataclasses

    from stochgear.paper.reproduction import QUICK, reproduce

    small = dict(sigmas=(0.03,), sigma_realisations=2, sigma_transient=50, sigma_record=32, eps02_realisations=2)
    small |= dict(eps02_periods=20, readings=("constant",), onset_eps=(0.5, 0.7, 5), reading_realisations=2)
    small |= dict(reading_transient=50, reading_periods=50, transient=100)
    cfg = dataclasses.replace(QUICK, n_eps=21, continuation_max_period=1, **small)
    result = reproduce(tmp_path / "r", config=cfg, progress=False, log=lambda *a: None)
    report = (tmp_path / "r" / "report.md").read_text()
    cont = result["continuation"]
    assert "## Bifurcation points located by continuation" in report
    assert "## The smearing predicted without Monte Carlo" in report
    assert all(
        (tmp_path / "r" / f).exists()
        for f in ("small_noise_along.nc", "small_noise_spread.png", "small_noise_band.png")
    )
    for r in bifurcation_table(cont):
        assert f"| {r['kind']} | 1 | {r['eps']:.6f} |" in report
    assert (tmp_path / "r" / "continuation.png").stat().st_size > 20_000
    assert (tmp_path / "r" / "continuation.nc").exists()


@pytest.mark.slow  # the spur model's adaptive kernels of its own
def test_spur_branches_are_each_kept_once():
    """A period-2 bubble joins two period-doublings of the period-1 orbit: it is continued once, so no
    period-doubling is the start or the end of two period-2 branches."""
    cont = continuation(sg.Gear(sg.GearParams(), model="spur"), (0.0, 1.0), max_period=2)
    pd = [r["eps"] for r in bifurcation_table(cont) if r["kind"] == "period-doubling" and r["period"] == 1]
    assert len(pd) >= 3
    used = {e: 0 for e in pd}
    for b in np.nonzero(cont.branch_period.values == 2)[0]:
        eps = cont.eps.values[cont.on_branch.values == b]
        for e in pd:
            starts_here = abs(eps[0] - e) < 1e-3
            ends_here = cont.branch_stop.values[b] == "merged" and min(eps[-2:]) - 1e-9 <= e <= max(eps[-2:]) + 1e-9
            used[e] += int(starts_here) + int(ends_here)
        assert any(abs(eps[0] - e) < 1e-3 for e in pd)  # every period-2 branch starts at a period-doubling
    assert max(used.values()) == 1 and sum(used.values()) >= 3, used


def test_bifurcation_points_are_the_tables_values_of_one_kind_in_order(tree):
    from stochgear.analysis.orbits import bifurcation_points

    folds = bifurcation_points(tree, "fold")
    assert folds == sorted(
        float(e) for k, e in zip(tree.bifurcation_kind.values, tree.bifurcation_eps.values) if k == "fold"
    )
    assert len(folds) >= 2 and any(0.25 < f < 0.30 for f in folds) and any(0.40 < f < 0.45 for f in folds)
    with pytest.raises(ValueError, match="kind must be one of"):
        bifurcation_points(tree, "saddle-node")
