"""The helpers the figures share: axes to draw on, the case dimension and its label, limits and legends."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stochgear.core.results import case_dimension as case_dim  # noqa: E402 (the figures' name for it)
from stochgear.core.results import period_name, quantity_label, rate_unit, state_units, time_label  # noqa: E402, F401
from stochgear.plotting.style import (  # noqa: E402
    frame,
)


def figure_axes(ax, figsize=(6, 4)) -> tuple:
    """The figure and axes to draw on: ``ax`` and its figure, or a new figure of ``figsize`` inches.

    Parameters
    ----------
    ax : matplotlib.axes.Axes or None
    figsize : tuple of float

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
        return fig, ax
    return ax.figure, ax


EPS_LABEL = r"$\varepsilon$ (mesh-stiffness variation amplitude)"


def case_label(ds, dim: str) -> str:
    """The axis label of the case dimension ``dim``.

    Parameters
    ----------
    ds : xarray.Dataset
    dim : str

    Returns
    -------
    str
    """
    return EPS_LABEL if dim == "eps" else str(ds[dim].attrs.get("long_name", dim))


def case_of(ds, value):
    """One case of ``ds`` (the nearest to ``value``; default the first), every realisation.

    Parameters
    ----------
    ds : xarray.Dataset
    value : float or None

    Returns
    -------
    xarray.Dataset
    """
    dim = case_dim(ds)
    return ds.isel({dim: 0}) if value is None else ds.sel({dim: value}, method="nearest")


def select_case(ds, value, realisation=0):
    """One case (the nearest to ``value``; default the first) and one realisation of ``ds``.

    Parameters
    ----------
    ds : xarray.Dataset
    value : float or None
    realisation : int
        Its position along ``realisation``.

    Returns
    -------
    xarray.Dataset
    """
    return case_of(ds, value).isel(realisation=realisation)


def at_label(sel, ds=None) -> str:
    """``"eps = 0.200"`` (or the swept parameter's name) for one selected case, and which realisation it is
    when ``ds``, the Dataset it was selected from, has several.

    Parameters
    ----------
    sel : xarray.Dataset
        One selected case.
    ds : xarray.Dataset or None

    Returns
    -------
    str
    """
    scalars = [str(c) for c in sel.coords if sel[c].ndim == 0 and c != "realisation"]
    dim = "eps" if "eps" in scalars else scalars[0]
    n = ds.sizes.get("realisation", 1) if ds is not None else 1
    return f"{dim} = {float(sel[dim]):.3f}" + (f", realisation 1 of {n}" if n > 1 else "")


def case_limits(ax, cases) -> None:
    """The case axis from the first to the last case; one case sits in the middle of a 2 % wide axis.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    cases : array_like
    """
    lo, hi = float(np.min(cases)), float(np.max(cases))
    half = 0.0 if hi > lo else 0.01 * max(abs(lo), 1.0)
    ax.set_xlim(lo - half, hi + half)


def around_zero(ax, exponents, axis: str = "y") -> None:
    """Limits around the finite exponents and zero (the sign is what an exponent says).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    exponents : array_like
    axis : {"x", "y"}
    """
    values = np.asarray(exponents, dtype=float).ravel()
    values = np.r_[values[np.isfinite(values)], 0.0]
    frame(ax, values if axis == "x" else [], values if axis == "y" else [], share=0.0)


def legend_beside(ax, **kwargs) -> None:
    """The legend to the right of the axes, off the data.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    **kwargs
        For ``Axes.legend``.
    """
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, **kwargs)


def default_pair(ds, x, y) -> tuple[str, str]:
    """The coordinates of a phase portrait: ``x`` and ``y`` where given, else the response and the state after
    it.

    Parameters
    ----------
    ds : xarray.Dataset
        With a ``state`` coordinate.
    x, y : str or None

    Returns
    -------
    tuple of str
    """
    names = [str(s) for s in ds.state.values]
    resp = ds.attrs.get("response", names[0])
    i = names.index(resp)
    return x or resp, y or names[min(i + 1, len(names) - 1)]
