"""The study's escape section: the least action of a switch off the quiet, non-impacting orbit at eps = 0.35
under each reading (:func:`stochgear.escape`), the Arrhenius slopes it predicts beside the ones the
coexistence study measured, the constant sample's predicted share off the orbit beside the measured one, and
the white-noise barrier across the hysteresis band, which vanishes at the upper fold."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from solvers.periodic import ShootingError, shoot
from stochgear.analysis.barriers import escape, off_orbit_fraction
from stochgear.analysis.orbits import bifurcation_points, continuation, period_map
from stochgear.analysis.transitions import arrhenius_fit
from stochgear.core.run import Run
from stochgear.models.gear.params import GearParams
from stochgear.noise.readings import Coloured, ConstantSample, PerCycle, WhiteNoise
from stochgear.paper.coexistence import (
    CoexistenceConfig,
    constant_sample_check,
    quiet_start,
    residence_curve,
    residence_runs,
)
from stochgear.plotting.escapes import plot_escape

#: where the switching runs start, and the continuation that finds the quiet and saddle orbits there
EPS, SPAN = 0.35, (0.25, 0.45)
#: the horizons (forcing periods) and RK4 steps a mesh period of the gear's escapes: two of each, to show the
#: action does not depend on them
HORIZONS, RESOLUTIONS = (16, 24), (128, 256)
#: the eps of the white-noise barrier across the band
BAND = (0.30, 0.34, 0.38, 0.40, 0.41, 0.415)


@dataclass
class EscapeResult:
    """What :func:`escape_section` computed.

    Attributes
    ----------
    barriers : dict of str to xarray.Dataset
        Per reading, the :func:`stochgear.escape` result at :data:`EPS` (the longer horizon).
    checks : list of dict
        ``{"reading", "periods", "steps", "barrier", "converged"}``: each path-based reading at each horizon and
        resolution (:func:`horizon_ladder`).
    band : list of tuple
        ``(eps, barrier)`` of white noise across the hysteresis band.
    fold : float
        The upper fold of the quiet branch.
    report : str
        The Markdown section.
    """

    barriers: dict
    checks: list
    band: list
    fold: float
    report: str


def orbit_pair(params: GearParams, cont: xr.Dataset, eps: float):
    """The stable quiet orbit and the saddle orbit at ``eps``, by Newton from the nearest points of ``cont``: the
    quiet branch up to its first fold, the saddle branch from there to the next fold.

    Parameters
    ----------
    params : GearParams
    cont : xarray.Dataset
        A period-1 :func:`~stochgear.analysis.orbits.continuation` over the hysteresis band.
    eps : float

    Returns
    -------
    quiet, saddle : solvers.periodic.Orbit
    """
    pmap = period_map(params)
    values, stable = cont.eps.values, cont.stable.values.astype(bool)
    first_unstable = int(np.argmax(~stable))  # the quiet branch ends at the upper fold, where the saddle begins
    after = first_unstable + int(np.argmax(stable[first_unstable:]))  # ... and the saddle at the lower fold
    quiet_points = np.arange(first_unstable)
    saddle_points = np.arange(first_unstable, after)
    quiet = quiet_points[np.argmin(np.abs(values[quiet_points] - eps))]
    saddle = saddle_points[np.argmin(np.abs(values[saddle_points] - eps))]
    return (
        shoot(pmap, cont.fixed_point.values[quiet], eps, 1),
        shoot(pmap, cont.fixed_point.values[saddle], eps, 1),
    )


def escape_section(params: GearParams, measured: dict | None = None, constant: dict | None = None) -> EscapeResult:
    """The barriers at :data:`EPS` per reading, their checks, the band's barriers and the report section.

    Parameters
    ----------
    params : GearParams
    measured : dict or None
        The coexistence study's Arrhenius fits, ``{reading: {"barrier", "barrier_stderr", ...}}``.
    constant : dict or None
        The coexistence study's constant-sample check, ``{sigma: (ended off, drawn past the fold, differ)}``.

    Returns
    -------
    EscapeResult
    """
    cont = continuation(params, SPAN, max_period=1)
    quiet, saddle = orbit_pair(params, cont, EPS)
    fold = min(f for f in bifurcation_points(cont, "fold") if f > EPS)
    T = params.period
    readings = path_readings(T)
    barriers, checks = {}, []
    for name, noise in readings.items():
        barriers[name], found = horizon_ladder(params, noise, quiet, saddle)
        checks += [{"reading": name} | row for row in found]
    barriers["constant"] = escape(params, EPS, Run(noise=ConstantSample(0.05, target="eps")), start=quiet, fold=fold)
    band = []
    for eps in BAND:
        try:
            a, s = orbit_pair(params, cont, eps)
        except ShootingError:
            band.append((eps, float("nan")))
            continue
        run = Run(noise=readings["white (matched)"], steps_per_period=RESOLUTIONS[0])
        found = escape(params, eps, run, start=a, target=s, periods=HORIZONS[0], shifts=0)
        band.append((eps, float(found.barrier)))
    report = _report(barriers, checks, band, fold, T, measured or {}, constant or {})
    return EscapeResult(barriers, checks, band, fold, report)


def path_readings(T: float) -> dict:
    """The three time-varying readings of the perturbation of eps as the switching runs take them: white at
    matched intensity and the coloured reading with a correlation time of one mesh period (the barriers are
    per sigma^2, so the sigmas here are immaterial).

    Parameters
    ----------
    T : float
        The mesh period.

    Returns
    -------
    dict
        ``{"white (matched)", "coloured", "per-cycle"}`` to their noise models.
    """
    return {
        "white (matched)": WhiteNoise.matched(0.02, T, target="eps"),
        "coloured": Coloured(0.05, T, target="eps"),
        "per-cycle": PerCycle(0.05, target="eps"),
    }


def horizon_ladder(params: GearParams, noise, quiet, saddle) -> tuple:
    """The escape under ``noise`` at both :data:`HORIZONS` and both :data:`RESOLUTIONS`, each warm-started
    from the one before: the shorter horizon first (its timing tried, ``shifts=4``), the longer from it, the
    finer resolution from the coarser. A longer horizon can only lower the least action (the path may rest on
    the quiet orbit), so a rise along the ladder would show a local minimum.

    Parameters
    ----------
    params : GearParams
    noise : NoiseModel
        A path-based reading.
    quiet, saddle : solvers.periodic.Orbit
        From :func:`orbit_pair`.

    Returns
    -------
    main : xarray.Dataset
        The escape at the longer horizon and the coarser resolution.
    checks : list of dict
        ``{"periods", "steps", "barrier", "converged"}`` for each of the four.
    """
    found, checks = {}, []
    for periods in HORIZONS:
        for steps in RESOLUTIONS:
            earlier = (
                found.get((periods, RESOLUTIONS[0])) if steps != RESOLUTIONS[0] else found.get((HORIZONS[0], steps))
            )
            run = Run(noise=noise, steps_per_period=steps)
            shifts = 4 if earlier is None else 0
            ds = escape(params, EPS, run, start=quiet, target=saddle, periods=periods, shifts=shifts, guess=earlier)
            found[(periods, steps)] = ds
            checks.append(
                {"periods": periods, "steps": steps, "barrier": float(ds.barrier), "converged": int(ds.converged)}
            )
    return found[(HORIZONS[-1], RESOLUTIONS[0])], checks


def escape_after(coexisting, params: GearParams, folder, stage) -> EscapeResult:
    """:func:`escape_section` beside a coexistence study's measurements; writes each reading's Dataset.

    Parameters
    ----------
    coexisting : stochgear.paper.coexistence.CoexistenceResult
        Its Arrhenius fits, folds, quiet orbit and constant-sample switching runs.
    params : GearParams
    folder : stochgear.core.outputs.OutputFolder
        Where ``escape_<reading>.nc`` is written.
    stage : callable
        The study's ``stage(name)`` context, which logs and times the work.

    Returns
    -------
    EscapeResult
    """
    with stage("minimum-action escape"):
        fold = min(f for f in coexisting.folds if f > EPS)
        constant = constant_sample_check(coexisting.switching["constant"], EPS, fold, coexisting.quiet)
        result = escape_section(params, coexisting.fits, constant)
        for name, ds in result.barriers.items():
            folder.dataset(f"escape_{name.split()[0]}.nc", ds)
        folder.figure("escape_paths.png", escape_figure(result, params, coexisting.basins.get((EPS, "near"))))
    return result


def escape_figure(result: EscapeResult, params: GearParams, basins=None):
    """The three time-varying readings' escape paths over the basins at :data:`EPS`, and their perturbations of
    eps per unit sigma (white at matched intensity, ``sqrt(2 T)`` per sigma) over the last mesh periods.

    Parameters
    ----------
    result : EscapeResult
    params : GearParams
    basins : xarray.Dataset or None
        The coexistence study's basins on (x9, x10) at :data:`EPS`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    paths = {name: ds for name, ds in result.barriers.items() if "path" in ds}
    scales = {"white (matched)": float(np.sqrt(2.0 * params.period))}
    return plot_escape(paths, basins, periods=4.0, scales=scales)


