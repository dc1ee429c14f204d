r"""Basins of attraction on a grid, basin fractions from random starts, and their continuation across a parameter.

For the gear or any system. Every start is one path of the engine: a :class:`~stochgear.core.problem.Problem`
of one case whose ``n`` realisations are the starts (no noise: they differ only in their initial
state), run for ``transient + record`` forcing periods in chunks (here, or on a Dask cluster: the
same bits). The last ``record`` section points of each path go to
:func:`stochgear.analysis.attractors.identify`, which finds the attractors and labels the paths.

* :func:`basins`: starts on a grid of two state coordinates (the others at a given state): the
  label of each cell.
* :func:`basin_fractions`: starts drawn from a given law; at each value of the parameter the fraction
  ``f_a = n_a / n`` of starts that reach attractor ``a`` (its basin stability) with its Wilson interval,
  and the attractors of neighbouring values matched (:func:`stochgear.analysis.attractors.match_attractors`),
  so that each keeps one identity across the parameter: where it is born, where it dies, into which
  it merges. The same starts serve every value (common random numbers), so the fractions' changes
  are the dynamics', not the draws'.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import xarray as xr

from solvers.checks import check_int, check_real
from stochgear.analysis.attractors import (
    DIVERGED,
    UNSETTLED,
    attractor_variables,
    coordinate_scale,
    identify,
    match_attractors,
)
from stochgear.analysis.statistics import binomial_interval
from stochgear.core.execution import ProgressBar, map_chunks, section_points
from stochgear.core.manifest import stamp
from stochgear.core.model import state_index
from stochgear.core.problem import Problem, build_problem
from stochgear.core.registry import analysis
from stochgear.core.run import Run, as_run

CHUNK = 8192  # starts per engine call: bounds the section record's memory (chunk x record x dim doubles)


@dataclass(frozen=True)
class Settle:
    """How long each start runs and how its final stretch is grouped into attractors (checked once).

    Attributes
    ----------
    transient : int
        Forcing periods before the final stretch.
    record : int
        Section points in the final stretch (>= 4).
    periodic_tol, cloud_tol : float
        :func:`stochgear.analysis.attractors.identify`'s tolerances (scaled by the coordinates' ranges).
    max_period : int or None
        Periods the classification tries, at most ``record // 2`` (``None``: 16, or ``record // 2`` if less).
    min_paths : int
        Fewest paths of a cloud taken for an attractor (fewer: unsettled, label ``-2``).
    chunk : int
        Starts per engine call (memory: chunk x record x dim doubles).
    """

    transient: int = 300
    record: int = 64
    periodic_tol: float = 1e-2
    cloud_tol: float = 0.1
    max_period: int | None = None
    min_paths: int = 3
    chunk: int = CHUNK

    def __post_init__(self):
        record = check_int(self.record, "record", 4)
        checked = {
            "transient": check_int(self.transient, "transient", 0),
            "record": record,
            "periodic_tol": check_real(self.periodic_tol, "periodic_tol", low=0.0, low_open=True),
            "cloud_tol": check_real(self.cloud_tol, "cloud_tol", low=0.0, low_open=True),
            "min_paths": check_int(self.min_paths, "min_paths", 1),
            "chunk": check_int(self.chunk, "chunk", 1),
        }
        if self.max_period is not None:
            checked["max_period"] = check_int(self.max_period, "max_period", 1, record // 2)
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def replace(self, **changes) -> Settle:
        """A copy with some fields changed (checked again).

        Parameters
        ----------
        **changes
            Fields of :class:`Settle` and their new values.

        Returns
        -------
        Settle
        """
        return dataclasses.replace(self, **changes)

    @property
    def periods_tried(self) -> int:
        """The periods the classification tries: ``max_period``, or 16 (``record // 2`` if less).

        Returns
        -------
        int
        """
        return min(16, self.record // 2) if self.max_period is None else self.max_period

    def to_dict(self) -> dict:
        """The settings, for a manifest.

        Returns
        -------
        dict
        """
        return dict(
            transient=self.transient,
            record=self.record,
            periodic_tol=self.periodic_tol,
            cloud_tol=self.cloud_tol,
            max_period=self.periods_tried,
            min_paths=self.min_paths,
        )

    def identify(self, points: np.ndarray, scale: np.ndarray, response: int) -> tuple[np.ndarray, list]:
        """:func:`stochgear.analysis.attractors.identify` with these settings.

        Parameters
        ----------
        points : ndarray (n, record, d)
        scale : ndarray (d,)
        response : int

        Returns
        -------
        labels : ndarray of int64 (n,)
        attractors : list of Attractor
        """
        return identify(
            points,
            scale=scale,
            response=response,
            periodic_tol=self.periodic_tol,
            cloud_tol=self.cloud_tol,
            max_period=self.periods_tried,
            min_paths=self.min_paths,
        )


def _settle(problem: Problem, starts: np.ndarray, settle: Settle, client, bar) -> tuple[np.ndarray, np.ndarray]:
    """Every start (dim, n) run to its final stretch, in chunks: ``(n, record, d)`` points and ``(n,)`` status."""
    jobs, at = [], 0
    for piece in problem.realisation_chunks(settle.chunk):
        jobs.append((piece, settle.transient + 1, settle.record, starts[:, at : at + piece.realisations]))
        at += piece.realisations
    done = None if bar is None else (lambda job: bar.update(job[0].realisations))
    results = map_chunks(section_points, jobs, client, done)
    return np.concatenate([r[0] for r in results]), np.concatenate([r[1] for r in results])


def _one_case_problem(system, value, run: Run, n: int, parameter) -> Problem:
    """The problem of ``n`` deterministic starts at one parameter value (the run's realisations are the starts)."""
    if run.noise.is_random:
        raise ValueError(
            "basins and basin fractions are deterministic: the run's noise must be None (see stochgear.switching)"
        )
    if run.realisations != 1 or run.first_realisation != 0:
        raise ValueError("the run's realisations are set by the number of starts here; leave them at 1 and 0")
    values = None if value is None else [value]
    return build_problem(system, values, run.replace(realisations=n), parameter=parameter)


def _checked_settle(settle) -> Settle:
    """``settle`` checked to be a :class:`Settle`."""
    if not isinstance(settle, Settle):
        raise ValueError(f"settle must be a stochgear.analysis.basin.Settle; got {type(settle).__name__}")
    return settle


# the flat keywords of the earlier signatures that fold into a Settle
SETTLE_KEYWORDS = {
    name: name for name in ("transient", "record", "periodic_tol", "cloud_tol", "max_period", "min_paths", "chunk")
}


def _replay_grid(inputs: dict) -> dict:
    """A manifest's inputs as :func:`basins` takes them: the grid's axes as tuples, the run's realisations
    (the grid's starts) left to the grid."""
    return inputs | {"x": tuple(inputs["x"]), "y": tuple(inputs["y"]), "realisations": 1}


def _replay_fractions(inputs: dict) -> dict:
    """A manifest's inputs as :func:`basin_fractions` takes them: the box of starts as a dict."""
    return inputs | {"starts": dict(inputs["starts"])}


def _coordinate_values(problem: Problem, axis, name: str) -> tuple[int, np.ndarray]:
    """A grid axis ``(coordinate, values)``: the state index and the values, checked."""
    if not (isinstance(axis, tuple) and len(axis) == 2):
        raise ValueError(f"{name} must be (coordinate, values), a state name or index and a 1-D array; got {axis!r}")
    k = state_index(problem.system, axis[0], name)
    values = np.asarray(axis[1], dtype=float)
    if values.ndim != 1 or values.size < 2 or not np.all(np.isfinite(values)):
        raise ValueError(f"{name}'s values must be a finite 1-D array of at least 2; got shape {values.shape}")
    return k, values


def _base_state(problem: Problem, at) -> np.ndarray:
    """The state the coordinates not on the grid (or not drawn) keep: ``at``, or the problem's ``x0``."""
    if at is None:
        return problem.x0[:, 0].copy()
    at = np.asarray(at, dtype=float)
    if at.shape != (problem.system.dim,) or not np.all(np.isfinite(at)):
        raise ValueError(f"at must be a finite state of shape ({problem.system.dim},); got {at.shape}")
    return at


def _identified_variables(attractors, state_names, case_dims=()) -> dict:
    """The attractor variables with their kind and period."""
    rows = [attractors] if not case_dims else attractors
    first = {}
    for row in rows:
        for i, a in enumerate(row):
            if a is not None and i not in first:
                first[i] = a
    n = max((len(r) for r in rows), default=0)
    return {
        "kind": (
            ("attractor",),
            np.array([first[i].kind for i in range(n)], dtype=str),
            {"long_name": "attractor kind"},
        ),
        "period": (("attractor",), np.array([first[i].period for i in range(n)]), {"long_name": "period (0: a cloud)"}),
        **attractor_variables(attractors, state_names, tuple(case_dims)),
    }


@analysis("basins", replay=_replay_grid, groups={"settle": (Settle, SETTLE_KEYWORDS)})
def basins(
    system,
    value=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    x,
    y,
    at=None,
    settle: Settle = Settle(),
    confidence: float = 0.95,
) -> xr.Dataset:
    """The basins of attraction on a grid of two state coordinates.

    Each grid point ``(x_i, y_j)`` (the other coordinates at ``at``) starts one path at ``t = 0``;
    after ``transient`` periods its last ``record`` section points say which attractor it reached
    (:func:`stochgear.analysis.attractors.identify`).

    Parameters
    ----------
    system, value, run, parameter
        The model (a :class:`stochgear.Model`, or the gear: :class:`stochgear.Gear` or a ``GearParams``), its
        case, the :class:`stochgear.Run` and the swept parameter (:func:`stochgear.core.problem.build_problem`).
    x, y : (coordinate, values)
        The grid's axes: a state name or index and its values (nx,), (ny,).
    at : array_like (dim,) or None
        The other coordinates (default: the problem's initial state; the gear: the static equilibrium).
    settle : Settle
        How long each start runs and how its final stretch is grouped into attractors.
    confidence : float
        Level of the fractions' Wilson intervals.

    Returns
    -------
    xarray.Dataset
        ``basin`` (y, x): the attractor of each start (``-1``: diverged, ``-2``: unsettled), dims named after the two
        coordinates; per ``attractor``: ``kind``, ``period``, ``fraction`` of the grid with
        ``fraction_ci_low``/``_high``, ``attractor_points`` (attractor, point, state),
        ``attractor_low``/``_high``/``_mean`` (attractor, state), ``attractor_paths``; ``scale`` (state)
        the identification's scales; ``diverged``, ``unsettled``: the fractions of such starts.
    """
    settle = _checked_settle(settle)
    confidence = check_real(confidence, "confidence", low=0.0, high=1.0, low_open=True, high_open=True)
    value = None if value is None else check_real(value, "value")
    run = as_run(run)
    probe = _one_case_problem(system, value, run, 1, parameter)
    kx, xs = _coordinate_values(probe, x, "x")
    ky, ys = _coordinate_values(probe, y, "y")
    if kx == ky:
        raise ValueError(f"x and y must be two different coordinates; both are {probe.system.state_names[kx]!r}")
    base = _base_state(probe, at)
    n = xs.size * ys.size
    problem = _one_case_problem(system, value, run, n, parameter)
    starts = np.repeat(base[:, None], n, axis=1)
    gx, gy = np.meshgrid(xs, ys)  # (ny, nx): row-major over y then x
    starts[kx], starts[ky] = gx.ravel(), gy.ravel()
    bar = ProgressBar.open(run.progress, n, "basins", client=run.client)
    points, status = _settle(problem, starts, settle, run.client, bar)
    if bar is not None:
        bar.close()
    scale = coordinate_scale(points)
    labels, attractors = settle.identify(points, scale, _reduced_index(problem, problem.response))
    counts = np.array([np.count_nonzero(labels == a) for a in range(len(attractors))], dtype=np.int64)
    low, high = binomial_interval(counts, np.full(counts.shape, n), confidence)
    names = _reduced_names(problem)
    xname, yname = problem.system.state_names[kx], problem.system.state_names[ky]
    return stamp(
        xr.Dataset(
            {
                "basin": (
                    (yname, xname),
                    labels.reshape(ys.size, xs.size),
                    {"long_name": "attractor reached (-1: diverged)"},
                ),
                "fraction": (("attractor",), counts / n, {"long_name": "fraction of the grid in the basin"}),
                "fraction_ci_low": (("attractor",), low, {"long_name": f"{confidence:.0%} Wilson interval, low"}),
                "fraction_ci_high": (("attractor",), high, {"long_name": f"{confidence:.0%} Wilson interval, high"}),
                "diverged": ((), np.mean(labels == DIVERGED), {"long_name": "fraction of starts diverged"}),
                "unsettled": ((), np.mean(labels == UNSETTLED), {"long_name": "fraction of starts unsettled"}),
                "status": ((yname, xname), status.reshape(ys.size, xs.size), {"long_name": "engine status code"}),
                **_identified_variables(attractors, names),
            },
            coords={
                xname: (xname, xs, {"long_name": f"initial {xname}"}),
                yname: (yname, ys, {"long_name": f"initial {yname}"}),
                "attractor": ("attractor", np.arange(len(attractors))),
                "state": ("state", names),
                "scale": ("state", scale, {"long_name": "identification scale of each coordinate"}),
            },
            attrs={
                **problem.attrs(
                    "basins",
                    "basins of attraction",
                    x=[xname, xs],
                    y=[yname, ys],
                    at=base,
                    confidence=confidence,
                    **settle.to_dict(),
                ),
                "case_name": problem.case_name,
                "case_value": float(problem.cases[0]),
                "x_coordinate": xname,
                "y_coordinate": yname,
            },
        )
    )


def _reduced_names(problem: Problem) -> list[str]:
    """The state names without a phase form's phase (the coordinates of the section points)."""
    return [str(n) for n in problem.without_phase(np.array(problem.system.state_names))]


def _reduced_index(problem: Problem, k: int) -> int:
    """State index ``k`` among the coordinates without a phase form's phase."""
    return _reduced_names(problem).index(problem.system.state_names[k])


def uniform_starts(box: dict) -> Callable:
    """A start law: each named coordinate uniform on its interval, the others at the base state.

    The coordinates are drawn in the order of the state (``x9`` before ``x10``), whatever the order of ``box``:
    a manifest stores the box with its keys sorted, and the same box gives the same starts.

    Parameters
    ----------
    box : dict
        ``{coordinate: (low, high)}``, coordinates by state name or index.

    Returns
    -------
    callable
        ``law(rng, n, base, system) -> (dim, n)``, what :func:`basin_fractions` takes as ``starts``.
    """
    if not isinstance(box, dict) or not box:
        raise ValueError(f"starts as a box must be a non-empty dict {{coordinate: (low, high)}}; got {box!r}")
    for key, bounds in box.items():
        ok = isinstance(bounds, (tuple, list)) and len(bounds) == 2 and np.all(np.isfinite(bounds))
        if not ok or not bounds[0] < bounds[1]:
            raise ValueError(f"starts[{key!r}] must be (low, high) with low < high; got {bounds!r}")

    def law(rng, n, base, system):  # numpydoc ignore=GL08
        out = np.repeat(base[:, None], n, axis=1)
        rows = sorted((state_index(system, key, "starts"), bounds) for key, bounds in box.items())
        for row, (lo, hi) in rows:  # in state order: the draws do not depend on the order the box is written in
            out[row] = rng.uniform(lo, hi, n)
        return out

    law.box = dict(box)
    return law


@analysis("basin_fractions", replay=_replay_fractions, groups={"settle": (Settle, SETTLE_KEYWORDS)})
def basin_fractions(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    starts,
    samples: int = 1000,
    at=None,
    settle: Settle = Settle(),
    match_tol: float = 0.25,
    confidence: float = 0.95,
) -> xr.Dataset:
    """Basin fractions from random starts, continued across the parameter with the attractors matched.

    At every value ``eps_c`` the same ``samples`` starts (drawn once from ``starts`` with the run's
    seed) are run and identified; the fraction reaching attractor ``a`` is ``f = n_a / samples`` with
    its Wilson interval. Attractors of neighbouring values are matched by their features
    (:func:`stochgear.analysis.attractors.match_attractors`, within ``match_tol``, on one scale for all
    values), so the ``attractor`` dimension is one identity across ``eps``: NaN fractions where it
    does not exist, ``born`` / ``died`` where it appears and disappears, ``merged_into`` when it
    ends inside another.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept parameter: :func:`~stochgear.core.problem.build_problem`.
    starts : dict or callable
        ``{coordinate: (low, high)}`` (uniform, :func:`uniform_starts`), or ``law(rng, n, base, system)``
        returning ``(dim, n)`` initial states from a ``numpy.random.Generator``.
    samples : int
        Starts at each value.
    at : array_like (dim,) or None
        The base state of the coordinates a law does not draw.
    settle : Settle
        How long each start runs and how its final stretch is grouped into attractors.
    match_tol : float
        Largest scaled feature distance of two attractors of neighbouring values matched as one.
    confidence : float
        Level of the fractions' Wilson intervals.

    Returns
    -------
    xarray.Dataset
        ``fraction``, ``fraction_ci_low``, ``fraction_ci_high`` (case, attractor), NaN where the
        attractor is absent; ``diverged``, ``unsettled`` (case); ``kind``, ``period`` (attractor, where first seen);
        ``attractor_points`` (case, attractor, point, state), ``attractor_low/high/mean``
        (case, attractor, state), ``attractor_paths``; ``born``, ``died`` (attractor): the first value
        it is seen at and the first value after its last (NaN: at the ends); ``merged_into``
        (attractor): ``-1`` or the attractor it merged into; ``scale`` (state).
    """
    settle = _checked_settle(settle)
    samples = check_int(samples, "samples", 1)
    match_tol = check_real(match_tol, "match_tol", low=0.0, low_open=True)
    confidence = check_real(confidence, "confidence", low=0.0, high=1.0, low_open=True, high_open=True)
    law = uniform_starts(starts) if isinstance(starts, dict) else starts
    if not callable(law):
        raise ValueError(f"starts must be a dict {{coordinate: (low, high)}} or a callable law; got {starts!r}")
    run = as_run(run)
    probe = build_problem(system, values, run.replace(noise=None), parameter=parameter)
    given, values = values, probe.cases
    base = _base_state(probe, at)
    rng = np.random.default_rng(probe.seed)
    x0 = np.asarray(law(rng, samples, base, probe.system), dtype=float)
    if x0.shape != (probe.system.dim, samples) or not np.all(np.isfinite(x0)):
        raise ValueError(f"starts must give finite states of shape ({probe.system.dim}, {samples}); got {x0.shape}")
    bar = ProgressBar.open(run.progress, samples * values.size, "basin fractions", client=run.client)
    finals = []
    for value in values:
        problem = _one_case_problem(system, None if given is None else float(value), run, samples, parameter)
        finals.append(_settle(problem, x0, settle, run.client, bar))
    if bar is not None:
        bar.close()
    scale = coordinate_scale(np.concatenate([f[0] for f in finals]))
    response = _reduced_index(probe, probe.response)
    per_case = [settle.identify(f[0], scale, response) for f in finals]
    ids, merged_into = _continue_identities([p[1] for p in per_case], scale, match_tol)
    n_global = max((int(i.max()) + 1 for i in ids if i.size), default=0)
    table = [[None] * n_global for _ in values]
    counts = np.zeros((values.size, n_global), dtype=np.int64)
    present = np.zeros((values.size, n_global), dtype=bool)
    for c, ((labels, atts), gid) in enumerate(zip(per_case, ids)):
        for local, g in enumerate(gid):
            table[c][g] = atts[local]
            counts[c, g] = np.count_nonzero(labels == local)
            present[c, g] = True
    low, high = binomial_interval(counts, np.full(counts.shape, samples), confidence)
    fraction = np.where(present, counts / samples, np.nan)
    born, died = _lifetimes(present, values)
    case = probe.case_name
    names = _reduced_names(probe)
    diverged = np.array([np.count_nonzero(p[0] == DIVERGED) / samples for p in per_case])
    unsettled = np.array([np.count_nonzero(p[0] == UNSETTLED) / samples for p in per_case])
    return stamp(
        xr.Dataset(
            {
                "fraction": ((case, "attractor"), fraction, {"long_name": "fraction of starts reaching the attractor"}),
                "fraction_ci_low": (
                    (case, "attractor"),
                    np.where(present, low, np.nan),
                    {"long_name": f"{confidence:.0%} Wilson interval, low"},
                ),
                "fraction_ci_high": (
                    (case, "attractor"),
                    np.where(present, high, np.nan),
                    {"long_name": f"{confidence:.0%} Wilson interval, high"},
                ),
                "diverged": ((case,), diverged, {"long_name": "fraction of starts diverged"}),
                "unsettled": ((case,), unsettled, {"long_name": "fraction of starts unsettled (a longer transient)"}),
                "born": (("attractor",), born, {"long_name": f"first {case} it is found at (NaN: the first value)"}),
                "died": (("attractor",), died, {"long_name": f"first {case} after its last (NaN: lives to the end)"}),
                "merged_into": (("attractor",), merged_into, {"long_name": "attractor it merged into (-1: none)"}),
                **_identified_variables(table, names, (case,)),
            },
            coords={
                case: (case, values, probe.case_attrs),
                "attractor": ("attractor", np.arange(n_global)),
                "state": ("state", names),
                "scale": ("state", scale, {"long_name": "identification scale of each coordinate"}),
            },
            attrs={
                **probe.attrs(
                    "basin_fractions",
                    "basin fractions",
                    samples=samples,
                    starts=getattr(law, "box", repr(law)),
                    at=base,
                    match_tol=match_tol,
                    confidence=confidence,
                    **settle.to_dict(),
                ),
                "case_name": case,
                "samples": samples,
            },
        )
    )


def _continue_identities(per_case: list, scale: np.ndarray, tol: float) -> tuple[list[np.ndarray], np.ndarray]:
    """Global identities of each case's attractors (matched to the previous case's, new ones numbered on),
    and for each identity the one it merged into (``-1``: none)."""
    ids, merges, next_id = [], [], 0
    for c, atts in enumerate(per_case):
        gid = np.full(len(atts), -1, dtype=np.int64)
        joins = []
        if c > 0:
            match, joins = match_attractors(per_case[c - 1], atts, scale, tol)
            gid[match >= 0] = ids[c - 1][match[match >= 0]]
        for j in np.flatnonzero(gid < 0):
            gid[j], next_id = next_id, next_id + 1
        merges += [(int(ids[c - 1][i]), int(gid[j])) for i, j in joins]
        ids.append(gid)
    merged_into = np.full(next_id, -1, dtype=np.int64)
    for old, into in merges:
        merged_into[old] = into
    return ids, merged_into


def _lifetimes(present: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``born``: the first value an attractor is present at (NaN at the first value); ``died``: the first value
    after its last presence (NaN when present at the last)."""
    n, k = present.shape
    born, died = np.full(k, np.nan), np.full(k, np.nan)
    for a in range(k):
        where = np.flatnonzero(present[:, a])
        if where.size == 0:
            continue
        if where[0] > 0:
            born[a] = values[where[0]]
        if where[-1] < n - 1:
            died[a] = values[where[-1] + 1]
    return born, died
