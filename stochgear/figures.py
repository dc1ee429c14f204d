"""The paper's figure set; every function returns a ``matplotlib.figure.Figure``.

Inputs are the Datasets of :func:`stochgear.bifurcation` and :func:`stochgear.simulate`.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _axes(ax, figsize=(6, 4)):
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
        return fig, ax
    return ax.figure, ax


def _select(ds, eps, realisation=0):
    if eps is None:
        eps = float(ds.eps[0])
    return ds.sel(eps=eps, method="nearest").isel(realisation=realisation)


def plot_bifurcation(ds, *, kind: str = "poincare", ax=None, markersize: float = 0.6, color="k"):
    """Bifurcation diagram: the response against eps; ``kind`` is ``"poincare"`` or ``"maxima"``."""
    if kind not in ("poincare", "maxima"):
        raise ValueError(f"kind must be 'poincare' or 'maxima'; got {kind!r}")
    fig, ax = _axes(ax, (8, 4.5))
    values = ds[kind].values  # (eps, realisation, n)
    eps = np.broadcast_to(ds.eps.values[:, None, None], values.shape)
    keep = np.isfinite(values)
    ax.plot(eps[keep], values[keep], ",", color=color, markersize=markersize, rasterized=True)
    label = "Poincare samples" if kind == "poincare" else "local maxima"
    ax.set_xlabel(r"$\varepsilon$ (mesh-stiffness variation amplitude)")
    ax.set_ylabel(f"{ds.attrs.get('response', 'x9')} ({label})")
    ax.set_xlim(float(ds.eps.min()), float(ds.eps.max()))
    return fig


def plot_lle(ds, *, ax=None):
    """Largest Lyapunov exponent against eps: each realisation as dots, the mean and its interval as a band."""
    if "lle" not in ds:
        raise ValueError("the Dataset has no 'lle': use bifurcation(..., lyapunov=True) or lyapunov()")
    fig, ax = _axes(ax, (8, 2.8))
    eps = ds.eps.values
    lle = ds.lle.values  # (eps, realisation)
    if lle.shape[1] > 1:
        ax.plot(np.repeat(eps, lle.shape[1]), lle.ravel(), ".", color="0.6", markersize=2, label="realisations")
        ax.fill_between(eps, ds.lle_ci_low.values, ds.lle_ci_high.values, color="C0", alpha=0.3,
                        label="95% interval of the mean")
    ax.plot(eps, ds.lle_mean.values if "lle_mean" in ds else lle[:, 0], color="C0", lw=1,
            label="mean over realisations" if lle.shape[1] > 1 else "largest exponent")
    ax.axhline(0.0, color="k", lw=0.6, ls="--")
    ax.set_xlabel(r"$\varepsilon$ (mesh-stiffness variation amplitude)")
    ax.set_ylabel("largest Lyapunov exponent\n(1 / dimensionless time)")
    ax.set_xlim(float(eps.min()), float(eps.max()))
    ax.legend(loc="upper left", fontsize="small")
    return fig


def plot_bifurcation_lle(ds, *, kind: str = "poincare", title: str | None = None):
    """The bifurcation diagram with the largest Lyapunov exponent beneath it on the same eps axis."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, constrained_layout=True,
                                      gridspec_kw={"height_ratios": [2.2, 1]})
    plot_bifurcation(ds, kind=kind, ax=top)
    top.set_xlabel("")
    plot_lle(ds, ax=bottom)
    if title:
        fig.suptitle(title)
    return fig


def plot_poincare(ds, eps=None, *, x: str | None = None, y: str | None = None, ax=None):
    """Poincare map: section points ``(x, y)`` (default the response and its velocity) at one eps."""
    sel = _select(ds, eps)
    x, y = _default_pair(ds, x, y)
    fig, ax = _axes(ax)
    ax.plot(sel.section.sel(state=x), sel.section.sel(state=y), ".", markersize=4)
    ax.ticklabel_format(useOffset=False)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(f"Poincare map, eps = {float(sel.eps):.3f}")
    return fig


def plot_phase_portrait(sim, eps=None, *, x: str | None = None, y: str | None = None, ax=None):
    """Phase portrait ``(x, y)`` of a :func:`simulate` trajectory at one eps."""
    sel = _select(sim, eps)
    x, y = _default_pair(sim, x, y)
    fig, ax = _axes(ax)
    ax.plot(sel.x.sel(state=x), sel.x.sel(state=y), lw=0.5)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(f"phase portrait, eps = {float(sel.eps):.3f}")
    return fig


def plot_time_history(sim, eps=None, *, coordinate: str | None = None, periods: int | None = 20, ax=None):
    """Time history of one coordinate (default the response) over the last ``periods`` mesh periods."""
    sel = _select(sim, eps)
    coordinate = coordinate or sim.attrs.get("response", str(sim.state.values[0]))
    series = sel.x.sel(state=coordinate)
    if periods is not None:
        t_last = float(series.time[-1])
        series = series.where(series.time >= t_last - periods * sim.attrs["mesh_period"], drop=True)
    fig, ax = _axes(ax)
    ax.plot(series.time, series, lw=0.7)
    ax.set_xlabel("t (dimensionless)")
    ax.set_ylabel(coordinate)
    ax.set_title(f"time history, eps = {float(sel.eps):.3f}")
    return fig


def plot_spectrum(sim, eps=None, *, coordinate: str | None = None, ax=None):
    """Amplitude spectrum of one coordinate (mean removed, Hann window), frequency in mesh orders."""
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
        ax.semilogy(order[1:], amp[1:], lw=0.7)
        ax.set_xlim(0, 5)
    ax.set_xlabel("frequency / mesh frequency")
    ax.set_ylabel(f"amplitude of {coordinate}")
    ax.set_title(f"spectrum, eps = {float(sel.eps):.3f}")
    return fig


def plot_overview(sim, eps=None, *, title: str | None = None):
    """The paper's panels at one eps: time history, phase portrait, Poincare map, spectrum."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), constrained_layout=True)
    plot_time_history(sim, eps, ax=axes[0, 0])
    plot_phase_portrait(sim, eps, ax=axes[0, 1])
    plot_poincare(sim, eps, ax=axes[1, 0])
    plot_spectrum(sim, eps, ax=axes[1, 1])
    if title:
        fig.suptitle(title)
    return fig


def _default_pair(ds, x, y):
    names = [str(s) for s in ds.state.values]
    resp = ds.attrs.get("response", names[0])
    i = names.index(resp)
    return x or resp, y or names[min(i + 1, len(names) - 1)]
