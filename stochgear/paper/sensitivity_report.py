"""The sensitivity study end to end: every case run, the tables and fits, the figures, and its section of
``report.md``."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
import xarray as xr

from stochgear.models.gear.params import GearParams
from stochgear.paper import figures as paper_figures
from stochgear.paper.landmarks import PAPER_VALUES
from stochgear.paper.sensitivity import (
    FULL,
    LANDMARK_LABELS,
    LANDMARKS,
    READING_PRECISION,
    Case,
    SensitivityConfig,
    best_fits,
    closest_choice,
    continued_points,
    effects,
    joint_fit,
    measured_table,
    one_at_a_time_cases,
    run_case,
    unknown_curve,
    verdicts,
)


@dataclass(frozen=True)
class SensitivityResult:
    """What :func:`sensitivity_study` measured and wrote.

    Attributes
    ----------
    table : xarray.Dataset
        :func:`measured_table` of the one-at-a-time cases.
    continued : xarray.Dataset
        :func:`continued_points` per coupling ratio.
    joint : xarray.Dataset
        :func:`joint_fit`.
    fits : list of Fit
        :func:`best_fits`, one per reading.
    report : str
        The report's section (Markdown).
    seconds : float
        Wall time of the whole study.
    """

    table: xr.Dataset
    continued: xr.Dataset
    joint: xr.Dataset
    fits: list
    report: str
    seconds: float


def sensitivity_study(folder, cfg: SensitivityConfig = FULL, params: GearParams | None = None, log=print):
    """Measure every landmark against every unknown, fit the coupling, write the files and the report section.

    Writes ``sensitivity.nc``, ``sensitivity_continuation.nc``, ``sensitivity_joint.nc``, one figure
    per unknown (``sensitivity_<unknown>.png``), ``sensitivity_coupling.png``,
    ``sensitivity_fit.png`` (the misfit and the diagram at the best coupling) and
    ``sensitivity.md`` into ``folder``.

    Parameters
    ----------
    folder : stochgear.core.outputs.OutputFolder
        Where the files go.
    cfg : SensitivityConfig
        :data:`FULL` or :data:`~stochgear.paper.sensitivity.QUICK` (or sizes of one's own).
    params : GearParams or None
        The default gear.
    log : callable
        Gets the progress lines.

    Returns
    -------
    SensitivityResult
    """
    t0 = time.perf_counter()
    params = GearParams() if params is None else params
    eps = np.linspace(0.0, 1.0, cfg.n_eps)
    log(f"sensitivity: {cfg.n_eps} eps per diagram, {cfg.transient} + {cfg.record} periods")
    table = measured_table(one_at_a_time_cases(cfg, params), eps, cfg.record, log=log)
    folder.dataset("sensitivity.nc", table)
    log("sensitivity: the period-1 branch by continuation at each coupling ratio")
    continued = continued_points(params, cfg.continuation_ratios, transient=cfg.transient)
    folder.dataset("sensitivity_continuation.nc", continued)
    joint = joint_fit(params, cfg, eps, log=log)
    folder.dataset("sensitivity_joint.nc", joint)
    fits = best_fits(joint, table, params)
    paper = dict(PAPER_VALUES)
    for unknown in ("integrator", "reading", "initial state", "transient", "section phase", "TE phase"):
        fig = paper_figures.plot_landmark_effects(
            table, unknown, paper, labels=LANDMARK_LABELS, precision=READING_PRECISION
        )
        folder.figure(f"sensitivity_{unknown.replace(' ', '_')}.png", fig)
    curves = {
        title: tuple(x if k == 0 else x[:, 0] for k, x in enumerate(unknown_curve(table, unknown, default)))
        for title, unknown, default in (
            ("pinion and gear together", "coupling (together)", params.coupling_pinion),
            (f"pinion apart (gear {params.coupling_gear:g})", "coupling (pinion)", params.coupling_pinion),
            (f"gear apart (pinion {params.coupling_pinion:g})", "coupling (gear)", params.coupling_gear),
        )
    }
    fig = paper_figures.plot_coupling_curves(
        curves, paper, continued=continued, default=params.coupling_pinion, labels=LANDMARK_LABELS
    )
    folder.figure("sensitivity_coupling.png", fig)
    best = min(fits, key=lambda f: f.chi2)
    fitted = dataclasses.replace(params, coupling_pinion=best.pinion[0], coupling_gear=best.gear[0])
    diagram = run_case(Case("fit", "", fitted, transient=cfg.transient), eps, cfg.record)
    fig = paper_figures.plot_joint_fit(joint, diagram, paper, (best.pinion[0], best.gear[0]), reading=best.reading)
    folder.figure("sensitivity_fit.png", fig)
    seconds = time.perf_counter() - t0
    text = report_section(table, continued, joint, fits, cfg, seconds)
    folder.text("sensitivity.md", text)
    return SensitivityResult(table, continued, joint, fits, text, seconds)


def _f(value) -> str:
    return "not found" if value is None or not np.isfinite(value) else f"{value:.3f}"


def report_section(table: xr.Dataset, continued: xr.Dataset, joint: xr.Dataset, fits: list, cfg, seconds: float) -> str:
    """The report's section: the table of effects and verdicts, the fitted coupling, the plain answer.

    Parameters
    ----------
    table : xarray.Dataset
        :func:`measured_table`.
    continued : xarray.Dataset
        :func:`continued_points`.
    joint : xarray.Dataset
        :func:`joint_fit`.
    fits : list of Fit
        :func:`best_fits`.
    cfg : SensitivityConfig
    seconds : float
        The study's wall time.

    Returns
    -------
    str
        Markdown.
    """
    ranges = effects(table)
    found = verdicts(table)
    default = table.location.values[table.unknown.values == "default"][0, 0]
    unknowns = [u for u in ranges if u != "reading"] + ["reading"]
    best = min(fits, key=lambda f: f.chi2)
    closest = closest_choice(table, joint)
    lines = [
        "## Why three landmarks differ from the paper: each unknown measured",
        "",
        f"Every diagram: {cfg.n_eps} eps over [0, 1] (step {1 / (cfg.n_eps - 1):.3f}), {cfg.transient} transient "
        f"and {cfg.record} recorded mesh periods, from the static equilibrium unless the row says otherwise; "
        f"{table.sizes['case']} one-at-a-time diagrams, {cfg.joint_ratios.__len__() ** 2} for the joint fit, "
        f"{seconds:.0f} s in all. A cell gives the range of the landmark over the unknown's cases "
        "(the default included); `sensitivity_<unknown>.png` draws each.",
        "",
        "| landmark | paper | ours | " + " | ".join(unknowns) + f" | best joint fit ({best.reading}) |",
        "|---|---|---|" + "---|" * len(unknowns) + "---|",
    ]
    for k, name in enumerate(LANDMARKS):
        cells = [_span(*ranges[u][name]) for u in unknowns]
        lines.append(
            f"| {LANDMARK_LABELS[name]} | {PAPER_VALUES[name]:.2f} | {_f(default[k])} | "
            + " | ".join(cells)
            + f" | {_f(best.landmarks[name])} |"
        )
    lines += ["", "Verdicts (within 0.02 of the paper's value counts as reproduced):", ""]
    for name in LANDMARKS:
        value, explaining = found[name]
        off = abs(value - PAPER_VALUES[name]) if np.isfinite(value) else np.inf
        if off <= 0.02:
            verdict = f"agrees with the defaults ({_f(value)})"
        elif explaining:
            parts = "; ".join(f"{u} = {v} moves it to {x:.3f}" for u, v, x in explaining)
            verdict = f"**explained**: {parts} (the default gives {_f(value)})"
        else:
            verdict = f"**not explained** by any one unknown (the default gives {_f(value)}, {off:.3f} away)"
        lines.append(f"- {LANDMARK_LABELS[name]} (paper {PAPER_VALUES[name]:.2f}): {verdict}.")
    lines += ["", "The period-1 branch by continuation (pinion and gear ratios together):", ""]
    lines += [
        "| ratio | folds | Neimark-Sacker (band ends) | period doubling after it | branch ended |",
        "|---|---|---|---|---|",
    ]
    for i, r in enumerate(continued.ratio.values):
        c = continued.isel(ratio=i)
        lines.append(
            f"| {r:.3f} | {_f(float(c.fold_low))}, {_f(float(c.fold_high))} | {_f(float(c.neimark_sacker))} "
            f"| {_f(float(c.period_doubling))} | {str(c.stop.values)} |"
        )
    lines += [
        "",
        "Fitted coupling (least squares on the five landmarks, error 0.01 each; interval: chi2 <= min + 1):",
        "",
    ]
    lines += ["| reading | pinion | gear | together | chi2 | largest miss |", "|---|---|---|---|---|---|"]
    for fit in fits:
        lines.append(
            f"| {fit.reading} | {_interval(fit.pinion)} | {_interval(fit.gear)} | {_interval(fit.together)} "
            f"| {fit.chi2:.1f} | {_miss(fit.worst)} |"
        )
    what, worst, values = closest
    found = ", ".join(f"{name} {_f(values[name])}" for name in LANDMARKS)
    lines += [
        "",
        "The misfit is a step function of the ratios (each landmark moves in steps of the eps grid), so an "
        "interval that lies between two grid points means the grid's step bounds it.",
        "",
        f"`sensitivity_fit.png` redraws the diagram at the best coupling of the joint grid (pinion "
        f"{best.pinion[0]:.3f}, gear {best.gear[0]:.3f}, {best.reading} reading) beside the paper's landmarks. "
        f"Of every diagram measured here, each one consistent set of choices, in either reading, the closest to "
        f"the paper is {what} ({found}), with its largest miss {_miss(worst)}: "
        + (
            "**one consistent set of choices brings all five landmarks within 0.02 of the paper's.**"
            if worst <= 0.02
            else "**no consistent set of choices tried brings all five within 0.02.**"
        ),
    ]
    return "\n".join(lines)


def _miss(worst: float) -> str:
    return f"{worst:.3f}" if np.isfinite(worst) else "a landmark not found"


def _span(lo: float, hi: float) -> str:
    if not np.isfinite(lo):
        return "not found"
    return _f(lo) if lo == hi else f"{_f(lo)}-{_f(hi)}"


def _interval(fit: tuple) -> str:
    best, lo, hi = fit
    return f"{best:.3f} [{lo:.3f}, {hi:.3f}]"
