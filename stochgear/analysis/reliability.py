r"""Crossing rates of levels, counted in the engine and predicted by Rice's formula, and the reliability
``R(t) = exp(-nu t)`` beside the measured survival.

:func:`crossing_rate` runs each (case, realisation) path once. Inside the kernel it counts the crossings of the
levels (:class:`solvers.Crossings`), streams the moments of the coordinate ``x`` and its derivative ``v``
(:class:`solvers.Moments`) and their joint histogram (:class:`solvers.Histogram`). Nothing of the path is stored.
From these it gives three rates per level ``a``:

* counted: crossings per unit time, the mean over the realisations with a t-interval;
* Rice, Gaussian: :math:`\nu(a) = \frac{1}{2\pi}\sqrt{m_2/m_0}\exp(-(a-\mu)^2 / 2 m_0)` from the measured mean
  ``mu`` and variances ``m0`` of ``x`` and ``m2`` of ``v``;
* Rice, joint density: :math:`\nu^+(a) = \int_0^\infty v\,p(a, v)\,dv` from the streamed joint density, which holds
  for a non-Gaussian process too (:func:`stochgear.analysis.statistics.rice_rate_from_joint`).

Rice's formula is a rate of a stationary process. Its reliability ``exp(-nu t)`` treats the crossings as a
Poisson stream. Crossings that come in clusters (one per forcing period while an orbit grazes the level) break
that, and then ``exp(-nu t)`` falls much faster than the measured survival. The first crossing of each path after
the transient is its first passage. Its survival and the constant-hazard rate fitted to it, counting the
censored paths, are what the predictions are compared with.

For the gear the teeth separate when ``x9`` crosses the half-backlash ``b`` downwards:
``crossing_rate(params, eps, run, direction="down")`` uses the gear's contact level and ``x10``.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import xarray as xr

import solvers
from solvers.checks import check_int
from stochgear.analysis import statistics as st
from stochgear.core.execution import ProgressBar
from stochgear.core.manifest import stamp
from stochgear.core.model import state_index
from stochgear.core.problem import Problem, build_problem
from stochgear.core.registry import analysis
from stochgear.core.run import AVERAGING_KEYWORDS, Averaging, Run, as_averaging, as_run
from stochgear.core.status import status_variable, warn_diverged_before

PILOT_PERIODS = 20
DIRECTIONS = ("up", "down")


def _levels(levels, problem: Problem) -> np.ndarray:
    """The levels as a finite 1-D array; ``None`` is the model's contact level."""
    if levels is None:
        level = problem.source.contact_level
        if level is None:
            raise ValueError(f"levels is required: {problem.model} has no contact level of its own (the gear's is b)")
        levels = [level]
    a = np.atleast_1d(np.asarray(levels, dtype=float))
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise ValueError(f"levels must be one or more finite numbers; got {levels!r}")
    return a


def _velocity(problem: Problem, k: int, velocity) -> int:
    """The state that is the time derivative of coordinate ``k``, checked at the initial states and at states moved
    off them (a state at rest would pass any pair): ``a_k(x) = x_v``."""
    if velocity is None:
        pair = problem.source.observed(problem.system, problem.response)[1]
        names = problem.system.state_names
        if not pair or pair[0] != names[k]:
            raise ValueError(
                f"velocity is required: name the state that is d{names[k]}/dt (the gear's response has its own)"
            )
        velocity = pair[1]
    v = state_index(problem.system, velocity, "velocity")
    P, _ = problem.path_parameters()
    x0 = np.repeat(problem.x0, problem.realisations, axis=1)
    moved = x0 + 0.5 * (1.0 + np.abs(x0)) * np.cos(np.arange(x0.shape[0]) + 1.0)[:, None]  # off a rest state
    for x in (x0, moved):
        drift = problem.system.evaluate_drift(0.0, x, P, problem.constants)
        if not np.allclose(drift[k], x[v], rtol=1e-9, atol=1e-12):
            raise ValueError(
                f"velocity={velocity!r} is not the time derivative of {problem.system.state_names[k]}: "
                "the drift of one differs from the other state at the initial states, or near them"
            )
    return v


