"""The paper's whole study, end to end, and ``report.md``: each claim beside the measured figure.

Used by ``stochgear reproduce`` and ``experiments/reproduce_paper.py``. Steps, each
written into the output folder as soon as it finishes (an interrupted run keeps them):

1. the deterministic diagram with the largest Lyapunov exponent beneath it;
2. the continuation sweeps up and down (coexisting attractors, the jump);
3. at eps = 0.2, the deterministic response beside the paper's sigma = 0.03
   (time history, phase portrait, Poincaré map, LLE of every realisation);
4. the diagrams for sigma = 0.01 ... 0.05 (the paper's reading, the constant
   sample) and the table of their effects, computed: smearing, the cascade
   obscured, the onset of complex response;
5. our own findings: the onset and the eps = 0.2 response under the other readings;
6. each landmark against each unknown of the paper and the coupling fitted to its
   landmarks (:mod:`stochgear.paper.sensitivity`; the full configuration only);
7. the coexisting attractors of the hysteresis band: basins, basin fractions across
   eps beside the folds, switching under each reading (:mod:`stochgear.paper.coexistence`;
   the full configuration only);
8. run-up, reliability against contact loss and fatigue (:mod:`stochgear.paper.engineering`; the full
   configuration only).

Every run integrates the tangent vector with the state (``lyapunov=True``), so the
whole study needs one compiled kernel per noise kind.
"""

from __future__ import annotations

import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stochgear import plotting as figures
from stochgear.analysis import statistics as st
from stochgear.analysis.orbits import continuation
from stochgear.analysis.readouts import critical_eps
from stochgear.analysis.response import bifurcation, hysteresis, simulate
from stochgear.core.outputs import OutputFolder
from stochgear.core.run import Averaging, Run
from stochgear.models.gear.checks import NegativeStiffnessWarning
from stochgear.models.gear.params import GearParams
from stochgear.noise.catalogue import READING_LABELS
from stochgear.noise.readings import ConstantSample
from stochgear.paper.coexistence import FULL as COEXISTENCE
from stochgear.paper.coexistence import coexistence_study
from stochgear.paper.comparison import concat_readings, reading_findings
from stochgear.paper.engineering import engineering_section
from stochgear.paper.escape_study import escape_after
from stochgear.paper.landmarks import (  # noqa: F401 - SWEEPS_ATOL, sweeps_differ: the study's names too
    CASCADE_WINDOW,
    SWEEPS_ATOL,
    Landmark,
    format_table,
    hysteresis_rows,
    located_points_report,
    paper_landmarks,
    regime_runs,
    sweeps_differ,
)
from stochgear.paper.readings import RANDOM_READINGS, onset_by_reading, stats_by_reading
from stochgear.paper.sensitivity import FULL as SENSITIVITY
from stochgear.paper.sensitivity_report import sensitivity_study
from stochgear.paper.small_noise_study import small_noise_section


@dataclass(frozen=True)
class StudyConfig:
    """Sizes of the study: eps grid, mesh periods (transient + recorded), realisations."""

    n_eps: int = 401
    transient: int = 600
    record: int = 100
    sigmas: tuple = (0.01, 0.02, 0.03, 0.04, 0.05)
    sigma_realisations: int = 8
    sigma_transient: int = 300
    sigma_record: int = 100
    eps02_sigma: float = 0.03
    eps02_realisations: int = 12
    eps02_periods: int = 100
    readings: tuple = RANDOM_READINGS
    reading_sigmas: tuple = (0.0, 0.02, 0.04)
    onset_eps: tuple = (0.50, 0.75, 51)
    reading_realisations: int = 8
    reading_transient: int = 150
    reading_periods: int = 150
    continuation_max_period: int = 4  # 0: no continuation
    sensitivity: bool = True  # the landmarks against each unknown of the paper (stochgear.paper.sensitivity)
    coexistence: bool = True  # basins, fractions across eps and switching (stochgear.paper.coexistence)
    engineering: bool = True  # run-up, reliability, fatigue (stochgear.paper.engineering)


