"""The sensitivity study's figures: each landmark against each unknown of the paper, the coupling curves and
the joint fit."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stochgear.plotting.axes import legend_beside
from stochgear.plotting.diagrams import plot_bifurcation
from stochgear.plotting.style import (  # noqa: E402
    PALETTE,
    styled,
)


def _paper_bands(ax, paper: dict, names, precision: float, horizontal: bool = True):
    """The paper's value of each landmark as a band of its reading precision, in the landmark's colour."""
    for band_colour, name in zip(PALETTE, names):
        value = paper[name]
        span = ax.axhspan if horizontal else ax.axvspan
        span(value - precision, value + precision, color=band_colour, alpha=0.15, lw=0)


@styled
def plot_landmark_effects(table, unknown: str, paper: dict, *, labels: dict | None = None, precision: float = 0.01):
    """Each landmark of the paper's diagram against one unknown: the measured eps per case, the paper's as a band.

    Parameters
    ----------
    table : xarray.Dataset
        A sensitivity table: ``location`` (case, reading, landmark), ``unknown`` and ``value`` per case
        (:func:`stochgear.paper.sensitivity.measured_table`).
    unknown : str
        The unknown shown (its cases, after the default case, marked by a grey band); ``"reading"``
        shows the default case read from the section and from the maxima.
    paper : dict
        The paper's value of each landmark (eps).
    labels : dict or None
        Legend text per landmark.
    precision : float
        Half-width of the paper's bands (its reading precision).

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = list(table.landmark.values)
    default = np.where(table.unknown.values == "default")[0]
    if unknown == "reading":
        values = table.location.values[default[0]]  # (reading, landmark)
        ticks = [f"{r}\n(default)" if r == "section" else str(r) for r in table.reading.values]
    else:
        rows = np.concatenate([default, np.where(table.unknown.values == unknown)[0]])
        if rows.size == default.size:
            raise ValueError(f"unknown {unknown!r} has no cases; the table has {sorted(set(table.unknown.values))}")
        values = table.location.values[rows, 0]
        ticks = ["default"] + [str(v) for v in table.value.values[rows[1:]]]
    fig, ax = plt.subplots(figsize=(max(6.0, 1.2 * len(ticks) + 2.0) + 3.0, 4.6), constrained_layout=True)
    _paper_bands(ax, paper, names, precision)
    x = np.arange(len(ticks))
    ax.axvspan(-0.45, 0.45, color="0.92", lw=0)
    offsets = np.linspace(-0.2, 0.2, len(names))  # side by side within a case, so equal values stay visible
    for landmark_colour, k, name in zip(PALETTE, range(len(names)), names):
        text = (labels or {}).get(name, name)
        ax.plot(x + offsets[k], values[:, k], "o", color=landmark_colour, label=f"{text} (paper {paper[name]:.2f})")
    ax.set_xticks(x, [t.replace(" ", "\n", 1) if len(t) > 10 else t for t in ticks])
    ax.set_xlim(-0.6, len(ticks) - 0.4)
    ax.set_xlabel("reading of the diagram" if unknown == "reading" else f"{unknown} (grey: the default case)")
    ax.set_ylabel(r"$\varepsilon$ of the landmark")
    ax.set_title(f"landmarks against the {unknown}\n(bands: the paper's value $\\pm$ {precision:g})")
    legend_beside(ax)
    return fig


@styled
def plot_coupling_curves(curves: dict, paper: dict, *, continued=None, default=None, labels=None, precision=0.01):
    """The landmarks as curves of the coupling ratio: together, pinion apart, gear apart, one panel each.

    Parameters
    ----------
    curves : dict
        ``{panel title: (ratios (n,), landmarks (n, n_landmarks))}``, landmarks in the order of ``paper``.
    paper : dict
        The paper's value of each landmark.
    continued : xarray.Dataset or None
        The period-1 branch's located points per ``ratio`` (``fold_low``, ``fold_high``,
        ``neimark_sacker``, ``period_doubling``), drawn as lines on the first panel.
    default : float or None
        The default ratio, marked.
    labels : dict or None
        Legend text per landmark.
    precision : float
        Half-width of the paper's bands.

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = list(paper)
    fig, axes = plt.subplots(
        1, len(curves), figsize=(4.2 * len(curves) + 2.5, 4.2), sharey=True, constrained_layout=True
    )
    axes = np.atleast_1d(axes)
    for ax, (title, (ratios, values)) in zip(axes, curves.items()):
        _paper_bands(ax, paper, names, precision)
        for landmark_colour, k, name in zip(PALETTE, range(len(names)), names):
            ax.plot(ratios, values[:, k], "o-", color=landmark_colour, label=(labels or {}).get(name, name))
        if default is not None:
            ax.axvline(default, color="0.5", ls=":", lw=1)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(r"coupling ratio $m_c/m_i$")
    if continued is not None:
        for var, style, text in (
            ("fold_low", "--", "folds (continuation)"),
            ("fold_high", "--", None),
            ("neimark_sacker", "-.", "Neimark-Sacker (continuation)"),
            ("period_doubling", ":", "period doubling (continuation)"),
        ):
            axes[0].plot(continued.ratio.values, continued[var].values, style, color="k", lw=1, label=text)
    axes[0].set_ylabel(r"$\varepsilon$ of the landmark")
    handles, texts = axes[0].get_legend_handles_labels()  # the landmarks and the continued points
    axes[-1].legend(handles, texts, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


@styled
def plot_joint_fit(joint, diagram, paper: dict, fit_point: tuple, *, reading: str = "section"):
    """The misfit over the (pinion, gear) coupling grid beside the diagram redrawn at the best point.

    Parameters
    ----------
    joint : xarray.Dataset
        ``chi2`` (pinion, gear, reading) (:func:`stochgear.paper.sensitivity.joint_fit`).
    diagram : xarray.Dataset
        The deterministic diagram at the best point.
    paper : dict
        The paper's landmarks, drawn as vertical lines on the diagram.
    fit_point : (float, float)
        The best (pinion, gear) ratios, marked.
    reading : str
        The reading whose misfit is shown.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (left, right) = plt.subplots(
        1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [1, 2]}, constrained_layout=True
    )
    c = joint.chi2.sel(reading=reading)
    mesh = left.pcolormesh(c.gear.values, c.pinion.values, np.log10(c.values), shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=left, label=r"$\log_{10}\chi^2$")
    left.plot(fit_point[1], fit_point[0], "*", color="w", ms=14, mec="k")
    left.set_xlabel(r"gear ratio $m_c/m_2$")
    left.set_ylabel(r"pinion ratio $m_c/m_1$")
    left.set_title(f"misfit to the paper's landmarks ({reading})", fontsize=10)
    plot_bifurcation(diagram, ax=right)
    for landmark_colour, (name, value) in zip(PALETTE, paper.items()):
        right.axvline(value, color=landmark_colour, lw=1.2, alpha=0.8, label=f"paper: {name} {value:.2f}")
    right.legend(fontsize=7, loc="upper left")
    right.set_title(f"diagram at the best coupling (pinion {fit_point[0]:.3f}, gear {fit_point[1]:.3f})", fontsize=10)
    return fig
