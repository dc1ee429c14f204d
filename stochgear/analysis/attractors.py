r"""Attractors identified from the final stretches of many paths, matched, and followed along noisy paths.

Nothing here integrates: the analyses (:mod:`stochgear.analysis.basin`, :mod:`stochgear.analysis.transitions`) run the
paths and hand over their section points; these rules group, match and label them, for any system.

**Identification.** Each path's final stretch is ``N`` section points ``p_i`` (one per forcing period;
a phase form's phase left out), in coordinates scaled by ``s_k`` (:func:`coordinate_scale`). A path
is

* *periodic* when :func:`stochgear.analysis.periodicity.classify` finds a period ``k``; its attractor is the
  set of its ``k`` distinct points, and two periodic paths share an attractor when their periods
  agree and the Hausdorff distance of their point sets (in the scaled max-norm) is at most
  ``periodic_tol``;
* a *cloud* otherwise (quasi-periodic or irregular: a torus, a chaotic set, or a path still
  transient); its features are the minimum, maximum and mean of every scaled coordinate over the
  stretch, and two clouds share an attractor when their features differ by at most ``cloud_tol``
  in every entry (the featurising idea of basin-fraction codes: the same chaotic set sampled twice
  has nearly the same extent and centre, two different sets do not);
* *diverged* when a sample is not finite (label ``-1``).

A cloud that fewer than ``min_paths`` paths reach is taken for paths still on their way (a start near
a basin boundary, a slow approach), not an attractor: its paths are *unsettled* (label ``-2``; a
longer transient settles them), as a clustering by density leaves its sparse points unassigned.

Groups whose features (box and mean over all their paths) then agree within ``periodic_tol`` (two
periodic groups) or ``cloud_tol`` (otherwise) are one attractor: a torus whose paths read as
period-k at some phases and quasi-periodic at others, or a slow spiral caught at several phases.
The groups are formed leader-first in path order and then numbered canonically (periodic before
clouds, by period, then by the mean of the response coordinate), so the labels do not depend on the
order of the paths.

**Matching** (:func:`match_attractors`) pairs the attractors of two parameter values by the
distance of their features with the assignment of least total distance; what is left over is born
or died, and an attractor whose features lie within the tolerance of one already matched has merged
into it.

**Occupation** (:func:`occupation`) labels each sample of a noisy path with the attractor whose core
it lies in, the set within ``radius`` (scaled) of the attractor's points (a cloud: of its box), and
keeps the last label between cores, so that a path wandering near a basin boundary does not count a
switch each time it crosses it (milestoning). :func:`residence_intervals` cuts the labelled paths into
stays, the last one of each path censored by the end of the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stochgear.analysis.periodicity import classify_many

DIVERGED = -1


UNSETTLED = -2


SCALE_FLOOR = 0.1  # a coordinate's scale is at least this fraction of the largest one


@dataclass(frozen=True)
class Attractor:
    """One attractor found among the paths.

    Attributes
    ----------
    kind : str
        ``"period-k"``, ``"quasi-periodic"`` or ``"irregular"`` (a cloud: the most common label of its paths).
    period : int
        ``k`` of a periodic attractor, 0 for a cloud.
    points : ndarray (n_points, d)
        A periodic attractor's ``k`` section points; a cloud's stretch from one of its paths.
    low, high, mean : ndarray (d,)
        Per coordinate, over the points of its paths' stretches: the box and the centre.
    paths : int
        Paths that reached it.
    """

    kind: str
    period: int
    points: np.ndarray
    low: np.ndarray
    high: np.ndarray
    mean: np.ndarray
    paths: int

    @property
    def is_cloud(self) -> bool:
        """Whether it is a cloud (quasi-periodic or irregular) rather than a periodic orbit.

        Returns
        -------
        bool
        """
        return self.period == 0

    def restricted(self, index) -> Attractor:
        """The attractor seen in some coordinates only.

        Parameters
        ----------
        index : array_like of int (m,)
            The coordinates kept.

        Returns
        -------
        Attractor
            With ``points`` (n_points, m) and ``low``, ``high``, ``mean`` (m,).
        """
        index = np.asarray(index, dtype=np.int64)
        return Attractor(
            kind=self.kind,
            period=self.period,
            points=self.points[:, index],
            low=self.low[index],
            high=self.high[index],
            mean=self.mean[index],
            paths=self.paths,
        )

    def features(self, scale: np.ndarray) -> np.ndarray:
        """The scaled ``(low, high, mean)`` of each coordinate.

        Parameters
        ----------
        scale : ndarray (d,)

        Returns
        -------
        ndarray (3 d,)
        """
        return np.concatenate([self.low, self.high, self.mean]) / np.tile(scale, 3)


def coordinate_scale(points: np.ndarray) -> np.ndarray:
    """The scale of each coordinate: its range over the finite points, at least ``SCALE_FLOOR`` of the largest.

    Parameters
    ----------
    points : ndarray (..., d)

    Returns
    -------
    ndarray (d,)
        Positive; all ones when every finite point is the same (or none is finite).
    """
    flat = points.reshape(-1, points.shape[-1])
    flat = flat[np.all(np.isfinite(flat), axis=1)]
    if flat.shape[0] == 0:
        return np.ones(points.shape[-1])
    span = flat.max(axis=0) - flat.min(axis=0)
    top = span.max()
    if top == 0.0:
        return np.ones(points.shape[-1])
    return np.maximum(span, SCALE_FLOOR * top)


def _hausdorff(a: np.ndarray, b: np.ndarray) -> float:
    """Hausdorff distance of two point sets (n, d), (m, d) in the max-norm."""
    d = np.max(np.abs(a[:, None, :] - b[None, :, :]), axis=-1)
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def _distinct(points: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` points of one period of a period-``k`` stretch, in a canonical order (by the first coordinate)."""
    one = points[-k:]
    return one[np.lexsort(one.T[::-1])]