def arrhenius_slope(name: str, barrier: float, T: float) -> float:
    """The Arrhenius slope a barrier predicts against the coexistence study's sigma.

    White noise is at matched intensity ``s = sigma sqrt(2 tau)``, ``tau = T``, so its slope in
    ``1 / sigma^2`` is the barrier per ``s^2`` over ``2 T``; the other readings' barriers are per sigma^2.

    Parameters
    ----------
    name : str
        The reading (``"white ..."``, ``"coloured"``, ``"per-cycle"``).
    barrier : float
        :func:`stochgear.escape`'s ``barrier``.
    T : float
        The mesh period.

    Returns
    -------
    float
    """
    return barrier / (2.0 * T) if name.startswith("white") else barrier


def _report(barriers, checks, band, fold, T, measured, constant) -> str:
    lines = [
        "## Why and how fast noise knocks the gear off its quiet orbit",
        "",
        f"The least action of a path from the quiet, non-impacting orbit at eps = {EPS} to the saddle orbit "
        "between the folds (`stochgear.escape`: shooting on the noise history with the adjoint of its RK4 "
        "steps) predicts the slope of log(mean residence) against 1/sigma^2 for each reading. The white "
        "reading is at matched sigma, as in the switching runs above.",
        "",
        "| reading | barrier (per sigma^2 of the reading) | predicted slope | measured slope | measured / "
        "predicted | converged | phase of the strongest noise |",
        "|---|---|---|---|---|---|---|",
    ]
    keys = {"white (matched)": "white", "coloured": "coloured", "per-cycle": "per-cycle"}
    for name, key in keys.items():
        ds = barriers[name]
        barrier = float(ds.barrier)
        slope = arrhenius_slope(name, barrier, T)
        fit = measured.get(key, {})
        got = float(fit.get("barrier", np.nan))
        ratio = got / slope if np.isfinite(got) and np.isfinite(slope) and slope > 0 else np.nan
        lines.append(
            f"| {name} | {_num(barrier)} | {_num(slope)} | {_num(got)} | {_num(ratio, '.2f')} | "
            f"{'yes' if int(ds.converged) else f'no (residual {float(ds.residual):.1e})'} | "
            f"{float(ds.escape_phase):.2f} |"
        )
    c = barriers["constant"]
    slopes = {name: arrhenius_slope(name, float(barriers[name].barrier), T) for name in keys}
    slopes["constant"] = float(c.barrier)
    order = sorted((v, k) for k, v in slopes.items() if np.isfinite(v))
    lines += [
        "",
        "At equal sigma the barriers, per sigma^2 (the lower, the likelier a switch), order the readings "
        + ", ".join(f"{k} {_num(v)}" for v, k in order)
        + " (the figure escape_paths.png draws the optimal perturbations of eps over the last mesh periods). "
        "White noise at matched intensity "
        "has the OU offset's power at zero frequency and keeps it at every frequency, where the OU's spectrum "
        "falls as 1/(1 + (2 pi f tau)^2) (tau one mesh period: 2.5 % of it at the mesh frequency); a draw held "
        "over each mesh period can alternate from one period to the next but not act within a period; a "
        "constant sample has to carry eps past the fold on its own.",
        "",
        f"The constant sample leaves the quiet orbit when its draw passes the upper fold at {fold:.4f}: "
        f"eta* = {float(c.eta_star):.4f}, barrier eta*^2/2 = {float(c.barrier):.5f} per sigma^2, exact. "
        "The share of realisations past the fold is the truncated Gaussian tail:",
        "",
        "| sigma | predicted off the quiet orbit | measured (ended off the quiet orbit) |",
        "|---|---|---|",
    ]
    for sigma in sorted(constant) or (0.02, 0.04, 0.06, 0.08, 0.10):
        predicted = off_orbit_fraction(float(c.eta_star), sigma, float(c.attrs["truncate"]))
        got = constant.get(sigma, (np.nan,))[0]
        lines.append(f"| {sigma:g} | {predicted:.1%} | {_num(got, '.1%')} |")
    lines += [
        "",
        "Each barrier at two horizons and two resolutions (the longer horizon warm-started from the shorter, the "
        "finer resolution from the coarser):",
        "",
        "| reading | " + " | ".join(f"{r['periods']} periods, {r['steps']} steps" for r in checks[:4]) + " |",
        "|---|" + "---|" * 4,
    ]
    for name in keys:
        rows = [r for r in checks if r["reading"] == name]
        lines.append(
            f"| {name} | "
            + " | ".join(_num(r["barrier"], ".5g") if r["converged"] else "not converged" for r in rows)
            + " |"
        )
    lines += [
        "",
        "Across the hysteresis band the white-noise barrier (per s^2) falls to zero at the upper fold: "
        + ", ".join(f"eps {e:g}: {_num(b)}" for e, b in band)
        + ".",
    ]
    per_cycle = barriers["per-cycle"]
    if "largest_draw" in per_cycle:
        largest = float(per_cycle.largest_draw)
        lines += [
            "",
            f"The per-cycle path's largest draw is {largest:.4f}; the reading truncates its draws at 3 sigma, so "
            f"below sigma = {largest / 3:.4f} the truncated reading cannot take this path at all.",
        ]
    return "\n".join(lines) + "\n"


