"""The paper's figure set; every function returns a ``matplotlib.figure.Figure``.

Inputs are the Datasets of :func:`stochgear.bifurcation` and :func:`stochgear.simulate` and of the
other analyses. Every function draws under the one style of :mod:`stochgear.style` (sizes, fonts,
the colour-blind-safe palette, the minimum span around degenerate data and the tick rules).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from .readouts import d_bifurcations, p_bifurcations  # noqa: E402
from .style import BACKGROUND, HIGHLIGHT, NEUTRAL, PALETTE, REFERENCE, colour, frame, note_if_empty, styled  # noqa: E402


def _axes(ax, figsize=(6, 4)):
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
        return fig, ax
    return ax.figure, ax


EPS_LABEL = r"$\varepsilon$ (mesh-stiffness variation amplitude)"


def _case_dim(ds) -> str:
    """The case dimension of an analysis result: ``eps`` for the gear, else the swept parameter or ``case``."""
    if "eps" in ds.dims:
        return "eps"
    var = ds["status"] if "status" in getattr(ds, "data_vars", {}) else ds
    return next(d for d in var.dims if d != "realisation")


def _case_label(ds, dim: str) -> str:
    """The axis label of the case dimension ``dim``."""
    return EPS_LABEL if dim == "eps" else str(ds[dim].attrs.get("long_name", dim))


def _case(ds, value):
    """One case of ``ds`` (the nearest to ``value``; default the first), every realisation."""
    dim = _case_dim(ds)
    return ds.isel({dim: 0}) if value is None else ds.sel({dim: value}, method="nearest")


def _select(ds, value, realisation=0):
    """One case (the nearest to ``value``; default the first) and one realisation of ``ds``."""
    return _case(ds, value).isel(realisation=realisation)


def _at(sel, ds=None) -> str:
    """``"eps = 0.200"`` (or the swept parameter's name) for one selected case, and which realisation it is
    when ``ds``, the Dataset it was selected from, has several."""
    scalars = [str(c) for c in sel.coords if sel[c].ndim == 0 and c != "realisation"]
    dim = "eps" if "eps" in scalars else scalars[0]
    n = ds.sizes.get("realisation", 1) if ds is not None else 1
    return f"{dim} = {float(sel[dim]):.3f}" + (f", realisation 1 of {n}" if n > 1 else "")


def _case_limits(ax, cases) -> None:
    """The case axis from the first to the last case; one case sits in the middle of a 2 % wide axis."""
    lo, hi = float(np.min(cases)), float(np.max(cases))
    half = 0.0 if hi > lo else 0.01 * max(abs(lo), 1.0)
    ax.set_xlim(lo - half, hi + half)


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
    """
    if kind not in ("poincare", "maxima"):
        raise ValueError(f"kind must be 'poincare' or 'maxima'; got {kind!r}")
    own = ax is None
    fig, ax = _axes(ax, (8, 4.5))
    dim = _case_dim(ds)
    values = ds[kind].transpose(dim, ...).values  # (case, realisation, n)
    cases = np.broadcast_to(ds[dim].values[:, None, None], values.shape)
    keep = np.isfinite(values)
    ax.plot(cases[keep], values[keep], ",", color=color, markersize=markersize, rasterized=True)
    label = "Poincare samples" if kind == "poincare" else "local maxima"
    ax.set_xlabel(_case_label(ds, dim))
    ax.set_ylabel(f"{ds.attrs.get('response', 'x9')} ({label}, dimensionless)")
    _case_limits(ax, ds[dim].values)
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
    """
    if "lle" not in ds:
        raise ValueError("the Dataset has no 'lle': use bifurcation(..., lyapunov=True) or lyapunov()")
    own = ax is None
    fig, ax = _axes(ax, (8, 2.8))
    dim = _case_dim(ds)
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
    ax.set_xlabel(_case_label(ds, dim))
    ax.set_ylabel("largest Lyapunov exponent\n(1 / dimensionless time)")
    _case_limits(ax, eps)
    _around_zero(ax, lle)
    if not note_if_empty(ax):
        _legend_beside(ax)
    if own:
        ax.set_title("largest Lyapunov exponent (negative: a stable orbit; positive: chaos)")
    return fig


def _around_zero(ax, exponents, axis: str = "y") -> None:
    """Limits around the finite exponents and zero (the sign is what an exponent says)."""
    values = np.asarray(exponents, dtype=float).ravel()
    values = np.r_[values[np.isfinite(values)], 0.0]
    frame(ax, values if axis == "x" else [], values if axis == "y" else [], share=0.0)


def _legend_beside(ax, **kwargs) -> None:
    """The legend to the right of the axes, off the data."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, **kwargs)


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
    """The sweeps up and down (each eps continued from its neighbour) one above the other on shared axes,
    the eps where they settle differently shaded in both.

    Parameters
    ----------
    up, down : xarray.Dataset
        The sweeps of :func:`stochgear.hysteresis`, on the same eps.
    differ : array_like of bool (n_eps,) or None
        Where the two sweeps differ (for the paper study, :func:`stochgear.paper.sweeps_differ`).
    meaning : str
        What ``differ`` marks, for the title.
    kind : {"poincare", "maxima"}

    Returns
    -------
    matplotlib.figure.Figure
    """
    eps = up.eps.values
    if not np.array_equal(eps, down.eps.values):
        raise ValueError(f"up and down must be on the same eps; got {eps.size} and {down.eps.size} values")
    marked = np.zeros(eps.size, dtype=bool) if differ is None else np.asarray(differ, dtype=bool)
    if marked.shape != eps.shape:
        raise ValueError(f"differ must have one entry per eps ({eps.size}); got shape {marked.shape}")
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.2), sharex=True, sharey=True, constrained_layout=True)
    step = np.min(np.diff(eps)) if eps.size > 1 else 0.0
    for ax, ds, i, where in ((axes[0], up, 0, "below"), (axes[1], down, 1, "above")):
        for lo, hi in _runs(eps, marked):
            ax.axvspan(lo - step / 2, hi + step / 2, color=HIGHLIGHT, alpha=0.45, lw=0)
        plot_bifurcation(ds, kind=kind, ax=ax, color=colour(i))
        direction = "up" if i == 0 else "down"
        ax.set_title(f"sweep {direction}: each eps started from the attractor at the eps {where}", fontsize="medium")
    axes[0].set_xlabel("")
    every = np.concatenate([ds[kind].values.ravel() for ds in (up, down)])
    frame(axes[0], [], every, share=0.02)
    if differ is None:
        said = "where they differ not marked"
    elif marked.any():
        said = f"shaded: the {int(marked.sum())} eps {meaning}"
    else:
        said = "they agree at every eps"
    fig.suptitle(f"continuation from the neighbouring eps: sweep up and sweep down\n({said})")
    return fig


