"""The paper's deterministic landmarks (the documentation, "The paper's reproduction") measured on a bifurcation
Dataset.

Each landmark is a rule applied to the periodicity labels along eps (one
realisation), so the comparison with the paper is computed, not described.
A measured value agrees when it is within ``tolerance`` (default 0.04) of the
paper's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from stochgear.analysis.orbits import KIND_LABELS, bifurcation_table
from stochgear.analysis.periodicity import LABEL_IRREGULAR, LABEL_QUASI, is_periodic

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


#: the five landmarks of the paper's deterministic diagram that the reproduction checks, and the paper's values
#: (read off its figures to about 0.01 in eps)
PAPER_VALUES = {
    "jump": 0.32,  # the jump of the period-1 response
    "qp_end": 0.50,  # the quasi-periodic band ends (periodic again)
    "doubling": 0.63,  # the first period doubling after that periodic window
    "window": 0.74,  # the periodic window inside the chaotic zone
    "chaos": 0.92,  # persistent chaos beyond it (the last periodic eps)
}


@dataclass(frozen=True)
class LandmarkValues:
    """Where each landmark of the paper's diagram lies on one measured diagram (eps; ``None``: not found).

    Attributes
    ----------
    jump : float or None
        eps just after the largest change of the response level in [0.2, 0.5].
    qp_start, qp_end : float or None
        First quasi-periodic or phase-locked (period > 4) eps after 0.2, and the first periodic eps after it.
    doubling : float or None
        First period-2/4/8 eps after ``qp_end`` (after 0.5 when there is none).
    onset : float or None
        First irregular eps after the same point.
    windows : tuple of (float, float, str)
        Periodic runs (period <= 8) after ``onset`` and below 0.92: ``(first eps, last eps, label)``.
    window : float or None
        The point of the window nearest 0.74 that is nearest 0.74 (0.74 itself when a window holds it).
    window_label : str or None
        That window's label and range, as ``"period-4 0.787-0.815"``.
    chaos : float or None
        The last periodic eps (period <= 4): persistent chaos lies beyond it.
    chaos_share : float
        Share of the eps above 0.92 that are irregular (NaN when there are none).
    qp_share : float
        Share of the band ``[qp_start, qp_end)`` that is quasi-periodic or phase-locked.
    """

    jump: float | None
    qp_start: float | None
    qp_end: float | None
    doubling: float | None
    onset: float | None
    windows: tuple
    window: float | None
    window_label: str | None
    chaos: float | None
    chaos_share: float
    qp_share: float

    def value(self, name: str) -> float:
        """One of the landmarks of :data:`PAPER_VALUES` as a float (NaN when not found).

        Parameters
        ----------
        name : str
            A key of :data:`PAPER_VALUES`.

        Returns
        -------
        float
        """
        v = getattr(self, name)
        return float("nan") if v is None else float(v)


def landmark_values(eps, labels, level) -> LandmarkValues:
    """Apply the landmark rules to periodicity labels and a response level along eps.

    Parameters
    ----------
    eps : array_like (n,)
        The cases (any order).
    labels : array_like of str (n,)
        Periodicity labels (``period-k``, quasi-periodic, irregular; :mod:`stochgear.analysis.periodicity`).
    level : array_like (n,)
        The response level whose jump is the paper's jump (the section's mean of the response).

    Returns
    -------
    LandmarkValues
    """
    eps = np.asarray(eps, dtype=float)
    order = np.argsort(eps)
    eps, labels, level = eps[order], np.asarray(labels)[order], np.asarray(level, dtype=float)[order]
    coarse = np.array([_coarse(lab) for lab in labels])
    jump = _jump(eps, level, 0.2, 0.5)
    qp = (coarse == LABEL_QUASI) | (coarse == "locked")
    qp_start = _first(eps, qp, after=0.2)
    qp_mask_band = qp & (eps > (qp_start or 0.0))
    qp_end = None
    if qp_start is not None:  # no band, no end of it
        qp_end = _first(eps, ~qp_mask_band & (eps > qp_start) & (coarse == "periodic"))
    qp_share = float("nan")
    if qp_start is not None and qp_end is not None:
        band = (eps >= qp_start) & (eps < qp_end)
        qp_share = float(np.mean(qp[band])) if band.any() else float("nan")
    after = qp_end if qp_end is not None else 0.5
    doubling = _first(eps, np.isin(labels, ("period-2", "period-4", "period-8")), after=after)
    onset = _first(eps, coarse == LABEL_IRREGULAR, after=after)
    windows = []
    if onset is not None:
        for lo, hi, lab in regime_runs(eps, labels):
            if lo > onset and hi < 0.92 and is_periodic(lab) and int(lab.split("-")[1]) <= 8:
                windows.append((lo, hi, lab))
    nearest = min(windows, key=lambda w: min(abs(w[0] - 0.74), abs(w[1] - 0.74))) if windows else None
    window = None if nearest is None else float(np.clip(0.74, nearest[0], nearest[1]))
    window_label = None if nearest is None else f"{nearest[2]} {nearest[0]:.3f}-{nearest[1]:.3f}"
    idx = np.where(coarse == "periodic")[0]
    chaos = float(eps[idx[-1]]) if idx.size else None
    tail = eps > 0.92
    chaos_share = float(np.mean(coarse[tail] == LABEL_IRREGULAR)) if tail.any() else float("nan")
    return LandmarkValues(
        jump, qp_start, qp_end, doubling, onset, tuple(windows), window, window_label, chaos, chaos_share, qp_share
    )


def diagram_landmarks(bif: xr.Dataset) -> LandmarkValues:
    """The landmarks of a deterministic diagram as a reader of its stroboscopic section reads them.

    Parameters
    ----------
    bif : xarray.Dataset
        A deterministic :func:`stochgear.bifurcation` result over eps (realisation 0 is read).

    Returns
    -------
    LandmarkValues
    """
    one = bif.isel(realisation=0)
    return landmark_values(bif.eps.values, one.periodicity.values, one.poincare.mean("sample").values)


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
    found = diagram_landmarks(bif)
    eps = np.sort(bif.eps.values)
    labels = bif.periodicity.isel(realisation=0).values[np.argsort(bif.eps.values)]
    end_p1 = _first(eps, labels != "period-1")
    rows = [Landmark("period-1 motion from eps = 0 up to", "0.32", _fmt(end_p1), _near(end_p1, 0.32, tolerance))]
    rows.append(
        Landmark(
            "jump of the period-1 response (fixed initial state)",
            "0.32",
            _fmt(found.jump),
            _near(found.jump, PAPER_VALUES["jump"], tolerance),
        )
    )
    for name, sweep in (("sweep up", up), ("sweep down", down)):
        if sweep is not None:
            rows.append(
                Landmark(f"jump location, {name} (hysteresis)", "0.32", _fmt(diagram_landmarks(sweep).jump), None)
            )
    rows.append(
        Landmark("quasi-periodic band starts at", "0.32", _fmt(found.qp_start), _near(found.qp_start, 0.32, tolerance))
    )
    rows.append(
        Landmark(
            "quasi-periodic band ends (periodic again) at",
            "0.50",
            _fmt(found.qp_end),
            _near(found.qp_end, PAPER_VALUES["qp_end"], tolerance),
        )
    )
    if found.qp_start is not None and found.qp_end is not None:
        rows.append(
            Landmark(
                "share of the band that is quasi-periodic or phase-locked (period > 4)",
                "closed curves",
                f"{found.qp_share:.2f}",
                None,
            )
        )
    rows.append(
        Landmark(
            "first period doubling after the periodic window",
            "0.63",
            _fmt(found.doubling),
            _near(found.doubling, PAPER_VALUES["doubling"], tolerance),
        )
    )
    rows.append(
        Landmark("onset of irregular (chaotic) motion", "0.63", _fmt(found.onset), _near(found.onset, 0.63, tolerance))
    )
    text = ", ".join(f"{lab} {lo:.3f}-{hi:.3f}" for lo, hi, lab in found.windows) or "none"
    rows.append(Landmark("periodic windows (period <= 8) inside the chaotic zone", "period-2/4 near 0.74", text, None))
    rows.append(
        Landmark(
            "periodic window nearest to 0.74",
            "0.74",
            found.window_label or "not found",
            found.window is not None and abs(found.window - PAPER_VALUES["window"]) <= tolerance,
        )
    )
    rows.append(
        Landmark(
            "persistent chaos: last periodic eps (period <= 4)",
            "0.92",
            _fmt(found.chaos),
            _near(found.chaos, PAPER_VALUES["chaos"], tolerance),
        )
    )
    rows.append(Landmark("share of eps > 0.92 that is irregular", "1.00", f"{found.chaos_share:.2f}", None))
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


# the paper's landmarks (the documentation, "The paper's reproduction") and the type of bifurcation that would make each
PAPER_LANDMARKS = (
    (PAPER_VALUES["jump"], "jump (period-1 ends)", "fold"),
    (PAPER_VALUES["qp_end"], "periodic again (the quasi-periodic window ends)", "neimark-sacker"),
    (PAPER_VALUES["doubling"], "first period-doubling", "period-doubling"),
)


def located_points_report(ds: xr.Dataset, diagram: xr.Dataset | None = None) -> str:
    """Markdown: for each of the paper's landmarks 0.32 / 0.5 / 0.63, the located points of the matching
    type within 0.15 of it and the nearest; then every located point (type, period, eps, critical
    multiplier) and, with ``diagram``, the brute-force regime one grid step either side.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stochgear.analysis.orbits.continuation` result of the gear.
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


#: sweeps whose mean section values are closer than this settle on the same response
SWEEPS_ATOL = 1e-3


def sweeps_differ(up, down, *, atol: float = SWEEPS_ATOL) -> np.ndarray:
    """Where the sweeps up and down settle on different responses: their mean section values apart by
    more than ``atol``.

    Parameters
    ----------
    up, down : xarray.Dataset
        The sweeps of :func:`stochgear.hysteresis` (the first realisation is compared).
    atol : float
        Responses closer than this are the same.

    Returns
    -------
    ndarray of bool (n_eps,)
        On ``up``'s eps.
    """
    eps = up.eps.values
    a = up.poincare.isel(realisation=0).mean("sample").values
    b = down.sel(eps=eps).poincare.isel(realisation=0).mean("sample").values
    return np.abs(a - b) > atol


def hysteresis_rows(up, down, *, atol: float = SWEEPS_ATOL) -> list[Landmark]:
    """Coexisting attractors: where the sweeps up and down settle on different responses.

    Parameters
    ----------
    up, down : xarray.Dataset
        The sweeps of :func:`stochgear.hysteresis`.
    atol : float
        Responses (mean section value) closer than this are the same.

    Returns
    -------
    list of Landmark
    """
    eps = up.eps.values
    differ = sweeps_differ(up, down, atol=atol)
    if not differ.any():
        return [
            Landmark(
                "coexisting attractors (sweeps up and down differ)",
                "jump near 0.32",
                "none found",
                False,
                evidence="bifurcation_sweeps.png",
            )
        ]
    idx = np.where(differ)[0]
    runs = [r for r in regime_runs(eps, differ.astype(int).astype(str)) if r[2] == "1"]
    text = ", ".join(f"{lo:.3f}-{hi:.3f}" for lo, hi, _ in runs[:6]) + (" ..." if len(runs) > 6 else "")
    near = bool(np.any((eps[idx] > 0.25) & (eps[idx] < 0.45)))
    return [
        Landmark(
            "coexisting attractors: the sweeps up and down settle differently on",
            "around the jump at 0.32",
            text,
            near,
            evidence="bifurcation_sweeps.png",
        )
    ]
