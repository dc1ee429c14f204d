"""The one style of every stochgear figure: palette, sizes and fonts, and the layout rules applied to each.

Every public function of :mod:`stochgear.plotting` draws under :func:`styled`: inside
``matplotlib.rc_context(RC)``, and through :func:`tidy` once the figure is built, so the sizes, the
colour-blind-safe palette (Okabe and Ito) and the tick rules are set here and nowhere else.

The rules a reader relies on:

* **A minimum span around degenerate data** (:func:`frame`): a period-1 orbit's section is one point
  whose coordinates agree to 1e-16; autoscaled, its axes would carry 15-digit tick labels. The axes
  are instead at least a share of a reference extent wide (the trajectory the points lie on).
* **Ticks that do not run into each other** (:func:`tidy`): tick labels are written in full (no
  offset), which :func:`frame` keeps to five significant digits; after the layout is drawn, an axis
  whose tick labels overlap gets fewer ticks, category labels that overlap are turned upright, and an axis
  whose labels still need more than six digits (a narrow band far from zero) gets an offset.
* **No blank panels** (:func:`note_if_empty`): a panel without a finite value says why.
"""

from __future__ import annotations

import contextlib
import functools
import re
import threading

import matplotlib as mpl
import numpy as np
from cycler import cycler
from matplotlib.ticker import FixedLocator, MaxNLocator, ScalarFormatter

#: one colour per line, attractor or reading, in this order (Okabe and Ito, safe for the common forms of
#: colour blindness; black last)
PALETTE = ("#0072B2", "#D55E00", "#009E73", "#E69F00", "#CC79A7", "#56B4E9", "#F0E442", "#000000")


#: starts that reached no attractor (diverged or unsettled)
NEUTRAL = "#BBBBBB"


#: data drawn beneath other data (the brute-force diagram under the continued branches)
BACKGROUND = "0.6"


#: reference lines: zero, the deterministic value, the folds
REFERENCE = "0.25"


#: the shading of marked parameter stretches (where two sweeps differ)
HIGHLIGHT = "#F0E442"


#: the matplotlib settings every figure is drawn under
RC = {
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 8.0,
    "figure.titlesize": 11.0,
    "axes.prop_cycle": cycler(color=PALETTE),
    "lines.linewidth": 1.0,
    "lines.markersize": 4.0,
    "errorbar.capsize": 2.0,
    "legend.framealpha": 0.85,
    "legend.borderaxespad": 0.4,
    "axes.formatter.useoffset": False,
    "image.cmap": "viridis",
}


def colour(i: int) -> str:
    """The ``i``-th colour of :data:`PALETTE` (cyclic).

    Parameters
    ----------
    i : int

    Returns
    -------
    str
    """
    return PALETTE[i % len(PALETTE)]


_drawing = threading.local()  # how deep this thread is in styled figure functions (one calling another)


@contextlib.contextmanager
def _drawing_in_style():
    """Apply :data:`RC` for the block; yields whether this is the outermost styled drawing of the thread."""
    depth = getattr(_drawing, "depth", 0)
    _drawing.depth = depth + 1
    try:
        with mpl.rc_context(RC):
            yield depth == 0
    finally:
        _drawing.depth = depth


def styled(draw):
    """Decorate a figure function: draw it under :data:`RC`, then :func:`tidy` the figure it returns.

    A figure function called by another (a panel of a larger figure) leaves the tidying to the outer one.

    Parameters
    ----------
    draw : callable
        Returns a ``matplotlib.figure.Figure``.

    Returns
    -------
    callable
    """

    @functools.wraps(draw)
    def wrapper(*args, **kwargs):  # numpydoc ignore=GL08
        with _drawing_in_style() as outermost:
            fig = draw(*args, **kwargs)
            return tidy(fig) if outermost else fig

    return wrapper


@contextlib.contextmanager
def panels(nrows: int = 1, ncols: int = 1, *, title: str, **subplots):
    """A figure of several panels drawn in the style: ``with panels(1, 3, title=...) as (fig, axes):``.

    Inside the block :data:`RC` applies (to the caller's own text as to the figure functions drawn
    with ``ax=``); on leaving it the figure gets its title and is tidied (:func:`tidy`).

    Parameters
    ----------
    nrows, ncols : int
    title : str
        What the figure shows.
    **subplots
        Passed to ``matplotlib.pyplot.subplots`` (``figsize``, ``sharex``, ...); constrained layout and
        ``squeeze=False`` are set.

    Yields
    ------
    (matplotlib.figure.Figure, ndarray of matplotlib.axes.Axes (nrows, ncols))
    """
    import matplotlib.pyplot as plt

    with _drawing_in_style():
        fig, axes = plt.subplots(nrows, ncols, constrained_layout=True, squeeze=False, **subplots)
        try:
            yield fig, axes
        except BaseException:
            plt.close(fig)
            raise
        fig.suptitle(title)
        tidy(fig)