def identify(
    points: np.ndarray,
    *,
    scale: np.ndarray | None = None,
    response: int = 0,
    periodic_tol: float = 1e-2,
    cloud_tol: float = 0.1,
    classify_tol: float = 1e-4,
    max_period: int = 32,
    min_paths: int = 3,
) -> tuple[np.ndarray, list[Attractor]]:
    """Group the final stretches of many paths into attractors and label each path.

    Parameters
    ----------
    points : ndarray (n_paths, N, d)
        Each path's last ``N`` section points (``N >= 2 max_period`` finds every period up to ``max_period``).
    scale : ndarray (d,) or None
        The coordinates' scales (default :func:`coordinate_scale` of ``points``).
    response : int
        The coordinate whose mean orders the attractors.
    periodic_tol : float
        Largest scaled Hausdorff distance of two periodic paths on one attractor.
    cloud_tol : float
        Largest scaled difference of two clouds' features on one attractor.
    classify_tol : float
        The periodicity tolerance (absolute, :func:`stochgear.analysis.periodicity.classify`).
    max_period : int
        Periods tried.
    min_paths : int
        Fewest paths of a cloud taken for an attractor.

    Returns
    -------
    labels : ndarray of int64 (n_paths,)
        The attractor of each path, ``-1`` for a diverged path, ``-2`` for an unsettled one.
    attractors : list of Attractor
        Numbered as the labels.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 3:
        raise ValueError(f"points must have shape (n_paths, N, d); got {points.shape}")
    scale = coordinate_scale(points) if scale is None else np.asarray(scale, dtype=float)
    kinds, periods = classify_many(points, tol=classify_tol, max_period=max_period)
    n = points.shape[0]
    group = np.full(n, DIVERGED, dtype=np.int64)
    leaders: list[tuple[int, np.ndarray]] = []  # (period, representative: scaled points or features)
    for j in range(n):
        if kinds[j] == "diverged":
            continue
        k = int(periods[j])
        z = points[j] / scale
        rep = _distinct(z, k) if k else _cloud_features(z)
        for g, (kg, lead) in enumerate(leaders):
            if kg != k:
                continue
            close = _hausdorff(rep, lead) <= periodic_tol if k else np.max(np.abs(rep - lead)) <= cloud_tol
            if close:
                group[j] = g
                break
        else:
            group[j] = len(leaders)
            leaders.append((k, rep))
    first = [_attractor(points, kinds, periods, group == g) for g in range(len(leaders))]
    group = _merge_close_groups(first, group, periodic_tol, cloud_tol, scale)
    found = [_attractor(points, kinds, periods, group == g) for g in range(int(group.max()) + 1)]
    kept = [g for g in range(len(found)) if not (found[g].is_cloud and found[g].paths < min_paths)]
    order = sorted(kept, key=lambda g: (found[g].is_cloud, found[g].period, found[g].mean[response]))
    relabel = np.full(len(found) + 1, UNSETTLED, dtype=np.int64)
    relabel[-1] = DIVERGED  # group -1
    relabel[np.array(order, dtype=np.int64)] = np.arange(len(order))
    return relabel[group], [found[g] for g in order]


def _merge_close_groups(groups: list, group, periodic_tol, cloud_tol, scale) -> np.ndarray:
    """Join groups whose features (box and mean over all their paths) agree: within ``periodic_tol`` for
    two periodic groups, ``cloud_tol`` otherwise (one torus whose paths read as period-k at some phases
    and quasi-periodic at others, a slow spiral caught at several phases). Returns the groups renumbered
    0, 1, ... in order of first appearance (``-1`` kept)."""
    n_groups = len(groups)
    if n_groups < 2:
        return group
    feats = [a.features(scale) for a in groups]
    periodic = [not a.is_cloud for a in groups]
    parent = list(range(n_groups))

    def root(g):  # numpydoc ignore=GL08
        while parent[g] != g:
            g = parent[g]
        return g

    for g in range(n_groups):
        for h in range(g + 1, n_groups):
            tol = periodic_tol if periodic[g] and periodic[h] else cloud_tol
            if np.max(np.abs(feats[g] - feats[h])) <= tol:
                parent[root(h)] = root(g)
    roots = np.array([root(g) for g in range(n_groups)] + [-1])
    merged = roots[group]  # group -1 indexes the appended -1
    _, first = np.unique(merged[merged >= 0], return_index=True)
    order = np.unique(merged[merged >= 0])[np.argsort(first)]
    renumber = {int(r): i for i, r in enumerate(order)}
    return np.array([renumber.get(int(m), -1) for m in merged], dtype=np.int64)


def _cloud_features(z: np.ndarray) -> np.ndarray:
    """``(min, max, mean)`` of each coordinate of a stretch (N, d)."""
    return np.concatenate([z.min(axis=0), z.max(axis=0), z.mean(axis=0)])


def _attractor(points: np.ndarray, kinds: np.ndarray, periods: np.ndarray, members: np.ndarray) -> Attractor:
    """The :class:`Attractor` of the member paths: the most common kind; a periodic one's points from its
    first path of that kind."""
    stretch = points[members]
    names, counts = np.unique(kinds[members], return_counts=True)
    kind = str(names[np.argmax(counts)])
    first = int(np.flatnonzero(members & (kinds == kind))[0])
    k = int(periods[first])
    return Attractor(
        kind=kind,
        period=k,
        points=_distinct(points[first], k) if k else points[first].copy(),
        low=stretch.min(axis=(0, 1)),
        high=stretch.max(axis=(0, 1)),
        mean=stretch.mean(axis=(0, 1)),
        paths=int(members.sum()),
    )


def match_attractors(
    before: list[Attractor], after: list[Attractor], scale: np.ndarray, tol: float
) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Pair the attractors of two neighbouring parameter values.

    The cost of a pair is the largest scaled difference of their features (:meth:`Attractor.features`);
    the assignment of least total cost is taken (``scipy.optimize.linear_sum_assignment``) and pairs
    costing more than ``tol`` are dropped.

    Parameters
    ----------
    before, after : list of Attractor
    scale : ndarray (d,)
    tol : float
        Largest cost of a pair.

    Returns
    -------
    match : ndarray of int64 (len(after),)
        The index in ``before`` of each attractor of ``after``, ``-1`` where none (born).
    merged : list of (int, int)
        ``(i, j)``: attractor ``i`` of ``before`` has no partner but lies within ``tol`` of attractor
        ``j`` of ``after``, which carries on another one (the two have merged).
    """
    from scipy.optimize import linear_sum_assignment

    match = np.full(len(after), -1, dtype=np.int64)
    if not before or not after:
        return match, []
    fa = np.array([a.features(scale) for a in before])
    fb = np.array([b.features(scale) for b in after])
    cost = np.max(np.abs(fa[:, None, :] - fb[None, :, :]), axis=-1)
    rows, cols = linear_sum_assignment(cost)
    for i, j in zip(rows, cols):
        if cost[i, j] <= tol:
            match[j] = i
    left = sorted(set(range(len(before))) - set(match[match >= 0].tolist()))
    merged = [(i, int(np.argmin(cost[i]))) for i in left if cost[i].min() <= tol]
    return match, merged