def _num(value: float, spec: str = ".3e") -> str:
    return "-" if not np.isfinite(value) else format(value, spec)


@dataclass(frozen=True)
class SlopesConfig:
    """The switching runs of :func:`slopes_study`: each reading's sigmas and the mesh periods run at each.

    Attributes
    ----------
    runs : dict
        ``{reading: ((sigma, periods), ...)}``, smallest sigma first; at each sigma the runs last some tens of
        mean residences, so the smallest sigmas run longest.
    lowest : int
        The fit over the smallest ``lowest`` sigmas of each reading, beside the fit over all.
    coexistence : CoexistenceConfig
        The start set's configuration and the runs' realisations and seed.
    """

    runs: dict = field(
        default_factory=lambda: {
            "white": ((0.008, 800000), (0.0085, 250000), (0.009, 60000), (0.010, 20000), (0.011, 8000), (0.012, 4000)),
            "coloured": ((0.027, 250000), (0.03, 40000), (0.035, 12000), (0.04, 4000), (0.05, 4000)),
            "per-cycle": ((0.032, 300000), (0.035, 24000), (0.04, 8000), (0.045, 4000), (0.05, 4000)),
        }
    )
    lowest: int = 3
    coexistence: CoexistenceConfig = field(default_factory=CoexistenceConfig)