def frame(ax, x, y, *, reference=None, share: float = 0.1) -> None:
    """Axis limits around the points ``(x, y)``, no narrower than ``share`` of the reference extents.

    Each axis spans ``max(1.1 (max - min), share extent, 1e-3 |midpoint|)`` about the points' midpoint
    (the last term keeps tick labels to five significant digits), where
    ``extent`` is the range of the reference values on that axis (for a Poincare map, the trajectory
    the section points lie on), or, without a reference wider than ``1e-6 |midpoint|``, the
    midpoint's size ``|midpoint|`` (1 at zero); a span that is still zero becomes
    ``0.1 max(|midpoint|, 1)``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    x, y : array_like
        The points (NaN ignored).
    reference : (array_like, array_like) or None
        Values whose range sets the minimum span of each axis.
    share : float
        The minimum span as a share of the reference range.
    """
    references = reference if reference is not None else (None, None)
    for values, ref, setter in ((x, references[0], ax.set_xlim), (y, references[1], ax.set_ylim)):
        values = np.asarray(values, dtype=float).ravel()
        values = values[np.isfinite(values)]
        if not values.size:
            continue
        lo, hi = float(values.min()), float(values.max())
        mid = 0.5 * (lo + hi)
        ref = np.asarray(ref if ref is not None else [], dtype=float).ravel()
        ref = ref[np.isfinite(ref)]
        extent = float(np.ptp(ref)) if ref.size else 0.0
        if extent <= 1e-6 * abs(mid):  # no reference, or one as degenerate as the points: their own size
            extent = abs(mid) or 1.0
        half = 0.5 * max(1.1 * (hi - lo), share * extent, 1e-3 * abs(mid)) or 0.05 * max(abs(mid), 1.0)
        setter(mid - half, mid + half)


def note_if_empty(ax, message: str = "no finite values (every path diverged)") -> bool:
    """Write ``message`` in the middle of ``ax`` when none of its data artists holds a finite value.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    message : str

    Returns
    -------
    bool
        Whether the panel was empty.
    """
    if any(np.isfinite(p.get_bbox().get_points()).all() for p in ax.patches if p.get_data_transform() == ax.transData):
        return False  # bars of a histogram
    for artist in [*ax.lines, *ax.collections]:
        data = artist.get_xydata() if hasattr(artist, "get_xydata") else artist.get_offsets()
        if np.isfinite(np.asarray(data, dtype=float)).all(axis=-1).any():
            return False
        paths = artist.get_paths() if hasattr(artist, "get_paths") else []
        if any(np.isfinite(p.vertices).all(axis=-1).any() for p in paths):
            return False
    if ax.images:
        return False
    ax.text(0.5, 0.5, message, transform=ax.transAxes, ha="center", va="center", color=REFERENCE, wrap=True)
    return True


def _labels(axis) -> list:
    """The major tick labels drawn: visible, written, at a tick inside the view."""
    lo, hi = sorted(axis.get_view_interval())
    slack = 1e-9 * max(hi - lo, 1e-300)
    pairs = zip(axis.get_majorticklabels(), axis.get_majorticklocs())
    return [t for t, loc in pairs if t.get_visible() and t.get_text() and lo - slack <= loc <= hi + slack]


def _overlapping(labels, renderer) -> bool:
    boxes = [t.get_window_extent(renderer) for t in labels]
    for a, b in zip(boxes, boxes[1:]):
        if a.x0 < b.x1 - 1 and b.x0 < a.x1 - 1 and a.y0 < b.y1 - 1 and b.y0 < a.y1 - 1:
            return True
    return False


def tidy(fig):
    """Lay the figure out and thin the ticks of every axis whose tick labels overlap.

    A numeric axis gets fewer ticks (at most three rounds); an x axis of category labels has its
    labels turned upright; a numeric axis whose labels need more than six digits is written with an
    offset.

    Parameters
    ----------
    fig : matplotlib.figure.Figure

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.
    """
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            formatter = axis.get_major_formatter()
            long = any(len(re.findall(r"[0-9]", t.get_text())) > 6 for t in _labels(axis))
            if long and isinstance(formatter, ScalarFormatter):
                formatter.set_useOffset(True)
                fig.draw_without_rendering()
            for _ in range(3):
                labels = _labels(axis)
                if not _overlapping(labels, renderer):
                    break
                locator = axis.get_major_locator()
                if isinstance(locator, FixedLocator) and axis is ax.xaxis:
                    axis.set_tick_params(labelrotation=90)
                elif isinstance(locator, MaxNLocator) and axis.get_scale() == "linear":
                    axis.set_major_locator(MaxNLocator(nbins=max(2, len(labels) // 2), steps=[1, 2, 2.5, 5, 10]))
                else:
                    break
                fig.draw_without_rendering()
    return fig