def match_orbits(attractors: list[Attractor], orbits: list[np.ndarray], scale: np.ndarray, tol: float) -> np.ndarray:
    """Which known periodic orbit (found by continuation, say) each periodic attractor is.

    Parameters
    ----------
    attractors : list of Attractor
    orbits : list of ndarray (k_i, d)
        The orbits' section points.
    scale : ndarray (d,)
    tol : float
        Largest scaled Hausdorff distance of a match.

    Returns
    -------
    ndarray of int64 (len(attractors),)
        The orbit's index, ``-1`` for a cloud or an attractor no orbit matches.
    """
    out = np.full(len(attractors), -1, dtype=np.int64)
    for a, att in enumerate(attractors):
        if att.is_cloud:
            continue
        dist = [
            _hausdorff(att.points / scale, np.asarray(o, dtype=float) / scale) if len(o) == att.period else np.inf
            for o in orbits
        ]
        if dist and min(dist) <= tol:
            out[a] = int(np.argmin(dist))
    return out


def core_distance(points: np.ndarray, attractor: Attractor, scale: np.ndarray) -> np.ndarray:
    """Scaled max-norm distance of points to an attractor: to its nearest point, or a cloud's box.

    Parameters
    ----------
    points : ndarray (..., d)
    attractor : Attractor
    scale : ndarray (d,)

    Returns
    -------
    ndarray (...)
    """
    z = points / scale
    if attractor.is_cloud:
        below = attractor.low / scale - z
        above = z - attractor.high / scale
        return np.max(np.maximum(np.maximum(below, above), 0.0), axis=-1)
    q = attractor.points / scale
    return np.min(np.max(np.abs(z[..., None, :] - q), axis=-1), axis=-1)