FULL = StudyConfig()


# --quick: one compiled kernel (the coloured and white readings would each compile their own)
QUICK = StudyConfig(
    n_eps=101,
    transient=200,
    record=64,
    sigmas=(0.01, 0.03, 0.05),
    sigma_realisations=4,
    sigma_transient=150,
    sigma_record=64,
    eps02_realisations=4,
    eps02_periods=50,
    readings=("constant", "per-cycle"),
    reading_sigmas=(0.0, 0.04),
    onset_eps=(0.50, 0.70, 21),
    reading_realisations=4,
    reading_transient=100,
    reading_periods=100,
    continuation_max_period=0,
    sensitivity=False,
    coexistence=False,
    engineering=False,
)


def reproduce(
    out: str | Path = "results",
    *,
    quick: bool = False,
    config: StudyConfig | None = None,
    params: GearParams | None = None,
    steps_per_period: int = 256,
    seed: int = 0,
    progress: bool = True,
    log=print,
) -> dict:
    """Run the study into ``out`` (NetCDF, PNG, ``report.md``).

    Parameters
    ----------
    out : str or Path
        The folder.
    quick : bool
        The small configuration (:data:`QUICK`).
    config : StudyConfig or None
        Overrides ``quick``.
    params : GearParams or None
    steps_per_period : int
    seed : int
    progress : bool
    log : callable
        Receives the report's text and the progress lines.

    Returns
    -------
    dict
        The Datasets (``diagram``, ``sweep_up``, ``sweep_down``, ``eps_0.2``, ``eps_0.2_noisy``,
        ``sigma_diagrams``, ``onset``, ``readings_eps_0.2``, ``continuation``; ``small_noise``, a
        :class:`~stochgear.paper.small_noise_study.SmallNoiseResult`; ``sensitivity``, a
        :class:`~stochgear.paper.sensitivity_report.SensitivityResult` or ``None``; ``coexistence``, a
        :class:`~stochgear.paper.coexistence.CoexistenceResult` or ``None``), the report rows
        (``paper_rows``, ``own_rows``), the wall times ``timings`` (s), the files ``written`` and the
        paths ``flagged``.
    """
    study = _Study(
        GearParams() if params is None else params,
        config or (QUICK if quick else FULL),
        steps_per_period,
        seed,
        progress,
        OutputFolder(out),
        log,
    )
    cfg = study.cfg
    eps = np.linspace(0.0, 1.0, cfg.n_eps)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", NegativeStiffnessWarning)
        diagram = study.deterministic_diagram(eps)
        cont = study.continued_orbits(diagram)
        up, down = study.sweeps(eps)
        sim_det, sim_noisy = study.eps02()
        noisy, effects, effect_rows = study.sigma_diagrams(diagram, eps)
        with study.stage("the small-noise prediction"):
            small = small_noise_section(study.params, diagram, noisy)
            study.folder.dataset("small_noise_along.nc", small.along)
            study.folder.figure("small_noise_spread.png", small.figure())
            study.folder.figure("small_noise_band.png", small.band_figure())
        onset_eps, onset, stats = study.other_readings()
        sensitivity = study.unknowns()
        coexisting = study.coexisting()
        escaping = coexisting and escape_after(coexisting, study.params, study.folder, study.stage)
        engineering = (
            engineering_section(study.params, study.folder, study.stage, seed=seed) if cfg.engineering else None
        )

    paper_rows = (
        paper_landmarks(diagram, up=up, down=down)
        + hysteresis_rows(up, down)
        + eps02_rows(sim_det, sim_noisy, cfg.eps02_sigma)
        + effect_rows
    )
    own_rows = reading_findings(onset, stats, eps0=float(onset_eps[0]))
    flagged = sum(
        int((ds.status != 0).sum()) for ds in (diagram, up, down, sim_det, sim_noisy, *noisy.values(), *stats.values())
    )
    text = _report(
        study.params,
        cfg,
        steps_per_period,
        seed,
        paper_rows,
        own_rows,
        diagram,
        effects,
        study.timings,
        sorted({str(w.message) for w in caught}),
        flagged,
        cont,
    )
    for part in (small, sensitivity, coexisting, escaping, engineering):
        if part is not None:
            text += "\n\n" + part.report
    study.folder.text("report.md", text)
    log(text)
    return {
        "diagram": diagram,
        "sweep_up": up,
        "sweep_down": down,
        "eps_0.2": sim_det,
        "eps_0.2_noisy": sim_noisy,
        "sigma_diagrams": noisy,
        "onset": onset,
        "readings_eps_0.2": stats,
        "paper_rows": paper_rows,
        "own_rows": own_rows,
        "timings": study.timings,
        "written": study.folder.written,
        "flagged": flagged,
        "continuation": cont,
        "small_noise": small,
        "sensitivity": sensitivity,
        "coexistence": coexisting,
        "escape": escaping,
        "engineering": engineering,
    }