def _pilot_ranges(problem: Problem, quantities: tuple, start: float, crossings: solvers.Crossings) -> tuple:
    """Joint-histogram ranges per case, (2, paths) each for low and high: the extremes of realisation 0 over
    ``PILOT_PERIODS`` periods after ``start``, padded by their span; the coordinate's also covers the levels.
    The pilot counts the crossings too, so that it runs on the main run's compiled kernel."""
    pilot = dataclasses.replace(problem, realisations=1, first_realisation=0)
    T = problem.period
    moments = solvers.Moments(quantities, start, 1)
    sol = pilot.run(start + PILOT_PERIODS * T, moments=moments, recorders=[crossings])
    levels = np.asarray(crossings.levels)
    lo, hi = sol.moments[0, :, 4], sol.moments[0, :, 5]  # (2, cases)
    lo, hi = st.padded_range(lo, hi)
    lo[0] = np.minimum(lo[0], levels.min() - 1e-6 * (1.0 + abs(levels.min())))
    hi[0] = np.maximum(hi[0], levels.max() + 1e-6 * (1.0 + abs(levels.max())))
    return np.repeat(lo, problem.realisations, axis=1), np.repeat(hi, problem.realisations, axis=1)


@analysis("crossing_rate", groups={"averaging": (Averaging, AVERAGING_KEYWORDS)})
def crossing_rate(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    levels=None,
    coordinate=None,
    velocity=None,
    direction: str = "up",
    averaging: Averaging = Averaging(transient=200, periods=500),
    bins: int = 60,
    points_per_period: int = 64,
) -> xr.Dataset:
    r"""The crossing rate of each level, counted and by Rice's formula, and the reliability against the survival.

    Each path runs ``transient`` periods, then ``periods`` more over which every crossing of the levels is
    counted (at every step) and the moments and joint histogram of ``(x, v)`` are streamed (every
    ``steps_per_period // points_per_period``-th step). The first crossing after the transient is the path's
    first passage.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept parameter: :func:`~stochgear.core.problem.build_problem`.
    levels : float, sequence of float or None
        The levels ``a``; ``None``: the model's contact level (the gear's half-backlash ``b``).
    coordinate : int, str or None
        The crossing coordinate ``x``; ``None`` is the response coordinate (the gear: ``x9``).
    velocity : int, str or None
        The state that is ``dx/dt`` (checked: its value must equal the drift of ``x`` at the initial states);
        ``None``: the model's (the gear: ``x10``).
    direction : {"up", "down"}
        The crossings counted: ``"up"`` from below to at-or-above a level, ``"down"`` the reverse (the gear's
        contact loss is a downward crossing of ``b``).
    averaging : Averaging
        ``transient``, ``periods`` and ``confidence`` (:class:`stochgear.Averaging`); ``batches`` set the
        moments' batch means.
    bins : int
        Bins of the joint histogram along each axis, ``>= 4`` (ranges from a pilot run of realisation 0,
        widened to cover the levels).
    points_per_period : int
        Points per period of the streamed moments and histogram.

    Returns
    -------
    xarray.Dataset
        ``count``, ``rate`` (case, realisation, level): the crossings counted and per unit time;
        ``rate_mean``, ``rate_low``, ``rate_high`` (case, level): their mean over the realisations and its
        t-interval; ``rice_gaussian``, ``rice_joint`` (case, level): the predictions; ``rice_joint_samples``
        (case, level): the samples behind the joint density's reading at the level
        (:func:`~stochgear.analysis.statistics.joint_samples_at`); ``passage_time`` (case, realisation, level):
        the first crossing after the transient (NaN: none; a crossing made before the path diverged stands);
        ``passage_diverged_before`` (case, level): the paths flagged before they crossed; ``passage_rate``,
        ``passage_rate_low``, ``passage_rate_high`` (case, level): the constant hazard fitted to those times,
        the censored paths counted, with its exact Poisson interval; ``survival``, ``reliability_gaussian``,
        ``reliability_joint`` (case, level, elapsed): the measured ``S(t)`` and ``exp(-nu t)`` at whole periods;
        ``mean``, ``variance``, ``velocity_variance``, ``minimum``, ``maximum`` (case): the pooled moments and
        extremes of ``x`` (and ``v``'s variance) behind the Gaussian prediction; ``status``.

    Warns
    -----
    RuntimeWarning
        For a level outside the range the coordinate visited at some case: it counts no crossing there. For a
        level inside it where the joint density is read from bins of fewer than 100 samples: ``rice_joint`` does
        not hold there, the counted rate does.
    DivergedBeforeEventWarning
        Where paths diverged before their first crossing (reported apart, left out of the survival).

    Raises
    ------
    ValueError
        For bad settings, naming the argument, before any path runs.
    """
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be 'up' or 'down'; got {direction!r}")
    averaging = as_averaging(averaging)
    bins = check_int(bins, "bins", 4)
    points_per_period = check_int(points_per_period, "points_per_period", 1)
    run = as_run(run)
    problem = build_problem(system, values, run, parameter=parameter)
    if solvers.METHOD_TABLE[problem.method].adaptive:
        raise ValueError(f"crossing_rate needs a fixed-step method; got {problem.method!r}")
    k = problem.response if coordinate is None else state_index(problem.system, coordinate, "coordinate")
    a = _levels(levels, problem)
    v = _velocity(problem, k, velocity)
    sol, edges = _run(problem, (k, v), a, direction, averaging, bins, points_per_period, run.progress)
    data = _rates(problem, sol, a, edges, direction, averaging)
    _warn_outside(data, a, problem.system.state_names[k])
    _warn_unresolved(data, a)
    coords = problem.coords()
    del coords["state"]
    T = problem.period
    coords["level"] = ("level", a, {"long_name": f"level of {problem.system.state_names[k]}"})
    coords["elapsed"] = (
        "elapsed",
        np.arange(averaging.periods + 1) * T,
        {"long_name": "time after the transient", "units": "1"},
    )
    data["status"] = status_variable(problem.split(sol.status, 0), (problem.case_name, "realisation"))
    names = problem.system.state_names
    attrs = problem.attrs(
        "crossing_rate",
        "crossing rates",
        levels=a,
        coordinate=names[k],
        velocity=names[v],
        direction=direction,
        **averaging.to_dict(),
        bins=bins,
        points_per_period=points_per_period,
    )
    attrs |= {"coordinate": names[k], "velocity": names[v], "direction": direction}
    return stamp(xr.Dataset(data, coords=coords, attrs=attrs))