def occupation(points: np.ndarray, attractors: list[Attractor], scale: np.ndarray, radius: float) -> np.ndarray:
    """The attractor each sample of each path is on, by cores and milestones.

    A sample within ``radius`` of an attractor's core distance (:func:`core_distance`; the nearest
    when several) takes that attractor's label; a sample in no core keeps the path's last label;
    a path that has not yet entered a core is ``-1`` (and a non-finite sample ends it: ``-1`` from there).

    Parameters
    ----------
    points : ndarray (n_paths, n_samples, d)
    attractors : list of Attractor
    scale : ndarray (d,)
    radius : float
        The cores' scaled radius.

    Returns
    -------
    ndarray of int64 (n_paths, n_samples)
    """
    dist = np.stack([core_distance(points, a, scale) for a in attractors], axis=-1)
    inside = np.where(np.min(dist, axis=-1) <= radius, np.argmin(dist, axis=-1), -1)
    # carry the last core forward: the index of the last sample in a core, at or before each sample
    idx = np.where(inside >= 0, np.arange(inside.shape[1]), -1)
    last = np.maximum.accumulate(idx, axis=1)
    labels = np.where(last >= 0, np.take_along_axis(inside, np.maximum(last, 0), axis=1), -1)
    bad = np.maximum.accumulate(~np.all(np.isfinite(points), axis=-1), axis=1)
    return np.where(bad, -1, labels)


@dataclass(frozen=True)
class Stays:
    """The stays of labelled paths on their attractors.

    Attributes
    ----------
    path : ndarray of int64 (n,)
        The path of each stay.
    attractor : ndarray of int64 (n,)
        Where it stayed.
    duration : ndarray (n,)
        How long, in samples times the interval.
    censored : ndarray of bool (n,)
        The stay was still going on at the end of the run (or when the path diverged).
    ended_on : ndarray of int64 (n,)
        The attractor it left for, ``-1`` when censored.
    """

    path: np.ndarray
    attractor: np.ndarray
    duration: np.ndarray
    censored: np.ndarray
    ended_on: np.ndarray


def residence_intervals(labels: np.ndarray, interval: float) -> Stays:
    """Cut labelled paths into stays: from entering an attractor's core to entering another's.

    Parameters
    ----------
    labels : ndarray of int (n_paths, n_samples)
        :func:`occupation`'s labels, sample ``i`` at time ``i * interval``.
    interval : float
        The time between samples.

    Returns
    -------
    Stays
        A path's first stay starts at its first labelled sample; its last stay, and a stay cut by
        divergence, is censored.
    """
    n_paths, n = labels.shape
    out = {k: [] for k in ("path", "attractor", "duration", "censored", "ended_on")}
    for j in range(n_paths):
        row = labels[j]
        change = np.flatnonzero(row[1:] != row[:-1]) + 1
        starts = np.concatenate([[0], change])
        ends = np.concatenate([change, [n]])
        for s, e in zip(starts, ends):
            a = int(row[s])
            if a < 0:
                continue
            nxt = int(row[e]) if e < n else -1
            out["path"].append(j)
            out["attractor"].append(a)
            out["duration"].append((e - s) * interval)
            out["censored"].append(nxt < 0)
            out["ended_on"].append(nxt)
    return Stays(
        path=np.array(out["path"], dtype=np.int64),
        attractor=np.array(out["attractor"], dtype=np.int64),
        duration=np.array(out["duration"], dtype=float),
        censored=np.array(out["censored"], dtype=bool),
        ended_on=np.array(out["ended_on"], dtype=np.int64),
    )