@styled
def plot_poincare(ds, eps=None, *, x: str | None = None, y: str | None = None, ax=None, reference=None):
    """Poincare map: section points ``(x, y)`` of every realisation at one eps.

    A period-1 orbit's section is one point: the axes are then at least a tenth of the reference
    extent wide (:func:`stochgear.style.frame`), not autoscaled to its rounding-level spread.

    Parameters
    ----------
    ds : xarray.Dataset
        A result with ``section``.
    eps : float or None
        The eps drawn (the nearest computed; default the first).
    x, y : str or None
        The state coordinates (default the response and its velocity).
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).
    reference : (array_like, array_like) or None
        Values whose range sets the minimum span (default: the trajectory ``x`` at this eps when the
        Dataset has one, else the section points at every eps).

    Returns
    -------
    matplotlib.figure.Figure
    """
    case = _case(ds, eps)
    x, y = _default_pair(ds, x, y)
    fig, ax = _axes(ax)
    xs, ys = case.section.sel(state=x).values.ravel(), case.section.sel(state=y).values.ravel()
    ax.plot(xs, ys, ".", markersize=4 if xs.size < 2000 else 1.5)
    if reference is None:
        whole = case.x if "x" in ds else ds.section
        reference = (whole.sel(state=x).values, whole.sel(state=y).values)
    frame(ax, xs, ys, reference=reference)
    note_if_empty(ax)
    ax.set_xlabel(_dimensionless(x))
    ax.set_ylabel(_dimensionless(y))
    n = case.sizes.get("realisation", 1)
    ax.set_title(f"Poincare map (once a mesh period){f', {n} realisations' if n > 1 else ''}, {_at(case)}")
    return fig


