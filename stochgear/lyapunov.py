r"""Lyapunov exponents along each realisation's own path, and the two-trajectory check.

Method (tangent dynamics). ``k`` tangent vectors follow the linearisation of
the scheme that integrates the state, with the same steps and the same noise:
``dv = J(t, x) v dt`` for the ODE readings (RK4 applied to the variational
equation, which is the exact derivative of the RK4 step), and for white noise
on a parameter with direction ``g = da/dp`` also ``s (dg/dx) v dW`` (and the
linearised Milstein term ``g'(g' v)``; the curvature term ``g''[g, v]`` is
dropped, which is exact when ``g`` is piecewise affine in the state, as for
every gear target). Every mesh period the vectors are re-orthonormalised
(``V = QR``, modified Gram-Schmidt); the exponents are

    lambda_i = (1 / (n T)) sum_{m=1..n} log R_ii(m)

over the ``n`` periods after the transient (units: 1 / dimensionless time).

The backlash ``f`` is continuous with a jump in its slope at ``|x9| = b``.
A saltation correction is needed only where the vector field jumps across a
switching surface; here ``a(t, x)`` is continuous, so the flow is Lipschitz
and its derivative along a path that crosses ``|x9| = b`` transversally is
the product of the Jacobians on either side, which the tangent integration
builds step by step (the step that straddles the crossing has an O(h) local
error in the tangent, not an O(1) jump). The test suite checks the tangent
estimate against the two-trajectory estimate (:func:`two_trajectory_lle`),
which needs no Jacobian at all.

Standard errors come from batch means over the recorded periods (per path);
across realisations the mean has a t-interval.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

import solvers
from solvers.checks import check_int

from .chaos import zero_one_test
from .ensemble import Problem, ProgressBar, build_problem, check_averaging
from .exponents import BATCHES, TANGENT_WARMUP, UNIT, exponents_from_logs, lle_variables
from .manifest import stamp
from .models import GearModel, get_model
from .params import GearParams
from .status import status_variable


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


def lyapunov(
    system_or_params=None,
    eps=None,
    *,
    noise=None,
    realisations: int = 1,
    seed: int = 0,
    transient: int = 200,
    periods: int = 500,
    steps_per_period: int = 256,
    spectrum=False,
    warmup: int = TANGENT_WARMUP,
    method: str | None = None,
    model="helical",
    x0=None,
    params=None,
    constants=None,
    period: float | None = None,
    response=0,
    parameter: str | None = None,
    batches: int = BATCHES,
    confidence: float = 0.95,
    zero_one: bool = True,
    bound: float = 1e6,
    progress: bool = False,
) -> xr.Dataset:
    """Lyapunov exponents per case and realisation, along each realisation's own noise path.

    Parameters
    ----------
    system_or_params : GearParams, None or solvers.System
        A :class:`GearParams` (or ``None``: the defaults) for the gear ``model``
        swept over ``eps``; or a user-defined :class:`solvers.System` with a
        ``jacobian`` or ``tangent``, given ``x0`` (dim,) or (n_cases, dim), ``params``
        (n_params,) or (n_cases, n_params), ``constants`` and ``period`` (the
        renormalisation interval, the gear's mesh period), with dimension ``case``
        (or, with ``parameter``, the swept parameter whose values ``eps`` holds).
    eps : float or array_like (n_cases,) or None
        The gear's stiffness amplitudes (``None``: ``params.eps``), or the values of a user system's
        swept ``parameter``.
    noise : NoiseModel or None
        As in :func:`stochgear.bifurcation` (for a user system, ``target`` is a parameter name or row).
    realisations : int
        Realisations per case (independent draws of the noise).
    seed : int
        Seed of every draw, in [0, 2^64).
    transient, periods : int
        Periods discarded, then averaged over.
    steps_per_period : int
        Fixed steps per forcing period (the first step of an adaptive method).
    spectrum : bool or int
        ``False``: the largest exponent only; ``True``: all ``dim``; an int ``k``: the ``k`` largest.
    warmup : int
        Periods of the transient (its last ones) in which the tangent vectors already
        run, to align with the leading directions; before them the state runs alone.
    method : str or None
        A method of :data:`solvers.METHOD_TABLE` (``None``: the noise model's default).
    model : str or GearModel
        The gear model, ``"helical"`` or ``"spur"``.
    x0 : array_like (dim,) or (n_cases, dim) or None
        Initial states (the gear: ``None`` is the static equilibrium).
    params : array_like (n_params,) or (n_cases, n_params) or None
        A user system's parameters (without ``parameter``, the rows are the cases).
    constants : sequence of float or None
        A user system's constants.
    period : float or None
        A user system's renormalisation interval (its forcing period; default 1). The gear's is its mesh
        period ``2 pi / GearParams.w`` and takes none.
    response : int or str
        A user system's response coordinate, a state index or name.
    parameter : str or None
        A user system's swept parameter (one of ``system.param_names``), whose values ``eps`` holds.
    batches : int
        Batch means for the per-path standard error.
    confidence : float
        Level of the intervals across realisations.
    zero_one : bool
        Also the 0-1 test's K on the section samples of coordinate ``response`` (gear: x9).
    bound : float
        A path whose state leaves ``|x_k| <= bound`` is stopped and flagged (NaN exponents).
    progress : bool
        Show a progress bar.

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
    transient, periods, batches, warmup, confidence = check_averaging(transient, periods, batches, warmup, confidence)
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
    k = tangent_vectors(problem, spectrum)
    T = problem.period
    section = problem.section(transient, periods)
    tangent = problem.tangent(k, start=transient * T, count=periods, begin=max(0, transient - warmup) * T)
    bar = ProgressBar.open(progress, problem.n_paths, "lyapunov")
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
    attrs = {
        "title": f"stochgear Lyapunov exponents, {problem.model}",
        "model": problem.model,
        "period": T,
        "manifest": problem.manifest(
            "lyapunov",
            transient=transient,
            periods=periods,
            vectors=k,
            spectrum=spectrum,
            zero_one=zero_one,
            warmup=warmup,
            batches=batches,
            confidence=confidence,
        ),
    }
    trace = problem.jacobian_trace
    if trace is not None:
        attrs["jacobian_trace"] = trace
    return stamp(xr.Dataset(data, coords=coords, attrs=attrs))


def two_trajectory_lle(
    params: GearParams | None = None,
    eps=None,
    *,
    transient: int = 200,
    periods: int = 500,
    steps_per_period: int = 256,
    separation: float = 1e-8,
    model="helical",
    batches: int = BATCHES,
) -> dict:
    """The largest exponent of the deterministic gear by two nearby trajectories (Benettin), no Jacobian.

    A copy of each path starts ``separation`` away along a fixed direction; after
    every mesh period the distance ``d`` is measured, ``log(d / separation)``
    accumulated, and the copy pulled back to ``separation`` along the current
    difference.

    Parameters
    ----------
    params : GearParams or None
        The gear (default ``GearParams()``).
    eps : array_like (n_eps,) or None
        Stiffness amplitudes (default ``params.eps``).
    transient, periods : int
        Mesh periods discarded, then averaged over.
    steps_per_period : int
        RK4 steps per mesh period.
    separation : float
        The distance of the copy.
    model : str or GearModel
    batches : int
        Batches of the batch-means standard error.

    Returns
    -------
    dict
        ``lle`` (n_eps,) and its ``stderr`` (batch means).
    """
    params = GearParams() if params is None else params
    model: GearModel = get_model(model)
    eps = np.atleast_1d(np.asarray(params.eps if eps is None else eps, dtype=float))
    T = params.period
    dt = T / steps_per_period
    n = eps.size
    P = np.concatenate([model.parameters(params, eps)] * 2, axis=1)
    q = model.constants(params)
    x = np.tile(model.equilibrium(params)[:, None], (1, n))
    x = solvers.solve(model.system, x, P[:, :n], q, t_span=(0.0, transient * T), dt=dt).final_state
    direction = np.random.default_rng(1).standard_normal(model.system.dim)
    if model.phase is not None:
        direction[model.phase] = 0.0  # the neutral phase direction is not one of the gear's
    y = x + separation * (direction / np.linalg.norm(direction))[:, None]
    logs = np.empty((periods, 1, n))
    for m in range(periods):
        t0 = (transient + m) * T
        end = solvers.solve(model.system, np.concatenate([x, y], axis=1), P, q, t_span=(t0, t0 + T), dt=dt).final_state
        x, y = end[:, :n], end[:, n:]
        d = np.linalg.norm(y - x, axis=0)
        logs[m, 0] = np.log(d / separation)
        y = x + (y - x) * (separation / d)
    est = exponents_from_logs(logs, T, batches)
    return dict(lle=est["exponents"][0], stderr=est["stderr"][0])
