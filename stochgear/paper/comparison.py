"""The readings compared, end to end (``stochgear compare``): the diagrams under each reading, the critical
eps against sigma, the moments and exponents, the correlation-time sweep, and ``compare.md`` with the
findings."""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from stochgear import plotting as figures
from stochgear.analysis.response import bifurcation
from stochgear.core.outputs import OutputFolder
from stochgear.core.run import Averaging, Run
from stochgear.models.gear.checks import NegativeStiffnessWarning
from stochgear.models.gear.params import GearParams
from stochgear.noise.catalogue import READING_LABELS, reading
from stochgear.paper.landmarks import Landmark, format_table
from stochgear.paper.readings import RANDOM_READINGS, check_readings, onset_by_reading, stats_by_reading, tau_sweep
from stochgear.plotting.style import panels


def _fmt_onset(c, i, eps0) -> str:
    v, lo, hi = (float(c[k].values[i]) for k in ("critical_eps", "ci_low", "ci_high"))
    if not np.isfinite(v):
        return "not complex on the grid"
    return ("<= " if v <= eps0 + 1e-12 else "") + f"{v:.3f} [{lo:.3f}, {hi:.3f}]"


def reading_findings(
    onset: dict, stats: dict | None = None, *, sigma_probe: float = 0.04, eps0: float | None = None
) -> list[Landmark]:
    """Rows claim | paper | measured | agrees comparing the readings.

    The paper's trend is an onset moved earlier, "about 0.60 at sigma = 0.04 against 0.63": a reading
    agrees when its median onset at the sigma nearest ``sigma_probe`` lies below the deterministic one
    with the whole interval below it.

    Parameters
    ----------
    onset : dict of str to xarray.Dataset
        :func:`onset_by_reading` (sigma 0 included).
    stats : dict of str to xarray.Dataset or None
        :func:`stats_by_reading` at eps = 0.2 (the LLE stays negative; contact).
    sigma_probe : float
    eps0 : float or None
        The lowest eps searched: an onset at it is written ``<= eps0`` (it may lie below the grid).

    Returns
    -------
    list of Landmark
    """
    rows = []
    first = next(iter(onset.values()))
    sig = first.sigma.values
    if not np.any(sig == 0):
        raise ValueError("onset must include sigma = 0 (the deterministic onset)")
    i0 = int(np.argmin(sig))
    i = int(np.argmin(np.abs(sig - sigma_probe)))
    eps0 = -np.inf if eps0 is None else eps0
    det = float(first.critical_eps.values[i0])
    for name, c in onset.items():
        v, hi = float(c.critical_eps.values[i]), float(c.ci_high.values[i])
        earliest = float(np.min(c.critical.values[i]))
        rows.append(
            Landmark(
                f"onset of complex response moves earlier, {READING_LABELS[name]}, sigma = {sig[i]:g} (median)",
                "0.60 (deterministic 0.63)",
                f"{_fmt_onset(c, i, eps0)}; deterministic {det:.3f}; earliest realisation {earliest:.3f}",
                bool(v < det and hi < det),
                evidence="critical_eps.png",
            )
        )
    if stats is not None:
        for name, ds in stats.items():
            if name == "deterministic":
                continue
            e = float(ds.eps.values[0])
            high = float(ds.lle_ci_high.values[0])
            rows.append(
                Landmark(
                    f"LLE at eps = {e:g} stays negative (a noisy limit cycle), {READING_LABELS[name]}",
                    "negative (constant sample, sigma 0.03)" if name == "constant" else "not studied",
                    f"mean {float(ds.lle_mean.values[0]):.5f}, 95 % interval upper end {high:.5f}; largest "
                    f"realisation {float(np.nanmax(ds.lle.values[0])):.5f}",
                    bool(high < 0),
                    evidence="eps_0.2.png" if name == "constant" else "lle_distributions.png",
                )
            )
            minimum = float(ds.minimum.sel(quantity=ds.attrs.get("density_quantity", "x9")).values[0].min())
            loss = float(ds.contact_loss_fraction.values[0].max())
            rows.append(
                Landmark(
                    f"no loss of tooth contact at eps = {e:g}, {READING_LABELS[name]}",
                    "not studied",
                    f"min x9 {minimum:.4f} (b = 1), contact-loss fraction {loss:.3g}",
                    None,
                )
            )
    return rows