@styled
def plot_peak_histogram(ds, eps=None, *, ax=None, bins: int = 40):
    """Histogram of the response's local maxima over every realisation at one eps.

    Parameters
    ----------
    ds : xarray.Dataset
        A result with ``maxima``.
    eps : float or None
        The eps drawn (the nearest computed; default the first).
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).
    bins : int

    Returns
    -------
    matplotlib.figure.Figure
    """
    case = _case(ds, eps)
    fig, ax = _axes(ax)
    peaks = case.maxima.values[np.isfinite(case.maxima.values)]
    if peaks.size:  # one peak value (a period-1 orbit) still gets bins 1e-3 of its size wide in all
        mid, half = 0.5 * (peaks.min() + peaks.max()), 0.5 * np.ptp(peaks)
        half = max(half, 5e-4 * max(abs(mid), 1e-12))
        ax.hist(peaks, bins=bins, range=(mid - 1.05 * half, mid + 1.05 * half), color=colour(0))
    note_if_empty(ax)
    response = ds.attrs.get("response", "x9")
    ax.set_xlabel(f"local maxima of {response} (dimensionless)")
    ax.set_ylabel("count")
    ax.set_title(f"local maxima of {response}, {_at(case)}")
    return fig


@styled
def plot_phase_portrait(sim, eps=None, *, x: str | None = None, y: str | None = None, ax=None):
    """Phase portrait ``(x, y)`` of a :func:`stochgear.simulate` trajectory at one eps.

    Parameters
    ----------
    sim : xarray.Dataset
        A :func:`stochgear.simulate` result.
    eps : float or None
        The eps drawn (the nearest computed; default the first).
    x, y : str or None
        The state coordinates (default the response and its velocity).
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    sel = _select(sim, eps)
    x, y = _default_pair(sim, x, y)
    fig, ax = _axes(ax)
    xs, ys = sel.x.sel(state=x).values, sel.x.sel(state=y).values
    ax.plot(xs, ys, lw=0.5)
    frame(ax, xs, ys, share=0.0)
    note_if_empty(ax)
    ax.set_xlabel(_dimensionless(x))
    ax.set_ylabel(_dimensionless(y))
    ax.set_title(f"phase portrait, {_at(sel, sim)}")
    return fig


@styled
def plot_time_history(sim, eps=None, *, coordinate: str | None = None, periods: int | None = 20, ax=None):
    """Time history of one coordinate over the last ``periods`` mesh periods.

    Parameters
    ----------
    sim : xarray.Dataset
        A :func:`stochgear.simulate` result.
    eps : float or None
        The eps drawn (the nearest computed; default the first).
    coordinate : str or None
        The state coordinate (default the response).
    periods : int or None
        The periods shown (``None``: all).
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    sel = _select(sim, eps)
    coordinate = coordinate or sim.attrs.get("response", str(sim.state.values[0]))
    series = sel.x.sel(state=coordinate)
    if periods is not None:
        t_last = float(series.time[-1])
        series = series.where(series.time >= t_last - periods * sim.attrs["mesh_period"], drop=True)
    fig, ax = _axes(ax)
    ax.plot(series.time, series, lw=0.7)
    ax.set_xlim(float(series.time[0]), float(series.time[-1]))
    frame(ax, [], series.values, share=0.0)
    note_if_empty(ax)
    ax.set_xlabel("t (dimensionless)")
    ax.set_ylabel(_dimensionless(coordinate))
    shown = f"last {periods} mesh periods" if periods is not None else "the whole record"
    ax.set_title(f"time history ({shown}), {_at(sel, sim)}")
    return fig


#: the spectrum is drawn down to this share of its highest peak (below it: rounding and window leakage)
SPECTRUM_FLOOR = 1e-8