@dataclass
class _Study:
    """The settings of one :func:`reproduce` run, its output folder and the wall time of each stage.

    Each method is one stage of the study: it runs its analyses, writes their Datasets and figures
    into the folder as soon as they are computed, logs its wall time and returns its Datasets.
    """

    params: GearParams
    cfg: StudyConfig
    steps_per_period: int
    seed: int
    progress: bool
    folder: OutputFolder
    log: object
    timings: dict = field(default_factory=dict)

    @contextmanager
    def stage(self, name: str):
        """Time the stage ``name`` into :attr:`timings` (s) and log it.

        Parameters
        ----------
        name : str
            The stage, as the report names it.

        Yields
        ------
        None
        """
        begin = time.perf_counter()
        yield
        self.timings[name] = time.perf_counter() - begin
        self.log(f"[{name}: {self.timings[name]:.1f} s]")

    def deterministic(self) -> dict:
        """The run and options of the deterministic diagrams and sweeps (with the LLE).

        Returns
        -------
        dict
        """
        cfg = self.cfg
        return dict(
            run=Run(steps_per_period=self.steps_per_period, progress=self.progress),
            transient=cfg.transient,
            record=cfg.record,
            lyapunov=True,
        )

    def deterministic_diagram(self, eps: np.ndarray):
        """Stage 1: the deterministic diagram with the LLE beneath it.

        Parameters
        ----------
        eps : ndarray (n_eps,)

        Returns
        -------
        xarray.Dataset
        """
        with self.stage("deterministic diagram with LLE"):
            diagram = bifurcation(self.params, eps, **self.deterministic())
            self.folder.dataset("diagram.nc", diagram)
            poincare = figures.plot_bifurcation(
                diagram, kind="poincare", title="deterministic diagram: Poincare samples (t = kT)"
            )
            self.folder.figure("bifurcation_poincare.png", poincare)
            maxima = figures.plot_bifurcation(diagram, kind="maxima", title="deterministic diagram: local maxima of x9")
            self.folder.figure("bifurcation_maxima.png", maxima)
            self.folder.figure(
                "bifurcation_lle.png",
                figures.plot_bifurcation_lle(diagram, title="deterministic diagram and largest Lyapunov exponent"),
            )
        return diagram

    def unknowns(self):
        """Each landmark against each unknown of the paper, and the fitted coupling (``None`` when not configured).

        Returns
        -------
        stochgear.paper.sensitivity_report.SensitivityResult or None
        """
        if not self.cfg.sensitivity:
            return None
        with self.stage("the paper's unknowns (sensitivity)"):
            return sensitivity_study(self.folder, SENSITIVITY, self.params, log=self.log)

    def coexisting(self):
        """The coexisting attractors: basins, fractions across eps, switching (``None`` when not configured).

        Returns
        -------
        stochgear.paper.coexistence.CoexistenceResult or None
        """
        if not self.cfg.coexistence:
            return None
        with self.stage("coexisting attractors (basins, fractions, switching)"):
            return coexistence_study(self.folder, COEXISTENCE, self.params, log=self.log)

    def continued_orbits(self, diagram):
        """The periodic orbits by continuation in eps (``None`` when the configuration has none).

        Parameters
        ----------
        diagram : xarray.Dataset
            The deterministic diagram, drawn beneath the branches.

        Returns
        -------
        xarray.Dataset or None
        """
        if self.cfg.continuation_max_period <= 0:
            return None
        with self.stage("periodic orbits by continuation"):
            cont = continuation(self.params, (0.0, 1.0), max_period=self.cfg.continuation_max_period)
            self.folder.dataset("continuation.nc", cont)
            overview = figures.plot_continuation_overview(cont, diagram, window=CASCADE_WINDOW)
            self.folder.figure("continuation.png", overview)
        return cont

    def sweeps(self, eps: np.ndarray) -> tuple:
        """Stage 2: the sweeps up and down (each eps continued from its neighbour).

        Parameters
        ----------
        eps : ndarray (n_eps,)

        Returns
        -------
        (xarray.Dataset, xarray.Dataset)
        """
        with self.stage("sweeps up and down"):
            up, down = hysteresis(self.params, eps, **self.deterministic())
            self.folder.dataset("sweep_up.nc", up)
            self.folder.dataset("sweep_down.nc", down)
            fig = figures.plot_sweeps(
                up,
                down,
                differ=sweeps_differ(up, down, atol=SWEEPS_ATOL),
                meaning=f"where their mean section values differ by more than {SWEEPS_ATOL:g}",
            )
            self.folder.figure("bifurcation_sweeps.png", fig)
        return up, down

    def eps02(self) -> tuple:
        """Stage 3: eps = 0.2, deterministic and under the paper's sigma.

        Returns
        -------
        (xarray.Dataset, xarray.Dataset)
        """
        cfg = self.cfg
        with self.stage("eps = 0.2, deterministic and noisy"):
            sim_kw = dict(periods=cfg.eps02_periods, transient=cfg.transient, lyapunov=True)
            run = Run(steps_per_period=self.steps_per_period, progress=self.progress)
            sim_det = simulate(self.params, 0.2, run, **sim_kw)
            noise = ConstantSample(cfg.eps02_sigma, target="eps")
            noisy = run.replace(noise=noise, realisations=cfg.eps02_realisations, seed=self.seed)
            sim_noisy = simulate(self.params, 0.2, noisy, **sim_kw)
            self.folder.dataset("eps_0.2.nc", sim_det)
            self.folder.dataset(f"eps_0.2_sigma{cfg.eps02_sigma:g}.nc", sim_noisy)
            label = f"constant sample, sigma = {cfg.eps02_sigma:g}"
            self.folder.figure("eps_0.2.png", figures.plot_noisy_beside_deterministic(sim_det, sim_noisy, label=label))
            overview = figures.plot_overview(sim_det, 0.2, title="eps = 0.2, deterministic")
            self.folder.figure("eps_0.2_overview.png", overview)
        return sim_det, sim_noisy

    def sigma_diagrams(self, diagram, eps: np.ndarray) -> tuple:
        """Stage 4: the diagrams for each sigma (the constant sample) and the table of their effects.

        Parameters
        ----------
        diagram : xarray.Dataset
            The deterministic diagram.
        eps : ndarray (n_eps,)

        Returns
        -------
        (dict, str, list of Landmark)
            The diagrams by sigma, the effects' table and its rows.
        """
        cfg = self.cfg
        with self.stage("diagrams for each sigma"):
            noisy = {}
            for s in cfg.sigmas:
                noisy[s] = bifurcation(
                    self.params,
                    eps,
                    transient=cfg.sigma_transient,
                    record=cfg.sigma_record,
                    lyapunov=True,
                    run=Run(
                        noise=ConstantSample(s, target="eps"),
                        realisations=cfg.sigma_realisations,
                        seed=self.seed,
                        steps_per_period=self.steps_per_period,
                        progress=self.progress,
                    ),
                )
                self.folder.dataset(f"diagram_sigma{s:g}.nc", noisy[s])
            labelled = {f"constant sample, sigma = {s:g}": ds for s, ds in noisy.items()}
            self.folder.figure("sigma_diagrams.png", figures.plot_sigma_diagrams(diagram, labelled))
            effects, effect_rows = sigma_effects(diagram, noisy)
            self.folder.text("sigma_effects.md", effects)
        return noisy, effects, effect_rows

    def other_readings(self) -> tuple:
        """Stage 5: the onset of complex response and the eps = 0.2 statistics under the other readings.

        Returns
        -------
        (ndarray, dict, dict)
            The onset's eps grid, the onset Datasets and the statistics Datasets by reading.
        """
        cfg = self.cfg
        common = dict(
            run=Run(realisations=cfg.reading_realisations, seed=self.seed, progress=self.progress),
            averaging=Averaging(transient=cfg.reading_transient, periods=cfg.reading_periods),
        )
        with self.stage("the other readings"):
            onset_eps = np.round(np.linspace(*cfg.onset_eps[:2], int(cfg.onset_eps[2])), 10)
            onset = onset_by_reading(self.params, onset_eps, cfg.reading_sigmas, cfg.readings, **common)
            self.folder.dataset("readings_onset.nc", concat_readings(onset))
            by_label = {READING_LABELS[k]: v for k, v in onset.items()}
            self.folder.figure("critical_eps.png", figures.plot_critical_eps(by_label))
            stats = stats_by_reading(self.params, [0.2], cfg.eps02_sigma, cfg.readings, **common)
            for name, ds in stats.items():
                self.folder.dataset(f"readings_eps_0.2_{name}.nc", ds)
        return onset_eps, onset, stats


