"""What a reader sees at once, checked on a rendered figure from its artists' extents.

:func:`problems` draws the figure (as ``savefig`` would) and lists, per panel:

* tick labels of one axis that overlap, and tick or offset labels of more than 6 digits;
* data points outside the axes' limits (artists in data coordinates only);
* an empty panel: no finite data point, bar, image or written message, and a message written over data;
* a legend inside the axes that covers data points;
* a panel with data but no axis label, where no panel sharing that axis carries one;
* a figure with no title at all;
* text (titles, labels, legends, annotations) running off the figure, and titles or axis labels
  running into each other.

It knows nothing of how :mod:`stochgear.plotting` draws: only matplotlib's artists.
"""

from __future__ import annotations

import re

import numpy as np
from matplotlib.collections import PathCollection, PolyCollection, QuadMesh
from matplotlib.text import Text

MAX_DIGITS = 6


def _digits(text: str) -> int:
    text = re.sub(r"\\mathdefault\{([^}]*)\}", r"\1", text)
    if re.search(r"\^\{", text):  # 10^{-4}: an exponent label
        return 0
    return len(re.findall(r"[0-9]", text))


def _data_points(artist, ax) -> np.ndarray | None:
    """The artist's points in data coordinates (n, 2), or None when it is not drawn in them."""
    if isinstance(artist, QuadMesh):
        return None
    if hasattr(artist, "get_xydata"):  # a line
        return np.asarray(artist.get_xydata(), dtype=float) if artist.get_transform() == ax.transData else None
    if isinstance(artist, PathCollection):  # markers: offsets in data coordinates
        if artist.get_offset_transform() != ax.transData:
            return None
        return np.asarray(artist.get_offsets(), dtype=float).reshape(-1, 2)
    if artist.get_transform() != ax.transData:
        return None
    paths = artist.get_paths()
    return np.concatenate([p.vertices for p in paths]) if paths else np.empty((0, 2))


def _drawn_tick_labels(axis) -> list:
    """The major tick labels matplotlib draws: visible, written, at a tick inside the view."""
    lo, hi = sorted(axis.get_view_interval())
    slack = 1e-9 * max(hi - lo, 1e-300)
    return [
        t
        for t, loc in zip(axis.get_majorticklabels(), axis.get_majorticklocs())
        if t.get_visible() and t.get_text() and lo - slack <= loc <= hi + slack
    ]


def _inside(points: np.ndarray, ax) -> np.ndarray:
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    tx, ty = 1e-9 * max(x1 - x0, 1e-300), 1e-9 * max(y1 - y0, 1e-300)
    return (points[:, 0] >= x0 - tx) & (points[:, 0] <= x1 + tx) & (points[:, 1] >= y0 - ty) & (points[:, 1] <= y1 + ty)


def _overlaps(a, b, slack: float = 0.5) -> bool:
    return a.x0 < b.x1 - slack and b.x0 < a.x1 - slack and a.y0 < b.y1 - slack and b.y0 < a.y1 - slack


def _is_colorbar(ax) -> bool:
    return getattr(ax, "_colorbar", None) is not None