@styled
def plot_spectrum(sim, eps=None, *, coordinate: str | None = None, orders: float = 5.0, ax=None):
    """Amplitude spectrum of one coordinate (mean removed, Hann window), frequency in mesh orders.

    Amplitudes below :data:`SPECTRUM_FLOOR` of the highest peak are left out.

    Parameters
    ----------
    sim : xarray.Dataset
        A :func:`stochgear.simulate` result.
    eps : float or None
        The eps drawn (the nearest computed; default the first).
    coordinate : str or None
        The state coordinate (default the response).
    orders : float
        The highest mesh order drawn.
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    sel = _select(sim, eps)
    coordinate = coordinate or sim.attrs.get("response", str(sim.state.values[0]))
    series = sel.x.sel(state=coordinate).values
    t = sim.time.values
    series = series[np.isfinite(series)]
    fig, ax = _axes(ax)
    if series.size > 8:
        window = np.hanning(series.size)
        amp = np.abs(np.fft.rfft((series - series.mean()) * window)) * 2 / window.sum()
        order = np.fft.rfftfreq(series.size, d=t[1] - t[0]) * sim.attrs["mesh_period"]
        shown = (order > 0) & (order <= orders)
        peak = amp[shown].max(initial=0.0)
        if peak > 0:
            ax.semilogy(order[shown], np.where(amp[shown] >= SPECTRUM_FLOOR * peak, amp[shown], np.nan), lw=0.7)
    ax.set_xlim(0, orders)
    note_if_empty(ax, "no spectrum: the signal is constant or diverged")
    ax.set_xlabel("frequency / mesh frequency")
    ax.set_ylabel(f"amplitude of {coordinate} (dimensionless)")
    ax.set_title(f"amplitude spectrum, {_at(sel, sim)}")
    return fig


@styled
def plot_overview(sim, eps=None, *, title: str | None = None):
    """The paper's panels at one eps: time history, phase portrait, Poincare map, spectrum.

    The Poincare map is at least a tenth of the phase portrait's extent wide.

    Parameters
    ----------
    sim : xarray.Dataset
        A :func:`stochgear.simulate` result.
    eps : float or None
        The eps drawn (the nearest computed; default the first).
    title : str or None
        What the run is (default: its eps); the figure's title adds what the panels show.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), constrained_layout=True)
    plot_time_history(sim, eps, ax=axes[0, 0])
    plot_phase_portrait(sim, eps, ax=axes[0, 1])
    plot_poincare(sim, eps, ax=axes[1, 0])
    plot_spectrum(sim, eps, ax=axes[1, 1])
    what = title or _at(_select(sim, eps))
    response = sim.attrs.get("response", str(sim.state.values[0]))
    fig.suptitle(f"{what}: time history, phase portrait, Poincare map and spectrum of {response}")
    return fig


def _dimensionless(name: str) -> str:
    return f"{name} (dimensionless)"


def _default_pair(ds, x, y):
    names = [str(s) for s in ds.state.values]
    resp = ds.attrs.get("response", names[0])
    i = names.index(resp)
    return x or resp, y or names[min(i + 1, len(names) - 1)]


# --- stochastic indicators (Datasets of stochgear.indicators) ---