def eps02_rows(det, noisy, sigma: float) -> list[Landmark]:
    """The paper's eps = 0.2 claim: the LLE is negative with and without the perturbation.

    Parameters
    ----------
    det, noisy : xarray.Dataset
        :func:`stochgear.simulate` results at eps = 0.2 with the LLE, deterministic and noisy.
    sigma : float
        The noisy run's intensity.

    Returns
    -------
    list of Landmark
    """
    d = float(det.lle.values[0, 0])
    de = float(det.lle_stderr.values[0, 0])
    top = noisy.lle.values[0] + 2 * noisy.lle_stderr.values[0]
    return [
        Landmark(
            "eps = 0.2, deterministic: largest Lyapunov exponent negative",
            "negative",
            f"{d:.5f} +- {de:.1e}",
            bool(d + 2 * de < 0),
            evidence="eps_0.2.png",
        ),
        Landmark(
            f"eps = 0.2 with the random amplitude (sigma {sigma:g}): LLE negative "
            "in every realisation (a noisy limit cycle, not chaos)",
            "negative",
            f"{noisy.realisation.size} realisations, largest LLE + 2 s.e. {float(np.max(top)):.5f}",
            bool(np.all(top < 0)),
            evidence="eps_0.2.png",
        ),
    ]


def _orbit_gap(points: np.ndarray) -> float:
    """Smallest distance between the distinct response values of a periodic orbit's section samples."""
    p = np.unique(np.round(points[np.isfinite(points)], 6))
    return float(np.min(np.diff(p))) if p.size > 1 else np.inf


