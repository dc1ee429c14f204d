"""Figures of the small-noise prediction (:mod:`stochgear.analysis.small_noise`) beside Monte Carlo: the
measured spread per unit sigma over the predicted one along a branch, and the noisy diagrams about the
stable orbit over the predicted bands. Each returns a ``matplotlib.figure.Figure``.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stochgear.plotting.axes import figure_axes  # noqa: E402
from stochgear.plotting.style import REFERENCE, colour, note_if_empty, styled  # noqa: E402


@styled
def plot_spread_against_prediction(along, measured: dict, departures: dict | None = None, *, ax=None):
    """The spread of noisy diagrams per unit sigma against the small-noise prediction along the branch.

    Parameters
    ----------
    along : xarray.Dataset
        A :func:`~stochgear.analysis.small_noise.linear_response_along` result (its ``spread_per_sigma``,
        first reading).
    measured : dict of float to ndarray
        ``{sigma: spread (n_cases,)}`` on ``along``'s cases, each to be divided by its sigma.
    departures : dict of float to float or None
        ``{sigma: case}`` where each departs from the prediction
        (:func:`~stochgear.analysis.small_noise.early_warning`), marked by a vertical line.
    ax : matplotlib.axes.Axes or None
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        The spread panel: the prediction as a line, the measured spreads as dots, each departure dashed.
    """
    fig, ax = figure_axes(ax, (7.5, 4))
    case = next(iter(along.spread_per_sigma.dims))
    grid = along[case].values
    ax.plot(grid, along.spread_per_sigma.isel(reading=0).values, color=REFERENCE, lw=1.6, label="predicted")
    for i, (sigma, spread) in enumerate(measured.items()):
        ax.plot(grid, np.asarray(spread) / sigma, "o", ms=3, color=colour(i), label=f"measured, sigma = {sigma:g}")
        where = (departures or {}).get(sigma, np.nan)
        if np.isfinite(where):
            ax.axvline(where, color=colour(i), lw=0.8, ls="--")
    ax.set_xlabel(f"{case} (the swept parameter)")
    ax.set_ylabel("Poincare spread per unit sigma")
    ax.set_title("spread of the noisy diagrams against the linear response; dashed: departure by > 20 %")
    ax.legend(fontsize=8, loc="upper left")
    note_if_empty(ax)
    return fig


@styled
def plot_diagrams_over_band(along, diagrams: dict, *, levels=(1, 2, 3)):
    """Each noisy diagram's section samples about the orbit, over the predicted 1-, 2- and 3-sigma bands.

    Drawn as the deviation ``x - x*(case)`` of every realisation's section sample of the response from the
    stable orbit's section point ``x*`` that :func:`~stochgear.analysis.small_noise.linear_response_along`
    followed: at the scale of the diagrams themselves the bands (a few ``1e-3``) would be a line. The band
    at sigma is ``+- k sigma s(case)``, ``s`` the predicted standard deviation per unit sigma; past the
    branch's end it has none.

    Parameters
    ----------
    along : xarray.Dataset
        A :func:`~stochgear.analysis.small_noise.linear_response_along` result (its first reading).
    diagrams : dict of float to xarray.Dataset
        ``{sigma: bifurcation Dataset}``, the diagrams for each sigma, on cases that include ``along``'s.
    levels : sequence of float
        The band's multiples of the standard deviation.

    Returns
    -------
    matplotlib.figure.Figure
        A row per sigma on one case axis, the bands shaded from the widest, the samples as dots (those
        beyond 2.5 times the widest band as ticks at the edge).
    """
    case = next(iter(along.spread_per_sigma.dims))
    grid = along[case].values
    response = along.attrs["response"]
    centre = along.section.sel(state=response).values
    unit = along.spread_per_sigma.isel(reading=0).values
    on = np.isfinite(unit) & np.isfinite(centre)
    n = max(len(diagrams), 1)
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.9 * n + 0.8), sharex=True, constrained_layout=True, squeeze=False)
    shades = sorted(levels, reverse=True)
    for ax, (sigma, ds) in zip(axes[:, 0], diagrams.items()):
        ax.set_title(f"sigma = {sigma:g}: {ds.realisation.size} realisations", fontsize="medium")
        if not on.any():
            note_if_empty(ax, "no stable orbit on these cases: no prediction")
            continue
        for j, k in enumerate(shades):
            half = k * sigma * unit[on]
            ax.fill_between(grid[on], -half, half, color=REFERENCE, alpha=0.12 + 0.12 * j, lw=0, label=f"{k:g} sigma")
        cloud = ds.poincare.sel({case: grid[on]}, method="nearest").values  # (case, realisation, sample)
        deviation = cloud - centre[on][:, None, None]
        xs = np.broadcast_to(grid[on][:, None, None], deviation.shape).ravel()
        widest = max(shades) * sigma * np.nanmax(unit[on], initial=0.0)
        limit = 2.5 * widest if widest > 0 else 1.0
        values = deviation.ravel()
        inside = np.abs(values) <= limit
        off = int(np.sum(~inside & np.isfinite(values)))
        ax.plot(xs[inside], values[inside], ".", ms=1.5, color=colour(1), label="Monte Carlo")
        beyond = ~inside & np.isfinite(values)  # the samples that left the band, drawn at the edge
        if beyond.any():
            edge = 0.97 * limit * np.sign(values[beyond])
            ax.plot(xs[beyond], edge, "|", ms=4, color=colour(2), label="beyond the scale")
        ax.set_ylim(-limit, limit)
        title = f"sigma = {sigma:g}: {ds.realisation.size} realisations; {off} samples beyond the scale"
        ax.set_title(title, fontsize="medium")
    if on.any():
        pad = 0.02 * max(np.ptp(grid[on]), 1e-9)
        axes[0, 0].set_xlim(grid[on][0] - pad, grid[on][-1] + pad)
        axes[0, 0].legend(fontsize=8, loc="upper left", ncol=len(levels) + 1)
    axes[-1, 0].set_xlabel(f"{case} (the swept parameter)")
    fig.supylabel(f"{response} - {response}* on the section", fontsize=plt.rcParams["axes.labelsize"])
    fig.suptitle("the noisy diagrams about the stable orbit, over the linear response's bands")
    return fig
