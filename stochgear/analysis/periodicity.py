r"""Periodicity classification from Poincare (stroboscopic) samples.

Rule, applied to the section points ``p_i = (q_i, q'_i)``, ``i = 0..N-1``
(relative displacement and velocity once per mesh period):

1. **period-k** for the smallest ``k <= max_period`` with
   ``max_i |p_{i+k} - p_i|_inf <= tol`` (``tol`` absolute, in units of the
   half-backlash; default ``1e-4``). Needs ``N >= 2 k``.
2. otherwise **quasi-periodic** when, for some ``k <= 3`` (a torus split over
   ``k`` islands), the every-``k``-th points behave like an orbit of a circle
   rotation ``theta -> theta + rho`` seen through a continuous curve: then the
   nearest neighbour of each point (coordinates scaled by their spread) lies
   at an index offset from a set of at most three values (the
   three-distance theorem), whatever shape the curve has in projection. We
   require at least ``1 - outlier_fraction`` (default 0.95) of the points to
   have their nearest-neighbour offset among the three most common ones and,
   when three offsets each hold more than that fraction, the largest to be
   the sum of the other two.
   Chaotic returns have no such index structure.
3. otherwise **irregular** (chaotic, or still transient).

Paths with NaN samples (diverged) are labelled **diverged**.
"""

from __future__ import annotations

import numpy as np

LABEL_QUASI = "quasi-periodic"


LABEL_IRREGULAR = "irregular"


LABEL_DIVERGED = "diverged"


def _period(points: np.ndarray, tol: float, max_period: int) -> int:
    """Smallest period ``k`` of ``points`` (N, d) within ``tol``, or 0."""
    n = points.shape[0]
    for k in range(1, min(max_period, n // 2) + 1):
        if np.max(np.abs(points[k:] - points[:-k])) <= tol:
            return k
    return 0


def _is_circle_rotation(points: np.ndarray, outlier_fraction: float) -> bool:
    """True when the ordered points (n, d) look like an orbit of a rotation on a closed curve."""
    n = points.shape[0]
    if n < 32:
        return False
    spread = points.std(axis=0)
    keep = spread > 0
    if not keep.any():
        return False
    z = points[:, keep] / spread[keep]
    dist = np.linalg.norm(z[:, None, :] - z[None, :, :], axis=-1)
    np.fill_diagonal(dist, np.inf)
    offset = np.abs(np.argmin(dist, axis=1) - np.arange(n))
    counts = np.bincount(offset)
    main = np.argsort(counts)[::-1][:3]
    main = main[counts[main] > 0]
    if counts[main].sum() < (1.0 - outlier_fraction) * n:
        return False
    # three distances: with three offsets, the largest is the sum of the other two
    main = np.sort(main[counts[main] > outlier_fraction * n]) if main.size == 3 else main
    return main.size < 3 or main[2] == main[0] + main[1]


def classify(
    points: np.ndarray, *, tol: float = 1e-4, max_period: int = 32, outlier_fraction: float = 0.05
) -> tuple[str, int]:
    """Classify one path's section points: all ``d`` coordinates are used.

    Parameters
    ----------
    points : ndarray (N, d)
    tol : float
        Absolute tolerance of a repeat, ``max_i |p_{i+k} - p_i|_inf <= tol`` (module docstring).
    max_period : int
        Periods tried.
    outlier_fraction : float
        Fraction of points whose nearest-neighbour offset may fall outside the three of a circle
        rotation (the quasi-periodic test).

    Returns
    -------
    label : str
        ``"period-k"``, ``"quasi-periodic"``, ``"irregular"`` or ``"diverged"``.
    period : int
        ``k``, or 0.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2:
        raise ValueError(f"points must have shape (N, d); got {points.shape}")
    if not np.all(np.isfinite(points)):
        return LABEL_DIVERGED, 0
    k = _period(points, tol, max_period)
    if k:
        return f"period-{k}", k
    for k in range(1, 4):
        if _is_circle_rotation(points[::k], outlier_fraction):
            return LABEL_QUASI, 0
    return LABEL_IRREGULAR, 0


def classify_many(points: np.ndarray, **kwargs) -> tuple[np.ndarray, np.ndarray]:
    """:func:`classify` over leading dimensions.

    Parameters
    ----------
    points : ndarray (..., N, d)
    **kwargs
        Passed to :func:`classify`.

    Returns
    -------
    labels : ndarray of str (...)
    periods : ndarray of int (...)
    """
    points = np.asarray(points, dtype=float)
    lead = points.shape[:-2]
    flat = points.reshape((-1,) + points.shape[-2:])
    labels = np.empty(flat.shape[0], dtype=object)
    periods = np.zeros(flat.shape[0], dtype=np.int64)
    for i, pts in enumerate(flat):
        labels[i], periods[i] = classify(pts, **kwargs)
    return labels.reshape(lead).astype(str), periods.reshape(lead)


def is_periodic(label: str) -> bool:
    """Whether a periodicity label is ``period-k``.

    Parameters
    ----------
    label : str

    Returns
    -------
    bool
    """
    return label.startswith("period-")
