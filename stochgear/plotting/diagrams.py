"""Figures of diagrams: bifurcation diagrams and exponents, sweeps, sigma diagrams, critical-eps curves,
indicator curves and continuation; every function returns a ``matplotlib.figure.Figure``.

Inputs are the Datasets of :func:`stochgear.bifurcation` and :func:`stochgear.simulate` and of the
other analyses. Every function draws under the one style of :mod:`stochgear.plotting.style` (sizes, fonts,
the colour-blind-safe palette, the minimum span around degenerate data and the tick rules).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from stochgear.analysis.readouts import d_bifurcations, p_bifurcations  # noqa: E402
from stochgear.core.results import forcing_period
from stochgear.plotting.axes import (
    EPS_LABEL,
    around_zero,
    case_dim,
    case_label,
    case_limits,
    figure_axes,
    legend_beside,
    period_name,
    quantity_label,
    rate_unit,
    state_units,
    time_label,
)
from stochgear.plotting.style import (  # noqa: E402
    BACKGROUND,
    HIGHLIGHT,
    REFERENCE,
    colour,
    frame,
    note_if_empty,
    styled,
)


@styled
def plot_bifurcation(
    ds, *, kind: str = "poincare", ax=None, markersize: float = 0.6, color="k", title: str | None = None
):
    """Bifurcation diagram: the response against eps, every realisation's points.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stochgear.bifurcation` result.
    kind : {"poincare", "maxima"}
        The section points or the local maxima.
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).
    markersize : float
    color : matplotlib colour
    title : str or None
        Default (in a new figure): what the diagram shows.

    Returns
    -------
    matplotlib.figure.Figure
        The diagram's figure (``ax``'s figure when one is given).
    """
    if kind not in ("poincare", "maxima"):
        raise ValueError(f"kind must be 'poincare' or 'maxima'; got {kind!r}")
    own = ax is None
    fig, ax = figure_axes(ax, (8, 4.5))
    dim = case_dim(ds)
    values = ds[kind].transpose(dim, ...).values  # (case, realisation, n)
    cases = np.broadcast_to(ds[dim].values[:, None, None], values.shape)
    keep = np.isfinite(values)
    ax.plot(cases[keep], values[keep], ",", color=color, markersize=markersize, rasterized=True)
    label = "Poincare samples" if kind == "poincare" else "local maxima"
    ax.set_xlabel(case_label(ds, dim))
    units = state_units(ds)
    ax.set_ylabel(f"{ds.attrs.get('response', 'the response')} ({label}{', ' + units if units else ''})")
    case_limits(ax, ds[dim].values)
    frame(ax, [], values[keep], share=0.02)
    note_if_empty(ax)
    if title is not None or own:
        n = values.shape[1]
        ax.set_title(
            title or f"bifurcation diagram: {label} against the parameter ({n} realisation{'s' if n != 1 else ''})"
        )
    return fig


@styled
def plot_lle(ds, *, ax=None):
    """Largest Lyapunov exponent against eps: each realisation as dots, the mean and its interval as a band.

    Parameters
    ----------
    ds : xarray.Dataset
        A result with ``lle`` (``lyapunov=True``).
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        The exponent's figure, with the zero line drawn.
    """
    if "lle" not in ds:
        raise ValueError("the Dataset has no 'lle': use bifurcation(..., lyapunov=True) or lyapunov()")
    own = ax is None
    fig, ax = figure_axes(ax, (8, 2.8))
    dim = case_dim(ds)
    eps = ds[dim].values
    lle = ds.lle.transpose(dim, ...).values  # (case, realisation)
    many = lle.shape[1] > 1
    if many:
        ax.plot(np.repeat(eps, lle.shape[1]), lle.ravel(), ".", color=BACKGROUND, markersize=2, label="realisations")
        ax.fill_between(
            eps,
            ds.lle_ci_low.values,
            ds.lle_ci_high.values,
            color=colour(0),
            alpha=0.3,
            label="95% interval of the mean",
        )
    mean = ds.lle_mean.values if "lle_mean" in ds else lle[:, 0]
    ax.plot(eps, mean, ".-" if eps.size < 3 else "-", color=colour(0), label="mean" if many else "largest exponent")
    ax.axhline(0.0, color=REFERENCE, lw=0.6, ls="--", label="zero")
    ax.set_xlabel(case_label(ds, dim))
    ax.set_ylabel(f"largest Lyapunov exponent\n({rate_unit(ds)})")
    case_limits(ax, eps)
    around_zero(ax, lle)
    if not note_if_empty(ax):
        legend_beside(ax)
    if own:
        ax.set_title("largest Lyapunov exponent (negative: a stable orbit; positive: chaos)")
    return fig


@styled
def plot_bifurcation_lle(ds, *, kind: str = "poincare", title: str | None = None):
    """The bifurcation diagram with the largest Lyapunov exponent beneath it on the same eps axis.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stochgear.bifurcation` result with ``lle``.
    kind : {"poincare", "maxima"}
    title : str or None
        Default: what the two panels show.

    Returns
    -------
    matplotlib.figure.Figure
        Two rows sharing the eps axis: the diagram on top, the exponent below.
    """
    fig, (top, bottom) = plt.subplots(
        2, 1, figsize=(8, 6.5), sharex=True, constrained_layout=True, gridspec_kw={"height_ratios": [2.2, 1]}
    )
    plot_bifurcation(ds, kind=kind, ax=top)
    top.set_xlabel("")
    plot_lle(ds, ax=bottom)
    n = ds.sizes.get("realisation", 1)
    fig.suptitle(
        title
        or f"bifurcation diagram ({n} realisation{'s' if n != 1 else ''}) and the largest Lyapunov exponent beneath"
    )
    return fig


def _runs(cases: np.ndarray, marked: np.ndarray) -> list[tuple[float, float]]:
    """The stretches ``(first, last)`` of consecutive marked cases."""
    runs, start = [], None
    for i, m in enumerate(marked):
        if m and start is None:
            start = i
        if start is not None and (not m or i == marked.size - 1):
            runs.append((float(cases[start]), float(cases[i if m else i - 1])))
            start = None
    return runs


@styled
def plot_sweeps(up, down, *, differ=None, meaning: str = "where they settle differently", kind: str = "poincare"):
    """The sweeps up and down (each case continued from its neighbour) one above the other on shared axes,
    the cases where they settle differently shaded in both.

    Parameters
    ----------
    up, down : xarray.Dataset
        The sweeps of :func:`stochgear.hysteresis`, on the same cases (the gear's eps).
    differ : array_like of bool (n_cases,) or None
        Where the two sweeps differ (for the paper study, :func:`stochgear.paper.reproduction.sweeps_differ`).
    meaning : str
        What ``differ`` marks, for the title.
    kind : {"poincare", "maxima"}

    Returns
    -------
    matplotlib.figure.Figure
        The sweep up on top, the sweep down beneath, on shared axes.
    """
    dim = case_dim(up)
    eps = up[dim].values
    if dim not in down.dims or not np.array_equal(eps, down[dim].values):
        raise ValueError(f"up and down must be on the same {dim}; got {eps.size} and {down.sizes.get(dim)} values")
    marked = np.zeros(eps.size, dtype=bool) if differ is None else np.asarray(differ, dtype=bool)
    if marked.shape != eps.shape:
        raise ValueError(f"differ must have one entry per {dim} ({eps.size}); got shape {marked.shape}")
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.2), sharex=True, sharey=True, constrained_layout=True)
    step = np.min(np.diff(eps)) if eps.size > 1 else 0.0
    for ax, ds, i, where in ((axes[0], up, 0, "below"), (axes[1], down, 1, "above")):
        for lo, hi in _runs(eps, marked):
            ax.axvspan(lo - step / 2, hi + step / 2, color=HIGHLIGHT, alpha=0.45, lw=0)
        plot_bifurcation(ds, kind=kind, ax=ax, color=colour(i))
        direction = "up" if i == 0 else "down"
        started = f"each {dim} started from the attractor at the {dim} {where}"
        ax.set_title(f"sweep {direction}: {started}", fontsize="medium")
    axes[0].set_xlabel("")
    every = np.concatenate([ds[kind].values.ravel() for ds in (up, down)])
    frame(axes[0], [], every, share=0.02)
    if differ is None:
        said = "where they differ not marked"
    elif marked.any():
        said = f"shaded: the {int(marked.sum())} {dim} {meaning}"
    else:
        said = f"they agree at every {dim}"
    fig.suptitle(f"continuation from the neighbouring {dim}: sweep up and sweep down\n({said})")
    return fig


@styled
def plot_pd_bifurcation(stats, *, parameter=None, title: str | None = None):
    """P/D diagram: mode count (P-bifurcations as dashed lines) above the mean top Lyapunov exponent with
    its interval (D-bifurcations as dotted lines).

    Parameters
    ----------
    stats : xarray.Dataset
        A :func:`stochgear.stationary_statistics` result with the exponents.
    parameter : array_like or None
        Values of the first dimension, to relabel a user system's case index.
    title : str or None

    Returns
    -------
    matplotlib.figure.Figure
        Two rows on one eps axis: the P panel (modes) and the D panel (exponent).
    """
    dim = stats.modes.dims[0]
    x = stats[dim].values if parameter is None else np.asarray(parameter, dtype=float)
    to_x = (lambda v: v) if parameter is None else (lambda v: np.interp(v, np.arange(x.size), x))
    has_lle = "lle_mean" in stats
    fig, axes = plt.subplots(
        2 if has_lle else 1, 1, figsize=(7, 5 if has_lle else 2.8), sharex=True, constrained_layout=True, squeeze=False
    )
    ax = axes[0, 0]
    ax.step(x, stats.modes.values, where="mid", color=colour(0), marker="o" if x.size < 3 else None)
    for k, change in enumerate(p_bifurcations(stats)):
        ax.axvline(to_x(change[0]), color=colour(1), ls="--", lw=1, label="P-bifurcation" if k == 0 else None)
    ax.set_ylabel("modes of the\nstationary density")
    top = int(stats.modes.max()) + 1
    ax.set_ylim(-0.3, top + 0.3)
    ax.set_yticks(range(0, top + 1))
    if ax.get_legend_handles_labels()[0]:
        legend_beside(ax)
    if has_lle:
        ax = axes[1, 0]
        ax.fill_between(
            x, stats.lle_ci_low.values, stats.lle_ci_high.values, color=colour(0), alpha=0.3, label="95% interval"
        )
        ax.plot(x, stats.lle_mean.values, color=colour(0), marker="o" if x.size < 3 else None, label="mean")
        ax.axhline(0.0, color=REFERENCE, lw=0.6)
        for k, d in enumerate(d_bifurcations(stats)):
            ax.axvline(to_x(d["location"]), color=colour(1), ls=":", lw=1.2, label="D-bifurcation" if k == 0 else None)
        ax.set_ylabel("top Lyapunov exponent\n(1 / time)")
        legend_beside(ax)
    case_limits(axes[-1, 0], x)
    axes[-1, 0].set_xlabel(case_label(stats, dim) if parameter is None else "parameter")
    fig.suptitle(
        title or "stochastic bifurcations: P (the density's modes change)\nand D (the top exponent crosses zero)"
    )
    return fig


@styled
def plot_critical_eps(curves: dict, *, ax=None):
    """Critical eps against sigma with bootstrap intervals, one line per noise reading.

    Parameters
    ----------
    curves : dict of str to xarray.Dataset
        ``{label: onset curve}`` (:func:`stochgear.paper.readings.onset_curve`).
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        A single panel of critical eps with bootstrap intervals per reading.
    """
    fig, ax = figure_axes(ax)
    sigmas = np.unique(np.concatenate([c.sigma.values for c in curves.values()]))
    step = np.min(np.diff(sigmas)) if sigmas.size > 1 else max(abs(float(sigmas[0])), 1.0)
    for i, (label, c) in enumerate(curves.items()):
        s, est = c.sigma.values, c.critical_eps.values
        finite = np.isfinite(est)
        err = np.array([est - c.ci_low.values, c.ci_high.values - est])
        ax.errorbar(  # side by side at each sigma, so that equal values stay visible
            s[finite] + 0.12 * step * (i - (len(curves) - 1) / 2) / max(len(curves) - 1, 1),
            est[finite],
            yerr=np.where(np.isfinite(err), err, 0.0)[:, finite],
            marker="o",
            color=colour(i),
            label=label + ("" if finite.all() else f" (none found at {np.sum(~finite)} sigma)"),
        )
    ax.set_xlabel(r"noise intensity $\sigma$ (dimensionless)")
    ax.set_ylabel(r"critical $\varepsilon$ (onset of complex response)")
    ax.legend(loc="best")
    ax.set_title("onset of complex response\n(median over realisations, 95% bootstrap interval)")
    return fig


@styled
def plot_noisy_beside_deterministic(det, noisy, *, label: str = "noisy", periods: int = 10):
    """Two rows (deterministic, ``noisy``) of four panels at one eps: time history, phase portrait,
    Poincare map (all realisations) and the largest Lyapunov exponent of each realisation.

    The rows share each column's axes, so the noisy row reads against the deterministic one; the
    Poincare maps are at least a tenth of the phase portraits' extent wide.

    Parameters
    ----------
    det, noisy : xarray.Dataset
        :func:`stochgear.simulate` results at one eps with ``lyapunov=True``.
    label : str
        The noisy row's name.
    periods : int
        Periods of the time history.

    Returns
    -------
    matplotlib.figure.Figure
        Eight panels in two rows of four.
    """
    fig, axes = plt.subplots(2, 4, figsize=(16, 7.5), constrained_layout=True)
    for c in range(4):  # each column's rows on one scale; the exponents' realisation axes apart
        if c < 3:
            axes[1, c].sharex(axes[0, c])
        axes[1, c].sharey(axes[0, c])
    resp = det.attrs.get("response", "the response")
    names = [str(s) for s in det.state.values]
    vel = names[names.index(resp) + 1]
    T = forcing_period(det)
    both = [ds.isel({case_dim(ds): 0}) for ds in (det, noisy)]
    trajectory = [np.concatenate([sel.x.sel(state=c).values.ravel() for sel in both]) for c in (resp, vel)]
    section = [np.concatenate([sel.section.sel(state=c).values.ravel() for sel in both]) for c in (resp, vel)]
    for row, (sel, name) in enumerate(zip(both, ("deterministic", label))):
        ds = det if row == 0 else noisy
        t = ds.time.values
        last = t >= t[-1] - periods * T
        n = sel.realisation.size
        for r in range(n):
            x = sel.x.isel(realisation=r)
            kw = dict(lw=0.6, alpha=0.8 if n > 1 else 1.0, color=colour(r))
            axes[row, 0].plot(t[last], x.sel(state=resp).values[last], **kw)
            axes[row, 1].plot(x.sel(state=resp).values, x.sel(state=vel).values, **kw)
            points = sel.section.isel(realisation=r)
            axes[row, 2].plot(points.sel(state=resp), points.sel(state=vel), ".", ms=4, color=colour(r))
        diverged = int(np.sum(~np.isfinite(sel.lle.values)))
        gone = f", {diverged} diverged" if diverged else ""
        axes[row, 0].set_ylabel(f"{name}\n\n{quantity_label(det, resp)}")
        axes[row, 0].set_title(f"time history, last {periods} {period_name(det)}s", fontsize="medium")
        axes[row, 1].set_title("phase portrait" + (f" ({n} realisations{gone})" if n > 1 else gone), fontsize="medium")
        axes[row, 2].set_title("Poincare map (t = kT)", fontsize="medium")
        _lle_by_realisation(axes[row, 3], sel.lle.values, sel.lle_stderr.values, rate_unit(det))
        for ax in axes[row, :3]:
            note_if_empty(ax)
    axes[1, 0].set_xlabel(time_label(det))
    for ax in axes[1, 1:3]:
        ax.set_xlabel(quantity_label(det, resp))
    for ax in axes[:, 1:3].ravel():
        ax.set_ylabel(quantity_label(det, vel))
    times = np.concatenate([ds.time.values for ds in (det, noisy)])
    axes[0, 0].set_xlim(times.max() - periods * T, times.max())
    frame(axes[0, 0], [], trajectory[0], share=0.0)
    frame(axes[0, 1], *trajectory, share=0.0)
    frame(axes[0, 2], *section, reference=trajectory)
    bars = [sel.lle.values.ravel() + sign * 2 * sel.lle_stderr.values.ravel() for sel in both for sign in (-1, 1)]
    around_zero(axes[0, 3], np.concatenate(bars))  # the error bars' ends in view too
    dim = case_dim(det)
    fig.suptitle(f"{dim} = {float(det[dim][0]):.3f}: deterministic (top) and {label} (bottom), on shared axes")
    return fig


def _lle_by_realisation(ax, lle, stderr, unit: str) -> None:
    """The largest exponent of each realisation with +- 2 standard errors; one realisation as its value."""
    lle, stderr = np.asarray(lle, dtype=float), np.asarray(stderr, dtype=float)
    n = lle.size
    ax.errorbar(np.arange(n), lle, yerr=2 * stderr, fmt="o", ms=4, color=colour(0), label="+- 2 s.e.")
    ax.axhline(0.0, color=REFERENCE, lw=0.6, ls="--", label="zero")
    ax.set_xlim(-0.5, n - 0.5)
    around_zero(ax, lle)
    finite = lle[np.isfinite(lle)]
    ax.set_ylabel(f"largest Lyapunov exponent\n({unit})")
    verdict = ": all < 0, a limit cycle" if finite.size and np.all(finite + 2 * stderr[np.isfinite(lle)] < 0) else ""
    if n == 1:
        ax.set_xticks([])
        ax.set_xlabel("the one path")
        text = f"{lle[0]:.4g} +- {2 * stderr[0]:.1g}" if np.isfinite(lle[0]) else "diverged"
        ax.annotate(text, (0, lle[0] if np.isfinite(lle[0]) else 0.0), xytext=(8, 0), textcoords="offset points")
        ax.set_title("LLE" + verdict, fontsize="medium")
    else:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("realisation")
        ax.set_title(f"LLE of each realisation{verdict}", fontsize="medium")
    ax.legend(loc="best")


@styled
def plot_sigma_diagrams(deterministic, diagrams: dict, *, kind: str = "poincare"):
    """The deterministic diagram above the diagrams with noise, each with all its realisations overlaid,
    on a shared eps axis.

    Parameters
    ----------
    deterministic : xarray.Dataset
    diagrams : dict of str to xarray.Dataset
        ``{label: bifurcation Dataset}``.
    kind : {"poincare", "maxima"}

    Returns
    -------
    matplotlib.figure.Figure
        One row per diagram, the deterministic one first, all on one eps axis.
    """
    n = 1 + len(diagrams)
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.9 * n + 0.6), sharex=True, sharey=True, constrained_layout=True)
    plot_bifurcation(deterministic, kind=kind, ax=axes[0])
    axes[0].set_title("deterministic", fontsize="medium")
    for ax, (label, ds) in zip(axes[1:], diagrams.items()):
        plot_bifurcation(ds, kind=kind, ax=ax, color=colour(1))
        ax.set_title(f"{label}: {ds.realisation.size} realisations overlaid", fontsize="medium")
    for ax in axes[:-1]:
        ax.set_xlabel("")
    fig.supylabel(axes[0].get_ylabel(), fontsize=plt.rcParams["axes.labelsize"])  # one label for the column
    for ax in axes:
        ax.set_ylabel("")
    every = np.concatenate([ds[kind].values.ravel() for ds in (deterministic, *diagrams.values())])
    frame(axes[0], [], every, share=0.02)
    what = "Poincare samples" if kind == "poincare" else "local maxima"
    fig.suptitle(f"bifurcation diagrams ({what}) without noise and under each noise, on one scale")
    return fig


@styled
def plot_lle_distributions(lle_by_label: dict, *, eps: float, reference: float | None = None, ax=None):
    """The per-realisation largest Lyapunov exponent at one eps, one row of dots per noise reading, its median marked.

    Parameters
    ----------
    lle_by_label : dict of str to ndarray
        ``{label: exponents (realisation,)}``.
    eps : float
        For the title.
    reference : float or None
        The deterministic exponent.
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        A dot strip per reading.
    """
    fig, ax = figure_axes(ax, (7, 0.6 * len(lle_by_label) + 2))
    rng = np.random.default_rng(0)
    for i, v in enumerate(lle_by_label.values()):
        v = np.asarray(v, float)[np.isfinite(v)]
        ax.plot(v, i + rng.uniform(-0.15, 0.15, v.size), "o", ms=4, alpha=0.7, color=colour(i))
        if v.size:
            ax.plot([np.median(v)] * 2, [i - 0.3, i + 0.3], color=colour(i), lw=2)
    ax.axvline(0.0, color=REFERENCE, lw=0.6, ls="--", label="zero")
    if reference is not None:
        ax.axvline(reference, color=REFERENCE, lw=1.2, label="deterministic")
    around_zero(ax, np.concatenate([np.asarray(v, float).ravel() for v in lle_by_label.values()]), axis="x")
    ax.set_ylim(-0.5, len(lle_by_label) - 0.5)
    ax.set_yticks(range(len(lle_by_label)), [f"{k} ({np.isfinite(v).sum()})" for k, v in lle_by_label.items()])
    ax.set_ylabel("reading (realisations)")
    ax.set_xlabel("largest Lyapunov exponent (1 / dimensionless time)")
    ax.set_title(f"LLE of each realisation (bar: median), eps = {eps:.3f}")
    legend_beside(ax)
    return fig


@styled
def plot_tau_sweep(sweep, *, ax=None):
    """Critical eps of coloured noise against its correlation time tau (in mesh periods), with the white
    noise matched to each tau and the constant sample (the tau -> infinity limit).

    Parameters
    ----------
    sweep : xarray.Dataset
        A :func:`stochgear.paper.readings.tau_sweep` result.
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        Critical eps against tau on a log axis, the constant-sample and deterministic values as dashed lines.
    """
    fig, ax = figure_axes(ax, (7, 4.2))
    tau = sweep.tau_periods.values
    for var, label, color in (
        ("coloured", "coloured (OU), variance sigma^2", colour(0)),
        ("white", "white, matched s = sigma sqrt(2 tau)", colour(1)),
    ):
        est = sweep[f"{var}_critical_eps"].values
        lo, hi = sweep[f"{var}_ci_low"].values, sweep[f"{var}_ci_high"].values
        ok = np.isfinite(est)
        err = np.where(np.isfinite([est - lo, hi - est]), [est - lo, hi - est], 0.0)
        ax.errorbar(tau[ok], est[ok], yerr=err[:, ok], marker="o", ms=4, capsize=3, color=color, label=label)
    for var, label, color in (
        ("constant", "constant sample (tau -> inf)", colour(2)),
        ("deterministic", "deterministic", REFERENCE),
    ):
        ax.axhline(float(sweep[f"{var}_critical_eps"]), color=color, ls="--", lw=1, label=label)
    ax.set_xscale("log")
    ax.set_xlabel("correlation time tau / mesh period T")
    ax.set_ylabel(r"critical $\varepsilon$ (median)")
    ax.set_title(f"from the white-noise to the constant-sample limit, sigma = {float(sweep.attrs['sigma'])}")
    legend_beside(ax)
    return fig


@styled
def plot_indicator_curves(study, *, lines: str = "perturbation", title: str | None = None):
    """Each indicator of a study over eps (one panel per variable over ``(lines, eps)``), one line per
    entry of ``lines``, and each line's onset of complex response marked where the study has it.

    Parameters
    ----------
    study : xarray.Dataset
        Variables over ``(lines, eps)`` (``complex_share``, ``contact_loss``, ``dynamic_load_factor``, ...), and
        optionally ``onset`` over ``lines``.
    lines : str
        The dimension drawn as separate lines.
    title : str or None
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        One row of panels, an indicator each, against eps.
    """
    names = [v for v in study.data_vars if study[v].dims == (lines, "eps")]
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.6), constrained_layout=True, squeeze=False)
    eps = study.eps.values
    for ax, name in zip(axes[0], names):
        for i, label in enumerate(study[lines].values):
            ax.plot(eps, study[name].values[i], marker="o", ms=3, color=colour(i), label=str(label))
            if name == "complex_share" and "onset" in study and np.isfinite(float(study.onset[i])):
                ax.axvline(float(study.onset[i]), color=colour(i), ls=":", lw=1)
        ax.set_xlabel(EPS_LABEL)
        ax.set_ylabel(str(study[name].attrs.get("long_name", name.replace("_", " "))))
    legend_beside(axes[0][-1], title=lines)
    fig.suptitle(title or f"indicators against eps, one line per {lines} (dotted: onset of complex response)")
    return fig


# marker, colour and short name of each located bifurcation (black: the colours belong to the branches)
_BIFURCATION_STYLE = {
    "fold": ("s", "k", "F"),
    "period-doubling": ("D", "k", "PD"),
    "neimark-sacker": ("o", "k", "NS"),
    "branch-point": ("^", "k", "BP"),
}


@styled
def plot_continuation(cont, *, diagram=None, ax=None, labels: bool = True, eps_window=None):
    """Continuation branches over a brute-force diagram: the response on the section against eps.

    Each period-k branch is drawn through its k section points, solid where the orbit is stable and
    dashed where it is not, with the located bifurcations marked and labelled (F fold, PD
    period-doubling, NS Neimark-Sacker, BP branch point); a label is left out where it would
    overlap one already written.

    Parameters
    ----------
    cont : xarray.Dataset
        A :func:`stochgear.analysis.orbits.continuation` result.
    diagram : xarray.Dataset or None
        A :func:`stochgear.bifurcation` result drawn beneath in grey.
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).
    labels : bool
        Label the bifurcations.
    eps_window : (low, high) or None
        Zoom in.

    Returns
    -------
    matplotlib.figure.Figure
        The branches' figure; stable parts solid, unstable dashed, the located points marked.
    """
    own = ax is None
    fig, ax = figure_axes(ax, (9, 5))
    name = str(cont.attrs.get("parameter", "eps"))  # the continued parameter (the gear's eps)
    values = cont[name].values
    lo, hi = eps_window if eps_window is not None else (float(np.nanmin(values)), float(np.nanmax(values)))
    if eps_window is None and diagram is not None:  # the whole of both
        lo, hi = min(lo, float(diagram[case_dim(diagram)].min())), max(hi, float(diagram[case_dim(diagram)].max()))
    y_drawn = []
    if diagram is not None:
        shown = diagram.sel({case_dim(diagram): slice(lo, hi)}) if eps_window is not None else diagram
        plot_bifurcation(shown, kind="poincare", ax=ax, color=BACKGROUND)
        y_drawn.append(shown.poincare.values.ravel())
    resp = list(cont.state.values).index(cont.attrs["response"])
    for b in range(cont.sizes["branch"]):
        sel = (cont.on_branch.values == b) & (values >= lo) & (values <= hi)
        eps = values[sel]
        if not eps.size:  # the branch lies outside the window
            continue
        stable = cont.stable.values[sel].astype(bool)
        k = int(cont.branch_period.values[b])
        branch_colour = colour(int(np.log2(k)))
        for j in range(k):
            y = cont.section.values[sel, j, resp]
            # consecutive runs of equal stability; each run shares its end point with the next
            cuts = np.nonzero(np.diff(stable.astype(int)))[0] + 1
            for a, e in zip(np.r_[0, cuts], np.r_[cuts, eps.size]):
                ax.plot(
                    eps[a : min(e + 1, eps.size)],
                    y[a : min(e + 1, eps.size)],
                    color=branch_colour,
                    lw=1.3,
                    ls="-" if stable[a] else "--",
                    label=(f"period-{k} {'stable' if stable[a] else 'unstable'}" if j == 0 else None),
                )
    inside = (values >= lo) & (values <= hi)
    y_drawn.append(cont.section.values[inside][..., resp].ravel())
    y_all = np.concatenate(y_drawn)
    y_lo, y_hi = np.nanmin(y_all), np.nanmax(y_all)
    pad = 0.08 * (y_hi - y_lo)
    written = []
    for i in np.argsort(cont[f"bifurcation_{name}"].values):
        kind = str(cont.bifurcation_kind.values[i])
        marker, mark_colour, short = _BIFURCATION_STYLE[kind]
        e = float(cont[f"bifurcation_{name}"].values[i])
        y = float(cont.bifurcation_state.values[i, resp])
        if not lo <= e <= hi:
            continue
        ax.plot([e], [y], marker, color=mark_colour, ms=6, mfc="none", mew=1.5)
        crowded = any(
            abs(e - e0) < 0.06 * (hi - lo) and abs(y - y0) < 0.06 * (y_hi - y_lo + 2 * pad) for e0, y0 in written
        )
        if labels and not crowded:
            ax.annotate(
                f"{short} {e:.4f}", (e, y), textcoords="offset points", xytext=(4, 6), fontsize=7, color=mark_colour
            )
            written.append((e, y))
    handles, names = ax.get_legend_handles_labels()
    seen = {}
    for h, n in zip(handles, names):
        seen.setdefault(n, h)
    ax.legend(seen.values(), seen.keys(), loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax.set_xlabel(EPS_LABEL if name == "eps" else str(cont[name].attrs.get("long_name", name)))
    ax.set_ylabel(f"{cont.attrs['response']} on the section")
    ax.set_xlim(lo, hi)
    ax.set_ylim(y_lo - pad, y_hi + pad)
    if own:
        ax.set_title(
            "period-k orbits by continuation" + (" over the brute-force diagram (grey)" if diagram is not None else "")
        )
    return fig


@styled
def plot_continuation_overview(cont, diagram=None, *, window=None):
    """:func:`plot_continuation` over the whole eps range and, with ``window``, enlarged on it beneath.

    Parameters
    ----------
    cont : xarray.Dataset
        A :func:`stochgear.analysis.orbits.continuation` result.
    diagram : xarray.Dataset or None
    window : (low, high) or None
        The stretch enlarged (the paper study passes the one where its sweeps differ).

    Returns
    -------
    matplotlib.figure.Figure
        The whole range on top and, with ``window``, its enlargement beneath.
    """
    fig, axes = plt.subplots(
        2 if window is not None else 1,
        1,
        figsize=(9, 9 if window is not None else 5),
        constrained_layout=True,
        squeeze=False,
    )
    top = axes[0, 0]
    plot_continuation(cont, diagram=diagram, ax=top)
    top.set_title("the whole range")
    if window is not None:
        bottom = axes[1, 0]
        plot_continuation(cont, diagram=diagram, ax=bottom, eps_window=window)
        bottom.set_title(f"enlarged: eps {window[0]} .. {window[1]}")
    fig.suptitle(
        "period-k orbits by continuation"
        + (" over the brute-force diagram (grey)" if diagram is not None else "")
        + "; solid stable, dashed unstable"
    )
    return fig
