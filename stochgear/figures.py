"""The paper's figure set; every function returns a ``matplotlib.figure.Figure``.

Inputs are the Datasets of :func:`stochgear.bifurcation` and :func:`stochgear.simulate`.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .readouts import d_bifurcations, p_bifurcations  # noqa: E402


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


def _select(ds, value, realisation=0):
    """One case (the nearest to ``value``; default the first) and one realisation of ``ds``."""
    dim = _case_dim(ds)
    sel = ds.isel({dim: 0}) if value is None else ds.sel({dim: value}, method="nearest")
    return sel.isel(realisation=realisation)


def _at(sel) -> str:
    """``"eps = 0.200"`` (or the swept parameter's name) for one selected case."""
    scalars = [str(c) for c in sel.coords if sel[c].ndim == 0 and c != "realisation"]
    dim = "eps" if "eps" in scalars else scalars[0]
    return f"{dim} = {float(sel[dim]):.3f}"


def plot_bifurcation(ds, *, kind: str = "poincare", ax=None, markersize: float = 0.6, color="k"):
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

    Returns
    -------
    matplotlib.figure.Figure
    """
    if kind not in ("poincare", "maxima"):
        raise ValueError(f"kind must be 'poincare' or 'maxima'; got {kind!r}")
    fig, ax = _axes(ax, (8, 4.5))
    dim = _case_dim(ds)
    values = ds[kind].transpose(dim, ...).values  # (case, realisation, n)
    cases = np.broadcast_to(ds[dim].values[:, None, None], values.shape)
    keep = np.isfinite(values)
    ax.plot(cases[keep], values[keep], ",", color=color, markersize=markersize, rasterized=True)
    label = "Poincare samples" if kind == "poincare" else "local maxima"
    ax.set_xlabel(_case_label(ds, dim))
    ax.set_ylabel(f"{ds.attrs.get('response', 'x9')} ({label})")
    ax.set_xlim(float(ds[dim].min()), float(ds[dim].max()))
    return fig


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
    fig, ax = _axes(ax, (8, 2.8))
    dim = _case_dim(ds)
    eps = ds[dim].values
    lle = ds.lle.transpose(dim, ...).values  # (case, realisation)
    if lle.shape[1] > 1:
        ax.plot(np.repeat(eps, lle.shape[1]), lle.ravel(), ".", color="0.6", markersize=2, label="realisations")
        ax.fill_between(
            eps, ds.lle_ci_low.values, ds.lle_ci_high.values, color="C0", alpha=0.3, label="95% interval of the mean"
        )
    ax.plot(
        eps,
        ds.lle_mean.values if "lle_mean" in ds else lle[:, 0],
        color="C0",
        lw=1,
        label="mean over realisations" if lle.shape[1] > 1 else "largest exponent",
    )
    ax.axhline(0.0, color="k", lw=0.6, ls="--")
    ax.set_xlabel(_case_label(ds, dim))
    ax.set_ylabel("largest Lyapunov exponent\n(1 / dimensionless time)")
    ax.set_xlim(float(eps.min()), float(eps.max()))
    ax.legend(loc="upper left", fontsize="small")
    return fig


def plot_bifurcation_lle(ds, *, kind: str = "poincare", title: str | None = None):
    """The bifurcation diagram with the largest Lyapunov exponent beneath it on the same eps axis.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stochgear.bifurcation` result with ``lle``.
    kind : {"poincare", "maxima"}
    title : str or None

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
    if title:
        fig.suptitle(title)
    return fig


def plot_poincare(ds, eps=None, *, x: str | None = None, y: str | None = None, ax=None):
    """Poincare map: section points ``(x, y)`` at one eps.

    Parameters
    ----------
    ds : xarray.Dataset
        A result with ``poincare``.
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
    sel = _select(ds, eps)
    x, y = _default_pair(ds, x, y)
    fig, ax = _axes(ax)
    ax.plot(sel.section.sel(state=x), sel.section.sel(state=y), ".", markersize=4)
    ax.ticklabel_format(useOffset=False)
    ax.set_xlabel(_dimensionless(x))
    ax.set_ylabel(_dimensionless(y))
    ax.set_title(f"Poincare map, {_at(sel)}")
    return fig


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
    ax.plot(sel.x.sel(state=x), sel.x.sel(state=y), lw=0.5)
    ax.set_xlabel(_dimensionless(x))
    ax.set_ylabel(_dimensionless(y))
    ax.set_title(f"phase portrait, {_at(sel)}")
    return fig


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
    ax.set_xlabel("t (dimensionless)")
    ax.set_ylabel(_dimensionless(coordinate))
    ax.set_title(f"time history, {_at(sel)}")
    return fig


def plot_spectrum(sim, eps=None, *, coordinate: str | None = None, ax=None):
    """Amplitude spectrum of one coordinate (mean removed, Hann window), frequency in mesh orders.

    Parameters
    ----------
    sim : xarray.Dataset
        A :func:`stochgear.simulate` result.
    eps : float or None
        The eps drawn (the nearest computed; default the first).
    coordinate : str or None
        The state coordinate (default the response).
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
        ax.semilogy(order[1:], amp[1:], lw=0.7)
        ax.set_xlim(0, 5)
    ax.set_xlabel("frequency / mesh frequency")
    ax.set_ylabel(f"amplitude of {coordinate}")
    ax.set_title(f"spectrum, {_at(sel)}")
    return fig


def plot_overview(sim, eps=None, *, title: str | None = None):
    """The paper's panels at one eps: time history, phase portrait, Poincare map, spectrum.

    Parameters
    ----------
    sim : xarray.Dataset
        A :func:`stochgear.simulate` result.
    eps : float or None
        The eps drawn (the nearest computed; default the first).
    title : str or None

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), constrained_layout=True)
    plot_time_history(sim, eps, ax=axes[0, 0])
    plot_phase_portrait(sim, eps, ax=axes[0, 1])
    plot_poincare(sim, eps, ax=axes[1, 0])
    plot_spectrum(sim, eps, ax=axes[1, 1])
    if title:
        fig.suptitle(title)
    return fig


def _dimensionless(name: str) -> str:
    return f"{name} (dimensionless)"


def _default_pair(ds, x, y):
    names = [str(s) for s in ds.state.values]
    resp = ds.attrs.get("response", names[0])
    i = names.index(resp)
    return x or resp, y or names[min(i + 1, len(names) - 1)]


# --- stochastic indicators (Datasets of stochgear.indicators) ---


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
    lo, hi = np.nan, np.nan
    for i, v in enumerate(values):
        sel = stats.sel({dim: v}, method="nearest")
        x = sel.bin_centre.values
        ax.plot(
            x,
            sel.kde.values,
            color=f"C{i % 10}",
            lw=1.2,
            label=f"{dim} = {float(sel[dim]):.3g} ({int(sel.modes)} mode{'s' if int(sel.modes) != 1 else ''})",
        )
        ax.step(x, sel.density.values, where="mid", color=f"C{i % 10}", lw=0.5, alpha=0.5)
        inside = x[sel.kde.values > 1e-3 * sel.kde.values.max()]
        if inside.size:
            lo, hi = min(lo, inside[0]) if i else inside[0], max(hi, inside[-1]) if i else inside[-1]
    if values.size and np.isfinite([lo, hi]).all() and hi > lo:
        ax.set_xlim(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
    ax.ticklabel_format(useOffset=False)
    ax.set_xlabel(f"{stats.attrs.get('density_quantity', 'x9')} (dimensionless)")
    ax.set_ylabel("stationary density")
    ax.legend(fontsize="small")
    ax.set_title("stationary density (kernel estimate; histogram as steps)")
    return fig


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
    sel = stats.isel({dim: 0}) if eps is None else stats.sel({dim: eps}, method="nearest")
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
    ax.step(x, stats.modes.values, where="mid", color="C0")
    for change in p_bifurcations(stats):
        ax.axvline(to_x(change[0]), color="C3", ls="--", lw=1, label="P-bifurcation")
    ax.set_ylabel("modes of the\nstationary density")
    ax.set_yticks(range(0, int(stats.modes.max()) + 2))
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="small")
    if has_lle:
        ax = axes[1, 0]
        ax.fill_between(
            x, stats.lle_ci_low.values, stats.lle_ci_high.values, color="C0", alpha=0.3, label="95% interval"
        )
        ax.plot(x, stats.lle_mean.values, color="C0", label="mean top Lyapunov exponent")
        ax.axhline(0.0, color="k", lw=0.6)
        for d in d_bifurcations(stats):
            ax.axvline(to_x(d["location"]), color="C3", ls=":", lw=1.2, label="D-bifurcation")
        ax.set_ylabel("top Lyapunov exponent\n(1 / time)")
        ax.legend(fontsize="small")
    axes[-1, 0].set_xlabel(dim if parameter is None else "parameter")
    if title:
        fig.suptitle(title)
    return fig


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
    for i, (label, c) in enumerate(curves.items()):
        s, est = c.sigma.values, c.critical_eps.values
        finite = np.isfinite(est)
        err = np.array([est - c.ci_low.values, c.ci_high.values - est])
        ax.errorbar(
            s[finite] + 0.0008 * (i - len(curves) / 2),
            est[finite],
            yerr=np.where(np.isfinite(err), err, 0.0)[:, finite],
            marker="o",
            ms=4,
            capsize=3,
            label=label,
        )
    ax.set_xlabel(r"noise intensity $\sigma$ (dimensionless)")
    ax.set_ylabel(r"critical $\varepsilon$ (onset of complex response)")
    ax.legend(fontsize="small")
    ax.set_title("onset of complex response\n(median over realisations, 95% bootstrap interval)")
    return fig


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
    sel = spectrum.isel({dim: 0}) if eps is None else spectrum.sel({dim: eps}, method="nearest")
    fig, ax = _axes(ax)
    f = spectrum.frequency.values
    ax.semilogy(f[1:], sel.values[1:], lw=0.8)
    fm = spectrum.attrs["mesh_frequency"]
    for k in range(1, harmonics + 1):
        ax.axvline(k * fm, color="0.6", lw=0.6, ls="--")
    ax.set_xlim(0, (harmonics + 0.5) * fm)
    ax.set_xlabel("frequency (cycles per dimensionless time); dashed: mesh harmonics")
    ax.set_ylabel(f"PSD of {spectrum.attrs.get('coordinate', 'x9')}")
    ax.set_title(f"power spectral density (Welch), {dim} = {float(sel[dim]):.3f}")
    return fig


def _pad_limits(ax, x, y, rel: float = 1e-3):
    """Axis limits around points, at least ``rel`` of their magnitude wide (a period-1 section is one point)."""
    for values, setter in ((np.asarray(x), ax.set_xlim), (np.asarray(y), ax.set_ylim)):
        values = values[np.isfinite(values)]
        if values.size:
            lo, hi = values.min(), values.max()
            half = max(0.55 * (hi - lo), rel * max(abs(lo), abs(hi), 1.0))
            setter(0.5 * (lo + hi) - half, 0.5 * (lo + hi) + half)


def plot_noisy_beside_deterministic(det, noisy, *, label: str = "noisy", periods: int = 10):
    """Two rows (deterministic, ``noisy``) of four panels at one eps: time history, phase portrait,
    Poincare map (all realisations) and the largest Lyapunov exponent of each realisation.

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
    resp = det.attrs.get("response", "x9")
    names = [str(s) for s in det.state.values]
    vel = names[names.index(resp) + 1]
    T = det.attrs["mesh_period"]
    for row, (ds, name) in enumerate(((det, "deterministic"), (noisy, label))):
        sel = ds.isel(eps=0)
        t = ds.time.values
        last = t >= t[-1] - periods * T
        n = sel.realisation.size
        for r in range(n):
            x = sel.x.isel(realisation=r)
            kw = dict(lw=0.6, alpha=0.8 if n > 1 else 1.0)
            axes[row, 0].plot(t[last], x.sel(state=resp).values[last], **kw)
            axes[row, 1].plot(x.sel(state=resp).values, x.sel(state=vel).values, **kw)
            axes[row, 2].plot(
                sel.section.isel(realisation=r).sel(state=resp),
                sel.section.isel(realisation=r).sel(state=vel),
                ".",
                ms=4,
            )
        _pad_limits(axes[row, 2], sel.section.sel(state=resp).values.ravel(), sel.section.sel(state=vel).values.ravel())
        axes[row, 0].set_xlabel("t (dimensionless)")
        axes[row, 0].set_ylabel(f"{name}\n\n{_dimensionless(resp)}")
        axes[row, 0].set_title(f"time history, last {periods} mesh periods", fontsize="medium")
        axes[row, 1].set_title("phase portrait" + (f" ({n} realisations)" if n > 1 else ""), fontsize="medium")
        axes[row, 2].set_title("Poincare map (t = kT)", fontsize="medium")
        for ax in axes[row, 1:3]:
            ax.set_xlabel(_dimensionless(resp))
            ax.set_ylabel(_dimensionless(vel))
            ax.ticklabel_format(useOffset=False)
            ax.locator_params(axis="x", nbins=4)
        lle = sel.lle.values
        err = sel.lle_stderr.values
        axes[row, 3].errorbar(
            np.arange(lle.size), lle, yerr=2 * err, fmt="o", ms=4, capsize=2, label="realisation, +- 2 s.e."
        )
        axes[row, 3].axhline(0.0, color="k", lw=0.6, ls="--", label="zero")
        axes[row, 3].set_xlim(-0.5, lle.size - 0.5)
        axes[row, 3].set_xlabel("realisation")
        axes[row, 3].set_ylabel("largest Lyapunov exponent\n(1 / dimensionless time)")
        axes[row, 3].set_title(
            "LLE" + (": all < 0, a limit cycle" if np.all(lle + 2 * err < 0) else ""), fontsize="medium"
        )
        axes[row, 3].legend(fontsize="small", loc="center right")
    fig.suptitle(f"eps = {float(det.eps[0]):.3f}: deterministic (top) and {label} (bottom)")
    return fig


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
        plot_bifurcation(ds, kind=kind, ax=ax, color="tab:red")
        ax.set_title(f"{label}: {ds.realisation.size} realisations overlaid", fontsize="medium")
    for ax in axes[:-1]:
        ax.set_xlabel("")
    return fig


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
        ax.plot(v, i + rng.uniform(-0.15, 0.15, v.size), "o", ms=4, alpha=0.7, color=f"C{i}")
        if v.size:
            ax.plot([np.median(v)] * 2, [i - 0.3, i + 0.3], color=f"C{i}", lw=2)
    ax.axvline(0.0, color="k", lw=0.6, ls="--", label="zero")
    if reference is not None:
        ax.axvline(reference, color="k", lw=1.2, label="deterministic")
    ax.set_yticks(range(len(lle_by_label)), [f"{k} ({np.isfinite(v).sum()})" for k, v in lle_by_label.items()])
    ax.set_xlabel("largest Lyapunov exponent (1 / dimensionless time)")
    ax.set_title(f"LLE of each realisation (bar: median), eps = {eps:.3f}")
    ax.legend(fontsize="small", loc="best")
    return fig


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
        ("coloured", "coloured (OU), variance sigma^2", "C0"),
        ("white", "white, matched s = sigma sqrt(2 tau)", "C1"),
    ):
        est = sweep[f"{var}_critical_eps"].values
        lo, hi = sweep[f"{var}_ci_low"].values, sweep[f"{var}_ci_high"].values
        ok = np.isfinite(est)
        err = np.where(np.isfinite([est - lo, hi - est]), [est - lo, hi - est], 0.0)
        ax.errorbar(tau[ok], est[ok], yerr=err[:, ok], marker="o", ms=4, capsize=3, color=color, label=label)
    for var, label, color in (
        ("constant", "constant sample (tau -> inf)", "C2"),
        ("deterministic", "deterministic", "k"),
    ):
        ax.axhline(float(sweep[f"{var}_critical_eps"]), color=color, ls="--", lw=1, label=label)
    ax.set_xscale("log")
    ax.set_xlabel("correlation time tau / mesh period T")
    ax.set_ylabel(r"critical $\varepsilon$ (median)")
    ax.set_title(f"from the white-noise to the constant-sample limit, sigma = {float(sweep.attrs['sigma'])}")
    ax.legend(fontsize="small")
    return fig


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
            ax.plot(eps, study[name].values[i], marker="o", ms=3, color=f"C{i}", label=str(label))
            if name == "complex_share" and "onset" in study and np.isfinite(float(study.onset[i])):
                ax.axvline(float(study.onset[i]), color=f"C{i}", ls=":", lw=1)
        ax.set_xlabel(EPS_LABEL)
        ax.set_ylabel(str(study[name].attrs.get("long_name", name.replace("_", " "))))
    axes[0][0].legend(fontsize="small", title=lines)
    if title:
        fig.suptitle(title)
    return fig


_BIFURCATION_STYLE = {
    "fold": ("s", "tab:red", "F"),
    "period-doubling": ("D", "tab:green", "PD"),
    "neimark-sacker": ("o", "tab:purple", "NS"),
    "branch-point": ("^", "tab:orange", "BP"),
}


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
    fig, ax = _axes(ax, (9, 5))
    lo, hi = eps_window if eps_window is not None else (float(cont.eps.min()), float(cont.eps.max()))
    if diagram is not None:
        plot_bifurcation(diagram, kind="poincare", ax=ax, color="0.55")
    resp = list(cont.state.values).index(cont.attrs["response"])
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for b in range(cont.sizes["branch"]):
        sel = cont.on_branch.values == b
        eps = cont.eps.values[sel]
        stable = cont.stable.values[sel].astype(bool)
        k = int(cont.branch_period.values[b])
        colour = colours[int(np.log2(k)) % len(colours)]
        for j in range(k):
            y = cont.section.values[sel, j, resp]
            # consecutive runs of equal stability; each run shares its end point with the next
            cuts = np.nonzero(np.diff(stable.astype(int)))[0] + 1
            for a, e in zip(np.r_[0, cuts], np.r_[cuts, eps.size]):
                ax.plot(
                    eps[a : min(e + 1, eps.size)],
                    y[a : min(e + 1, eps.size)],
                    color=colour,
                    lw=1.3,
                    ls="-" if stable[a] else "--",
                    label=(f"period-{k} {'stable' if stable[a] else 'unstable'}" if j == 0 else None),
                )
    inside = (cont.eps.values >= lo) & (cont.eps.values <= hi)
    y_all = cont.section.values[inside][..., resp]
    y_lo, y_hi = np.nanmin(y_all), np.nanmax(y_all)
    pad = 0.08 * (y_hi - y_lo)
    written = []
    for i in np.argsort(cont.bifurcation_eps.values):
        kind = str(cont.bifurcation_kind.values[i])
        marker, colour, short = _BIFURCATION_STYLE[kind]
        e = float(cont.bifurcation_eps.values[i])
        y = float(cont.bifurcation_state.values[i, resp])
        if not lo <= e <= hi:
            continue
        ax.plot([e], [y], marker, color=colour, ms=6, mfc="none", mew=1.5)
        crowded = any(
            abs(e - e0) < 0.06 * (hi - lo) and abs(y - y0) < 0.06 * (y_hi - y_lo + 2 * pad) for e0, y0 in written
        )
        if labels and not crowded:
            ax.annotate(f"{short} {e:.4f}", (e, y), textcoords="offset points", xytext=(4, 6), fontsize=7, color=colour)
            written.append((e, y))
    handles, names = ax.get_legend_handles_labels()
    seen = {}
    for h, n in zip(handles, names):
        seen.setdefault(n, h)
    ax.legend(seen.values(), seen.keys(), fontsize=7, loc="upper left")
    ax.set_xlabel(EPS_LABEL)
    ax.set_ylabel(f"{cont.attrs['response']} on the section")
    ax.set_xlim(lo, hi)
    ax.set_ylim(y_lo - pad, y_hi + pad)
    return fig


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
    top.set_title("period-k orbits by continuation over the brute-force diagram (grey); solid stable, dashed unstable")
    if window is not None:
        bottom = axes[1, 0]
        plot_continuation(cont, diagram=diagram, ax=bottom, eps_window=window)
        bottom.set_title(f"enlarged: eps {window[0]} .. {window[1]}")
    return fig


# one colour per landmark of the sensitivity figures (Okabe-Ito, colour-blind safe)
_LANDMARK_COLOURS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#D55E00")


def _paper_bands(ax, paper: dict, names, precision: float, horizontal: bool = True):
    """The paper's value of each landmark as a band of its reading precision, in the landmark's colour."""
    for colour, name in zip(_LANDMARK_COLOURS, names):
        value = paper[name]
        span = ax.axhspan if horizontal else ax.axvspan
        span(value - precision, value + precision, color=colour, alpha=0.15, lw=0)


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
    fig, ax = plt.subplots(figsize=(max(6.0, 1.2 * len(ticks) + 2.0), 5.2), constrained_layout=True)
    _paper_bands(ax, paper, names, precision)
    x = np.arange(len(ticks))
    ax.axvspan(-0.45, 0.45, color="0.9", lw=0)
    offsets = np.linspace(-0.2, 0.2, len(names))  # side by side within a case, so equal values stay visible
    for colour, k, name in zip(_LANDMARK_COLOURS, range(len(names)), names):
        text = (labels or {}).get(name, name)
        ax.plot(x + offsets[k], values[:, k], "o", color=colour, label=f"{text} (paper {paper[name]:.2f})", ms=6)
    ax.set_xticks(x, [t.replace(" ", "\n", 1) if len(t) > 10 else t for t in ticks], fontsize=8)
    ax.set_xlim(-0.6, len(ticks) - 0.4)
    ax.set_ylabel(r"$\varepsilon$ of the landmark")
    ax.set_title(f"landmarks against the {unknown}\n(bands: the paper's value $\\pm$ {precision:g})", fontsize=10)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    return fig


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
        for colour, k, name in zip(_LANDMARK_COLOURS, range(len(names)), names):
            ax.plot(ratios, values[:, k], "o-", color=colour, ms=4, label=(labels or {}).get(name, name))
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
    for colour, (name, value) in zip(_LANDMARK_COLOURS, paper.items()):
        right.axvline(value, color=colour, lw=1.2, alpha=0.8, label=f"paper: {name} {value:.2f}")
    right.legend(fontsize=7, loc="upper left")
    right.set_title(f"diagram at the best coupling (pinion {fit_point[0]:.3f}, gear {fit_point[1]:.3f})", fontsize=10)
    return fig


# one colour per attractor (Okabe-Ito, colour-blind safe); grey for diverged or unsettled starts
_ATTRACTOR_COLOURS = ("#0072B2", "#D55E00", "#009E73", "#E69F00", "#CC79A7", "#56B4E9", "#F0E442", "#000000")
_NO_ATTRACTOR = "#BBBBBB"


def attractor_colours(n: int) -> tuple:
    """The first ``n`` colours of the attractor palette (Okabe-Ito).

    Parameters
    ----------
    n : int

    Returns
    -------
    tuple of str
    """
    return tuple(_ATTRACTOR_COLOURS[i % len(_ATTRACTOR_COLOURS)] for i in range(n))


def _attractor_names(ds, names) -> list[str]:
    """``names`` (one per attractor), or the attractors' kinds numbered."""
    if names is not None:
        return list(names)
    return [f"{int(a)}: {k}" for a, k in zip(ds["attractor"].values, ds["kind"].values)]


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
    own = colours if colours is not None else [_ATTRACTOR_COLOURS[i % len(_ATTRACTOR_COLOURS)] for i in range(n)]
    colours = [_NO_ATTRACTOR] + list(own)
    codes = np.where(ds["basin"].values >= 0, ds["basin"].values + 1, 0)
    xs, ys = ds[xname].values, ds[yname].values
    ax.pcolormesh(xs, ys, codes, cmap=ListedColormap(colours), vmin=-0.5, vmax=n + 0.5, shading="nearest")
    for i in range(n):  # the attractor itself: its section points in these two coordinates
        pts = ds["attractor_points"].isel(attractor=i)
        ax.plot(pts.sel(state=xname), pts.sel(state=yname), "o", ms=4, mfc="white", mec="k", mew=0.8)
    handles = [Patch(color=colours[i + 1], label=f"{labels[i]} ({float(ds.fraction[i]):.0%})") for i in range(n)]
    if float(ds["diverged"]) + float(ds["unsettled"]) > 0:
        handles.append(Patch(color=_NO_ATTRACTOR, label="diverged or unsettled"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=8, frameon=False)
    ax.set_xlabel(f"initial {xname}")
    ax.set_ylabel(f"initial {yname}")
    case = ds.attrs.get("case_name", "eps")
    ax.set_title(
        title or f"basins at {case} = {ds.attrs['case_value']:.3f} ({ds.sizes[xname]} x {ds.sizes[yname]} starts)"
    )
    return fig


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
        colour = _ATTRACTOR_COLOURS[i % len(_ATTRACTOR_COLOURS)]
        f = ds["fraction"].isel(attractor=i).values
        ax.fill_between(
            x,
            ds["fraction_ci_low"].isel(attractor=i),
            ds["fraction_ci_high"].isel(attractor=i),
            color=colour,
            alpha=0.2,
            lw=0,
        )
        ax.plot(x, f, "o-", ms=3, color=colour, label=labels[i])
    for k, fold in enumerate(folds):
        ax.axvline(fold, color="0.3", ls="--", lw=1, label="fold (continuation)" if k == 0 else None)
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel(_case_label(ds, case))
    ax.set_ylabel("fraction of starts")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    ax.set_title(title or f"basin fractions ({ds.attrs.get('samples', '?')} starts per value, 95% Wilson intervals)")
    return fig


def plot_residence(curves: dict, *, fits: dict | None = None, title: str | None = None, xlabel: str = r"$\sigma$"):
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
        colour = _ATTRACTOR_COLOURS[i % len(_ATTRACTOR_COLOURS)]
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
            color=colour,
            label=label,
        )
        bound = ~seen & np.isfinite(low) & (low > 0)
        ax.plot(sigma[bound], low[bound], "^", mfc="none", color=colour)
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
                color=colour,
                label=f"{label}: slope {fits[label]['barrier']:.2g}",
            )
            line = np.linspace(x.min(), x.max(), 50)
            right.plot(line, np.exp(fits[label]["log_prefactor"] + fits[label]["barrier"] * line), "-", color=colour)
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("mean residence time (forcing periods)")
    ax.legend(fontsize=8, frameon=False)
    ax.set_title("95% intervals; open: no switch seen (a lower bound)", fontsize=9)
    if fits:
        right = axes[0, 1]
        right.set_yscale("log")
        right.set_xlabel(r"$1 / \sigma^2$")
        right.set_title("Arrhenius: log(residence) linear in 1/sigma^2", fontsize=9)
        right.legend(fontsize=8, frameon=False)
    fig.suptitle(title or "mean residence time before a switch", fontsize=11)
    return fig