def sigma_effects(det, noisy: dict, *, probe: float = 0.04) -> tuple[str, list[Landmark]]:
    """The effects of the perturbation, computed from the diagrams: the table and the report rows for
    smearing, the obscured cascade and the onset.

    Parameters
    ----------
    det : xarray.Dataset
        The deterministic diagram.
    noisy : dict of float to xarray.Dataset
        ``{sigma: diagram}``.
    probe : float
        The sigma whose onset is compared with the paper's.

    Returns
    -------
    table : str
        Markdown.
    rows : list of Landmark
    """
    eps = det.eps.values
    labels = det.periodicity.isel(realisation=0).values.astype(str)
    period = det.period.isel(realisation=0).values
    window = (eps >= 0.55) & (eps <= 0.95) & np.isin(period, (2, 4, 8))
    quiet = eps < 0.3
    det_onset = critical_eps(det)
    d0 = float(det_onset.critical_eps)
    table = [
        "| sigma | spread, eps < 0.3 (median) | spread, all eps (median) | deterministic period-2/4/8 eps "
        "still resolved | critical eps, median [95 %] | earliest realisation | realisations periodic at "
        "eps = 0.2 |",
        "|---|---|---|---|---|---|---|",
    ]
    table.append(
        f"| 0 | 0 | 0 | {int(window.sum())} of {int(window.sum())} | {d0:.4f} | {d0:.4f} | "
        f"{int(labels[np.argmin(np.abs(eps - 0.2))].startswith('period-'))} of 1 |"
    )
    spreads, resolved, onsets = [], [], {}
    ref = det.poincare.values
    for s, ds in noisy.items():
        # the spread of diagram_indicators, without its cluster counts (not used here)
        spread = np.array([st.cloud_spread(ds.poincare.values[e], ref[e]) for e in range(eps.size)])
        sp_quiet = float(np.nanmedian(spread[quiet]))
        sp_all = float(np.nanmedian(spread))
        ok = [spread[e] < _orbit_gap(det.poincare.values[e, 0]) / 4 for e in np.where(window)[0]]
        share = float(np.mean(ok)) if ok else float("nan")
        c = critical_eps(ds)
        onsets[s] = c
        j = int(np.argmin(np.abs(eps - 0.2)))
        periodic = int(np.sum(np.char.startswith(ds.periodicity.values[j].astype(str), "period-")))
        spreads.append(sp_quiet)
        resolved.append(share)
        table.append(
            f"| {s:g} | {sp_quiet:.2e} | {sp_all:.2e} | {int(np.sum(ok))} of {len(ok)} | "
            f"{float(c.critical_eps):.4f} [{float(c.ci_low):.4f}, {float(c.ci_high):.4f}] | "
            f"{float(np.min(c.critical.values)):.4f} | {periodic} of {ds.realisation.size} |"
        )
    sig = np.array(list(noisy))
    spreads, resolved = np.array(spreads), np.array(resolved)
    rows = [
        Landmark(
            "smearing grows with sigma (median RMS distance of the Poincare cloud to the deterministic "
            "diagram, eps < 0.3)",
            "smearing first, growing with sigma",
            ", ".join(f"{v:.1e}" for v in spreads) + f" at sigma {', '.join(f'{s:g}' for s in sig)}",
            bool(np.all(np.diff(spreads) > 0)),
            evidence="sigma_diagrams.png, sigma_effects.md",
        )
    ]
    if window.any():
        rows.append(
            Landmark(
                "period-doubling cascade obscured as sigma grows (share of the deterministic "
                "period-2/4/8 eps where the cloud's spread stays below a quarter of the orbit's smallest gap)",
                "obscured as sigma grows",
                ", ".join(f"{v:.2f}" for v in resolved) + f" at sigma {', '.join(f'{s:g}' for s in sig)}",
                bool(np.all(np.diff(resolved) <= 0) and resolved[-1] < resolved[0]),
                evidence="sigma_diagrams.png, sigma_effects.md",
            )
        )
    k = int(np.argmin(np.abs(sig - probe)))
    c = onsets[sig[k]]
    earliest = float(np.min(c.critical.values))
    rows.append(
        Landmark(
            f"onset of complex response moved earlier, sigma = {sig[k]:g}: the earliest realisation "
            "(what the overlaid diagram shows)",
            "about 0.60 (deterministic 0.63)",
            f"{earliest:.4f} (deterministic {d0:.4f}, shift {earliest - d0:+.4f})",
            bool(earliest < d0),
            evidence="sigma_diagrams.png, sigma_effects.md",
        )
    )
    rows.append(
        Landmark(
            f"onset of complex response moved earlier, sigma = {sig[k]:g}: the median realisation",
            "about 0.60 (deterministic 0.63)",
            f"{float(c.critical_eps):.4f} [{float(c.ci_low):.4f}, {float(c.ci_high):.4f}] (deterministic {d0:.4f})",
            bool(float(c.ci_high) < d0),
            evidence="each realisation of the constant sample is the deterministic gear at eps + eta, "
            "eta symmetric about 0, so its onset is the deterministic onset shifted by -eta: the "
            "median stays, the earliest realisation moves earlier (sigma_effects.md, "
            "sigma_diagrams.png)",
        )
    )
    return "\n".join(table) + "\n", rows


