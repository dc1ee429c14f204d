"""Figures of one response: Poincare sections, peak histograms, phase portraits, time histories, spectra,
stationary densities and PSDs."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stochgear.core.results import forcing_period
from stochgear.plotting.axes import (
    at_label,
    case_dim,
    case_of,
    default_pair,
    figure_axes,
    period_name,
    quantity_label,
    select_case,
    state_units,
    time_label,
)
from stochgear.plotting.style import (  # noqa: E402
    BACKGROUND,
    colour,
    frame,
    note_if_empty,
    styled,
)


@styled
def plot_poincare(ds, eps=None, *, x: str | None = None, y: str | None = None, ax=None, reference=None):
    """Poincare map: section points ``(x, y)`` of every realisation at one eps.

    A period-1 orbit's section is one point: the axes are then at least a tenth of the reference
    extent wide (:func:`stochgear.plotting.style.frame`), not autoscaled to its rounding-level spread.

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
        The section cloud's figure.
    """
    case = case_of(ds, eps)
    x, y = default_pair(ds, x, y)
    fig, ax = figure_axes(ax)
    xs, ys = case.section.sel(state=x).values.ravel(), case.section.sel(state=y).values.ravel()
    ax.plot(xs, ys, ".", markersize=4 if xs.size < 2000 else 1.5)
    if reference is None:
        whole = case.x if "x" in ds else ds.section
        reference = (whole.sel(state=x).values, whole.sel(state=y).values)
    frame(ax, xs, ys, reference=reference)
    note_if_empty(ax)
    ax.set_xlabel(quantity_label(ds, x))
    ax.set_ylabel(quantity_label(ds, y))
    n = case.sizes.get("realisation", 1)
    ax.set_title(f"Poincare map (once a {period_name(ds)}){f', {n} realisations' if n > 1 else ''}, {at_label(case)}")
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
        A histogram panel of the maxima, counted over every realisation.
    """
    case = case_of(ds, eps)
    fig, ax = figure_axes(ax)
    peaks = case.maxima.values[np.isfinite(case.maxima.values)]
    if peaks.size:  # one peak value (a period-1 orbit) still gets bins 1e-3 of its size wide in all
        mid, half = 0.5 * (peaks.min() + peaks.max()), 0.5 * np.ptp(peaks)
        half = max(half, 5e-4 * max(abs(mid), 1e-12))
        ax.hist(peaks, bins=bins, range=(mid - 1.05 * half, mid + 1.05 * half), color=colour(0))
    note_if_empty(ax)
    response = ds.attrs.get("response", "the response")
    ax.set_xlabel(quantity_label(ds, f"local maxima of {response}"))
    ax.set_ylabel("count")
    ax.set_title(f"local maxima of {response}, {at_label(case)}")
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
        The portrait's figure, the trajectory as one line.
    """
    sel = select_case(sim, eps)
    x, y = default_pair(sim, x, y)
    fig, ax = figure_axes(ax)
    xs, ys = sel.x.sel(state=x).values, sel.x.sel(state=y).values
    ax.plot(xs, ys, lw=0.5)
    frame(ax, xs, ys, share=0.0)
    note_if_empty(ax)
    ax.set_xlabel(quantity_label(sim, x))
    ax.set_ylabel(quantity_label(sim, y))
    ax.set_title(f"phase portrait, {at_label(sel, sim)}")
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
        A panel of the coordinate against dimensionless time.
    """
    sel = select_case(sim, eps)
    coordinate = coordinate or sim.attrs.get("response", str(sim.state.values[0]))
    series = sel.x.sel(state=coordinate)
    if periods is not None:
        t_last = float(series.time[-1])
        series = series.where(series.time >= t_last - periods * forcing_period(sim), drop=True)
    fig, ax = figure_axes(ax)
    ax.plot(series.time, series, lw=0.7)
    ax.set_xlim(float(series.time[0]), float(series.time[-1]))
    frame(ax, [], series.values, share=0.0)
    note_if_empty(ax)
    ax.set_xlabel(time_label(sim))
    ax.set_ylabel(quantity_label(sim, coordinate))
    shown = f"last {periods} {period_name(sim)}s" if periods is not None else "the whole record"
    ax.set_title(f"time history ({shown}), {at_label(sel, sim)}")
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
        The spectrum on a log amplitude axis, against mesh orders.
    """
    sel = select_case(sim, eps)
    coordinate = coordinate or sim.attrs.get("response", str(sim.state.values[0]))
    series = sel.x.sel(state=coordinate).values
    t = sim.time.values
    series = series[np.isfinite(series)]
    fig, ax = figure_axes(ax)
    if series.size > 8:
        window = np.hanning(series.size)
        amp = np.abs(np.fft.rfft((series - series.mean()) * window)) * 2 / window.sum()
        order = np.fft.rfftfreq(series.size, d=t[1] - t[0]) * forcing_period(sim)
        shown = (order > 0) & (order <= orders)
        peak = amp[shown].max(initial=0.0)
        if peak > 0:
            ax.semilogy(order[shown], np.where(amp[shown] >= SPECTRUM_FLOOR * peak, amp[shown], np.nan), lw=0.7)
    ax.set_xlim(0, orders)
    note_if_empty(ax, "no spectrum: the signal is constant or diverged")
    ax.set_xlabel(f"frequency / {period_name(sim).replace('period', 'frequency')}")
    ax.set_ylabel(quantity_label(sim, f"amplitude of {coordinate}"))
    ax.set_title(f"amplitude spectrum, {at_label(sel, sim)}")
    return fig


@styled
def plot_overview(sim, eps=None, *, title: str | None = None):
    """Four panels at one case: time history, phase portrait, Poincare map, spectrum.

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
        A 2 x 2 grid of the four panels, titled by the case.
    """
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), constrained_layout=True)
    plot_time_history(sim, eps, ax=axes[0, 0])
    plot_phase_portrait(sim, eps, ax=axes[0, 1])
    plot_poincare(sim, eps, ax=axes[1, 0])
    plot_spectrum(sim, eps, ax=axes[1, 1])
    what = title or at_label(select_case(sim, eps))
    response = sim.attrs.get("response", str(sim.state.values[0]))
    fig.suptitle(f"{what}: time history, phase portrait, Poincare map and spectrum of {response}")
    return fig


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
        The densities' panel, one colour per eps with its mode count in the legend.
    """
    fig, ax = figure_axes(ax)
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
    units = state_units(stats)
    ax.set_xlabel(quantity_label(stats, stats.attrs.get("density_quantity", "the quantity")))
    ax.set_ylabel(f"stationary density (1 / {units})" if units else "stationary density")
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
        The joint density as a log-scaled colour map with its colour bar.
    """
    if "joint_density" not in stats:
        raise ValueError("the Dataset has no 'joint_density': pass joint=(q1, q2)")
    dim = stats.joint_density.dims[0]
    sel = case_of(stats, eps)
    fig, ax = figure_axes(ax, (5.5, 4.5))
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
    pair = stats.joint_density.attrs.get("long_name", "").rpartition(" of ")[2].strip("()").split(", ")
    first, second = pair if len(pair) == 2 else ("first quantity", "second quantity")
    ax.set_xlabel(quantity_label(stats, first))
    ax.set_ylabel(quantity_label(stats, second))
    ax.set_title(f"joint density, {dim} = {float(sel[dim]):.3g}")
    return fig


@styled
def plot_psd(spectrum, eps=None, *, harmonics: int = 6, ax=None):
    """Welch PSD (:func:`stochgear.analysis.readouts.psd`) at one case, the forcing's harmonics marked.

    Parameters
    ----------
    spectrum : xarray.Dataset
    eps : float or None
        The eps drawn (the nearest computed; default the first).
    harmonics : int
        Harmonics of the forcing frequency marked (the gear's mesh harmonics).
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        The PSD on a log axis, the forcing's harmonics as dashed lines.
    """
    dim = case_dim(spectrum)
    sel = case_of(spectrum, eps)
    fig, ax = figure_axes(ax)
    f = spectrum.frequency.values
    fm = spectrum.attrs.get("forcing_frequency", spectrum.attrs.get("mesh_frequency"))
    shown = (f > 0) & (f <= (harmonics + 0.5) * fm)
    ax.semilogy(f[shown], np.where(sel.values[shown] > 0, sel.values[shown], np.nan), lw=0.8)
    for k in range(1, harmonics + 1):
        ax.axvline(k * fm, color=BACKGROUND, lw=0.6, ls="--")
    ax.set_xlim(0, (harmonics + 0.5) * fm)
    note_if_empty(ax)
    dimensionless = state_units(spectrum) == "dimensionless"
    ax.set_xlabel(f"frequency (cycles per {'dimensionless' if dimensionless else 'unit of'} time)")
    ax.set_ylabel(f"PSD of {spectrum.attrs.get('coordinate', 'the coordinate')} (per frequency)")
    harmonics = period_name(spectrum).split()[0]  # the gear's mesh, a forcing's
    ax.set_title(f"power spectral density (Welch), {dim} = {float(sel[dim]):.3f}; dashed: {harmonics} harmonics")
    return fig