def problems(fig) -> list[str]:
    """Everything :mod:`readability` finds wrong with ``fig``, one line each (empty: none).

    Parameters
    ----------
    fig : matplotlib.figure.Figure

    Returns
    -------
    list of str
    """
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    found = []
    titled = bool(fig._suptitle is not None and fig._suptitle.get_text())
    for k, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        name = f"panel {k} ({ax.get_title() or ax.get_ylabel() or 'untitled'!r})"
        titled |= bool(ax.get_title())
        for letter, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            labels = _drawn_tick_labels(axis)
            boxes = [t.get_window_extent(renderer) for t in labels]
            for i in range(len(boxes)):
                for j in range(i + 1, len(boxes)):
                    if _overlaps(boxes[i], boxes[j]):
                        found.append(
                            f"{name}: {letter} tick labels {labels[i].get_text()!r} and "
                            f"{labels[j].get_text()!r} overlap"
                        )
            for t in labels:
                if _digits(t.get_text()) > MAX_DIGITS:
                    found.append(f"{name}: {letter} tick label {t.get_text()!r} has more than {MAX_DIGITS} digits")
            offset = axis.get_offset_text()
            if offset.get_visible() and _digits(offset.get_text()) > MAX_DIGITS:
                found.append(f"{name}: {letter} offset {offset.get_text()!r} has more than {MAX_DIGITS} digits")
        if _is_colorbar(ax):
            continue
        finite_points = 0
        drawn = []
        for artist in [*ax.lines, *ax.collections]:
            if not artist.get_visible():
                continue
            points = _data_points(artist, ax)
            if points is None:
                continue
            points = points[np.isfinite(points).all(axis=1)] if points.size else points.reshape(0, 2)
            if isinstance(artist, PolyCollection):  # fills (intervals): their edges may run under the limits
                finite_points += len(points)
                continue
            outside = int((~_inside(points, ax)).sum()) if len(points) else 0
            if outside:
                found.append(f"{name}: {outside} of {len(points)} points of {artist.get_label()!r} outside the axes")
            finite_points += len(points)
            drawn.append(points)
        bars = [p for p in ax.patches if p.get_visible() and p.get_data_transform() == ax.transData]
        for bar in bars:  # a histogram's bars: their corners in data coordinates
            corners = bar.get_bbox().get_points()
            if np.isfinite(corners).all():
                finite_points += 1
                outside = int((~_inside(corners, ax)).sum())
                if outside:
                    found.append(f"{name}: a bar of {bar.get_label()!r} outside the axes")
        has_image = bool(ax.images) or any(isinstance(c, QuadMesh) for c in ax.collections)
        if finite_points == 0 and not has_image and not ax.texts:
            found.append(f"{name}: empty panel (no finite data, image or message)")
        middle = [t for t in ax.texts if t.get_transform() == ax.transAxes and t.get_position() == (0.5, 0.5)]
        if middle and (finite_points or has_image):
            found.append(f"{name}: the message {middle[0].get_text()!r} is written over data")
        legend = ax.get_legend()
        if legend is not None and drawn:
            box = legend.get_window_extent(renderer)
            if _overlaps(box, ax.get_window_extent(renderer), slack=2.0):
                covered = sum(
                    int(
                        (
                            (pix[:, 0] > box.x0) & (pix[:, 0] < box.x1) & (pix[:, 1] > box.y0) & (pix[:, 1] < box.y1)
                        ).sum()
                    )
                    for pix in (ax.transData.transform(p) for p in drawn if len(p))
                )
                if covered:
                    found.append(f"{name}: the legend covers {covered} data points")
        if finite_points or has_image:
            for letter, label, shared in (
                ("x", ax.get_xlabel(), ax.get_shared_x_axes().get_siblings(ax)),
                ("y", ax.get_ylabel(), ax.get_shared_y_axes().get_siblings(ax)),
            ):
                others = [o.get_xlabel() if letter == "x" else o.get_ylabel() for o in shared]
                figure_label = fig._supxlabel if letter == "x" else fig._supylabel
                others.append(figure_label.get_text() if figure_label is not None else "")
                if not label and not any(others):
                    found.append(f"{name}: no {letter} label")
    if not titled:
        found.append("the figure has no title")
    headings = [fig._suptitle, fig._supxlabel, fig._supylabel]
    headings += [t for ax in fig.axes for t in (ax.title, ax.xaxis.label, ax.yaxis.label)]
    headings = [t for t in headings if t is not None and t.get_visible() and t.get_text().strip()]
    boxes = [t.get_window_extent(renderer) for t in headings]
    for i in range(len(headings)):
        for j in range(i + 1, len(headings)):
            if _overlaps(boxes[i], boxes[j], slack=1.0):
                found.append(f"{headings[i].get_text()[:30]!r} and {headings[j].get_text()[:30]!r} run into each other")
    page = fig.bbox
    ticks = {id(t) for ax in fig.axes for axis in (ax.xaxis, ax.yaxis) for t in axis.get_ticklabels(which="both")}
    for text in fig.findobj(Text):  # tick labels are checked above, and those outside the view are not drawn
        if id(text) in ticks or not (text.get_visible() and text.get_text().strip()):
            continue
        box = text.get_window_extent(renderer)
        if box.x0 < page.x0 - 1 or box.x1 > page.x1 + 1 or box.y0 < page.y0 - 1 or box.y1 > page.y1 + 1:
            found.append(f"text {text.get_text()[:40]!r} runs off the figure")
    return found
