r"""Lyapunov exponents along each realisation's own path (:func:`lyapunov`), the two-trajectory check
(:func:`two_trajectory_lle`), and the estimates from the engine's tangent logs with their intervals.

The engine's tangent recorder (:class:`solvers.Tangent`) re-orthonormalises
``k`` tangent vectors every interval ``T`` (``V = QR``) and logs
``log R_ii``. Over ``n`` logged intervals the exponents are

    lambda_i = (1 / (n T)) sum_{m=1..n} log R_ii(m)

(units: 1 / dimensionless time). Standard errors come from batch means over
the logged intervals (per path); across realisations the mean has a
t-interval.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

import solvers
from solvers.checks import check_int, check_real
from stochgear.analysis.chaos import MIN_SAMPLES, zero_one_test
from stochgear.core.execution import ProgressBar
from stochgear.core.manifest import stamp
from stochgear.core.problem import Problem, build_problem
from stochgear.core.registry import analysis
from stochgear.core.run import AVERAGING_FIELDS, AVERAGING_KEYWORDS, Averaging, Run, as_averaging, as_run
from stochgear.core.status import status_variable

TANGENT_WARMUP = Averaging.warmup  # periods of tangent integration before the averaging starts


BATCHES = Averaging.batches  # batch means for the per-path standard error


UNIT = "1 / dimensionless time"


def _t_quantile(dof, p):
    """Student's t quantile (``scipy.special.stdtrit``; imported here, on first use: a run that reports no
    interval does not pay its 0.1 s, and ``scipy.stats`` would cost a second)."""
    from scipy.special import stdtrit

    return stdtrit(dof, p)


def exponents_from_logs(logs: np.ndarray, interval: float, batches: int = BATCHES) -> dict:
    """Exponents, running estimates and batch-means standard errors from the recorded ``log R_ii``.

    Parameters
    ----------
    logs : ndarray (count, k, n)
        ``log R_ii`` per interval, vector and path.
    interval : float
        The renormalisation interval ``T``.
    batches : int
        Batch means for the standard error.

    Returns
    -------
    dict
        ``exponents`` (k, n); ``running`` (count, k, n): the estimate after each
        interval; ``stderr`` (k, n): the standard deviation of ``batches`` batch
        means over sqrt(batches) (NaN with fewer than 2 batches).
    """
    count = logs.shape[0]
    totals = np.cumsum(logs, axis=0)
    exponents = totals[-1] / (count * interval)
    running = totals / (interval * np.arange(1, count + 1))[:, None, None]
    B = min(int(batches), count)
    if B < 2:
        return dict(exponents=exponents, running=running, stderr=np.full(exponents.shape, np.nan))
    size = count // B
    means = _sum_in_order(logs[: B * size].reshape(B, size, *logs.shape[1:]), axis=1) / (size * interval)
    centred = means - _sum_in_order(means, axis=0) / B
    return dict(
        exponents=exponents, running=running, stderr=np.sqrt(_sum_in_order(centred**2, axis=0) / (B - 1)) / np.sqrt(B)
    )


def _sum_in_order(a: np.ndarray, axis: int) -> np.ndarray:
    """Sum along ``axis`` term after term: the same rounding whatever the other axes' sizes (numpy's
    ``sum`` adds pairwise along a contiguous axis, so one path alone would round differently)."""
    return np.take(np.cumsum(a, axis=axis), -1, axis=axis)


def confidence_interval(values: np.ndarray, axis: int, confidence: float = 0.95):
    """Mean and t-interval of ``values`` along ``axis``.

    Parameters
    ----------
    values : ndarray
        Values with the realisations along ``axis``.
    axis : int
        The realisation axis.
    confidence : float
        Level of the interval.

    Returns
    -------
    mean, low, high : ndarray
        ``values`` reduced over ``axis``; ``low``/``high`` are
        ``mean -/+ t_{(1+c)/2, R-1} s / sqrt(R)`` (NaN with one value).
    """
    v = np.moveaxis(np.asarray(values, dtype=float), axis, -1)
    R = v.shape[-1]
    mean = v.mean(axis=-1)
    if R < 2:
        nan = np.full(mean.shape, np.nan)
        return mean, nan, nan
    half = _t_quantile(R - 1, 0.5 + confidence / 2) * v.std(axis=-1, ddof=1) / np.sqrt(R)
    return mean, mean - half, mean + half


def lle_variables(lle: np.ndarray, stderr: np.ndarray, dim: str, batches: int, confidence: float = 0.95) -> dict:
    """Dataset variables of the largest exponent.

    Parameters
    ----------
    lle, stderr : ndarray (n_cases, R)
        Per-path exponent and its batch-means standard error.
    dim : str
        Name of the case dimension.
    batches : int
        Batches of the batch-means standard error.
    confidence : float
        Level of the interval.

    Returns
    -------
    dict
        ``lle``, ``lle_stderr`` (dim, realisation) and ``lle_mean``, ``lle_ci_low``,
        ``lle_ci_high`` (dim): a t-interval across realisations, or with one
        realisation the batch-means interval of that path.
    """
    if lle.shape[1] >= 2:
        mean, low, high = confidence_interval(lle, axis=1, confidence=confidence)
    else:
        half = _t_quantile(batches - 1, 0.5 + confidence / 2) * stderr[:, 0]
        mean, low, high = lle[:, 0], lle[:, 0] - half, lle[:, 0] + half
    return {
        "lle": ((dim, "realisation"), lle, {"long_name": "largest Lyapunov exponent", "units": UNIT}),
        "lle_stderr": (
            (dim, "realisation"),
            stderr,
            {"long_name": f"standard error of lle ({batches} batch means)", "units": UNIT},
        ),
        "lle_mean": ((dim,), mean, {"long_name": "lle mean over realisations", "units": UNIT}),
        "lle_ci_low": ((dim,), low, {"long_name": f"lower end of the {confidence:.0%} interval", "units": UNIT}),
        "lle_ci_high": ((dim,), high, {"long_name": f"upper end of the {confidence:.0%} interval", "units": UNIT}),
    }


def tangent_vectors(problem: Problem, spectrum) -> int:
    """The number of tangent vectors ``spectrum`` asks for (``False``: 1, ``True``: dim, an int ``k``).

    Parameters
    ----------
    problem : Problem
        The checked run.
    spectrum : bool or int
        ``False``: the largest exponent; ``True``: all ``dim`` (a phase form: ``dim - 1``, the neutral phase
        direction left out); an int ``k``: the ``k`` largest.

    Returns
    -------
    int
        ``False``: 1, ``True``: :attr:`Problem.tangent_dim`, an int ``k``: k (checked against it).
    """
    system = problem.system
    if system.tangent is None and system.jacobian is None:
        raise ValueError(f"system {system.name!r} needs a jacobian or a tangent for Lyapunov exponents")
    if spectrum is True:
        return problem.tangent_dim
    if spectrum is False:
        return 1
    k = check_int(spectrum, "spectrum", 1)
    if k > problem.tangent_dim:
        left_out = " (the neutral phase direction left out)" if problem.phase is not None else ""
        raise ValueError(f"spectrum must be <= dim={problem.tangent_dim}{left_out}; got {k}")
    return k


@analysis("lyapunov", groups={"averaging": (Averaging, AVERAGING_KEYWORDS)})
def lyapunov(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    averaging: Averaging = Averaging(),
    spectrum=False,
    zero_one: bool = True,
) -> xr.Dataset:
    """Lyapunov exponents per case and realisation, along each realisation's own noise path.

    Each path carries ``k`` tangent vectors, ``v' = A(t, x) v`` with ``A = df/dx`` (and the noise's own
    Jacobian term on a stochastic path), from ``transient - warmup`` periods on, re-orthonormalised by QR
    every forcing period ``T``. Over the ``n = periods`` recorded periods,
    ``lambda_i = (1 / (n T)) sum_j log R_ii(j)``; its standard error is that of ``batches`` batch means.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept parameter: :func:`~stochgear.core.problem.build_problem`.
    averaging : Averaging
        The transient, the periods averaged over, the batch means, the tangent warm-up and the level of
        the intervals across realisations (:class:`stochgear.Averaging`).
    spectrum : bool or int
        ``False``: the largest exponent only; ``True``: all ``dim``; an int ``k``: the ``k`` largest.
    zero_one : bool
        Also the 0-1 test's K on the section samples of coordinate ``response`` (gear: x9); needs
        ``averaging.periods >= 20``.

    Returns
    -------
    xarray.Dataset
        ``lle``, ``lle_stderr`` (case, realisation); ``lle_running`` (case, realisation, time);
        ``lle_mean``, ``lle_ci_low``, ``lle_ci_high`` (case): across realisations (t-interval;
        with one realisation, the batch-means interval of that path); with a spectrum
        ``exponents``, ``exponents_stderr`` (case, realisation, exponent), ``exponent_sum`` and
        ``exponents_mean`` (case, exponent); ``zero_one_K`` (case, realisation); ``section``
        (case, realisation, sample); ``status``; attribute ``manifest`` (and ``jacobian_trace``
        for the gear: what the spectrum must sum to). The case dimension is ``eps`` for the gear.
    """
    averaging = as_averaging(averaging)
    transient, periods, batches, warmup, confidence = (getattr(averaging, k) for k in AVERAGING_FIELDS)
    if zero_one and periods < MIN_SAMPLES:
        raise ValueError(
            f"zero_one=True needs at least {MIN_SAMPLES} section samples, one a period: averaging.periods >= "
            f"{MIN_SAMPLES}; got periods={periods} (pass zero_one=False for a shorter run)"
        )
    run = as_run(run)
    problem = build_problem(system, values, run, parameter=parameter)
    k = tangent_vectors(problem, spectrum)
    T = problem.period
    section = problem.section(transient, periods)
    tangent = problem.tangent(k, start=transient * T, count=periods, begin=max(0, transient - warmup) * T)
    bar = ProgressBar.open(run.progress, problem.n_paths, "lyapunov")
    sol = problem.run((transient + periods) * T, samples=[section], tangent=tangent, progress=bar)
    if bar is not None:
        bar.close()
    est = exponents_from_logs(sol.tangent_log, T, batches)
    exps = problem.split(est["exponents"], 1)  # (case, R, k)
    errs = problem.split(est["stderr"], 1)
    running = problem.split(est["running"][:, 0], 1)  # (case, R, count)
    case = problem.case_name
    poincare = problem.split(sol.samples[0][:, problem.response], 1)  # (case, R, sample)
    coords = problem.coords()
    del coords["state"]
    coords["time"] = (
        "time",
        (transient + np.arange(1, periods + 1)) * T,
        {"long_name": "time of each renormalisation", "units": "1"},
    )
    coords["sample"] = ("sample", np.arange(periods), {"long_name": "period index after the transient"})
    data = {
        **lle_variables(exps[..., 0], errs[..., 0], case, batches, confidence),
        "lle_running": (
            (case, "realisation", "time"),
            running,
            {"long_name": "running estimate of lle", "units": UNIT},
        ),
        "section": (
            (case, "realisation", "sample"),
            poincare,
            {"long_name": f"{problem.response_name} on the section t = kT", "units": "1"},
        ),
        "status": status_variable(problem.split(sol.status, 0), (case, "realisation")),
    }
    if k > 1:
        coords["exponent"] = ("exponent", np.arange(1, k + 1), {"long_name": "exponent index, largest first"})
        data["exponents"] = (
            (case, "realisation", "exponent"),
            exps,
            {"long_name": "Lyapunov exponents", "units": UNIT},
        )
        data["exponents_stderr"] = (
            (case, "realisation", "exponent"),
            errs,
            {"long_name": "standard errors of the exponents", "units": UNIT},
        )
        data["exponent_sum"] = (
            (case, "realisation"),
            exps.sum(axis=-1),
            {"long_name": "sum of the exponents", "units": UNIT},
        )
        data["exponents_mean"] = (
            (case, "exponent"),
            exps.mean(axis=1),
            {"long_name": "exponents, mean over realisations", "units": UNIT},
        )
    if zero_one:
        data["zero_one_K"] = (
            (case, "realisation"),
            zero_one_test(poincare, seed=problem.seed),
            {"long_name": "0-1 test K on the section samples (0 regular, 1 chaotic)"},
        )
    options = {name: getattr(averaging, name) for name in AVERAGING_FIELDS}
    attrs = {
        **problem.attrs("lyapunov", "Lyapunov exponents", **options, vectors=k, spectrum=spectrum, zero_one=zero_one),
    }
    trace = problem.jacobian_trace
    if trace is not None:
        attrs["jacobian_trace"] = trace
    return stamp(xr.Dataset(data, coords=coords, attrs=attrs))


@analysis("two_trajectory_lle", stamps=False)
def two_trajectory_lle(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    transient: int = 200,
    periods: int = 500,
    separation: float = 1e-8,
    batches: int = BATCHES,
) -> dict:
    """The largest exponent of a deterministic system by two nearby trajectories (Benettin), no Jacobian.

    A copy of each path starts ``separation`` away along a fixed direction; after
    every forcing period the distance ``d`` is measured, ``log(d / separation)``
    accumulated, and the copy pulled back to ``separation`` along the current
    difference (the run's fixed step; no noise).

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept parameter: :func:`~stochgear.core.problem.build_problem`.
    transient, periods : int
        Forcing periods discarded, then averaged over.
    separation : float
        The distance of the copy.
    batches : int
        Batches of the batch-means standard error.

    Returns
    -------
    dict
        ``lle`` (n_cases,) and its ``stderr`` (batch means).
    """
    problem = build_problem(system, values, run, parameter=parameter)
    if problem.noise.is_random:
        raise ValueError("two_trajectory_lle follows deterministic trajectories: the run takes no noise")
    transient, periods = check_int(transient, "transient", 0), check_int(periods, "periods", 1)
    separation = check_real(separation, "separation", low=0.0, low_open=True)
    T, dt, n = problem.period, problem.dt, problem.n_cases
    P = np.concatenate([problem.params] * 2, axis=1)
    q, system = problem.constants, problem.system
    x = solvers.solve(system, problem.x0, P[:, :n], q, t_span=(0.0, transient * T), dt=dt).final_state
    direction = np.random.default_rng(1).standard_normal(system.dim)
    if problem.phase is not None:
        direction[problem.phase] = 0.0  # the neutral phase direction is not one of the dynamics'
    y = x + separation * (direction / np.linalg.norm(direction))[:, None]
    logs = np.empty((periods, 1, n))
    for m in range(periods):
        t0 = (transient + m) * T
        end = solvers.solve(system, np.concatenate([x, y], axis=1), P, q, t_span=(t0, t0 + T), dt=dt).final_state
        x, y = end[:, :n], end[:, n:]
        d = np.linalg.norm(y - x, axis=0)
        logs[m, 0] = np.log(d / separation)
        y = x + (y - x) * (separation / d)
    est = exponents_from_logs(logs, T, batches)
    return dict(lle=est["exponents"][0], stderr=est["stderr"][0])