#: a check that it runs: three short runs a reading
QUICK_SLOPES = SlopesConfig(
    runs={
        name: ((s, 300), (s * 1.15, 300), (s * 1.3, 300))
        for name, s in (("white", 0.016), ("coloured", 0.06), ("per-cycle", 0.06))
    },
    lowest=2,
)


@dataclass
class SlopesResult:
    """What :func:`slopes_study` measured.

    Attributes
    ----------
    curves : dict
        ``{reading: (sigma, mean, low, high)}``, mean residences in mesh periods.
    fits : dict
        ``{reading: {"all": ..., "lowest": ..., "power": ...}}``: :func:`arrhenius_fit` over every sigma, over
        the smallest ``lowest``, and over every sigma with the prefactor's power free.
    predicted : dict
        ``{reading: predicted slope}`` from the escape's barrier.
    report : str
    """

    curves: dict
    fits: dict
    predicted: dict
    report: str


def slopes_study(folder, cfg: SlopesConfig) -> SlopesResult:
    """The Arrhenius slopes of the gear's switches off the quiet orbit, measured down to smaller sigma, beside
    the minimum-action prediction; writes ``slopes_<reading>.nc`` and ``slopes.md``.

    Parameters
    ----------
    folder : stochgear.core.outputs.OutputFolder
    cfg : SlopesConfig

    Returns
    -------
    SlopesResult
    """
    params = GearParams()
    start_set, _, quiet = quiet_start(params, cfg.coexistence)
    curves = {}
    for name, runs in cfg.runs.items():
        parts = []
        for sigma, periods in runs:
            ds = residence_runs(params, cfg.coexistence, start_set, quiet, name, [sigma], periods)
            parts.append(residence_curve(params, [sigma], ds, quiet))
            folder.dataset(f"slopes_{name}_{sigma:g}.nc", ds)
        curves[name] = tuple(np.concatenate(column) for column in zip(*parts))
    fits = {
        name: {
            "all": arrhenius_fit(*curve),
            "lowest": arrhenius_fit(*(c[: cfg.lowest] for c in curve)),
            "power": arrhenius_fit(*curve, power=True),
        }
        for name, curve in curves.items()
    }
    cont = continuation(params, SPAN, max_period=1)
    quiet_orbit, saddle = orbit_pair(params, cont, EPS)
    readings = path_readings(params.period)
    predicted = {}
    for name in cfg.runs:
        found, _ = horizon_ladder(params, readings["white (matched)" if name == "white" else name], quiet_orbit, saddle)
        predicted[name] = arrhenius_slope(name, float(found.barrier), params.period)
    report = _slopes_report(curves, fits, predicted, cfg)
    folder.text("slopes.md", report)
    return SlopesResult(curves, fits, predicted, report)


