"""Figures of what a gear engineer reports: run-up and coast-down over the steady frequency response
(:func:`stochgear.run_up`), crossing rates beside Rice's predictions (:func:`stochgear.crossing_rate`), and the
fatigue damage by reading and method (:func:`stochgear.fatigue`). Each returns a ``matplotlib.figure.Figure``.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import numpy as np  # noqa: E402

from stochgear.plotting.axes import case_dim  # noqa: E402
from stochgear.plotting.style import colour, panels, styled  # noqa: E402


@styled
def plot_run_up(branch: dict, sweeps: dict, noisy: dict | None = None, *, parameter: str = "w"):
    """Run-up and coast-down traces over the steady response's frequency-response curve.

    Parameters
    ----------
    branch : dict or None
        ``{"value", "amplitude", "stable"}``, arrays along the continued branch: the parameter, the half
        peak-to-peak amplitude of the orbit's response, whether it is stable; ``None``: the sweeps alone.
    sweeps : dict of str to (xarray.Dataset, int)
        ``{label: (run_up result, profile index)}``: the envelope's half swing of the first case and realisation
        against the profile's value.
    noisy : dict of str to (xarray.Dataset, int) or None
        Sweeps with noise, drawn as their realisations' mean and spread.
    parameter : str
        The swept parameter's name, for the axis.

    Returns
    -------
    matplotlib.figure.Figure
        The branch (stable solid, unstable dashed) and the sweeps' half swings.
    """
    title = "run-up and coast-down over the steady frequency response"
    with panels(1, 1, figsize=(11.5, 5.4), title=title) as (fig, axes):
        ax = axes[0, 0]
        if branch is not None:
            value, amplitude, stable = (np.asarray(branch[k]) for k in ("value", "amplitude", "stable"))
            for flag, style, label in ((1, "-", "steady, stable"), (0, "--", "steady, unstable")):
                shown = np.where(stable == flag, amplitude, np.nan)
                ax.plot(value, shown, style, color="0.25", lw=1.6, label=label)
        for i, (label, (ds, p)) in enumerate(sweeps.items()):
            swing = (ds.envelope_high - ds.envelope_low).isel(profile=p, quantity=0).values[0, 0] / 2.0
            ax.plot(ds.window_value.values[p], swing, "-", lw=0.9, color=colour(i + 1), label=label)
        for i, (label, (ds, p)) in enumerate((noisy or {}).items()):
            swing = (ds.envelope_high - ds.envelope_low).isel(profile=p, quantity=0).values[0] / 2.0
            x = ds.window_value.values[p]
            ax.fill_between(x, np.nanmin(swing, axis=0), np.nanmax(swing, axis=0), color=colour(7 - i), alpha=0.25)
            ax.plot(x, np.nanmean(swing, axis=0), ":", lw=1.2, color=colour(7 - i), label=label)
        ax.set_xlabel(f"mesh frequency {parameter}")
        ax.set_ylabel("half peak-to-peak amplitude of the mesh displacement")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return fig


@styled
def plot_crossing_rates(rates: dict, *, case: str | None = None):
    """Counted crossing rates beside Rice's predictions and the first-passage hazard, one panel per noise level.

    Parameters
    ----------
    rates : dict of str to xarray.Dataset
        ``{label: crossing_rate result}`` over the same cases, one level.
    case : str or None
        The case dimension (default: the results', the gear's ``eps``).

    Returns
    -------
    matplotlib.figure.Figure
        Log rate against the case: counted (dots with their interval), Rice Gaussian (dashed), Rice from the joint
        density (solid), the hazard fitted to the first passages (crosses).
    """
    n = len(rates)
    with panels(
        1, n, figsize=(4.2 * n + 1.0, 4.6), sharey=True, title="contact-loss rate: counted, Rice, first passage"
    ) as (
        fig,
        axes,
    ):
        for ax, (label, ds) in zip(axes[0], rates.items()):
            case = case_dim(ds) if case is None else case
            x = ds[case].values
            counted = ds.rate_mean.values[:, 0]
            error = np.abs(np.stack([counted - ds.rate_low.values[:, 0], ds.rate_high.values[:, 0] - counted]))
            ax.errorbar(x, counted, yerr=np.nan_to_num(error), fmt="o", ms=4, color=colour(0), label="counted")
            ax.plot(x, ds.rice_gaussian.values[:, 0], "--", color=colour(1), label="Rice, Gaussian")
            ax.plot(x, ds.rice_joint.values[:, 0], "-", color=colour(2), label="Rice, joint density")
            ax.plot(x, ds.passage_rate.values[:, 0], "x", ms=6, color=colour(3), label="first-passage hazard")
            ax.set_yscale("log")
            ax.set_xlabel(case)
            ax.set_title(label)
        axes[0, 0].set_ylabel("crossings per unit time")
        axes[0, 0].legend(loc="lower right", fontsize="small")
    return fig


@styled
def plot_fatigue(results: dict, reference: str):
    """The damage rate of each reading by each method, over the reference's rainflow damage.

    Parameters
    ----------
    results : dict of str to xarray.Dataset
        ``{reading: fatigue result}`` at one case.
    reference : str
        The key whose rainflow damage is 1.

    Returns
    -------
    matplotlib.figure.Figure
        Grouped bars on a log scale, one group per reading, one bar per method, with the realisations' interval.
    """
    methods = list(next(iter(results.values())).estimate.values)
    base = float(results[reference].damage_rate_mean.sel(estimate="rainflow").values[0])
    with panels(1, 1, figsize=(9.5, 4.8), title="fatigue damage of the mesh force, by reading and method") as (
        fig,
        axes,
    ):
        ax = axes[0, 0]
        width = 0.8 / len(methods)
        ratios = [
            float(ds.damage_rate_mean.sel(estimate=method).values[0]) / base
            for ds in results.values()
            for method in methods
        ]
        floor = 10.0 ** np.floor(np.log10(np.nanmin(ratios) / 2.0))  # the bars rise from here on the log scale
        tops = []
        for m, method in enumerate(methods):
            heights = [float(ds.damage_rate_mean.sel(estimate=method).values[0]) / base for ds in results.values()]
            lows = [float(ds.damage_rate_low.sel(estimate=method).values[0]) / base for ds in results.values()]
            highs = [float(ds.damage_rate_high.sel(estimate=method).values[0]) / base for ds in results.values()]
            x = np.arange(len(results)) + (m - (len(methods) - 1) / 2) * width
            lows = np.clip(np.nan_to_num(lows, nan=floor), floor, None)  # an interval below the floor stops there
            error = np.abs(np.stack([np.subtract(heights, lows), np.subtract(highs, heights)]))
            tops.append(np.nanmax(highs, initial=np.nanmax(heights)))
            ax.bar(x, np.subtract(heights, floor), width, bottom=floor, color=colour(m), label=method.replace("_", "-"))
            ax.errorbar(x, heights, yerr=np.nan_to_num(error), fmt="none", ecolor="0.2", lw=0.8)
        ax.set_xticks(np.arange(len(results)), list(results), rotation=15)
        ax.set_yscale("log")
        ax.set_ylim(floor, 3.0 * max(np.nanmax(ratios), np.nanmax(tops)))
        ax.set_xlabel("reading")
        ax.set_ylabel(f"damage rate / {reference}'s by rainflow")
        ax.legend(loc="upper left", fontsize="small", ncols=2)
    return fig
