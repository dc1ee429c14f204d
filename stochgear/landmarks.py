"""The paper's deterministic landmarks (README, "What the paper reproduction shows") measured on a bifurcation Dataset.

Each landmark is a rule applied to the periodicity labels along eps (one
realisation), so the comparison with the paper is computed, not described.
A measured value agrees when it is within ``tolerance`` (default 0.04) of the
paper's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from .orbits import KIND_LABELS, bifurcation_table
from .periodicity import LABEL_IRREGULAR, LABEL_QUASI, is_periodic

# the stretch of eps where the gear's first doubling cascade runs and its sweeps up and down differ (with the
# defaults): the continuation figure of the study enlarges it
CASCADE_WINDOW = (0.578, 0.602)


@dataclass(frozen=True)
class Landmark:
    """One landmark of the paper's diagram: where it lies (eps), what it is, and what we measure for it."""

    claim: str
    paper: str
    measured: str
    agrees: bool | None  # None: nothing to compare (informative row)
    evidence: str = ""  # where to look (a figure or table of the report)


def regime_runs(eps: np.ndarray, labels: np.ndarray) -> list[tuple[float, float, str]]:
    """Contiguous runs of equal labels along ascending eps.

    Parameters
    ----------
    eps : ndarray (n,)
    labels : ndarray of str (n,)

    Returns
    -------
    list of (float, float, str)
        ``(eps_first, eps_last, label)``.
    """
    order = np.argsort(eps)
    eps, labels = np.asarray(eps)[order], np.asarray(labels)[order]
    runs = []
    start = 0
    for i in range(1, len(eps) + 1):
        if i == len(eps) or labels[i] != labels[start]:
            runs.append((float(eps[start]), float(eps[i - 1]), str(labels[start])))
            start = i
    return runs


def _coarse(label: str) -> str:
    """``periodic``, ``quasi-periodic`` or ``irregular``; long periods (> 4) count as locked tori."""
    if is_periodic(label):
        return "periodic" if int(label.split("-")[1]) <= 4 else "locked"
    return label


def _first(eps, mask, after=-np.inf):
    idx = np.where(mask & (eps > after))[0]
    return float(eps[idx[0]]) if idx.size else None


def _fmt(value):
    return "not found" if value is None else f"{value:.3f}"


def _near(value, target, tolerance):
    return value is not None and abs(value - target) <= tolerance


def _jump(eps, values, lo, hi):
    """eps just after the largest change of ``values`` between neighbours inside [lo, hi]."""
    inside = np.where((eps[:-1] >= lo) & (eps[1:] <= hi))[0]
    if inside.size == 0:
        return None
    diffs = np.abs(np.diff(values))[inside]
    return float(eps[inside[np.nanargmax(diffs)] + 1])


def paper_landmarks(bif, *, up=None, down=None, tolerance: float = 0.04) -> list[Landmark]:
    """Compare a deterministic diagram (and optional sweeps up/down) with the paper's regime sequence.

    Parameters
    ----------
    bif : xarray.Dataset
        A deterministic :func:`stochgear.bifurcation` result over eps.
    up, down : xarray.Dataset or None
        The sweeps of :func:`stochgear.hysteresis`.
    tolerance : float
        How far in eps a landmark may lie from the paper's and agree.

    Returns
    -------
    list of Landmark
    """
    eps = bif.eps.values
    order = np.argsort(eps)
    eps = eps[order]
    labels = bif.periodicity.isel(realisation=0).values[order]
    coarse = np.array([_coarse(lab) for lab in labels])
    period1 = labels == "period-1"
    rows = []

    end_p1 = _first(eps, ~period1)
    rows.append(Landmark("period-1 motion from eps = 0 up to", "0.32", _fmt(end_p1), _near(end_p1, 0.32, tolerance)))

    level = bif.poincare.isel(realisation=0).mean("sample").values[order]
    jump = _jump(eps, level, 0.2, 0.5)
    rows.append(
        Landmark(
            "jump of the period-1 response (fixed initial state)", "0.32", _fmt(jump), _near(jump, 0.32, tolerance)
        )
    )
    for name, sweep in (("sweep up", up), ("sweep down", down)):
        if sweep is not None:
            s_eps = sweep.eps.values
            s_ord = np.argsort(s_eps)
            s_level = sweep.poincare.isel(realisation=0).mean("sample").values[s_ord]
            j = _jump(s_eps[s_ord], s_level, 0.2, 0.5)
            rows.append(Landmark(f"jump location, {name} (hysteresis)", "0.32", _fmt(j), None))

    qp = (coarse == LABEL_QUASI) | (coarse == "locked")
    qp_start = _first(eps, qp, after=0.2)
    qp_mask_band = qp & (eps > (qp_start or 0.0))
    end_qp = _first(eps, ~qp_mask_band & (eps > (qp_start or 0.0)) & (coarse == "periodic"))
    rows.append(Landmark("quasi-periodic band starts at", "0.32", _fmt(qp_start), _near(qp_start, 0.32, tolerance)))
    rows.append(
        Landmark("quasi-periodic band ends (periodic again) at", "0.50", _fmt(end_qp), _near(end_qp, 0.50, tolerance))
    )
    if qp_start is not None and end_qp is not None:
        band = (eps >= qp_start) & (eps < end_qp)
        share = float(np.mean(qp[band])) if band.any() else float("nan")
        rows.append(
            Landmark(
                "share of the band that is quasi-periodic or phase-locked (period > 4)",
                "closed curves",
                f"{share:.2f}",
                None,
            )
        )

    after = end_qp if end_qp is not None else 0.5
    doubling = _first(eps, np.isin(labels, ("period-2", "period-4", "period-8")), after=after)
    onset = _first(eps, coarse == LABEL_IRREGULAR, after=after)
    rows.append(
        Landmark(
            "first period doubling after the periodic window", "0.63", _fmt(doubling), _near(doubling, 0.63, tolerance)
        )
    )
    rows.append(Landmark("onset of irregular (chaotic) motion", "0.63", _fmt(onset), _near(onset, 0.63, tolerance)))

    windows = []
    if onset is not None:
        for lo, hi, lab in regime_runs(eps, labels):
            if lo > onset and hi < 0.92 and is_periodic(lab) and int(lab.split("-")[1]) <= 8:
                windows.append((lo, hi, lab))
    near_074 = min(windows, key=lambda w: min(abs(w[0] - 0.74), abs(w[1] - 0.74))) if windows else None
    text = ", ".join(f"{lab} {lo:.3f}-{hi:.3f}" for lo, hi, lab in windows) or "none"
    rows.append(Landmark("periodic windows (period <= 8) inside the chaotic zone", "period-2/4 near 0.74", text, None))
    dist = None if near_074 is None else min(abs(near_074[0] - 0.74), abs(near_074[1] - 0.74))
    rows.append(
        Landmark(
            "periodic window nearest to 0.74",
            "0.74",
            "not found" if near_074 is None else f"{near_074[2]} {near_074[0]:.3f}-{near_074[1]:.3f}",
            dist is not None and dist <= tolerance,
        )
    )

    last_periodic = None
    idx = np.where(coarse == "periodic")[0]
    if idx.size:
        last_periodic = float(eps[idx[-1]])
    tail = eps > 0.92
    share = float(np.mean(coarse[tail] == LABEL_IRREGULAR)) if tail.any() else float("nan")
    rows.append(
        Landmark(
            "persistent chaos: last periodic eps (period <= 4)",
            "0.92",
            _fmt(last_periodic),
            _near(last_periodic, 0.92, tolerance),
        )
    )
    rows.append(Landmark("share of eps > 0.92 that is irregular", "1.00", f"{share:.2f}", None))
    return rows


