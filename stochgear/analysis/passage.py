"""First-passage times across realisations: when a coordinate first crosses a level (the gear: contact loss).

For the gear, ``x9`` is the dynamic transmission error over the half-backlash ``b`` and the teeth are in
contact on the drive side while ``x9 > b``; the first downward crossing of ``b`` is the first contact loss.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

import solvers
from solvers.checks import check_int, check_real
from stochgear.analysis.statistics import binomial_interval
from stochgear.core.execution import ProgressBar
from stochgear.core.manifest import stamp
from stochgear.core.model import state_index
from stochgear.core.problem import build_problem
from stochgear.core.registry import analysis
from stochgear.core.run import Run, as_run
from stochgear.core.status import status_variable, warn_diverged_before


@analysis("first_passage")
def first_passage(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    level: float | None = None,
    coordinate=None,
    direction: str = "down",
    periods: int = 100,
    transient: int = 0,
    confidence: float = 0.95,
) -> xr.Dataset:
    """The first time each path's coordinate crosses a level, and its distribution over the realisations.

    The time is counted from the end of the transient: ``T_r = inf {t > 0 : x_k(t_tr + t)`` crosses the
    level``}`` (crossings located by linear interpolation inside the step; see
    :class:`solvers.FirstPassage`). A path that has not crossed by the end is censored at
    ``periods T``; the survival function ``S(t) = P(T > t)`` is then estimated, without bias, by the
    fraction of realisations that have not crossed by ``t`` (every path is observed to the same time).

    A path that crosses and then diverges (its drift runs away past a saddle, as in a potential that
    falls away) is stopped and flagged by the engine; its crossing stands, and counts in ``time``,
    ``survival`` and ``crossed``. A path flagged before it crossed was neither seen to cross nor
    watched to the end: it is counted apart in ``diverged_before``, left out of the fractions, and
    named in a :class:`~stochgear.core.status.DivergedBeforeEventWarning`.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept parameter: :func:`~stochgear.core.problem.build_problem`.
    level : float or None
        The level; ``None``: the model's contact level (the gear's half-backlash ``b``; a user system has none).
    coordinate : int, str or None
        The state coordinate (index or name); ``None`` is the response coordinate (the gear: ``x9``).
    direction : {"down", "up"}
        ``down``: from above to at-or-below the level (the gear's contact loss); ``up``: the reverse.
    periods, transient : int
        Forcing periods watched, after ``transient`` periods not watched.
    confidence : float
        Level of the binomial intervals of the fraction crossed.

    Returns
    -------
    xarray.Dataset
        ``time`` (case, realisation): the first-passage times, NaN where censored or flagged before
        the crossing; ``survival`` (case, elapsed): ``S(t)`` at whole periods ``t = k T``,
        ``k = 0 .. periods``; ``crossed``, ``crossed_ci_low``, ``crossed_ci_high`` (case): the fraction
        that crossed by the end (of the paths that crossed or were watched to the end) and its Wilson
        interval; ``median_time`` (case): ``S^-1(1/2)``, NaN while fewer than half crossed;
        ``diverged_before`` (case): the paths flagged before they crossed; ``status`` (case,
        realisation).
    """
    periods = check_int(periods, "periods", 1)
    transient = check_int(transient, "transient", 0)
    confidence = check_real(confidence, "confidence", low=0.0, high=1.0, low_open=True, high_open=True)
    run = as_run(run)
    problem = build_problem(system, values, run, parameter=parameter)
    if solvers.METHOD_TABLE[problem.method].adaptive:
        raise ValueError(f"first_passage needs a fixed-step method; got {problem.method!r}")
    k = problem.response if coordinate is None else state_index(problem.system, coordinate, "coordinate")
    if level is None:
        level = problem.source.contact_level
        if level is None:
            raise ValueError(f"level is required: {problem.model} has no contact level of its own (the gear's is b)")
    level = check_real(level, "level")
    T = problem.period
    recorder = solvers.FirstPassage(k, level, direction, start=transient * T)
    bar = ProgressBar.open(run.progress, problem.n_paths, "first passage")
    sol = problem.run((transient + periods) * T, recorders=[recorder], progress=bar)
    if bar is not None:
        bar.close()
    times = problem.split(sol.recorded[0] - transient * T, 0)  # (case, realisation)
    crossed_ok = np.isfinite(times)
    # observed: crossed (whatever happened after) or watched to the end; a path stopped before it crossed is neither
    ok = crossed_ok | problem.split(sol.status == 0, 0)
    diverged_before = (~ok).sum(axis=1)
    warn_diverged_before(
        diverged_before.sum(),
        ok.size,
        "crossed the level",
        "first_passage",
        "diverged_before",
    )
    elapsed = np.arange(periods + 1) * T
    n_ok = ok.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        crossed_by = (times[:, :, None] <= elapsed[None, None, :]).sum(axis=1)
        survival = 1.0 - crossed_by / n_ok[:, None]
        crossed = crossed_ok.sum(axis=1)
        fraction = crossed / n_ok
    low, high = binomial_interval(crossed, n_ok, confidence)
    median = np.full(problem.n_cases, np.nan)
    for c in range(problem.n_cases):
        if 2 * crossed[c] >= n_ok[c] > 0:
            median[c] = np.quantile(np.where(np.isfinite(times[c]), times[c], np.inf)[ok[c]], 0.5, method="lower")
    case = problem.case_name
    coords = problem.coords()
    coords["elapsed"] = ("elapsed", elapsed, {"long_name": "time after the transient", "units": "1"})
    name = problem.system.state_names[k]
    return stamp(
        xr.Dataset(
            {
                "time": (
                    (case, "realisation"),
                    times,
                    {"long_name": f"first {direction}ward crossing of {level:g} by {name} after the transient"},
                ),
                "survival": ((case, "elapsed"), survival, {"long_name": "fraction not yet crossed, S(t)"}),
                "crossed": ((case,), fraction, {"long_name": "fraction crossed by the end"}),
                "crossed_ci_low": ((case,), low, {"long_name": f"{confidence:.0%} Wilson interval, low"}),
                "crossed_ci_high": ((case,), high, {"long_name": f"{confidence:.0%} Wilson interval, high"}),
                "median_time": ((case,), median, {"long_name": "median first-passage time (NaN: under half crossed)"}),
                "diverged_before": ((case,), diverged_before, {"long_name": "paths flagged before they crossed"}),
                "status": status_variable(problem.split(sol.status, 0), (case, "realisation")),
                **problem.noise_draws(transient + periods),
            },
            coords=coords,
            attrs={
                **problem.attrs(
                    "first_passage",
                    "first-passage times",
                    level=level,
                    coordinate=name,
                    direction=direction,
                    periods=periods,
                    transient=transient,
                    confidence=confidence,
                ),
                "coordinate": name,
                "level": level,
                "direction": direction,
            },
        )
    )