def attractor_variables(
    attractors: list[Attractor], state_names, lead: tuple = (), n_points: int | None = None
) -> dict:
    """The attractors as Dataset variables along an ``attractor`` dimension.

    Parameters
    ----------
    attractors : list of Attractor, or a list of such lists (one per entry of ``lead``), ``None`` where absent
        One list: the variables have the ``attractor`` dimension first; a list of lists (cases): the case
        dimension ``lead[0]`` first, and attractor ``i`` of each case is global attractor ``i``.
    state_names : sequence of str (d,)
    lead : tuple of str
        ``()`` or ``(case_name,)``.
    n_points : int or None
        Length of the ``point`` dimension (default: the most points of any attractor).

    Returns
    -------
    dict
        ``attractor_points`` (..., attractor, point, state), NaN-padded; ``attractor_low``,
        ``attractor_high``, ``attractor_mean`` (..., attractor, state); ``attractor_paths`` (..., attractor).
    """
    rows = [attractors] if not lead else attractors
    n_att = max((len(r) for r in rows), default=0)
    d = len(state_names)
    every = [a for r in rows for a in r if a is not None]
    n_points = max((a.points.shape[0] for a in every), default=1) if n_points is None else n_points
    pts = np.full((len(rows), n_att, n_points, d), np.nan)
    box = {k: np.full((len(rows), n_att, d), np.nan) for k in ("low", "high", "mean")}
    paths = np.zeros((len(rows), n_att), dtype=np.int64)
    for c, row in enumerate(rows):
        for i, a in enumerate(row):
            if a is None:
                continue
            pts[c, i, : a.points.shape[0]] = a.points[:n_points]
            for k in box:
                box[k][c, i] = getattr(a, k)
            paths[c, i] = a.paths
    cut = (lambda v: v[0]) if not lead else (lambda v: v)
    dims = tuple(lead) + ("attractor",)
    return {
        "attractor_points": (dims + ("point", "state"), cut(pts), {"long_name": "section points of the attractor"}),
        "attractor_low": (dims + ("state",), cut(box["low"]), {"long_name": "lowest value on the attractor"}),
        "attractor_high": (dims + ("state",), cut(box["high"]), {"long_name": "highest value on the attractor"}),
        "attractor_mean": (dims + ("state",), cut(box["mean"]), {"long_name": "mean value on the attractor"}),
        "attractor_paths": (dims, cut(paths), {"long_name": "paths that reached the attractor"}),
    }


def attractors_from_dataset(ds) -> tuple[list[Attractor], np.ndarray, np.ndarray]:
    """The attractors a basin Dataset holds (one case: select it first), to follow under noise.

    Parameters
    ----------
    ds : xarray.Dataset
        With ``attractor_points``, ``attractor_low/high/mean``, ``attractor_paths``, ``kind``,
        ``period`` and the coordinate ``scale`` (state), without a case dimension.

    Returns
    -------
    attractors : list of Attractor
        Those present (a case of a fraction continuation lacks some).
    ids : ndarray of int64
        Their ``attractor`` coordinate values.
    scale : ndarray (d,)
    """
    if ds["attractor_low"].ndim != 2:
        raise ValueError(
            "attractors must be the Dataset of one case (select it: ds.sel(eps=...)); "
            f"got attractor_low with dimensions {ds['attractor_low'].dims}"
        )
    out, ids = [], []
    for i, att in enumerate(ds["attractor"].values):
        low = ds["attractor_low"].values[i]
        if not np.all(np.isfinite(low)):
            continue
        k = int(ds["period"].values[i])
        pts = ds["attractor_points"].values[i]
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        out.append(
            Attractor(
                kind=str(ds["kind"].values[i]),
                period=k,
                points=pts[:k] if k else pts,
                low=low,
                high=ds["attractor_high"].values[i],
                mean=ds["attractor_mean"].values[i],
                paths=int(ds["attractor_paths"].values[i]),
            )
        )
        ids.append(int(att))
    return out, np.array(ids, dtype=np.int64), ds["scale"].values