def _agreement(rows) -> str:
    n = sum(r.agrees is not None for r in rows)
    return f"{sum(bool(r.agrees) for r in rows)} of {n} checked claims agree"


def _report(params, cfg, spp, seed, paper_rows, own_rows, diagram, effects, timings, notes, flagged, cont=None) -> str:
    disagree = [r for r in paper_rows if r.agrees is False]
    lines = [
        "# Reproduction of the paper's study of the helical gear pair",
        "",
        f"Deterministic diagram: {cfg.n_eps} values of eps in [0, 1], {cfg.transient} transient + {cfg.record} "
        f"recorded mesh periods, RK4 with {spp} steps per period, initial state the static equilibrium. "
        f"Random amplitude (the paper's reading, a constant sample per realisation, truncated at 3 sigma): "
        f"{cfg.sigma_realisations} realisations per sigma, {cfg.sigma_transient} + {cfg.sigma_record} periods; "
        f"seed {seed}. Coupling stiffnesses inferred: k_i5(t) = {params.coupling_pinion} k55(t) (pinion), "
        f"{params.coupling_gear} k55(t) (gear). Paths flagged (diverged): {flagged}.",
        "",
        "Criteria: periodicity from the Poincare samples (tolerance 1e-4); complex response = LLE - 2 s.e. > 0 "
        "and 0-1 test K > 0.5; a landmark agrees within 0.04 of the paper's eps.",
        "",
        f"## The paper's claims: {_agreement(paper_rows)}",
        "",
        format_table(paper_rows),
        "",
        "## Where we disagree with the paper, and the evidence",
        "",
    ]
    lines += [
        f"- **{r.claim}**: paper {r.paper}, measured {r.measured}. Evidence: "
        f"{r.evidence or 'bifurcation_lle.png and the regime table below'}."
        for r in disagree
    ] or ["- nowhere"]
    lines += [
        "",
        "## Effects of the random amplitude, computed from the diagrams",
        "",
        "Spread: RMS distance of the Poincare samples of all realisations to the nearest deterministic "
        "sample at the same eps. Resolved: at an eps where the deterministic response has period 2, 4 or 8, "
        "the spread is below a quarter of the smallest gap between the orbit's section values.",
        "",
        effects,
        f"## Our findings: the readings of the perturbation at matched intensity: {_agreement(own_rows)}",
        "",
        f"Readings: {', '.join(READING_LABELS[k] for k in cfg.readings)}; coloured noise with correlation time "
        "one mesh period T, white noise matched by s = sigma sqrt(2 T). Onset on eps "
        f"{cfg.onset_eps[0]}..{cfg.onset_eps[1]} ({cfg.onset_eps[2]} values), {cfg.reading_realisations} "
        f"realisations, {cfg.reading_transient} + {cfg.reading_periods} periods (median, 95 % bootstrap interval; "
        "'<=': complex already at the first eps of the grid). `stochgear compare` runs the full comparison.",
        "",
        format_table(own_rows),
        "",
        "## Largest Lyapunov exponent against the periodicity classification",
        "",
        _lle_agreement(diagram),
        "",
        "## Bifurcation points located by continuation (deterministic)",
        "",
        (
            "Periodic orbits solved for by shooting and continued in eps (period 1 and the period-doubled "
            f"branches up to period {cfg.continuation_max_period}); points located to 1e-6 in eps by their Floquet "
            "multipliers (F fold: +1, PD period-doubling: -1, NS Neimark-Sacker: a complex pair on the unit circle). "
            "`continuation.png` draws the branches over the diagram.\n\n" + located_points_report(cont, diagram)
        )
        if cont is not None
        else "Not run (--quick); `python experiments/continuation.py` runs it.",
        "",
        "## Regimes along eps (deterministic, fixed initial state)",
        "",
        "| from | to | regime |",
        "|---|---|---|",
    ]
    lines += [
        f"| {lo:.4f} | {hi:.4f} | {lab} |"
        for lo, hi, lab in regime_runs(diagram.eps.values, diagram.periodicity.isel(realisation=0).values)
    ]
    lines += ["", "## Notes", ""] + ([f"- {n}" for n in notes] or ["- none"])
    lines += [
        "",
        "## Figures",
        "",
        "- `bifurcation_lle.png`: the deterministic diagram with the LLE beneath it",
        "- `bifurcation_poincare.png`, `bifurcation_maxima.png`: the diagram as Poincare samples, as maxima",
        "- `bifurcation_sweeps.png`: continuation up and down (the jump, hysteresis)",
        "- `eps_0.2.png`: eps = 0.2, deterministic beside the random amplitude; `eps_0.2_overview.png`",
        "- `sigma_diagrams.png`: the diagrams for each sigma, realisations overlaid",
        "- `critical_eps.png`: the onset against sigma for each reading",
        "- `continuation.png` (full run): the continued period-k orbits, solid stable, dashed unstable, "
        "over the diagram",
        "",
        "## Wall time",
        "",
    ]
    lines += [f"- {name}: {sec:.1f} s" for name, sec in timings.items()]
    lines.append(f"- total: {sum(timings.values()):.1f} s (compilation of the kernels included)")
    return "\n".join(lines) + "\n"


