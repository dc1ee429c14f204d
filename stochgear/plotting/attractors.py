"""Figures of coexisting attractors: basins on a grid, basin fractions across a parameter, residence times
under noise."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stochgear.plotting.axes import case_label, figure_axes, quantity_label
from stochgear.plotting.style import (  # noqa: E402
    NEUTRAL,
    colour,
    styled,
)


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
        A :func:`stochgear.analysis.basin.basins` result.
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
        The figure of ``ax`` (a new one by default): the basin picture and its legend of attractors.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    fig, ax = figure_axes(ax, figsize=(5.6, 4.6))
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
    ax.set_xlabel(f"initial {quantity_label(ds, xname)}")
    ax.set_ylabel(f"initial {quantity_label(ds, yname)}")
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
        A :func:`stochgear.analysis.basin.basin_fractions` result over several values.
    names : sequence of str or None
        One label per attractor.
    folds : sequence of float
        Parameter values to mark (the folds located by continuation).
    ax : matplotlib Axes or None
    title : str or None

    Returns
    -------
    matplotlib.figure.Figure
        One panel: each attractor's fraction with its interval band, the folds as vertical lines.
    """
    fig, ax = figure_axes(ax, figsize=(6.4, 4))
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
    ax.set_xlabel(case_label(ds, case))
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
        ``{label: stochgear.analysis.transitions.arrhenius_fit(...)}``: adds a second panel, ``log tau`` against
        ``1 / sigma^2`` with the fitted lines (small-noise theory: straight).
    title : str or None
        The figure's title.
    xlabel : str

    Returns
    -------
    matplotlib.figure.Figure
        The residence panel, and with ``fits`` the Arrhenius panel beside it.
    """
    panels = 2 if fits else 1
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 4), constrained_layout=True, squeeze=False)
    ax = axes[0, 0]
    for i, (label, (sigma, mean, low, high)) in enumerate(curves.items()):
        line_colour = colour(i)
        sigma, mean, low, high = (np.asarray(v, dtype=float) for v in (sigma, mean, low, high))
        seen = np.isfinite(mean) & (mean > 0)
        top = np.where(np.isfinite(high[seen]), high[seen], mean[seen])
        bars = dict(yerr=[mean[seen] - low[seen], top - mean[seen]], ms=4, capsize=2, color=line_colour)
        ax.errorbar(sigma[seen], mean[seen], fmt="o-", label=label, **bars)
        bound = ~seen & np.isfinite(low) & (low > 0)
        ax.plot(sigma[bound], low[bound], "^", mfc="none", color=line_colour)
        if fits and label in fits and np.isfinite(fits[label]["barrier"]):
            right = axes[0, 1]
            x = 1.0 / sigma[seen] ** 2
            right.errorbar(x, mean[seen], fmt="o", label=f"{label}: slope {fits[label]['barrier']:.2g}", **bars)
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
