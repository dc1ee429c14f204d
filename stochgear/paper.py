"""The paper's deterministic study, end to end: diagrams, the eps = 0.2 panels, the landmark table.

Used by ``experiments/reproduce_paper.py`` and ``stochgear reproduce``.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from . import figures
from .dynamics import bifurcation, hysteresis, simulate
from .landmarks import format_table, paper_landmarks, regime_runs
from .params import GearParams

FULL = dict(n_eps=401, transient=600, record=100)
QUICK = dict(n_eps=101, transient=200, record=64)


def reproduce(out: str | Path = "results", *, quick: bool = False, params: GearParams | None = None,
              steps_per_period: int = 256, progress: bool = True, log=print) -> dict:
    """Run the deterministic study and write NetCDF, PNG and ``summary.md`` into ``out``.

    Returns a dict with the Datasets (``diagram``, ``sweep_up``, ``sweep_down``,
    ``eps_0.2``), the landmark rows and the wall times in seconds.
    """
    params = GearParams() if params is None else params
    cfg = QUICK if quick else FULL
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    eps = np.linspace(0.0, 1.0, cfg["n_eps"])
    common = dict(transient=cfg["transient"], record=cfg["record"], steps_per_period=steps_per_period,
                  progress=progress)
    timings = {}

    t0 = time.perf_counter()
    diagram = bifurcation(params, eps, lyapunov=True, **common)
    timings["diagram with LLE (fixed initial state)"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    up, down = hysteresis(params, eps, **common)
    timings["sweeps up and down"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    sim = simulate(params, 0.2, periods=100, transient=cfg["transient"], steps_per_period=steps_per_period)
    timings["eps = 0.2 time history"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    results = {"diagram": diagram, "sweep_up": up, "sweep_down": down, "eps_0.2": sim}
    for name, ds in results.items():
        ds.to_netcdf(out / f"{name}.nc")
    figures.plot_bifurcation(diagram, kind="poincare").savefig(out / "bifurcation_poincare.png", dpi=150)
    figures.plot_bifurcation(diagram, kind="maxima").savefig(out / "bifurcation_maxima.png", dpi=150)
    figures.plot_bifurcation_lle(diagram, title="deterministic diagram and largest Lyapunov exponent").savefig(
        out / "bifurcation_lle.png", dpi=150)
    fig = figures.plot_bifurcation(up, kind="poincare", color="tab:blue")
    figures.plot_bifurcation(down, kind="poincare", color="tab:red", ax=fig.axes[0])
    fig.axes[0].set_title("continuation: sweep up (blue), sweep down (red)")
    fig.savefig(out / "bifurcation_sweeps.png", dpi=150)
    figures.plot_overview(sim, 0.2, title="eps = 0.2, deterministic").savefig(out / "eps_0.2.png", dpi=120)
    timings["writing files"] = time.perf_counter() - t0

    rows = paper_landmarks(diagram, up=up, down=down)
    runs = regime_runs(diagram.eps.values, diagram.periodicity.isel(realisation=0).values)
    text = _summary(params, cfg, steps_per_period, rows, runs, diagram, timings)
    (out / "summary.md").write_text(text)
    log(text)
    return {**results, "landmarks": rows, "timings": timings}


def _summary(params, cfg, spp, rows, runs, diagram, timings) -> str:
    lines = [
        "# Deterministic study of the helical gear pair",
        "",
        f"{cfg['n_eps']} values of eps in [0, 1]; {cfg['transient']} transient + {cfg['record']} recorded mesh "
        f"periods; RK4 with {spp} steps per period; initial state: static equilibrium.",
        f"Paths flagged (diverged): {int((diagram.status != 0).sum())}.",
        "",
        "## Paper landmarks (DESIGN.md §1.2) against this run",
        "",
        format_table(rows),
        "",
        "## Largest Lyapunov exponent against the periodicity classification",
        "",
        _lle_agreement(diagram),
        "",
        "## Regimes found along eps (fixed initial state)",
        "",
        "| from | to | regime |",
        "|---|---|---|",
    ]
    lines += [f"| {lo:.4f} | {hi:.4f} | {lab} |" for lo, hi, lab in runs]
    lines += ["", "## Wall time", ""]
    lines += [f"- {name}: {sec:.1f} s" for name, sec in timings.items()]
    lines.append(f"- total: {sum(timings.values()):.1f} s")
    return "\n".join(lines) + "\n"


def _lle_agreement(diagram) -> str:
    """How often the sign of the LLE agrees with the class: periodic < 0, quasi-periodic ~ 0, irregular > 0."""
    labels = diagram.periodicity.isel(realisation=0).values
    lle = diagram.lle.isel(realisation=0).values
    err = diagram.lle_stderr.isel(realisation=0).values
    groups = {"periodic (LLE < 0)": (np.char.startswith(labels.astype(str), "period-"), lle < 0),
              "quasi-periodic (abs(LLE) < max(4 s.e., 1e-3))": (labels == "quasi-periodic",
                                                             np.abs(lle) < np.maximum(4 * err, 1e-3)),
              "irregular (LLE > 0)": (labels == "irregular", lle > 0)}
    lines = ["| class | eps values | LLE agrees | LLE range |", "|---|---|---|---|"]
    for name, (mask, ok) in groups.items():
        if mask.any():
            lines.append(f"| {name} | {int(mask.sum())} | {int((ok & mask).sum())} | "
                         f"{lle[mask].min():.2e} .. {lle[mask].max():.2e} |")
    i = int(np.argmin(np.abs(diagram.eps.values - 0.2)))
    lines += ["", f"At eps = {diagram.eps.values[i]:.3f}: LLE = {lle[i]:.5f} +- {err[i]:.1e} "
              "(1 / dimensionless time)."]
    return "\n".join(lines)
