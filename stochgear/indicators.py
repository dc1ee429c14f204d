r"""Stationary statistics, stochastic bifurcation indicators and gear indicators, as Datasets.

:func:`stationary_statistics` integrates each (eps or case, realisation) path
once and streams, inside the kernel, the moments of chosen quantities and the
histograms of a coordinate and of a pair (:class:`solvers.Moments`,
:class:`solvers.Histogram`); optionally a tangent vector for the top Lyapunov
exponent rides on the same run. The estimators and rules are those of
:mod:`stochgear.statistics`.

Gear indicators (per path, after the transient; ``q = x9`` the relative mesh
displacement over the half-backlash ``b``):

* contact zones: the fraction of time with ``q > b`` (drive-side contact),
  ``|q| <= b`` (no contact: the contact-loss fraction) and ``q < -b``
  (back-side contact);
* impact regime: *no impact* when the teeth never separate; *single-sided
  impact* when they separate and touch again on one flank only;
  *double-sided impact* when both flanks are touched; *no contact* when they
  never touch;
* dynamic load factor: the maximum of the dynamic mesh force
  ``F = k55(t) f(q) + 2 z55 q'`` over its time mean (the mean equals ``FT``
  on a bounded path);
* RMS of the dynamic transmission error: the standard deviation of ``q``
  about its time mean.

Critical eps (:func:`critical_eps`): a realisation is *complex* at ``eps``
when, by the chosen criterion, ``lle - z lle_stderr > 0`` (``"lle"``), the
0-1 test gives ``K > k_min`` (``"zero_one"``), or both (``"both"``, the
default); its critical eps is the first eps of the grid where it is complex.
The ensemble value is a quantile (the median by default) of the
realisations' critical eps, with a percentile-bootstrap interval.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import xarray as xr
from scipy import signal

import solvers
from solvers.checks import check_int

from . import statistics as st
from .chaos import zero_one_test
from .ensemble import Problem, ProgressBar, build_problem, check_averaging
from .exponents import BATCHES, TANGENT_WARMUP, confidence_interval, exponents_from_logs, lle_variables
from .status import status_variable

GEAR_OBSERVABLES = ("mesh_force", "drive_contact", "back_contact")
ZONES = ("drive-side contact", "no contact", "back-side contact")
REGIMES = ("no impact", "single-sided impact", "double-sided impact", "no contact")
CRITERIA = ("both", "lle", "zero_one")


PILOT_PERIODS = 20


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
    tangent = (
        solvers.Tangent(vectors=1, interval=T, start=transient * T, count=PILOT_PERIODS, begin=transient * T)
        if lyapunov
        else None
    )
    sol = pilot.run(
        (transient + PILOT_PERIODS) * T, moments=solvers.Moments(tuple(q_idx), transient * T, 1), tangent=tangent
    )
    n_paths_per_case = problem.realisations
    lo, hi = sol.moments[0, :, 4], sol.moments[0, :, 5]  # (nq, cases)
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    pad = span + 1e-6 * (1.0 + np.abs(np.nan_to_num(hi + lo)))
    lo = np.where(np.isfinite(lo), lo - pad, -1.0)
    hi = np.where(np.isfinite(hi), hi + pad, 1.0)
    return np.repeat(lo, n_paths_per_case, axis=1), np.repeat(hi, n_paths_per_case, axis=1)  # (nq, paths)


def stationary_statistics(
    system_or_params=None,
    eps=None,
    *,
    noise=None,
    realisations: int = 1,
    seed: int = 0,
    transient: int = 200,
    periods: int = 300,
    steps_per_period: int = 256,
    method: str | None = None,
    model="helical",
    quantities=None,
    density=None,
    density_range=None,
    density_bins: int = 240,
    joint=None,
    joint_range=None,
    joint_bins: int = 60,
    points_per_period: int = 64,
    batches: int = BATCHES,
    confidence: float = 0.95,
    ensemble_times=None,
    lyapunov: bool = False,
    warmup: int = TANGENT_WARMUP,
    bandwidth=None,
    z: float = 3.0,
    floor: float = 0.01,
    x0=None,
    params=None,
    constants=None,
    period: float = 1.0,
    response=0,
    parameter: str | None = None,
    bound: float = 1e6,
    progress: bool = False,
) -> xr.Dataset:
    """Moments, densities, mode counts (and gear indicators, LLE) per eps (or case) and realisation.

    Parameters
    ----------
    system_or_params : GearParams, None or solvers.System
        As in :func:`stochgear.lyapunov` (a user system needs ``x0``, ``params``,
        ``constants``, ``period``; its cases form the dimension ``case``).
    eps : float or array_like (n_cases,) or None
        The gear's stiffness amplitudes (``None``: ``params.eps``), or the values of a user system's
        swept ``parameter``.
    noise : NoiseModel or None
        The random perturbation (:mod:`stochgear.noise`; ``None``: deterministic). For a user system
        its ``target`` is a parameter name or row.
    realisations : int
        Realisations per case (independent draws of the noise).
    seed : int
        Seed of every draw, in [0, 2^64).
    transient, periods : int
        Periods discarded, then streamed.
    steps_per_period : int
        Fixed steps per forcing period (the first step of an adaptive method).
    method : str or None
        A method of :data:`solvers.METHOD_TABLE` (``None``: the noise model's default).
    model : str or GearModel
        The gear model, ``"helical"`` or ``"spur"``.
    quantities : sequence of str or None
        Quantities whose moments are streamed (state names or observables such as
        ``"mesh_force"``); default: the gear's x9, x10 and mesh force, or a user system's state.
    density, joint : str, (str, str) or None
        The coordinate of the 1-D density (default: the response, x9) and the pair of
        the joint density (gear default ``("x9", "x10")``; ``()`` for none).
    density_range, joint_range, density_bins, joint_bins : (float, float) or None, and int
        Histogram ranges (gear defaults cover the paper's regimes; required for a
        user system) and bins; points outside are counted in ``outside_fraction``.
    points_per_period : int
        Grid points per period that the statistics count: every ``steps_per_period // points_per_period``-th
        step (attribute ``stride``; 4 at the default 256 steps per period). A contact shorter
        than that stride can escape the impact regime; pass ``points_per_period=steps_per_period``
        to count every step.
    batches, confidence : int, float
        Batches of the batch-means intervals, and the level of every interval.
    ensemble_times : sequence of int or None
        Periods after the transient at which the ensemble moments across realisations
        are taken (needs realisations >= 3).
    lyapunov : bool
        Also the top Lyapunov exponent (tangent vector over ``warmup`` transient periods
        and the streamed ones) and the 0-1 test on the section.
    warmup : int
        Periods of the transient (its last ones) in which the tangent vectors already run, to align
        with the leading directions.
    bandwidth : float or None
        Kernel bandwidth of the 1-D density; default Silverman's rule per eps, and for the gear's
        response at least the RMS distance it moves between two counted points (RMS velocity times
        the stride): a periodic orbit sampled in phase gives a comb of repeated values, not a density.
    z, floor : float
        The mode-significance rule (:mod:`stochgear.statistics`).
    x0 : array_like (dim,) or (n_cases, dim) or None
        Initial states (the gear: ``None`` is the static equilibrium).
    params : array_like (n_params,) or (n_cases, n_params) or None
        A user system's parameters (without ``parameter``, the rows are the cases).
    constants : sequence of float or None
        A user system's constants.
    period : float or None
        A user system's forcing period (the section interval).
    response : int or str
        A user system's response coordinate, a state index or name.
    parameter : str or None
        A user system's swept parameter (one of ``system.param_names``), whose values ``eps`` holds.
    bound : float
        A path whose state leaves ``|x_k| <= bound`` is stopped and flagged (status, NaN records).
    progress : bool
        Show a progress bar.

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
        (eps, ensemble_time, quantity, statistic); gear: ``contact_fraction`` (eps, realisation,
        zone), ``contact_loss_fraction``, ``impact_regime``, ``dynamic_load_factor``, ``rms_dte``;
        with ``lyapunov`` the variables of :func:`stochgear.lyapunov` ``lle``... and ``zero_one_K``.
    """
    transient, periods, batches, warmup, confidence = check_averaging(transient, periods, batches, warmup, confidence)
    density_bins = check_int(density_bins, "density_bins", 2)
    joint_bins = check_int(joint_bins, "joint_bins", 2)
    points_per_period = check_int(points_per_period, "points_per_period", 1)
    if not isinstance(lyapunov, bool):
        raise ValueError(f"lyapunov must be True or False; got {lyapunov!r}")
    for name, val in (("z", z), ("floor", floor)):
        if not (np.isfinite(val) and val >= 0):
            raise ValueError(f"{name} must be >= 0; got {val}")
    problem = build_problem(
        system_or_params,
        eps,
        parameter=parameter,
        model=model,
        x0=x0,
        params=params,
        constants=constants,
        period=period,
        response=response,
        noise=noise,
        realisations=realisations,
        seed=seed,
        method=method,
        steps_per_period=steps_per_period,
        bound=bound,
    )
    R, seed = problem.realisations, problem.seed
    gear = problem.gear is not None
    system = problem.system
    names = system.quantity_names
    resp = names[problem.response]
    gear_quantities = (resp, names[problem.response + 1]) + GEAR_OBSERVABLES if gear else ()
    quantities = list(gear_quantities or system.state_names) if quantities is None else list(quantities)
    quantities += [q for q in gear_quantities if q not in quantities]  # the gear indicators need them
    q_idx = [system.quantity_index(q) for q in quantities]
    quantities = [names[i] for i in q_idx]
    density = resp if density is None else density
    d_idx = system.quantity_index(density)
    if joint is None:  # the gear's mesh displacement and velocity
        joint = (resp, names[problem.response + 1]) if gear else ()
    joint = tuple(joint)
    if joint and len(joint) != 2:
        raise ValueError(f"joint must be a pair of quantities or (); got {joint!r}")
    j_idx = [system.quantity_index(q) for q in joint]
    ranges = {}
    if density_range is not None:
        ranges[d_idx] = _check_range(names[d_idx], density_range)
    if j_idx and joint_range is not None:
        if len(joint_range) != 2:
            raise ValueError(f"joint_range must be a pair of (low, high) ranges; got {joint_range!r}")
        for i, r in zip(j_idx, joint_range):
            ranges[i] = _check_range(names[i], r)
    if ensemble_times is not None:
        ensemble_times = [check_int(k, "ensemble_times", 0) for k in np.atleast_1d(ensemble_times).tolist()]
        if max(ensemble_times) > periods:
            raise ValueError(
                f"ensemble_times must be periods after the transient in [0, {periods}]; got {ensemble_times}"
            )
        if R < 3:
            raise ValueError(f"ensemble_times needs realisations >= 3; got {R}")
    if not (bandwidth is None or (np.isfinite(bandwidth) and bandwidth > 0)):
        raise ValueError(f"bandwidth must be > 0 or None; got {bandwidth}")

    T = problem.period
    start = transient * T
    n_cases = problem.n_cases
    missing = [i for i in [d_idx] + j_idx if i not in ranges]
    if missing:  # a range per case, shared by its realisations
        lo, hi = _pilot_ranges(problem, transient, missing, lyapunov)
        ranges.update({i: (lo[k], hi[k]) for k, i in enumerate(missing)})
    stride = max(1, problem.steps_per_period // points_per_period)
    hist = [solvers.Histogram((d_idx,), (ranges[d_idx][0],), (ranges[d_idx][1],), (density_bins,), start, stride)]
    if j_idx:
        hist.append(
            solvers.Histogram(
                tuple(j_idx),
                tuple(ranges[i][0] for i in j_idx),
                tuple(ranges[i][1] for i in j_idx),
                (joint_bins, joint_bins),
                start,
                stride,
            )
        )
    samples = []
    if ensemble_times is not None:
        samples.append(solvers.Samples(start, T, periods + 1))
    if lyapunov:
        samples.append(solvers.Samples(start, T, periods))
    tangent = (
        solvers.Tangent(vectors=1, interval=T, start=start, count=periods, begin=max(0, transient - warmup) * T)
        if lyapunov
        else None
    )
    bar = ProgressBar.open(progress, problem.n_paths, "statistics")
    sol = problem.run(
        (transient + periods) * T,
        samples=samples,
        tangent=tangent,
        moments=solvers.Moments(tuple(q_idx), start, batches, stride),
        histograms=hist,
        progress=bar,
    )
    if bar is not None:
        bar.close()
    case = problem.case_name
    split = problem.split

    mom = st.moments_from_sums(sol.moments, sol.moment_counts, sol.moment_shift, confidence)
    per_path = {k: split(np.moveaxis(mom[k], 0, 1)) for k in ("estimate", "stderr", "low", "high")}  # (c, R, nq, 4)
    mean, low, high = confidence_interval(per_path["estimate"], axis=1, confidence=confidence)
    dims4 = (case, "realisation", "quantity", "statistic")
    data = {
        "moment": (
            dims4,
            per_path["estimate"],
            {"long_name": "time statistic after the transient", "kurtosis": "m4 / m2^2 (3 for a normal law)"},
        ),
        "moment_stderr": (dims4, per_path["stderr"], {"long_name": f"standard error ({batches} batch means)"}),
        "moment_low": (dims4, per_path["low"], {"long_name": f"lower end of the {confidence:.0%} interval"}),
        "moment_high": (dims4, per_path["high"], {"long_name": f"upper end of the {confidence:.0%} interval"}),
        "moment_mean": ((case, "quantity", "statistic"), mean, {"long_name": "time statistic, mean over realisations"}),
        "moment_mean_low": ((case, "quantity", "statistic"), low, {"long_name": "t-interval across realisations"}),
        "moment_mean_high": ((case, "quantity", "statistic"), high, {"long_name": "t-interval across realisations"}),
        "minimum": ((case, "realisation", "quantity"), split(mom["minimum"]), {"long_name": "minimum over time"}),
        "maximum": ((case, "realisation", "quantity"), split(mom["maximum"]), {"long_name": "maximum over time"}),
    }
    n_paths = n_cases * R

    # (cases, bins + 1): the range of each case (shared by its realisations)
    def case_edges(i, bins):  # numpydoc ignore=GL08
        lo, hi = (np.broadcast_to(np.asarray(v, dtype=float), (n_paths,)).reshape(n_cases, R)[:, 0] for v in ranges[i])
        return np.linspace(lo, hi, bins + 1, axis=-1)

    counts = split(sol.histograms[0])  # (c, R, cells)
    min_bandwidth = 0.0
    if gear and d_idx == problem.response:  # at least the RMS distance the response moves between counted points
        v = per_path["estimate"][:, :, quantities.index(names[d_idx + 1])]  # velocity statistics (c, R, 4)
        min_bandwidth = np.sqrt(np.nanmean(v[..., 0] ** 2 + v[..., 1], axis=1)) * stride * problem.dt
    density_vars = _density_vars(
        counts, case_edges(d_idx, density_bins), bandwidth, min_bandwidth, z, floor, case, names[d_idx]
    )
    data.update(density_vars)
    outside = density_vars["outside_fraction"][1]
    coords = problem.coords()
    del coords["state"]
    coords |= {
        "quantity": ("quantity", quantities, {"long_name": "streamed quantity"}),
        "statistic": ("statistic", list(st.STATISTICS)),
        "bin": ("bin", np.arange(density_bins), {"long_name": "density bin index"}),
        "cell": (
            "cell",
            np.arange(counts.shape[-1]),
            {"long_name": "histogram cell: 0 below the range, 1..bins, bins+1 above"},
        ),
    }
    if j_idx:
        jcounts = np.moveaxis(sol.histograms[1], -1, 0).reshape((n_cases, R) + sol.histograms[1].shape[:2])
        data.update(
            _joint_vars(
                jcounts.sum(axis=1),
                case_edges(j_idx[0], joint_bins),
                case_edges(j_idx[1], joint_bins),
                case,
                [names[i] for i in j_idx],
            )
        )
        coords["bin_x"] = ("bin_x", np.arange(joint_bins))
        coords["bin_y"] = ("bin_y", np.arange(joint_bins))
    if np.nanmax(outside, initial=0.0) > 0.01:
        warnings.warn(
            f"up to {np.nanmax(outside):.1%} of the points fall outside the density range; widen density_range",
            RuntimeWarning,
            stacklevel=2,
        )
    k_samp = 0
    if ensemble_times is not None:
        X = sol.samples[0][ensemble_times]  # (times, dim, paths)
        times = start + T * np.asarray(ensemble_times, dtype=float)
        path_parameters = problem.path_parameters()[0]
        rows = [
            X[:, i]
            if i < system.dim
            else np.stack(
                [
                    system.evaluate_observables(t, x, path_parameters, problem.constants)[i - system.dim]
                    for t, x in zip(times, X)
                ]
            )
            for i in q_idx
        ]
        vals = split(np.stack(rows, axis=1))  # (c, R, times, nq)
        ens = st.ensemble_moments(vals, axis=1, confidence=confidence)  # (4, c, times, nq)
        dims_e = (case, "ensemble_time", "quantity", "statistic")
        coords["ensemble_time"] = (
            "ensemble_time",
            times,
            {"long_name": "time of the ensemble statistics", "units": "1"},
        )
        for key, suffix in (("estimate", ""), ("stderr", "_stderr"), ("low", "_low"), ("high", "_high")):
            data["ensemble_moment" + suffix] = (
                dims_e,
                np.moveaxis(ens[key], 0, -1),
                {"long_name": f"ensemble statistic across realisations ({key}, jackknife)"},
            )
        k_samp = 1
    if lyapunov:
        est = exponents_from_logs(sol.tangent_log, T, batches)
        data.update(lle_variables(split(est["exponents"][0]), split(est["stderr"][0]), case, batches, confidence))
        poincare = split(sol.samples[k_samp][:, problem.response], 1)
        data["zero_one_K"] = (
            (case, "realisation"),
            zero_one_test(poincare, seed=seed),
            {"long_name": "0-1 test K on the section samples (0 regular, 1 chaotic)"},
        )
    if gear:
        data.update(
            _gear_indicators(
                per_path["estimate"][..., 0],
                per_path["estimate"][..., 1],
                split(mom["maximum"]),
                quantities,
                resp,
                case,
            )
        )
        coords["zone"] = ("zone", list(ZONES))
    data["status"] = status_variable(split(sol.status, 0), (case, "realisation"))
    return xr.Dataset(
        data,
        coords=coords,
        attrs={
            "title": f"stochgear stationary statistics, {problem.model}",
            "model": problem.model,
            "period": T,
            "density_quantity": names[d_idx],
            "response": resp,
            "stride": stride,
            "manifest": problem.manifest(
                "stationary_statistics",
                transient=transient,
                periods=periods,
                quantities=quantities,
                density=names[d_idx],
                density_range=density_range,
                density_bins=density_bins,
                points_per_period=points_per_period,
                joint=list(joint),
                joint_range=joint_range,
                joint_bins=joint_bins,
                batches=batches,
                confidence=confidence,
                lyapunov=lyapunov,
                z=z,
                floor=floor,
            ),
        },
    )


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


def _gear_indicators(mean, variance, maximum, quantities, response, case) -> dict:
    """Contact zones, impact regime, dynamic load factor and RMS DTE from the streamed time means
    ``mean`` and maxima (case, realisation, quantity) (the contact indicators are 0/1, so their
    power sums, and the fractions, are exact)."""
    q = {name: i for i, name in enumerate(quantities)}
    drive, back = mean[..., q["drive_contact"]], mean[..., q["back_contact"]]
    frac = np.stack([drive, 1.0 - drive - back, back], axis=-1)
    touched_drive, touched_back = maximum[..., q["drive_contact"]] > 0, maximum[..., q["back_contact"]] > 0
    regime = np.where(
        ~touched_drive & ~touched_back, 3, np.where(frac[..., 1] == 0, 0, np.where(touched_drive & touched_back, 2, 1))
    )
    labels = np.asarray(REGIMES, dtype=object)[regime].astype(str)
    labels = np.where(np.isfinite(drive), labels, "diverged")
    iq, iF = q[response], q["mesh_force"]
    with np.errstate(divide="ignore", invalid="ignore"):
        dlf = maximum[..., iF] / mean[..., iF]
    return {
        "contact_fraction": ((case, "realisation", "zone"), frac, {"long_name": "fraction of time in each zone"}),
        "contact_loss_fraction": (
            (case, "realisation"),
            frac[..., 1],
            {"long_name": "fraction of time with the teeth apart (|q| <= b)"},
        ),
        "impact_regime": ((case, "realisation"), labels, {"long_name": "impact regime", "values": ", ".join(REGIMES)}),
        "dynamic_load_factor": ((case, "realisation"), dlf, {"long_name": "max over mean of the dynamic mesh force"}),
        "rms_dte": (
            (case, "realisation"),
            np.sqrt(variance[..., iq]),
            {"long_name": "RMS of the dynamic transmission error (sd of q)", "units": "1"},
        ),
    }


def p_bifurcations(ds: xr.Dataset) -> list[tuple]:
    """P-bifurcation points of a :func:`stationary_statistics` Dataset: where ``modes`` changes along
    its first dimension, ``(midpoint, left, right, modes_left, modes_right)``.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stationary_statistics` result.

    Returns
    -------
    list of tuple
        ``(midpoint, left, right, modes_left, modes_right)`` where ``modes`` changes.
    """
    dim = ds.modes.dims[0]
    order = np.argsort(ds[dim].values)
    return st.change_points(ds.modes.values[order], ds[dim].values[order])


def d_bifurcations(ds: xr.Dataset) -> list[dict]:
    """D-bifurcation points (sign changes of ``lle_mean`` with its interval) along the first dimension.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stationary_statistics` result.

    Returns
    -------
    list of dict
        As :func:`stochgear.statistics.d_bifurcations`.
    """
    if "lle_mean" not in ds:
        raise ValueError("the Dataset has no 'lle_mean': use lyapunov=True or stochgear.lyapunov()")
    dim = ds.lle_mean.dims[0]
    order = np.argsort(ds[dim].values)
    return st.d_bifurcations(
        ds.lle_mean.values[order], ds.lle_ci_low.values[order], ds.lle_ci_high.values[order], ds[dim].values[order]
    )


def complex_flags(ds: xr.Dataset, *, criterion: str = "both", z: float = 2.0, k_min: float = 0.5) -> xr.DataArray:
    """Per (eps, realisation): complex response by ``criterion`` (module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stochgear.lyapunov` result (``lle``, ``lle_stderr``, ``zero_one_K``).
    criterion : {"both", "lle", "zero_one"}
        Which test marks a path complex (module docstring).
    z : float
        Standard errors by which the exponent must exceed 0.
    k_min : float
        The 0-1 test's K above which the response counts as chaotic.

    Returns
    -------
    xarray.DataArray of bool (eps, realisation)
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}; got {criterion!r}")
    need = {"both": ("lle", "zero_one_K"), "lle": ("lle",), "zero_one": ("zero_one_K",)}[criterion]
    for var in need:
        if var not in ds:
            raise ValueError(f"criterion {criterion!r} needs {var!r} in the Dataset (stochgear.lyapunov output)")
    chaotic_lle = (ds.lle - z * ds.lle_stderr) > 0 if "lle" in need else True
    chaotic_k = ds.zero_one_K > k_min if "zero_one_K" in need else True
    return xr.DataArray(np.asarray(chaotic_lle & chaotic_k), dims=ds.lle.dims if "lle" in ds else ds.zero_one_K.dims)


def critical_eps(
    ds: xr.Dataset,
    *,
    criterion: str = "both",
    z: float = 2.0,
    k_min: float = 0.5,
    quantile: float = 0.5,
    confidence: float = 0.95,
    n_resamples: int = 2000,
    seed: int = 0,
) -> xr.Dataset:
    """First eps of complex response per realisation, and its ensemble quantile with a bootstrap interval.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stochgear.lyapunov` result over eps (``lle``, ``lle_stderr``, ``zero_one_K``).
    criterion : {"both", "lle", "zero_one"}
        Which test marks a path complex (module docstring).
    z : float
        Standard errors by which the exponent must exceed 0.
    k_min : float
        The 0-1 test's K above which the response counts as chaotic.
    quantile : float
        The ensemble quantile of the realisations' critical eps.
    confidence : float
        Level of the bootstrap interval.
    n_resamples : int
        Bootstrap resamples.
    seed : int
        Seed of the bootstrap.

    Returns
    -------
    xarray.Dataset
        ``critical`` (realisation; ``inf``: not complex anywhere on the grid), and scalars
        ``critical_eps``, ``ci_low``, ``ci_high``, ``found_fraction``.
    """
    if "eps" not in ds.dims:
        raise ValueError("critical_eps needs a Dataset over eps")
    if not 0 < quantile < 1:
        raise ValueError(f"quantile must be in (0, 1); got {quantile}")
    flags = complex_flags(ds, criterion=criterion, z=z, k_min=k_min)
    order = np.argsort(ds.eps.values)
    crit = st.first_crossing(flags.values[order], ds.eps.values[order])  # (realisation,)
    est, low, high = st.bootstrap_quantile(crit, quantile, confidence=confidence, n_resamples=n_resamples, seed=seed)
    return xr.Dataset(
        {
            "critical": (("realisation",), crit, {"long_name": "first eps of complex response (inf: none)"}),
            "critical_eps": ((), est, {"long_name": f"quantile {quantile} of the realisations' critical eps"}),
            "ci_low": ((), low, {"long_name": f"{confidence:.0%} percentile-bootstrap interval"}),
            "ci_high": ((), high, {"long_name": f"{confidence:.0%} percentile-bootstrap interval"}),
            "found_fraction": ((), float(np.isfinite(crit).mean()), {"long_name": "realisations complex somewhere"}),
        },
        coords={"realisation": ds.realisation.values},
        attrs={"criterion": criterion, "z": z, "k_min": k_min, "quantile": quantile, "confidence": confidence},
    )


def diagram_indicators(diagram: xr.Dataset, reference: xr.Dataset | None = None, *, tol: float = 0.01) -> xr.Dataset:
    """Spread and cluster count of the Poincare cloud per eps of a :func:`stochgear.bifurcation` Dataset.

    Parameters
    ----------
    diagram : xarray.Dataset
        A :func:`stochgear.bifurcation` result.
    reference : xarray.Dataset or None
        The deterministic diagram on the same eps grid.
    tol : float
        Cluster distance, as a fraction of each coordinate's range over the whole diagram.

    Returns
    -------
    xarray.Dataset
        ``spread`` (eps): RMS distance of the response samples (all realisations) to the nearest sample
        of the ``reference`` diagram at the same eps; ``clusters`` (eps, realisation): single-linkage
        clusters of the section points (response, velocity), each coordinate divided by its range, at
        distance ``tol``; and ``clusters_median`` (eps).
    """
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be > 0; got {tol}")
    pc = diagram.poincare.values  # (eps, R, sample)
    names = [str(v) for v in diagram.state.values]
    i = names.index(diagram.attrs.get("response", names[0]))
    pts = diagram.section.values[..., i : i + 2]  # (eps, R, sample, 2)
    scale = np.nanmax(pts, axis=(0, 1, 2)) - np.nanmin(pts, axis=(0, 1, 2))
    pts = pts / np.where(scale > 0, scale, 1.0)
    clusters = np.array([[st.cluster_count(pts[e, r], tol) for r in range(pc.shape[1])] for e in range(pc.shape[0])])
    data = {
        "clusters": (
            ("eps", "realisation"),
            clusters,
            {"long_name": f"clusters of the section at distance {tol} of its range"},
        ),
        "clusters_median": (("eps",), np.median(clusters, axis=1), {"long_name": "median cluster count"}),
    }
    if reference is not None:
        if reference.eps.size != diagram.eps.size or not np.allclose(reference.eps.values, diagram.eps.values):
            raise ValueError("reference must be a diagram on the same eps grid")
        ref = reference.poincare.values
        data["spread"] = (
            ("eps",),
            np.array([st.cloud_spread(pc[e], ref[e]) for e in range(pc.shape[0])]),
            {"long_name": "RMS distance of the cloud to the reference diagram", "units": "1"},
        )
    return xr.Dataset(
        data, coords={"eps": diagram.eps.values, "realisation": diagram.realisation.values}, attrs={"tol": tol}
    )


def psd(sim: xr.Dataset, *, coordinate: str | None = None, nperseg: int | None = None) -> xr.DataArray:
    """Welch power spectral density of a coordinate of :func:`stochgear.simulate` output, averaged over realisations.

    Parameters
    ----------
    sim : xarray.Dataset
        A :func:`stochgear.simulate` result.
    coordinate : str or None
        The state coordinate (default the response).
    nperseg : int or None
        Welch segment length (default: the record, at most 4096).

    Returns
    -------
    xarray.DataArray (eps, frequency)
        Frequency in cycles per dimensionless time; the attribute ``mesh_frequency`` is ``w / (2 pi)``
        (the harmonics are its multiples).
    """
    coordinate = sim.attrs.get("response", "x9") if coordinate is None else coordinate
    x = sim.x.sel(state=coordinate).values  # (eps, R, time)
    t = sim.time.values
    if t.size < 16:
        raise ValueError(f"psd needs at least 16 time points; got {t.size}")
    fs = 1.0 / (t[1] - t[0])
    nperseg = min(t.size, 4096) if nperseg is None else check_int(nperseg, "nperseg", 8)
    ok = np.all(np.isfinite(x), axis=-1)
    f, p = signal.welch(np.where(ok[..., None], x, 0.0), fs=fs, nperseg=nperseg, axis=-1)
    with np.errstate(invalid="ignore"):
        p = np.nansum(np.where(ok[..., None], p, np.nan), axis=1) / ok.sum(axis=1)[:, None]
    mesh = 1.0 / float(sim.attrs["mesh_period"])
    return xr.DataArray(
        p,
        dims=("eps", "frequency"),
        coords={"eps": sim.eps.values, "frequency": ("frequency", f, {"long_name": "frequency", "units": "1 / time"})},
        attrs={
            "long_name": f"power spectral density of {coordinate} (Welch)",
            "mesh_frequency": mesh,
            "coordinate": coordinate,
        },
    )