@styled
def plot_density(stats, eps=None, *, ax=None):
    """Stationary kernel densities of the response at the given eps, the histogram as steps.

    Parameters
    ----------
    stats : xarray.Dataset
        A :func:`stochgear.stationary_statistics` result.
    eps : float or sequence of float or None
        Default: all.
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _axes(ax)
    dim = stats.density.dims[0]
    values = stats[dim].values if eps is None else np.atleast_1d(eps)
    picked = [stats.sel({dim: v}, method="nearest") for v in values]
    # the window: where any density is above a thousandth of its peak
    lo, hi = np.inf, -np.inf
    for sel in picked:
        x, kde = sel.bin_centre.values, sel.kde.values
        inside = x[kde > 1e-3 * np.nanmax(kde, initial=0.0)]
        if inside.size:
            lo, hi = min(lo, inside[0]), max(hi, inside[-1])
    if hi > lo:
        lo, hi = lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)
    for i, sel in enumerate(picked):
        x = sel.bin_centre.values
        shown = (x >= lo) & (x <= hi) if hi > lo else np.isfinite(x)
        modes = int(sel.modes)
        ax.plot(
            x[shown],
            sel.kde.values[shown],
            color=colour(i),
            lw=1.2,
            label=f"{dim} = {float(sel[dim]):.3g} ({modes} mode{'s' if modes != 1 else ''})",
        )
        ax.step(x[shown], sel.density.values[shown], where="mid", color=colour(i), lw=0.5, alpha=0.5)
    if hi > lo:
        ax.set_xlim(lo, hi)
    note_if_empty(ax)
    ax.set_xlabel(f"{stats.attrs.get('density_quantity', 'x9')} (dimensionless)")
    ax.set_ylabel("stationary density (1 / dimensionless)")
    ax.legend(loc="best")
    ax.set_title("stationary density (kernel estimate; histogram as steps)")
    return fig


@styled
def plot_joint_density(stats, eps=None, *, ax=None):
    """Joint stationary density of the pair recorded by ``stationary_statistics`` at one eps (log colour scale).

    Parameters
    ----------
    stats : xarray.Dataset
        A :func:`stochgear.stationary_statistics` result with ``joint_density``.
    eps : float or None
        The eps drawn (the nearest computed; default the first).
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if "joint_density" not in stats:
        raise ValueError("the Dataset has no 'joint_density': pass joint=(q1, q2)")
    dim = stats.joint_density.dims[0]
    sel = _case(stats, eps)
    fig, ax = _axes(ax, (5.5, 4.5))
    d = sel.joint_density.values.T
    positive = d[d > 0]
    from matplotlib.colors import LogNorm

    mesh = ax.pcolormesh(
        sel.joint_x.values,
        sel.joint_y.values,
        np.where(d > 0, d, np.nan),
        shading="nearest",
        norm=LogNorm(vmin=positive.min(), vmax=positive.max()) if positive.size else None,
    )
    fig.colorbar(mesh, ax=ax, label="density")
    ax.ticklabel_format(useOffset=False)
    name = stats.joint_density.attrs.get("long_name", "")
    ax.set_xlabel("x9 (dimensionless)" if "x9" in name else "first quantity")
    ax.set_ylabel("x10 (dimensionless)" if "x10" in name else "second quantity")
    ax.set_title(f"joint density, {dim} = {float(sel[dim]):.3g}")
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
        _legend_beside(ax)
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
        _legend_beside(ax)
    _case_limits(axes[-1, 0], x)
    axes[-1, 0].set_xlabel(_case_label(stats, dim) if parameter is None else "parameter")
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
        ``{label: onset curve}`` (:func:`stochgear.comparison.onset_curve`).
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _axes(ax)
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
def plot_psd(spectrum, eps=None, *, harmonics: int = 6, ax=None):
    """Welch PSD (:func:`stochgear.readouts.psd`) at one eps, mesh harmonics marked.

    Parameters
    ----------
    spectrum : xarray.Dataset
    eps : float or None
        The eps drawn (the nearest computed; default the first).
    harmonics : int
        Mesh harmonics marked.
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    dim = _case_dim(spectrum)
    sel = _case(spectrum, eps)
    fig, ax = _axes(ax)
    f = spectrum.frequency.values
    fm = spectrum.attrs["mesh_frequency"]
    shown = (f > 0) & (f <= (harmonics + 0.5) * fm)
    ax.semilogy(f[shown], np.where(sel.values[shown] > 0, sel.values[shown], np.nan), lw=0.8)
    for k in range(1, harmonics + 1):
        ax.axvline(k * fm, color=BACKGROUND, lw=0.6, ls="--")
    ax.set_xlim(0, (harmonics + 0.5) * fm)
    note_if_empty(ax)
    ax.set_xlabel("frequency (cycles per dimensionless time)")
    ax.set_ylabel(f"PSD of {spectrum.attrs.get('coordinate', 'x9')} (per frequency)")
    ax.set_title(f"power spectral density (Welch), {dim} = {float(sel[dim]):.3f}; dashed: mesh harmonics")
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
    """
    fig, axes = plt.subplots(2, 4, figsize=(16, 7.5), constrained_layout=True)
    for c in range(4):  # each column's rows on one scale; the exponents' realisation axes apart
        if c < 3:
            axes[1, c].sharex(axes[0, c])
        axes[1, c].sharey(axes[0, c])
    resp = det.attrs.get("response", "x9")
    names = [str(s) for s in det.state.values]
    vel = names[names.index(resp) + 1]
    T = det.attrs["mesh_period"]
    both = [ds.isel(eps=0) for ds in (det, noisy)]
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
        axes[row, 0].set_ylabel(f"{name}\n\n{_dimensionless(resp)}")
        axes[row, 0].set_title(f"time history, last {periods} mesh periods", fontsize="medium")
        axes[row, 1].set_title("phase portrait" + (f" ({n} realisations{gone})" if n > 1 else gone), fontsize="medium")
        axes[row, 2].set_title("Poincare map (t = kT)", fontsize="medium")
        _lle_by_realisation(axes[row, 3], sel.lle.values, sel.lle_stderr.values)
        for ax in axes[row, :3]:
            note_if_empty(ax)
    axes[1, 0].set_xlabel("t (dimensionless)")
    for ax in axes[1, 1:3]:
        ax.set_xlabel(_dimensionless(resp))
    for ax in axes[:, 1:3].ravel():
        ax.set_ylabel(_dimensionless(vel))
    times = np.concatenate([ds.time.values for ds in (det, noisy)])
    axes[0, 0].set_xlim(times.max() - periods * T, times.max())
    frame(axes[0, 0], [], trajectory[0], share=0.0)
    frame(axes[0, 1], *trajectory, share=0.0)
    frame(axes[0, 2], *section, reference=trajectory)
    _around_zero(axes[0, 3], np.concatenate([sel.lle.values.ravel() for sel in both]))
    fig.suptitle(f"eps = {float(det.eps[0]):.3f}: deterministic (top) and {label} (bottom), on shared axes")
    return fig


