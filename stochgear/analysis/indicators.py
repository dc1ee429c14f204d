r"""Stationary statistics and stochastic bifurcation indicators, as Datasets.

:func:`stationary_statistics` integrates each (eps or case, realisation) path
once and streams, inside the kernel, the moments of chosen quantities and the
histograms of a coordinate and of a pair (:class:`solvers.Moments`,
:class:`solvers.Histogram`); optionally a tangent vector for the top Lyapunov
exponent rides on the same run. The estimators and rules are those of
:mod:`stochgear.analysis.statistics`.

A model adds its own indicators through its hooks (the gear: the contact zones, the impact regime, the
dynamic load factor and the RMS transmission error, :mod:`stochgear.models.gear.indicators`).

The rules read from these Datasets (P- and D-bifurcation points, critical
eps, PSD) are in :mod:`stochgear.analysis.readouts`.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass

import numpy as np
import xarray as xr

import solvers
from solvers.checks import check_int
from stochgear.analysis import statistics as st
from stochgear.analysis.chaos import MIN_SAMPLES, zero_one_test
from stochgear.analysis.exponents import (
    confidence_interval,
    exponents_from_logs,
    lle_variables,
)
from stochgear.core.execution import ProgressBar
from stochgear.core.manifest import stamp
from stochgear.core.problem import Problem, build_problem
from stochgear.core.registry import analysis
from stochgear.core.run import AVERAGING_KEYWORDS, Averaging, Run, as_run
from stochgear.core.status import status_variable

PILOT_PERIODS = 20


@dataclass(frozen=True)
class Density:
    """The 1-D stationary density of one quantity, and the rule that counts its modes.

    Attributes
    ----------
    quantity : str or None
        A state name or observable (default: the response coordinate).
    range : (float, float) or None
        The histogram's range (default: from a short pilot run of each case, padded); points outside are
        counted in ``outside_fraction``.
    bins : int
        Histogram bins, ``>= 2``.
    bandwidth : float or None
        Kernel bandwidth of the density estimate (default: Silverman's rule per case, and for a response
        whose model names its velocity, the gear's, at least the RMS distance it moves between two counted
        points: a periodic orbit sampled in phase gives a comb of repeated values, not a density).
    z, floor : float
        The mode-significance rule (:mod:`stochgear.analysis.statistics`), ``>= 0``.
    """

    quantity: str | None = None
    range: tuple | None = None
    bins: int = 240
    bandwidth: float | None = None
    z: float = 3.0
    floor: float = 0.01

    def __post_init__(self):
        object.__setattr__(self, "bins", check_int(self.bins, "density bins", 2))
        for name in ("z", "floor"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be >= 0; got {value}")
            object.__setattr__(self, name, float(value))
        if not (self.bandwidth is None or (np.isfinite(self.bandwidth) and self.bandwidth > 0)):
            raise ValueError(f"bandwidth must be > 0 or None; got {self.bandwidth}")


@dataclass(frozen=True)
class Joint:
    """The joint stationary density of two quantities.

    Attributes
    ----------
    quantities : (str, str), () or None
        The pair (default: the model's, the gear's ``("x9", "x10")``; a user system's none); ``()`` for none.
    range : ((float, float), (float, float)) or None
        The histogram's ranges (default: from the pilot run).
    bins : int
        Bins along each axis, ``>= 2``.
    """

    quantities: tuple | None = None
    range: tuple | None = None
    bins: int = 60

    def __post_init__(self):
        object.__setattr__(self, "bins", check_int(self.bins, "joint bins", 2))


# the flat keywords of the earlier signature that fold into the option objects
DENSITY_KEYWORDS = {
    "density": "quantity",
    "density_range": "range",
    "density_bins": "bins",
    "bandwidth": "bandwidth",
    "z": "z",
    "floor": "floor",
}
JOINT_KEYWORDS = {"joint": "quantities", "joint_range": "range", "joint_bins": "bins"}


def _check_range(name, given):
    lo, hi = (float(v) for v in given)
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise ValueError(f"the range of {name!r} must be finite (low, high) with high > low; got {given!r}")
    return lo, hi


def _pilot_ranges(problem: Problem, transient, q_idx, lyapunov):
    """Histogram ranges per case from a pilot run of realisation 0: the transient, then
    ``PILOT_PERIODS`` periods whose extremes ``[lo, hi]`` give ``[lo - span, hi + span]``.
    With ``lyapunov`` the pilot carries a tangent vector too, so it runs the main run's compiled kernel.
    Returns ``lo, hi`` (nq, paths)."""
    T = problem.period
    pilot = dataclasses.replace(problem, realisations=1, first_realisation=0)
    tangent = problem.tangent(1, start=transient * T, count=PILOT_PERIODS, begin=transient * T) if lyapunov else None
    sol = pilot.run(
        (transient + PILOT_PERIODS) * T, moments=solvers.Moments(tuple(q_idx), transient * T, 1), tangent=tangent
    )
    n_paths_per_case = problem.realisations
    lo, hi = sol.moments[0, :, 4], sol.moments[0, :, 5]  # (nq, cases)
    lo, hi = st.padded_range(lo, hi)
    return np.repeat(lo, n_paths_per_case, axis=1), np.repeat(hi, n_paths_per_case, axis=1)  # (nq, paths)


@analysis(
    "stationary_statistics",
    groups={
        "averaging": (Averaging, AVERAGING_KEYWORDS),
        "density": (Density, DENSITY_KEYWORDS),
        "joint": (Joint, JOINT_KEYWORDS),
    },
)
def stationary_statistics(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    averaging: Averaging = Averaging(periods=300),
    quantities=None,
    density: Density = Density(),
    joint: Joint = Joint(),
    points_per_period: int = 64,
    ensemble_times=None,
    lyapunov: bool = False,
) -> xr.Dataset:
    """Moments, densities, mode counts (and gear indicators, LLE) per eps (or case) and realisation.

    Each path is streamed for ``periods`` periods after the transient, one point every
    ``steps_per_period // points_per_period`` steps: the time averages ``E[q^p]`` (``p = 1..4``) of each
    quantity with batch-means intervals, the histogram and kernel density of one quantity, its modes,
    the joint histogram of a pair, and the model's own indicators. Nothing of the path is stored.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept parameter: :func:`~stochgear.core.problem.build_problem`.
    averaging : Averaging
        The transient, the periods streamed, the batch means and the level of every interval, and the
        tangent warm-up with ``lyapunov`` (:class:`stochgear.Averaging`).
    quantities : sequence of str or None
        Quantities whose moments are streamed (state names or observables such as
        ``"mesh_force"``); default: the state. The model adds what its indicators need (the gear: x9, x10
        and the mesh observables).
    density : Density
        The 1-D density: its quantity, range, bins, bandwidth and mode rule (:class:`stochgear.Density`).
    joint : Joint
        The joint density: its pair, ranges and bins (:class:`stochgear.Joint`).
    points_per_period : int
        Grid points per period that the statistics count: every ``steps_per_period // points_per_period``-th
        step (attribute ``stride``; 4 at the default 256 steps per period). A contact shorter
        than that stride can escape the impact regime; pass ``points_per_period=steps_per_period``
        to count every step.
    ensemble_times : sequence of int or None
        Periods after the transient at which the ensemble moments across realisations
        are taken (needs realisations >= 3).
    lyapunov : bool
        Also the top Lyapunov exponent (tangent vector over ``warmup`` transient periods
        and the streamed ones) and, with 20 or more streamed periods, the 0-1 test on the section.

    Returns
    -------
    xarray.Dataset
        ``moment``, ``moment_stderr``, ``moment_low``, ``moment_high`` (eps, realisation, quantity,
        statistic): time averages with batch-means intervals; ``moment_mean`` (+ ``_low``,
        ``_high``) (eps, quantity, statistic): their mean over realisations (t-interval);
        ``minimum``, ``maximum`` (eps, realisation, quantity); ``counts`` (eps, realisation, cell);
        ``density``, ``density_stderr``, ``kde``, ``kde_stderr`` (eps, bin), pooled over
        realisations; ``outside_fraction``, ``bandwidth``, ``modes`` (eps); ``joint_density``
        (eps, bin_x, bin_y); with ``ensemble_times`` ``ensemble_moment`` (+ ``_low``, ``_high``)
        (eps, ensemble_time, quantity, statistic); the model's own indicators (the gear: ``contact_fraction``
        (eps, realisation, zone), ``contact_loss_fraction``, ``impact_regime``, ``dynamic_load_factor``,
        ``rms_dte``); with ``lyapunov`` the variables of :func:`stochgear.lyapunov` ``lle``... and ``zero_one_K``.
    """
    averaging, density, joint = _option_objects(averaging, density, joint)
    opts = _check_options(averaging, density, joint, points_per_period, lyapunov)
    run = as_run(run)
    problem = build_problem(system, values, run, parameter=parameter)
    streams = _streamed(problem, quantities, density.quantity, joint.quantities, density.range, joint.range)
    times = _check_ensemble_times(ensemble_times, opts.periods, problem.realisations)
    sol, ranges, stride = _run_streams(problem, streams, times, opts, run.progress)
    case, split, names = problem.case_name, problem.split, problem.system.quantity_names
    T, confidence, batches = problem.period, opts.confidence, opts.batches
    mom = st.moments_from_sums(sol.moments, sol.moment_counts, sol.moment_shift, confidence)
    per_path = {k: split(np.moveaxis(mom[k], 0, 1)) for k in ("estimate", "stderr", "low", "high")}  # (c, R, nq, 4)
    data = _moment_vars(per_path, split(mom["minimum"]), split(mom["maximum"]), case, batches, confidence)
    coords = problem.coords()
    del coords["state"]
    coords |= {
        "quantity": ("quantity", [names[i] for i in streams.quantities], {"long_name": "streamed quantity"}),
        "statistic": ("statistic", list(st.STATISTICS)),
    }
    histogram_data, histogram_coords = _histogram_vars(problem, sol, streams, ranges, per_path, stride, opts)
    data.update(histogram_data)
    coords.update(histogram_coords)
    if times is not None:
        t = (opts.transient + np.asarray(times, dtype=float)) * T
        data.update(_ensemble_vars(problem, sol.samples[0][times], t, streams.quantities, confidence))
        coords["ensemble_time"] = ("ensemble_time", t, {"long_name": "time of the ensemble statistics", "units": "1"})
    if opts.lyapunov:
        est = exponents_from_logs(sol.tangent_log, T, batches)
        data.update(lle_variables(split(est["exponents"][0]), split(est["stderr"][0]), case, batches, confidence))
        poincare = split(sol.samples[-1][:, problem.response], 1)
        if poincare.shape[-1] >= MIN_SAMPLES:
            data["zero_one_K"] = (
                (case, "realisation"),
                zero_one_test(poincare, seed=problem.seed),
                {"long_name": "0-1 test K on the section samples (0 regular, 1 chaotic)"},
            )
    mean, variance, maximum = per_path["estimate"][..., 0], per_path["estimate"][..., 1], split(mom["maximum"])
    quantity_names = [names[i] for i in streams.quantities]
    response = names[problem.response]
    extra, extra_coords = problem.source.indicators(mean, variance, maximum, quantity_names, response, case)
    data.update(extra)
    coords.update(extra_coords)
    data["status"] = status_variable(split(sol.status, 0), (case, "realisation"))
    settings = {k: getattr(opts, k) for k in ("transient", "periods", "density_bins", "points_per_period")}
    settings |= {k: getattr(opts, k) for k in ("joint_bins", "batches", "confidence", "lyapunov", "z", "floor")}
    settings |= {"warmup": opts.warmup, "bandwidth": opts.bandwidth, "ensemble_times": times}
    attrs = problem.attrs(
        "stationary_statistics",
        "stationary statistics",
        quantities=[names[i] for i in streams.quantities],
        density=names[streams.density],
        density_range=density.range,
        joint=[names[i] for i in streams.joint],
        joint_range=joint.range,
        **settings,
    )
    attrs |= {
        "density_quantity": names[streams.density],
        "response": names[problem.response],
        "stride": stride,
    }
    return stamp(xr.Dataset(data, coords=coords, attrs=attrs))


def _histogram_vars(problem: Problem, sol, streams, ranges: dict, per_path: dict, stride: int, opts) -> tuple:
    """The density variables (case, bin) from the first histogram, the joint density's from the second,
    and their coordinates; warns when more than 1 % of a case's points fall outside the density range.

    ``per_path`` holds the moments (case, realisation, quantity, statistic), whose velocity statistics
    set the smallest bandwidth of a response whose model names its velocity (the gear's): the RMS distance it
    moves between two counted points."""
    case, split, names = problem.case_name, problem.split, problem.system.quantity_names
    min_bandwidth = 0.0
    pair = problem.source.observed(problem.system, problem.response)[1]
    if pair and streams.density == problem.response:  # the response's velocity is the pair's second
        velocity = problem.system.quantity_index(pair[1])
        v = per_path["estimate"][:, :, streams.quantities.index(velocity)]  # velocity statistics (c, R, 4)
        min_bandwidth = np.sqrt(np.nanmean(v[..., 0] ** 2 + v[..., 1], axis=1)) * stride * problem.dt
    counts = split(sol.histograms[0])  # (c, R, cells)
    edges = _case_edges(problem, ranges[streams.density], opts.density_bins)
    name = names[streams.density]
    data = _density_vars(counts, edges, opts.bandwidth, min_bandwidth, opts.z, opts.floor, case, name)
    coords = {
        "bin": ("bin", np.arange(opts.density_bins), {"long_name": "density bin index"}),
        "cell": (
            "cell",
            np.arange(counts.shape[-1]),
            {"long_name": "histogram cell: 0 below the range, 1..bins, bins+1 above"},
        ),
    }
    outside = data["outside_fraction"][1]
    if np.nanmax(outside, initial=0.0) > 0.01:
        warnings.warn(
            f"up to {np.nanmax(outside):.1%} of the points fall outside the density range; widen density_range",
            RuntimeWarning,
            stacklevel=3,
        )
    if streams.joint:
        jcounts = split(sol.histograms[1]).sum(axis=1)  # (c, bins, bins) pooled over realisations
        jx, jy = (_case_edges(problem, ranges[i], opts.joint_bins) for i in streams.joint)
        data.update(_joint_vars(jcounts, jx, jy, case, [names[i] for i in streams.joint]))
        coords["bin_x"] = ("bin_x", np.arange(opts.joint_bins))
        coords["bin_y"] = ("bin_y", np.arange(opts.joint_bins))
    return data, coords


@dataclass(frozen=True)
class _Options:
    """The checked settings of :func:`stationary_statistics` (its parameters of the same names)."""

    transient: int
    periods: int
    batches: int
    warmup: int
    confidence: float
    density_bins: int
    joint_bins: int
    points_per_period: int
    lyapunov: bool
    bandwidth: float | None
    z: float
    floor: float


def _option_objects(averaging, density, joint) -> tuple:
    """The option objects of :func:`stationary_statistics`, each checked to be of its class."""
    for name, value, cls in (
        ("averaging", averaging, Averaging),
        ("density", density, Density),
        ("joint", joint, Joint),
    ):
        if not isinstance(value, cls):
            raise ValueError(f"{name} must be a stochgear.{cls.__name__}; got {type(value).__name__}")
    return averaging, density, joint


def _check_options(averaging: Averaging, density: Density, joint: Joint, points_per_period, lyapunov) -> _Options:
    """The settings of :func:`stationary_statistics` in one record (``ValueError`` naming the argument)."""
    if not isinstance(lyapunov, bool):
        raise ValueError(f"lyapunov must be True or False; got {lyapunov!r}")
    return _Options(
        averaging.transient,
        averaging.periods,
        averaging.batches,
        averaging.warmup,
        averaging.confidence,
        density.bins,
        joint.bins,
        check_int(points_per_period, "points_per_period", 1),
        lyapunov,
        density.bandwidth,
        density.z,
        density.floor,
    )


@dataclass(frozen=True)
class _Streams:
    """What :func:`stationary_statistics` streams, as quantity indices of the system
    (:attr:`solvers.System.quantity_names`): the quantities whose moments are taken, the density's
    coordinate, the joint density's pair (or none) and the histogram ranges given (index -> (low, high))."""

    quantities: tuple
    density: int
    joint: tuple
    ranges: dict


def _streamed(problem: Problem, quantities, density, joint, density_range, joint_range) -> _Streams:
    """The quantities, densities and given ranges of :func:`stationary_statistics`, checked against the
    system (a gear run always streams the response, its velocity and the gear observables, which its
    indicators need)."""
    system = problem.system
    names = system.quantity_names
    resp = names[problem.response]
    observed, pair = problem.source.observed(system, problem.response)  # what the model's indicators need
    quantities = list(observed or system.state_names) if quantities is None else list(quantities)
    quantities += [q for q in observed if q not in quantities]
    d_idx = system.quantity_index(resp if density is None else density)
    joint = tuple(pair if joint is None else joint)
    if joint and len(joint) != 2:
        raise ValueError(f"joint must be a pair of quantities or (); got {joint!r}")
    j_idx = tuple(system.quantity_index(q) for q in joint)
    ranges = {}
    if density_range is not None:
        ranges[d_idx] = _check_range(names[d_idx], density_range)
    if j_idx and joint_range is not None:
        if len(joint_range) != 2:
            raise ValueError(f"joint_range must be a pair of (low, high) ranges; got {joint_range!r}")
        for i, r in zip(j_idx, joint_range):
            ranges[i] = _check_range(names[i], r)
    return _Streams(tuple(system.quantity_index(q) for q in quantities), d_idx, j_idx, ranges)


def _run_streams(problem: Problem, streams: _Streams, times: list | None, opts: _Options, progress: bool) -> tuple:
    """Run the problem with the moments, the histograms (ranges from a pilot run where none is given),
    the section samples of the ensemble times and of the 0-1 test, and the tangent vector of the LLE.

    Returns ``(solution, ranges (index -> (low, high)), stride)``."""
    transient, periods, lyapunov = opts.transient, opts.periods, opts.lyapunov
    T = problem.period
    start = transient * T
    missing = [i for i in (streams.density,) + streams.joint if i not in streams.ranges]
    ranges = dict(streams.ranges)
    if missing:  # a range per case, shared by its realisations
        lo, hi = _pilot_ranges(problem, transient, missing, lyapunov)
        ranges.update({i: (lo[k], hi[k]) for k, i in enumerate(missing)})
    stride = max(1, problem.steps_per_period // opts.points_per_period)
    histograms = [_histogram(ranges, (streams.density,), opts.density_bins, start, stride)]
    if streams.joint:
        histograms.append(_histogram(ranges, streams.joint, opts.joint_bins, start, stride))
    samples = [solvers.Samples(start, T, periods + 1)] if times is not None else []
    if lyapunov:
        samples.append(problem.section(transient, periods))
    tangent = (
        problem.tangent(1, start=start, count=periods, begin=max(0, transient - opts.warmup) * T) if lyapunov else None
    )
    bar = ProgressBar.open(progress, problem.n_paths, "statistics")
    sol = problem.run(
        (transient + periods) * T,
        samples=samples,
        tangent=tangent,
        moments=solvers.Moments(streams.quantities, start, opts.batches, stride),
        histograms=histograms,
        progress=bar,
    )
    if bar is not None:
        bar.close()
    return sol, ranges, stride


def _check_ensemble_times(ensemble_times, periods: int, realisations: int) -> list | None:
    """The periods after the transient at which the ensemble moments are taken, checked."""
    if ensemble_times is None:
        return None
    times = [check_int(k, "ensemble_times", 0) for k in np.atleast_1d(ensemble_times).tolist()]
    if max(times) > periods:
        raise ValueError(f"ensemble_times must be periods after the transient in [0, {periods}]; got {times}")
    if realisations < 3:
        raise ValueError(f"ensemble_times needs realisations >= 3; got {realisations}")
    return times


def _histogram(ranges: dict, quantities: tuple, bins: int, start: float, stride: int) -> solvers.Histogram:
    """The histogram of one quantity or a pair, ``bins`` per axis, over ``ranges`` (per path or shared)."""
    low, high = tuple(ranges[i][0] for i in quantities), tuple(ranges[i][1] for i in quantities)
    return solvers.Histogram(quantities, low, high, (bins,) * len(quantities), start, stride)


def _case_edges(problem: Problem, value_range, bins: int) -> np.ndarray:
    """The bin edges (cases, bins + 1) of a range given per path or shared (the same for a case's realisations)."""
    lo, hi = (np.broadcast_to(np.asarray(v, dtype=float), (problem.n_paths,)) for v in value_range)
    lo, hi = (problem.split(v)[:, 0] for v in (lo, hi))
    return np.linspace(lo, hi, bins + 1, axis=-1)


def _moment_vars(per_path: dict, minimum, maximum, case: str, batches: int, confidence: float) -> dict:
    """The time statistics per path (case, realisation, quantity, statistic) with their intervals, their
    mean over realisations (t-interval), and the extremes (case, realisation, quantity)."""
    mean, low, high = confidence_interval(per_path["estimate"], axis=1, confidence=confidence)
    dims4 = (case, "realisation", "quantity", "statistic")
    dims3 = (case, "quantity", "statistic")
    return {
        "moment": (
            dims4,
            per_path["estimate"],
            {"long_name": "time statistic after the transient", "kurtosis": "m4 / m2^2 (3 for a normal law)"},
        ),
        "moment_stderr": (dims4, per_path["stderr"], {"long_name": f"standard error ({batches} batch means)"}),
        "moment_low": (dims4, per_path["low"], {"long_name": f"lower end of the {confidence:.0%} interval"}),
        "moment_high": (dims4, per_path["high"], {"long_name": f"upper end of the {confidence:.0%} interval"}),
        "moment_mean": (dims3, mean, {"long_name": "time statistic, mean over realisations"}),
        "moment_mean_low": (dims3, low, {"long_name": "t-interval across realisations"}),
        "moment_mean_high": (dims3, high, {"long_name": "t-interval across realisations"}),
        "minimum": ((case, "realisation", "quantity"), minimum, {"long_name": "minimum over time"}),
        "maximum": ((case, "realisation", "quantity"), maximum, {"long_name": "maximum over time"}),
    }


def _ensemble_vars(problem: Problem, X: np.ndarray, times: np.ndarray, quantities: tuple, confidence: float) -> dict:
    """The moments across realisations (jackknife intervals) of the quantities at the section states
    ``X`` (times, dim, paths) taken at ``times``; variables (case, ensemble_time, quantity, statistic)."""
    system = problem.system
    path_parameters = problem.path_parameters()[0]
    observed = None  # the observables at each time, evaluated once for all the quantities that need them
    rows = []
    for i in quantities:
        if i < system.dim:
            rows.append(X[:, i])
            continue
        if observed is None:
            observed = [system.evaluate_observables(t, x, path_parameters, problem.constants) for t, x in zip(times, X)]
        rows.append(np.stack([o[i - system.dim] for o in observed]))
    ens = st.ensemble_moments(problem.split(np.stack(rows, axis=1)), axis=1, confidence=confidence)  # (4, c, t, nq)
    dims = (problem.case_name, "ensemble_time", "quantity", "statistic")
    return {
        "ensemble_moment" + suffix: (
            dims,
            np.moveaxis(ens[key], 0, -1),
            {"long_name": f"ensemble statistic across realisations ({key}, jackknife)"},
        )
        for key, suffix in (("estimate", ""), ("stderr", "_stderr"), ("low", "_low"), ("high", "_high"))
    }


def _density_vars(counts, edges, bandwidth, min_bandwidth, z, floor, case, name) -> dict:
    """Histogram, kernel density (each with its standard error across realisations) and mode count per case
    from the counts (case, realisation, cells) on the bin edges (case, bins + 1). The default bandwidth
    is Silverman's, at least ``min_bandwidth`` (case,) or scalar."""
    n_cases, R = counts.shape[:2]
    bins = edges.shape[1] - 1
    dens_r = np.empty((n_cases, R, bins))
    kde_r = np.empty_like(dens_r)
    outside = np.empty(n_cases)
    bw = np.empty(n_cases)
    min_bandwidth = np.broadcast_to(np.nan_to_num(np.asarray(min_bandwidth, dtype=float)), (n_cases,))
    for c in range(n_cases):
        d, out = st.density_from_counts(counts[c].T, edges[c])  # (bins, R), (R,)
        dens_r[c] = d.T
        outside[c] = out.mean()
        bw[c] = (
            float(bandwidth)
            if bandwidth is not None
            else max(st.silverman_bandwidth(d.mean(axis=1), edges[c], max(int(counts[c].sum()), 1)), min_bandwidth[c])
        )
        kde_r[c] = st.kernel_density(d, edges[c, 1] - edges[c, 0], bw[c]).T

    def se(a):  # standard error of the mean over realisations
        return a.std(axis=1, ddof=1) / math.sqrt(R) if R > 1 else np.zeros(a[:, 0].shape)

    kde, kde_se = kde_r.mean(axis=1), se(kde_r)
    modes = np.array([st.count_modes(kde[c], kde_se[c], z=z, floor=floor)[0] for c in range(n_cases)])
    unit = f"1 / {name}"
    return {
        "bin_centre": (
            (case, "bin"),
            0.5 * (edges[:, 1:] + edges[:, :-1]),
            {"long_name": f"{name} at the bin centre", "units": "1"},
        ),
        "counts": ((case, "realisation", "cell"), counts, {"long_name": f"time points per cell of {name}"}),
        "density": (
            (case, "bin"),
            dens_r.mean(axis=1),
            {"long_name": f"stationary density of {name} (histogram)", "units": unit},
        ),
        "density_stderr": (
            (case, "bin"),
            se(dens_r),
            {"long_name": "standard error across realisations", "units": unit},
        ),
        "kde": ((case, "bin"), kde, {"long_name": f"kernel density of {name}", "units": unit}),
        "kde_stderr": ((case, "bin"), kde_se, {"long_name": "standard error across realisations", "units": unit}),
        "outside_fraction": ((case,), outside, {"long_name": "fraction of points outside the range"}),
        "bandwidth": ((case,), bw, {"long_name": "kernel bandwidth", "units": "1"}),
        "modes": (
            (case,),
            modes,
            {"long_name": "significant modes of the kernel density", "rule": f"prominence > max({z} se, {floor} max)"},
        ),
    }


def _joint_vars(counts, ex, ey, case, names) -> dict:
    """Joint histogram density and its kernel estimate per case from the counts pooled over realisations
    (case, cells_x, cells_y) on the edges ``ex``, ``ey`` (case, bins + 1)."""
    jd = np.stack([st.density_from_counts(counts[c], [ex[c], ey[c]])[0] for c in range(counts.shape[0])])
    jk = np.empty_like(jd)
    for c in range(counts.shape[0]):
        n_c = max(int(counts[c].sum()), 1)
        widths = (ex[c, 1] - ex[c, 0], ey[c, 1] - ey[c, 0])
        bws = [
            st.silverman_bandwidth(jd[c].sum(axis=1 - k) * widths[1 - k], e, n_c, dimensions=2)
            for k, e in enumerate((ex[c], ey[c]))
        ]
        jk[c] = st.kernel_density(jd[c], widths, bws)
    pair = f"({names[0]}, {names[1]})"
    return {
        "joint_x": (
            (case, "bin_x"),
            0.5 * (ex[:, 1:] + ex[:, :-1]),
            {"long_name": f"{names[0]} at the bin centre", "units": "1"},
        ),
        "joint_y": (
            (case, "bin_y"),
            0.5 * (ey[:, 1:] + ey[:, :-1]),
            {"long_name": f"{names[1]} at the bin centre", "units": "1"},
        ),
        "joint_density": ((case, "bin_x", "bin_y"), jd, {"long_name": f"joint stationary density of {pair}"}),
        "joint_kde": (
            (case, "bin_x", "bin_y"),
            jk,
            {"long_name": f"kernel estimate of the joint density of {pair} (Silverman bandwidth per axis)"},
        ),
    }