@dataclass
class CompareConfig:
    """Sizes of ``compare_readings``: eps grids, realisations, mesh periods; sigma and tau (in T)."""

    sigma: float = 0.03
    tau_periods: float = 1.0
    readings: tuple = RANDOM_READINGS
    diagram_eps: int = 201
    diagram_realisations: int = 4
    diagram_transient: int = 300
    diagram_record: int = 100
    onset_eps: tuple = (0.50, 0.75, 51)
    sigmas: tuple = (0.0, 0.01, 0.02, 0.03, 0.04, 0.05)
    onset_realisations: int = 12
    onset_transient: int = 200
    onset_periods: int = 200
    stats_eps: tuple = (0.2, 0.42, 0.7)
    stats_realisations: int = 16
    taus: tuple = (0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0)
    tau_realisations: int = 8


QUICK_COMPARE = CompareConfig(
    diagram_eps=41,
    diagram_realisations=2,
    diagram_transient=100,
    diagram_record=30,
    onset_eps=(0.50, 0.70, 11),
    sigmas=(0.0, 0.03),
    onset_realisations=4,
    onset_transient=100,
    onset_periods=100,
    stats_eps=(0.2, 0.7),
    stats_realisations=4,
    taus=(0.1, 10.0),
    tau_realisations=4,
)