def _lle_by_realisation(ax, lle, stderr) -> None:
    """The largest exponent of each realisation with +- 2 standard errors; one realisation as its value."""
    lle, stderr = np.asarray(lle, dtype=float), np.asarray(stderr, dtype=float)
    n = lle.size
    ax.errorbar(np.arange(n), lle, yerr=2 * stderr, fmt="o", ms=4, color=colour(0), label="+- 2 s.e.")
    ax.axhline(0.0, color=REFERENCE, lw=0.6, ls="--", label="zero")
    ax.set_xlim(-0.5, n - 0.5)
    _around_zero(ax, lle)
    finite = lle[np.isfinite(lle)]
    ax.set_ylabel("largest Lyapunov exponent\n(1 / dimensionless time)")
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
    """
    fig, ax = _axes(ax, (7, 0.6 * len(lle_by_label) + 2))
    rng = np.random.default_rng(0)
    for i, v in enumerate(lle_by_label.values()):
        v = np.asarray(v, float)[np.isfinite(v)]
        ax.plot(v, i + rng.uniform(-0.15, 0.15, v.size), "o", ms=4, alpha=0.7, color=colour(i))
        if v.size:
            ax.plot([np.median(v)] * 2, [i - 0.3, i + 0.3], color=colour(i), lw=2)
    ax.axvline(0.0, color=REFERENCE, lw=0.6, ls="--", label="zero")
    if reference is not None:
        ax.axvline(reference, color=REFERENCE, lw=1.2, label="deterministic")
    _around_zero(ax, np.concatenate([np.asarray(v, float).ravel() for v in lle_by_label.values()]), axis="x")
    ax.set_ylim(-0.5, len(lle_by_label) - 0.5)
    ax.set_yticks(range(len(lle_by_label)), [f"{k} ({np.isfinite(v).sum()})" for k, v in lle_by_label.items()])
    ax.set_ylabel("reading (realisations)")
    ax.set_xlabel("largest Lyapunov exponent (1 / dimensionless time)")
    ax.set_title(f"LLE of each realisation (bar: median), eps = {eps:.3f}")
    _legend_beside(ax)
    return fig


@styled
def plot_tau_sweep(sweep, *, ax=None):
    """Critical eps of coloured noise against its correlation time tau (in mesh periods), with the white
    noise matched to each tau and the constant sample (the tau -> infinity limit).

    Parameters
    ----------
    sweep : xarray.Dataset
        A :func:`stochgear.comparison.tau_sweep` result.
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _axes(ax, (7, 4.2))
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
    _legend_beside(ax)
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
    _legend_beside(axes[0][-1], title=lines)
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
        A :func:`stochgear.orbits.continuation` result.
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
    """
    own = ax is None
    fig, ax = _axes(ax, (9, 5))
    lo, hi = eps_window if eps_window is not None else (float(cont.eps.min()), float(cont.eps.max()))
    if eps_window is None and diagram is not None:  # the whole of both
        lo, hi = min(lo, float(diagram.eps.min())), max(hi, float(diagram.eps.max()))
    y_drawn = []
    if diagram is not None:
        shown = diagram.sel(eps=slice(lo, hi)) if eps_window is not None else diagram
        plot_bifurcation(shown, kind="poincare", ax=ax, color=BACKGROUND)
        y_drawn.append(shown.poincare.values.ravel())
    resp = list(cont.state.values).index(cont.attrs["response"])
    for b in range(cont.sizes["branch"]):
        sel = (cont.on_branch.values == b) & (cont.eps.values >= lo) & (cont.eps.values <= hi)
        eps = cont.eps.values[sel]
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
    inside = (cont.eps.values >= lo) & (cont.eps.values <= hi)
    y_drawn.append(cont.section.values[inside][..., resp].ravel())
    y_all = np.concatenate(y_drawn)
    y_lo, y_hi = np.nanmin(y_all), np.nanmax(y_all)
    pad = 0.08 * (y_hi - y_lo)
    written = []
    for i in np.argsort(cont.bifurcation_eps.values):
        kind = str(cont.bifurcation_kind.values[i])
        marker, mark_colour, short = _BIFURCATION_STYLE[kind]
        e = float(cont.bifurcation_eps.values[i])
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
    ax.set_xlabel(EPS_LABEL)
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
        A :func:`stochgear.orbits.continuation` result.
    diagram : xarray.Dataset or None
    window : (low, high) or None
        The stretch enlarged (the paper study passes the one where its sweeps differ).

    Returns
    -------
    matplotlib.figure.Figure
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
        (:func:`stochgear.sensitivity.measured_table`).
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
    _legend_beside(ax)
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
        ``chi2`` (pinion, gear, reading) (:func:`stochgear.sensitivity.joint_fit`).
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


def attractor_colours(n: int) -> tuple:
    """The first ``n`` colours of the attractor palette (Okabe-Ito).

    Parameters
    ----------
    n : int

    Returns
    -------
    tuple of str
    """
    return tuple(colour(i) for i in range(n))


def _attractor_names(ds, names) -> list[str]:
    """``names`` (one per attractor), or the attractors' kinds numbered."""
    if names is not None:
        return list(names)
    return [f"{int(a)}: {k}" for a, k in zip(ds["attractor"].values, ds["kind"].values)]