def _lle_agreement(diagram) -> str:
    """How often the sign of the LLE agrees with the class: periodic < 0, quasi-periodic ~ 0, irregular > 0."""
    labels = diagram.periodicity.isel(realisation=0).values
    lle = diagram.lle.isel(realisation=0).values
    err = diagram.lle_stderr.isel(realisation=0).values
    groups = {
        "periodic (LLE < 0)": (np.char.startswith(labels.astype(str), "period-"), lle < 0),
        "quasi-periodic (abs(LLE) < max(4 s.e., 1e-3))": (
            labels == "quasi-periodic",
            np.abs(lle) < np.maximum(4 * err, 1e-3),
        ),
        "irregular (LLE > 0)": (labels == "irregular", lle > 0),
    }
    lines = ["| class | eps values | LLE agrees | LLE range |", "|---|---|---|---|"]
    for name, (mask, ok) in groups.items():
        if mask.any():
            lines.append(
                f"| {name} | {int(mask.sum())} | {int((ok & mask).sum())} | "
                f"{lle[mask].min():.2e} .. {lle[mask].max():.2e} |"
            )
    i = int(np.argmin(np.abs(diagram.eps.values - 0.2)))
    lines += ["", f"At eps = {diagram.eps.values[i]:.3f}: LLE = {lle[i]:.5f} +- {err[i]:.1e} (1 / dimensionless time)."]
    return "\n".join(lines)