def _slopes_report(curves, fits, predicted, cfg) -> str:
    lines = [
        "## Measured Arrhenius slopes down to smaller sigma, beside the least action",
        "",
        f"Mean residence on the quiet orbit at eps = {EPS} ({cfg.coexistence.realisations} realisations from it, "
        "mesh periods; white at matched sigma):",
        "",
        "| reading | sigma | mean residence | 95 % interval |",
        "|---|---|---|---|",
    ]
    for name, (sigma, mean, low, high) in curves.items():
        lines += [f"| {name} | {s:g} | {m:.4g} | {lo:.4g} - {hi:.4g} |" for s, m, lo, hi in zip(sigma, mean, low, high)]
    lines += [
        "",
        "The slope of log(mean residence) against 1/sigma^2, fitted over every sigma, over the smallest "
        f"{cfg.lowest}, and over every sigma with a prefactor sigma^a (small-noise theory fixes the barrier, "
        "not the prefactor; a power a moves the two-parameter slope by about a sigma^2 / 2); +- is the 95 % "
        "interval:",
        "",
        "| reading | predicted slope | fit | measured slope | measured / predicted | prefactor power a | chi^2 (dof) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, fit in fits.items():
        p = predicted[name]
        for key, label in (("all", "every sigma"), ("lowest", f"smallest {cfg.lowest}"), ("power", "with sigma^a")):
            f = fit[key]
            b, e = f["barrier"], 1.96 * f["barrier_stderr"]
            a = f"{f['power']:.2f} +- {1.96 * f['power_stderr']:.2f}" if "power" in f else "-"
            dof = f["points"] - (3 if "power" in f else 2)
            lines.append(
                f"| {name} | {_num(p)} | {label} | {_num(b)} +- {_num(e, '.1e')} | "
                f"{_num(b / p, '.2f')} +- {_num(e / p, '.2f')} | {a} | {_num(f['chi2'], '.2f')} ({dof}) |"
            )
    return "\n".join(lines) + "\n"