@styled
def plot_basins(ds, *, names=None, colours=None, ax=None, title: str | None = None):
    """The basins of attraction on the grid: one colour per attractor, its section points on top.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stochgear.basins.basins` result.
    names : sequence of str or None
        One label per attractor (default: its kind).
    colours : sequence of colours or None
        One per attractor (default: the palette in the attractors' order), to keep an attractor's
        colour across several pictures.
    ax : matplotlib Axes or None
    title : str or None
        Default: what and where.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    fig, ax = _axes(ax, figsize=(5.6, 4.6))
    labels = _attractor_names(ds, names)
    xname, yname = ds.attrs["x_coordinate"], ds.attrs["y_coordinate"]
    n = ds.sizes["attractor"]
    own = colours if colours is not None else attractor_colours(n)
    colours = [NEUTRAL] + list(own)
    codes = np.where(ds["basin"].values >= 0, ds["basin"].values + 1, 0)
    xs, ys = ds[xname].values, ds[yname].values
    ax.pcolormesh(xs, ys, codes, cmap=ListedColormap(colours), vmin=-0.5, vmax=n + 0.5, shading="nearest")
    for i in range(n):  # the attractor itself: its section points in these two coordinates
        pts = ds["attractor_points"].isel(attractor=i)
        ax.plot(pts.sel(state=xname), pts.sel(state=yname), "o", ms=4, mfc="white", mec="k", mew=0.8)
    handles = [Patch(color=colours[i + 1], label=f"{labels[i]} ({float(ds.fraction[i]):.0%})") for i in range(n)]
    if float(ds["diverged"]) + float(ds["unsettled"]) > 0:
        handles.append(Patch(color=NEUTRAL, label="diverged or unsettled"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=8, frameon=False)
    ax.set_xlabel(f"initial {_dimensionless(xname)}")
    ax.set_ylabel(f"initial {_dimensionless(yname)}")
    case = ds.attrs.get("case_name", "eps")
    ax.set_title(
        title or f"basins at {case} = {ds.attrs['case_value']:.3f} ({ds.sizes[xname]} x {ds.sizes[yname]} starts)"
    )
    return fig


@styled
def plot_basin_fractions(ds, *, names=None, folds=(), ax=None, title: str | None = None):
    """Basin fractions across the parameter, with their intervals and the folds beside them.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stochgear.basins.basin_fractions` result over several values.
    names : sequence of str or None
        One label per attractor.
    folds : sequence of float
        Parameter values to mark (the folds located by continuation).
    ax : matplotlib Axes or None
    title : str or None

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _axes(ax, figsize=(6.4, 4))
    labels = _attractor_names(ds, names)
    case = ds.attrs.get("case_name", "eps")
    x = ds[case].values
    for i in range(ds.sizes["attractor"]):
        line_colour = colour(i)
        f = ds["fraction"].isel(attractor=i).values
        ax.fill_between(
            x,
            ds["fraction_ci_low"].isel(attractor=i),
            ds["fraction_ci_high"].isel(attractor=i),
            color=line_colour,
            alpha=0.2,
            lw=0,
        )
        ax.plot(x, f, "o-", ms=3, color=line_colour, label=labels[i])
    for k, fold in enumerate(folds):
        ax.axvline(fold, color="0.3", ls="--", lw=1, label="fold (continuation)" if k == 0 else None)
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel(_case_label(ds, case))
    ax.set_ylabel("fraction of starts")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    ax.set_title(title or f"basin fractions ({ds.attrs.get('samples', '?')} starts per value, 95% Wilson intervals)")
    return fig


@styled
def plot_residence(
    curves: dict, *, fits: dict | None = None, title: str | None = None, xlabel: str = r"noise intensity $\sigma$"
):
    """Mean residence time against the noise's sigma, one line per reading, and its Arrhenius plot.

    Parameters
    ----------
    curves : dict
        ``{label: (sigma (n,), mean (n,), low (n,), high (n,))}``; infinite or NaN means (no switch
        seen) are drawn as the lower bound the run gives (an open marker at ``low``).
    fits : dict or None
        ``{label: stochgear.switching.arrhenius_fit(...)}``: adds a second panel, ``log tau`` against
        ``1 / sigma^2`` with the fitted lines (small-noise theory: straight).
    title : str or None
        The figure's title.
    xlabel : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    panels = 2 if fits else 1
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 4), constrained_layout=True, squeeze=False)
    ax = axes[0, 0]
    for i, (label, (sigma, mean, low, high)) in enumerate(curves.items()):
        line_colour = colour(i)
        sigma, mean, low, high = (np.asarray(v, dtype=float) for v in (sigma, mean, low, high))
        seen = np.isfinite(mean) & (mean > 0)
        top = np.where(np.isfinite(high[seen]), high[seen], mean[seen])
        ax.errorbar(
            sigma[seen],
            mean[seen],
            yerr=[mean[seen] - low[seen], top - mean[seen]],
            fmt="o-",
            ms=4,
            capsize=2,
            color=line_colour,
            label=label,
        )
        bound = ~seen & np.isfinite(low) & (low > 0)
        ax.plot(sigma[bound], low[bound], "^", mfc="none", color=line_colour)
        if fits and label in fits and np.isfinite(fits[label]["barrier"]):
            right = axes[0, 1]
            x = 1.0 / sigma[seen] ** 2
            right.errorbar(
                x,
                mean[seen],
                yerr=[mean[seen] - low[seen], top - mean[seen]],
                fmt="o",
                ms=4,
                capsize=2,
                color=line_colour,
                label=f"{label}: slope {fits[label]['barrier']:.2g}",
            )
            line = np.linspace(x.min(), x.max(), 50)
            right.plot(
                line, np.exp(fits[label]["log_prefactor"] + fits[label]["barrier"] * line), "-", color=line_colour
            )
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("mean residence time (forcing periods)")
    ax.legend(fontsize=8, frameon=False)
    ax.set_title("95% intervals; open: no switch seen (a lower bound)", fontsize=9)
    if fits:
        right = axes[0, 1]
        right.set_yscale("log")
        right.set_xlabel(r"$1 / \sigma^2$")
        right.set_ylabel("mean residence time (forcing periods)")
        right.set_title("Arrhenius: log(residence) linear in 1/sigma^2", fontsize=9)
        right.legend(fontsize=8, frameon=False)
    fig.suptitle(title or "mean residence time before a switch", fontsize=11)
    return fig