def format_table(rows: list[Landmark]) -> str:
    """Markdown table: claim | paper | measured | agrees.

    Parameters
    ----------
    rows : list of Landmark

    Returns
    -------
    str
    """
    lines = ["| claim | paper | measured | agrees |", "|---|---|---|---|"]
    for r in rows:
        agrees = "" if r.agrees is None else ("yes" if r.agrees else "no")
        lines.append(f"| {r.claim} | {r.paper} | {r.measured} | {agrees} |")
    return "\n".join(lines)


# the paper's landmarks (README, "What the paper reproduction shows") and the type of bifurcation that would make each
PAPER_LANDMARKS = (
    (0.32, "jump (period-1 ends)", "fold"),
    (0.5, "periodic again (the quasi-periodic window ends)", "neimark-sacker"),
    (0.63, "first period-doubling", "period-doubling"),
)


def located_points_report(ds: xr.Dataset, diagram: xr.Dataset | None = None) -> str:
    """Markdown: for each of the paper's landmarks 0.32 / 0.5 / 0.63, the located points of the matching
    type within 0.15 of it and the nearest; then every located point (type, period, eps, critical
    multiplier) and, with ``diagram``, the brute-force regime one grid step either side.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stochgear.orbits.continuation` result of the gear.
    diagram : xarray.Dataset or None
        A deterministic :func:`stochgear.bifurcation` result.

    Returns
    -------
    str
    """
    rows = bifurcation_table(ds)
    lines = [
        "| paper's landmark | located of that type within 0.15 (period, eps) | nearest, difference |",
        "|---|---|---|",
    ]
    for eps, what, kind in PAPER_LANDMARKS:
        near = [r for r in rows if r["kind"] == kind and abs(r["eps"] - eps) <= 0.15]
        listed = "; ".join(f"{KIND_LABELS[kind]} (period {r['period']}) {r['eps']:.6f}" for r in near) or "none"
        best = min(near, key=lambda r: abs(r["eps"] - eps)) if near else None
        nearest = f"{best['eps']:.6f}, {best['eps'] - eps:+.3f}" if best else "none"
        lines.append(f"| {eps} {what}: {kind} | {listed} | {nearest} |")
    lines += ["", "| type | period | eps | critical multiplier | brute force below / above |", "|---|---|---|---|---|"]
    for r in rows:
        c = r["critical"]
        regime = ""
        if diagram is not None:
            grid = diagram.eps.values
            step = float(np.min(np.diff(grid))) if grid.size > 1 else 0.0
            label = [
                str(diagram.periodicity.values[int(np.argmin(np.abs(grid - r["eps"] + s * step))), 0]) for s in (1, -1)
            ]
            regime = f"{label[0]} / {label[1]}"
        lines.append(f"| {r['kind']} | {r['period']} | {r['eps']:.6f} | {c.real:+.6f} {c.imag:+.6f}i | {regime} |")
    if ds.attrs.get("failures"):
        lines += ["", f"Not started: {ds.attrs['failures']}."]
    return "\n".join(lines)
