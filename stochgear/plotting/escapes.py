"""Figures of minimum-action escapes (:func:`stochgear.escape`): the most probable escape path over the basins
of the attractors it leaves and reaches, and the noise history that drives it against the forcing phase.
Each returns a ``matplotlib.figure.Figure``.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import numpy as np  # noqa: E402

from stochgear.analysis.barriers import perturbation_history  # noqa: E402
from stochgear.plotting.attractors import plot_basins  # noqa: E402
from stochgear.plotting.axes import quantity_label  # noqa: E402
from stochgear.plotting.style import colour, panels, styled  # noqa: E402

#: the paths' colours: apart from the first attractors' (the basins beneath)
PATHS = (colour(7), colour(4), colour(2), colour(3))


def _pair(ds) -> tuple[str, str]:
    """The response coordinate of an escape result and the state after it (the first two where it names none)."""
    names = [str(n) for n in ds.coordinate.values]
    i = names.index(ds.attrs["response"]) if ds.attrs.get("response") in names else 0
    if len(names) < 2:
        raise ValueError(f"plot_escape draws paths in two coordinates; the system has one ({names[0]!r})")
    return (names[i], names[i + 1]) if i + 1 < len(names) else (names[i - 1], names[i])


@styled
def plot_escape(escapes: dict, basins=None, *, coordinates=None, periods: float = 4.0, scales=None):
    """The escape paths over the basins, and each one's perturbation over its last ``periods`` forcing periods.

    Parameters
    ----------
    escapes : dict of str to xarray.Dataset
        ``{label: escape result}``, path-based readings (one noise each); a path that did not converge is
        labelled so.
    basins : xarray.Dataset or None
        A :func:`stochgear.analysis.basin.basins` result on ``coordinates``, drawn under the paths (default:
        the paths alone).
    coordinates : tuple of str or None
        The two state coordinates the paths are drawn in (default: the response and the state after it, the
        gear's ``("x9", "x10")``; a 1-state system's path against time is not drawn here).
    periods : float
        The forcing periods before the end shown in the history panel.
    scales : dict of str to float or None
        A factor for each label's perturbation (default 1), to put the readings on one scale (white noise
        at matched intensity: ``sqrt(2 tau)`` per unit sigma).

    Returns
    -------
    matplotlib.figure.Figure
        Left: the paths on (``coordinates``), each with a dot where it crosses the section, from the start
        orbit (circle) to the saddle orbit (cross), in a box twice the paths' extent. Right: the
        perturbations against time in forcing periods before the end, the forcing period's boundaries dotted.
    """
    scales = scales or {}
    xname, yname = _pair(next(iter(escapes.values()))) if coordinates is None else coordinates
    with panels(1, 2, figsize=(12.5, 5.2), title="most probable escape: path and noise history") as (fig, axes):
        left, right = axes[0]
        if basins is not None:
            plot_basins(basins, ax=left, title="escape paths over the basins (section at the start's phase)")
        for i, (name, ds) in enumerate(escapes.items()):
            label = name if int(ds.converged) else f"{name} (not converged)"
            path = ds.path.sel(coordinate=[xname, yname]).values
            per_period = max(1, round((path.shape[0] - 1) / max(1, _periods(ds))))
            left.plot(path[:, 0], path[:, 1], "-", lw=1.0, color=PATHS[i % len(PATHS)], label=label)
            left.plot(path[::per_period, 0], path[::per_period, 1], ".", ms=4, color=PATHS[i % len(PATHS)])
            left.plot(path[0, 0], path[0, 1], "o", ms=8, mfc="none", mec="k")
            left.plot(path[-1, 0], path[-1, 1], "x", ms=8, color="k")
            time, value, held = perturbation_history(ds)
            before = time - _periods(ds)
            value = value * float(scales.get(name, 1.0))
            if held:  # each draw held to the next period's start, the last to the end
                before, value = np.r_[before, 0.0], np.r_[value, value[-1]]
            shown = before >= -periods - 1e-9
            if held:
                right.step(before[shown], value[shown], where="post", color=PATHS[i % len(PATHS)], label=label)
            else:
                right.plot(before[shown], value[shown], color=PATHS[i % len(PATHS)], lw=1.2, label=label)
        extent = np.vstack([ds.path.sel(coordinate=[xname, yname]).values for ds in escapes.values()])
        low, high = np.nanmin(extent, axis=0), np.nanmax(extent, axis=0)
        pad = np.maximum(high - low, 1e-6)  # the paths' box, doubled: the basins about them
        left.set_xlim(low[0] - pad[0], high[0] + pad[0])
        left.set_ylim(low[1] - pad[1], high[1] + pad[1])
        first = next(iter(escapes.values()))
        left.set_xlabel(quantity_label(first, xname))
        left.set_ylabel(quantity_label(first, yname))
        left.legend(loc="best", fontsize=8)
        for k in range(int(np.ceil(periods)) + 1):
            right.axvline(-k, color="0.7", lw=0.6, ls=":")
        right.axhline(0.0, color="0.5", lw=0.6)
        right.set_xlabel("time before the end (forcing periods)")
        right.set_ylabel("perturbation of the parameter per unit sigma")
        right.legend(loc="best", fontsize=8)
    return fig


def _periods(ds) -> int:
    """The escape's horizon in forcing periods."""
    T = float(ds.attrs["forcing_period"])
    times = ds.period.values if "period" in ds.coords else ds.time.values
    return round((times[-1] - times[0]) / T)