def _run(problem: Problem, pair: tuple, levels, direction, averaging: Averaging, bins, points_per_period, progress):
    """One run with the crossings, the moments of the pair and its joint histogram; returns the solution and the
    histogram's edges per case, ``((bins + 1, cases), (bins + 1, cases))``."""
    T = problem.period
    start = averaging.transient * T
    stride = max(1, problem.steps_per_period // points_per_period)
    recorders = [solvers.Crossings(pair[0], tuple(levels), direction, start=start)]
    low, high = _pilot_ranges(problem, pair, start, recorders[0])
    moments = solvers.Moments(pair, start, averaging.batches, stride)
    histogram = solvers.Histogram(pair, (low[0], low[1]), (high[0], high[1]), (bins, bins), start, stride)
    bar = ProgressBar.open(progress, problem.n_paths, "crossings")
    sol = problem.run(
        start + averaging.periods * T, moments=moments, histograms=[histogram], recorders=recorders, progress=bar
    )
    if bar is not None:
        bar.close()
    first = np.arange(problem.n_cases) * problem.realisations  # the ranges are per case
    edges = tuple(np.linspace(low[i, first], high[i, first], bins + 1) for i in range(2))
    return sol, edges


def _rates(problem: Problem, sol, levels, edges, direction, averaging: Averaging) -> dict:
    """The Dataset variables of :func:`crossing_rate` but the status."""
    case, split, confidence = problem.case_name, problem.split, averaging.confidence
    T = problem.period
    duration = averaging.periods * T
    count, first = sol.recorded[0][0].copy(), sol.recorded[0][1]
    flagged = sol.status != 0  # a stopped path counted over a shorter time: left out of the rates
    count[:, flagged] = np.nan
    count = split(count, 1)  # (case, realisation, level)
    rate = count / duration
    mean, low, high = st.mean_interval(rate, 1, confidence)
    mom = st.moments_from_sums(sol.moments, sol.moment_counts, sol.moment_shift, confidence)
    est = split(np.moveaxis(mom["estimate"], 0, 1))  # (case, realisation, 2, 4): mean, variance, ...
    pooled = np.nanmean(est, axis=1)  # (case, 2, 4): time averages over the same durations, so a plain mean
    spread = np.nanvar(est[..., 0], axis=1)  # (case, 2): the variance of the paths' means
    mu, m0, m2 = pooled[:, 0, 0], pooled[:, 0, 1] + spread[:, 0], pooled[:, 1, 1] + spread[:, 1]
    gaussian = st.rice_rate(mu, m0, m2, levels)
    counts = split(sol.histograms[0]).sum(axis=1)  # (case, bins + 2, bins + 2) pooled over realisations
    joint = np.stack(
        [
            st.rice_rate_from_joint(counts[c], edges[0][:, c], edges[1][:, c], levels, direction)
            for c in range(problem.n_cases)
        ]
    )
    behind = np.stack([st.joint_samples_at(counts[c], edges[0][:, c], levels) for c in range(problem.n_cases)])
    # a first crossing made before a path was stopped stands; a path stopped before it crossed is neither seen
    # to cross nor watched to the end: counted apart
    passage = split(first, 1) - averaging.transient * T  # (case, realisation, level)
    observed = np.isfinite(passage) | split(sol.status == 0, 0)[..., None]
    diverged_before = (~observed).sum(axis=1)  # (case, level)
    warn_diverged_before(
        diverged_before.max(axis=1).sum(),  # a path stopped before any level's crossing, counted once
        problem.n_paths,
        "crossed a level",
        "crossing_rate",
        "passage_diverged_before",
    )
    elapsed = np.arange(averaging.periods + 1) * T
    survival, hazard = _survival(passage, observed, elapsed, duration, confidence)
    dims = (case, "realisation", "level")
    extremes = split(mom["minimum"]).min(axis=1), split(mom["maximum"]).max(axis=1)  # (case, 2)
    return {
        "count": (dims, count, {"long_name": f"{direction}ward crossings counted"}),
        "rate": (dims, rate, {"long_name": "crossings per unit time"}),
        "rate_mean": ((case, "level"), mean, {"long_name": "counted crossing rate, mean over realisations"}),
        "rate_low": ((case, "level"), low, {"long_name": f"{confidence:.0%} t-interval, low"}),
        "rate_high": ((case, "level"), high, {"long_name": f"{confidence:.0%} t-interval, high"}),
        "rice_gaussian": ((case, "level"), gaussian, {"long_name": "Rice's rate of a Gaussian process"}),
        "rice_joint": ((case, "level"), joint, {"long_name": "Rice's rate from the joint density"}),
        "rice_joint_samples": (
            (case, "level"),
            behind,
            {"long_name": "samples in the joint density's bins read at the level (resolved from 100)"},
        ),
        "passage_time": (dims, passage, {"long_name": "first crossing after the transient (NaN: none)"}),
        "passage_rate": ((case, "level"), hazard[0], {"long_name": "constant hazard fitted to the first passages"}),
        "passage_diverged_before": (
            (case, "level"),
            diverged_before,
            {"long_name": "paths flagged before their first crossing"},
        ),
        "passage_rate_low": ((case, "level"), hazard[1], {"long_name": f"{confidence:.0%} Poisson interval, low"}),
        "passage_rate_high": ((case, "level"), hazard[2], {"long_name": f"{confidence:.0%} Poisson interval, high"}),
        "survival": ((case, "level", "elapsed"), survival, {"long_name": "fraction not yet crossed, S(t)"}),
        "reliability_gaussian": (
            (case, "level", "elapsed"),
            np.exp(-gaussian[..., None] * elapsed),
            {"long_name": "exp(-nu t), nu Rice's Gaussian rate"},
        ),
        "reliability_joint": (
            (case, "level", "elapsed"),
            np.exp(-joint[..., None] * elapsed),
            {"long_name": "exp(-nu t), nu Rice's rate from the joint density"},
        ),
        "mean": ((case,), mu, {"long_name": "mean of the coordinate"}),
        "variance": ((case,), m0, {"long_name": "variance of the coordinate (m0)"}),
        "velocity_variance": ((case,), m2, {"long_name": "variance of its derivative (m2)"}),
        "minimum": ((case,), extremes[0][:, 0], {"long_name": "smallest value visited"}),
        "maximum": ((case,), extremes[1][:, 0], {"long_name": "largest value visited"}),
    }


def _survival(passage: np.ndarray, observed: np.ndarray, elapsed: np.ndarray, duration: float, confidence: float):
    """``S(t)`` (case, level, elapsed) of the observed paths (crossed, or watched to the end; ``observed`` (case,
    realisation, level)), and the fitted hazard ``(rate, low, high)`` (case, level) of
    :func:`stochgear.analysis.statistics.exponential_rate` (censored at ``duration``)."""
    n_cases, _, n_levels = passage.shape
    survival = np.full((n_cases, n_levels, elapsed.size), np.nan)
    hazard = np.full((3, n_cases, n_levels), np.nan)
    for c in range(n_cases):
        for i in range(n_levels):
            times = passage[c, observed[c, :, i], i]
            if times.size == 0:
                continue
            crossed = np.isfinite(times)
            survival[c, i] = 1.0 - (times[crossed][:, None] <= elapsed[None, :]).sum(axis=0) / times.size
            fit = st.exponential_rate(np.where(crossed, times, duration), ~crossed, confidence)
            hazard[:, c, i] = fit["rate"], fit["rate_low"], fit["rate_high"]
    return survival, hazard


JOINT_SAMPLES_RESOLVED = 100  # a bin's density to about 10 % (1 / sqrt(n) for independent samples)


def _warn_unresolved(data: dict, levels: np.ndarray) -> None:
    """Warn for the levels inside the visited range where the joint density is read from a bin of fewer than
    :data:`JOINT_SAMPLES_RESOLVED` samples at some case (the outside ones have their own warning)."""
    behind = data["rice_joint_samples"][1]
    low, high = data["minimum"][1][:, None], data["maximum"][1][:, None]
    unresolved = (behind < JOINT_SAMPLES_RESOLVED) & (levels[None, :] >= low) & (levels[None, :] <= high)
    if unresolved.any():
        shown = [float(a) for a in levels[unresolved.any(axis=0)]]
        warnings.warn(
            f"crossing_rate: at levels {shown} the joint density is read from bins of fewer than "
            f"{JOINT_SAMPLES_RESOLVED} samples at some case (rice_joint_samples), where it changes faster than a "
            "bin resolves (an orbit's turning points, a tail): rice_joint does not hold there; the counted rate "
            "(rate_mean) does, and rice_gaussian for a Gaussian process; more bins or realisations resolve it",
            RuntimeWarning,
            stacklevel=3,
        )


def _warn_outside(data: dict, levels: np.ndarray, name: str) -> None:
    """Warn for each level outside the range the coordinate visited at some case."""
    low, high = data["minimum"][1], data["maximum"][1]
    outside = [a for a in levels if np.any((a < low) | (a > high))]
    if outside:
        warnings.warn(
            f"levels {outside} lie outside the range of {name} visited at some cases "
            f"([{np.nanmin(low):.4g}, {np.nanmax(high):.4g}]): no crossings there (their counts are 0)",
            RuntimeWarning,
            stacklevel=3,
        )