def compare_readings(
    out: str | Path = "compare",
    *,
    quick: bool = False,
    config: CompareConfig | None = None,
    params: GearParams | None = None,
    seed: int = 0,
    progress: bool = True,
    log=print,
) -> dict:
    """The readings side by side at matched intensity, written into ``out`` as each part finishes.

    ``diagram_<reading>.nc`` and ``diagrams.png``; ``onset.nc`` and ``critical_eps.png``;
    ``statistics_<reading>.nc``, ``moments.md`` and ``lle_distributions.png``; ``tau_sweep.nc`` and
    ``tau_sweep.png``; ``compare.md`` (the findings as claim | paper | measured | agrees).

    Parameters
    ----------
    out : str or Path
        The folder.
    quick : bool
        The small configuration (:data:`QUICK_COMPARE`).
    config : CompareConfig or None
        Overrides ``quick``.
    params : GearParams or None
    seed : int
    progress : bool
    log : callable
        Receives the report's text.

    Returns
    -------
    dict
        ``diagrams``, ``onset``, ``statistics``, ``tau_sweep``, ``findings``, ``timings``, ``written``
        (the files), ``flagged`` (paths flagged per part).
    """
    params = GearParams() if params is None else params
    cfg = config or (QUICK_COMPARE if quick else CompareConfig())
    readings = check_readings(cfg.readings)
    folder = OutputFolder(out)
    tau = cfg.tau_periods * params.period
    timings = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", NegativeStiffnessWarning)

        t0 = time.perf_counter()
        eps = np.linspace(0.0, 1.0, cfg.diagram_eps)
        kw = dict(transient=cfg.diagram_transient, record=cfg.diagram_record, lyapunov=True)
        run = Run(seed=seed, progress=progress)
        det = bifurcation(params, eps, run, **kw)
        folder.dataset("diagram_deterministic.nc", det)
        diagrams = {}
        for name in readings:
            noisy = run.replace(
                noise=reading(name, cfg.sigma, tau, target="eps"), realisations=cfg.diagram_realisations
            )
            diagrams[name] = bifurcation(params, eps, noisy, **kw)
            folder.dataset(f"diagram_{name}.nc", diagrams[name])
        folder.figure(
            "diagrams.png",
            figures.plot_sigma_diagrams(
                det, {f"{READING_LABELS[k]}, sigma = {cfg.sigma}": v for k, v in diagrams.items()}
            ),
        )
        timings["diagrams"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        onset_eps = np.round(np.linspace(*cfg.onset_eps[:2], int(cfg.onset_eps[2])), 10)
        averaging = Averaging(transient=cfg.onset_transient, periods=cfg.onset_periods)
        onset = onset_by_reading(
            params,
            onset_eps,
            cfg.sigmas,
            readings,
            tau=tau,
            run=Run(realisations=cfg.onset_realisations, seed=seed, progress=progress),
            averaging=averaging,
        )
        folder.dataset("onset.nc", concat_readings(onset))
        folder.figure("critical_eps.png", figures.plot_critical_eps({READING_LABELS[k]: v for k, v in onset.items()}))
        timings["critical eps against sigma"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        stats = stats_by_reading(
            params,
            list(cfg.stats_eps),
            cfg.sigma,
            readings,
            tau=tau,
            run=Run(realisations=cfg.stats_realisations, seed=seed, progress=progress),
            averaging=averaging,
        )
        for name, ds in stats.items():
            folder.dataset(f"statistics_{name}.nc", ds)
        folder.text("moments.md", moments_table(stats))
        title = "largest Lyapunov exponent of each realisation under each reading"
        with panels(len(cfg.stats_eps), 1, title=title, figsize=(8, 2.6 * len(cfg.stats_eps))) as (fig, axes):
            for ax, e in zip(axes[:, 0], cfg.stats_eps):
                figures.plot_lle_distributions(
                    {READING_LABELS[k]: v.lle.sel(eps=e).values for k, v in stats.items() if k != "deterministic"},
                    eps=e,
                    ax=ax,
                    reference=float(stats["deterministic"].lle.sel(eps=e).values[0]),
                )
        folder.figure("lle_distributions.png", fig)
        timings["moments and LLE distributions"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        sweep = tau_sweep(
            params,
            onset_eps,
            cfg.sigma,
            cfg.taus,
            run=Run(realisations=cfg.tau_realisations, seed=seed, progress=progress),
            averaging=averaging,
        )
        folder.dataset("tau_sweep.nc", sweep)
        folder.figure("tau_sweep.png", figures.plot_tau_sweep(sweep))
        timings["OU correlation-time sweep"] = time.perf_counter() - t0

    rows = reading_findings(
        onset, {k: v.sel(eps=[cfg.stats_eps[0]]) for k, v in stats.items()}, eps0=float(onset_eps[0])
    )
    rows += tau_findings(sweep)
    flagged = _flagged(det, *diagrams.values(), *stats.values())
    text = _compare_text(cfg, rows, stats, timings, caught, flagged)
    folder.text("compare.md", text)
    log(text)
    return {
        "diagrams": diagrams,
        "onset": onset,
        "statistics": stats,
        "tau_sweep": sweep,
        "findings": rows,
        "timings": timings,
        "written": folder.written,
        "flagged": flagged,
    }


def concat_readings(parts: dict) -> xr.Dataset:
    """One Dataset with a ``reading`` dimension from Datasets of equal shape.

    Parameters
    ----------
    parts : dict of str to xarray.Dataset
        ``{reading: Dataset}``.

    Returns
    -------
    xarray.Dataset
    """
    names = list(parts)
    ds = xr.concat([parts[k] for k in names], dim="reading")
    return ds.assign_coords(reading=("reading", names))


def tau_findings(sweep: xr.Dataset) -> list[Landmark]:
    """Rows: at the shortest tau the OU onset is the matched white noise's; at the longest, the constant sample's.

    Parameters
    ----------
    sweep : xarray.Dataset
        A :func:`tau_sweep` result.

    Returns
    -------
    list of Landmark
    """
    rows = []
    c, w = sweep.coloured_critical_eps.values, sweep.white_critical_eps.values
    lo, hi = sweep.coloured_ci_low.values, sweep.coloured_ci_high.values
    t = sweep.tau_periods.values
    wl, wh = sweep.white_ci_low.values[0], sweep.white_ci_high.values[0]
    rows.append(
        Landmark(
            f"OU at tau = {t[0]:g} T has the onset of the matched white noise",
            "not studied",
            f"OU {c[0]:.3f} [{lo[0]:.3f}, {hi[0]:.3f}], white {w[0]:.3f} [{wl:.3f}, {wh:.3f}]",
            bool(max(lo[0], wl) <= min(hi[0], wh)),
            evidence="tau_sweep.png",
        )
    )
    cl, ch = float(sweep.constant_ci_low), float(sweep.constant_ci_high)
    rows.append(
        Landmark(
            f"OU at tau = {t[-1]:g} T has the onset of the constant sample",
            "not studied",
            f"OU {c[-1]:.3f} [{lo[-1]:.3f}, {hi[-1]:.3f}], constant sample "
            f"{float(sweep.constant_critical_eps):.3f} [{cl:.3f}, {ch:.3f}]",
            bool(max(lo[-1], cl) <= min(hi[-1], ch)),
            evidence="tau_sweep.png",
        )
    )
    return rows


def moments_table(stats: dict, quantity: str = "x9") -> str:
    """Markdown: mean, variance, skewness, kurtosis of ``quantity`` (mean over realisations), LLE, DLF per
    reading and eps.

    Parameters
    ----------
    stats : dict of str to xarray.Dataset
        :func:`stats_by_reading`.
    quantity : str
        A state or observable name.

    Returns
    -------
    str
    """
    lines = [
        f"| reading | eps | mean {quantity} | variance | skewness | kurtosis | LLE (mean) | "
        "dynamic load factor | impact regime |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, ds in stats.items():
        m = ds.moment.sel(quantity=quantity)
        for k, e in enumerate(ds.eps.values):
            vals = [
                float(np.nanmean(m.sel(statistic=s).values[k])) for s in ("mean", "variance", "skewness", "kurtosis")
            ]
            regimes = ", ".join(sorted(set(str(v) for v in ds.impact_regime.values[k])))
            lines.append(
                f"| {READING_LABELS[name]} | {e:g} | {vals[0]:.5f} | {vals[1]:.4g} | {vals[2]:.3f} | "
                f"{vals[3]:.3f} | {float(ds.lle_mean.values[k]):.4g} | "
                f"{float(np.nanmean(ds.dynamic_load_factor.values[k])):.3f} | {regimes} |"
            )
    return "\n".join(lines) + "\n"


def _flagged(*datasets) -> int:
    return int(sum(int((ds.status != 0).sum()) for ds in datasets))


def _compare_text(cfg, rows, stats, timings, caught, flagged) -> str:
    lines = [
        "# The readings of the random perturbation, side by side",
        "",
        f"Matched intensity: sigma = {cfg.sigma}; coloured noise with correlation time tau = "
        f"{cfg.tau_periods:g} T; white noise matched by s = sigma sqrt(2 tau). Critical eps: first eps with "
        "LLE - 2 s.e. > 0 and 0-1 K > 0.5 per realisation, median over realisations with a 95 % "
        f"bootstrap interval, on eps {cfg.onset_eps[0]}..{cfg.onset_eps[1]} ({cfg.onset_eps[2]} values), "
        f"{cfg.onset_realisations} realisations, {cfg.onset_transient} + {cfg.onset_periods} mesh periods.",
        f"Paths flagged (diverged): {flagged}.",
        "",
        "## Findings",
        "",
        format_table(rows),
        "",
        "## Moments of x9, LLE and gear indicators",
        "",
        moments_table(stats),
        "## Notes",
        "",
    ]
    lines += [f"- {msg}" for msg in sorted({str(w.message) for w in caught})] or ["- none"]
    lines += ["", "## Wall time", ""] + [f"- {k}: {v:.1f} s" for k, v in timings.items()]
    return "\n".join(lines) + "\n"
