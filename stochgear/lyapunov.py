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
from scipy.special import stdtrit  # the t quantile (scipy.stats costs a second to import)

import solvers
from solvers.checks import check_int
from solvers.random import check_seed

from .chaos import zero_one_test
from .dynamics import _common_checks, _initial_states, _progress_bar
from .manifest import make_manifest
from .models import GearModel, get_model
from .noise import check_noise, warn_if_stiffness_can_turn_negative
from .params import GearParams
from .status import status_variable


TANGENT_WARMUP = 100  # mesh periods of tangent integration before the averaging starts
BATCHES = 10  # batch means for the per-path standard error


def exponents_from_logs(logs: np.ndarray, interval: float, batches: int = BATCHES) -> dict:
    """Exponents, running estimates and batch-means standard errors from the recorded ``log R_ii``.

    ``logs`` (count, k, n) -> ``exponents`` (k, n), ``running`` (count, k, n): the estimate
    after each interval, and ``stderr`` (k, n): the standard deviation of ``batches``
    batch means over sqrt(batches) (NaN with fewer than 2 batches).
    """
    count = logs.shape[0]
    totals = np.cumsum(logs, axis=0)
    exponents = totals[-1] / (count * interval)
    running = totals / (interval * np.arange(1, count + 1))[:, None, None]
    B = min(int(batches), count)
    if B < 2:
        return dict(exponents=exponents, running=running, stderr=np.full(exponents.shape, np.nan))
    size = count // B
    means = _sum_in_order(logs[:B * size].reshape(B, size, *logs.shape[1:]), axis=1) / (size * interval)
    centred = means - _sum_in_order(means, axis=0) / B
    return dict(exponents=exponents, running=running,
                stderr=np.sqrt(_sum_in_order(centred ** 2, axis=0) / (B - 1)) / np.sqrt(B))


def _sum_in_order(a: np.ndarray, axis: int) -> np.ndarray:
    """Sum along ``axis`` term after term: the same rounding whatever the other axes' sizes (numpy's
    ``sum`` adds pairwise along a contiguous axis, so one path alone would round differently)."""
    return np.take(np.cumsum(a, axis=axis), -1, axis=axis)


def confidence_interval(values: np.ndarray, axis: int, confidence: float = 0.95):
    """Mean and t-interval ``(mean, low, high)`` of ``values`` along ``axis`` (NaN with one value)."""
    v = np.moveaxis(np.asarray(values, dtype=float), axis, -1)
    R = v.shape[-1]
    mean = v.mean(axis=-1)
    if R < 2:
        nan = np.full(mean.shape, np.nan)
        return mean, nan, nan
    half = stdtrit(R - 1, 0.5 + confidence / 2) * v.std(axis=-1, ddof=1) / np.sqrt(R)
    return mean, mean - half, mean + half


UNIT = "1 / dimensionless time"


def lle_variables(lle: np.ndarray, stderr: np.ndarray, dim: str, batches: int, confidence: float = 0.95) -> dict:
    """Dataset variables of the largest exponent: ``lle``, ``lle_stderr`` (dim, realisation) and
    ``lle_mean``, ``lle_ci_low``, ``lle_ci_high`` (dim): a t-interval across realisations, or with
    one realisation the batch-means interval of that path."""
    if lle.shape[1] >= 2:
        mean, low, high = confidence_interval(lle, axis=1, confidence=confidence)
    else:
        half = stdtrit(batches - 1, 0.5 + confidence / 2) * stderr[:, 0]
        mean, low, high = lle[:, 0], lle[:, 0] - half, lle[:, 0] + half
    return {
        "lle": ((dim, "realisation"), lle, {"long_name": "largest Lyapunov exponent", "units": UNIT}),
        "lle_stderr": ((dim, "realisation"), stderr,
                       {"long_name": f"standard error of lle ({batches} batch means)", "units": UNIT}),
        "lle_mean": ((dim,), mean, {"long_name": "lle mean over realisations", "units": UNIT}),
        "lle_ci_low": ((dim,), low, {"long_name": f"lower end of the {confidence:.0%} interval", "units": UNIT}),
        "lle_ci_high": ((dim,), high, {"long_name": f"upper end of the {confidence:.0%} interval", "units": UNIT}),
    }


def check_run_inputs(noise, realisations, seed, transient, periods, batches, warmup, confidence) -> tuple:
    """Validate the inputs shared by the per-path analyses; returns
    ``(noise, realisations, seed, transient, periods, batches, warmup)``."""
    noise = check_noise(noise)
    out = (noise, check_int(realisations, "realisations", 1), check_seed(seed), check_int(transient, "transient", 0),
           check_int(periods, "periods", 2), check_int(batches, "batches", 2), check_int(warmup, "warmup", 0))
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1); got {confidence}")
    return out


def setup_cases(system_or_params, eps, *, model, x0, params, constants, period, noise, realisations, seed, method,
                steps_per_period, response) -> dict:
    """The cases of an analysis: the gear over ``eps`` (a GearParams or ``None``) or a user ``solvers.System``."""
    if isinstance(system_or_params, solvers.System):
        return setup_user_cases(system_or_params, x0, params, constants, period, noise, method, steps_per_period,
                                response)
    if system_or_params is None or isinstance(system_or_params, GearParams):
        return setup_gear_cases(system_or_params, eps, model, x0, noise, realisations, seed, method, steps_per_period)
    raise ValueError("system_or_params must be a GearParams, None or a solvers.System; "
                     f"got {type(system_or_params).__name__}")


def setup_gear_cases(params, eps, model, x0, noise, R, seed, method, steps_per_period):
    params = GearParams() if params is None else params
    eps = params.eps if eps is None else eps
    model, eps, steps_per_period, method = _common_checks(params, eps, steps_per_period, method, model, noise)
    warn_if_stiffness_can_turn_negative(noise, eps, np.arange(R), seed)
    x0s = _initial_states(model, params, x0, eps.size)
    return dict(system=model.system, P=model.parameters(params, eps), q=model.constants(params), x0=x0s,
                period=params.period, method=method, steps_per_period=steps_per_period, response=model.response,
                case_name="eps", cases=eps, trace=model.jacobian_trace(params), model=model.name,
                inputs=dict(params=params.to_dict(), eps=eps, model=model.name))


def setup_user_cases(system, x0, params, constants, period, noise, method, steps_per_period, response):
    if x0 is None or params is None or constants is None:
        raise ValueError("a user-defined system needs x0, params and constants")
    dim, npar = system.dim, len(system.param_names)
    x0 = np.atleast_2d(np.asarray(x0, dtype=float))
    P = np.atleast_2d(np.asarray(params, dtype=float))
    if x0.shape[1] != dim:
        raise ValueError(f"x0 must have shape ({dim},) or (n_cases, {dim}); got {np.shape(x0)}")
    if P.shape[1] != npar:
        raise ValueError(f"params must have shape ({npar},) or (n_cases, {npar}); got {np.shape(params)}")
    n = max(x0.shape[0], P.shape[0])
    if x0.shape[0] not in (1, n) or P.shape[0] not in (1, n):
        raise ValueError(f"x0 and params must have the same number of cases; got {x0.shape[0]} and {P.shape[0]}")
    if not (np.isfinite(period) and period > 0):
        raise ValueError(f"period (the renormalisation interval) must be > 0; got {period}")
    if not 0 <= response < dim:
        raise ValueError(f"response must be a state index in [0, {dim}); got {response}")
    if noise.engine_kind != "none" and noise.target_index >= npar:
        raise ValueError(f"noise target row {noise.target_index} is beyond the {npar} parameters {system.param_names}")
    method = noise.default_method if method is None else method
    solvers.check_method(method, noise.engine_kind, noise.calculus)
    return dict(system=system, P=np.broadcast_to(P, (n, npar)).T.copy(), q=tuple(constants),
                x0=np.broadcast_to(x0, (n, dim)).T.copy(), period=float(period), method=method,
                steps_per_period=check_int(steps_per_period, "steps_per_period", 1), response=response,
                case_name="case", cases=np.arange(n), trace=None, model=system.name,
                inputs=dict(system=system.name, x0=x0, params=P, constants=tuple(constants), period=period))


def lyapunov(system_or_params=None, eps=None, *, noise=None, realisations: int = 1, seed: int = 0,
             transient: int = 200, periods: int = 500, steps_per_period: int = 256, spectrum=False,
             warmup: int = TANGENT_WARMUP,
             method: str | None = None, model="helical", x0=None, params=None, constants=None,
             period: float = 1.0, response: int = 0, batches: int = BATCHES, confidence: float = 0.95,
             zero_one: bool = True, bound: float = 1e6, progress: bool = False) -> xr.Dataset:
    """Lyapunov exponents per eps (or case) and realisation, along each realisation's own noise path.

    Parameters
    ----------
    system_or_params : GearParams, None or solvers.System
        A :class:`GearParams` (or ``None``: the defaults) for the gear ``model``
        swept over ``eps``; or a user-defined :class:`solvers.System` with a
        ``jacobian`` or ``tangent``, given ``x0`` (dim,) or (n_cases, dim), ``params``
        (n_params,) or (n_cases, n_params), ``constants`` and ``period`` (the
        renormalisation interval, the gear's mesh period), with dimension ``case``.
    noise : NoiseModel or None
        As in :func:`stochgear.bifurcation` (for a user system, ``target`` is a parameter row).
    transient, periods : int
        Periods discarded, then averaged over.
    warmup : int
        Periods of the transient (its last ones) in which the tangent vectors already
        run, to align with the leading directions; before them the state runs alone.
    spectrum : bool or int
        ``False``: the largest exponent only; ``True``: all ``dim``; an int ``k``: the ``k`` largest.
    batches : int
        Batch means for the per-path standard error.
    zero_one : bool
        Also the 0-1 test's K on the section samples of coordinate ``response`` (gear: x9).
    bound : float
        A path whose state leaves ``|x_k| <= bound`` is stopped and flagged (NaN exponents).

    Returns
    -------
    xarray.Dataset
        ``lle``, ``lle_stderr`` (eps, realisation); ``lle_running`` (eps, realisation, time);
        ``lle_mean``, ``lle_ci_low``, ``lle_ci_high`` (eps): across realisations (t-interval;
        with one realisation, the batch-means interval of that path); with a spectrum
        ``exponents``, ``exponents_stderr`` (eps, realisation, exponent), ``exponent_sum`` and
        ``exponents_mean`` (eps, exponent); ``zero_one_K`` (eps, realisation); ``section``
        (eps, realisation, sample); ``status``; attribute ``manifest`` (and ``jacobian_trace``
        for the gear: what the spectrum must sum to).
    """
    noise, R, seed, transient, periods, batches, warmup = check_run_inputs(
        noise, realisations, seed, transient, periods, batches, warmup, confidence)
    setup = setup_cases(system_or_params, eps, model=model, x0=x0, params=params, constants=constants, period=period,
                        noise=noise, realisations=R, seed=seed, method=method, steps_per_period=steps_per_period,
                        response=response)
    system = setup["system"]
    if system.tangent is None and system.jacobian is None:
        raise ValueError(f"system {system.name!r} needs a jacobian or a tangent for Lyapunov exponents")
    dim = system.dim
    if spectrum is True:
        k = dim
    elif spectrum is False:
        k = 1
    else:
        k = check_int(spectrum, "spectrum", 1)
        if k > dim:
            raise ValueError(f"spectrum must be <= dim={dim}; got {k}")

    T = setup["period"]
    n_cases = setup["cases"].size
    real = np.tile(np.arange(R, dtype=np.int64), n_cases)
    P, engine = noise.prepare(np.repeat(setup["P"], R, axis=1), real, seed, T)
    section = solvers.Samples(transient * T, T, periods)
    tangent = solvers.Tangent(vectors=k, interval=T, start=transient * T, count=periods,
                              begin=max(0, transient - warmup) * T)
    bar, update = _progress_bar(progress, n_cases * R, "lyapunov")
    sol = solvers.solve(system, np.repeat(setup["x0"], R, axis=1), P, setup["q"],
                        t_span=(0.0, (transient + periods) * T), method=setup["method"],
                        dt=T / setup["steps_per_period"], samples=[section], tangent=tangent,
                        bound=bound, progress=update, **engine)
    if bar is not None:
        bar.close()
    est = exponents_from_logs(sol.tangent_log, T, batches)

    def split(a, axis):  # path axis -> (case, realisation) in front
        a = np.moveaxis(a, axis, 0)
        return a.reshape((n_cases, R) + a.shape[1:])

    exps = split(est["exponents"], 1)  # (case, R, k)
    errs = split(est["stderr"], 1)
    running = split(est["running"][:, 0], 1)  # (case, R, count)
    case = setup["case_name"]
    poincare = split(sol.samples[0][:, setup["response"]], 1)  # (case, R, sample)
    coords = {
        case: (case, setup["cases"], {"long_name": "mesh-stiffness variation amplitude" if case == "eps"
                                      else "case index", "units": "1"}),
        "realisation": ("realisation", np.arange(R), {"long_name": "realisation index"}),
        "time": ("time", (transient + np.arange(1, periods + 1)) * T,
                 {"long_name": "time of each renormalisation", "units": "1"}),
        "sample": ("sample", np.arange(periods), {"long_name": "period index after the transient"}),
    }
    unit = UNIT
    data = {
        **lle_variables(exps[..., 0], errs[..., 0], case, batches, confidence),
        "lle_running": ((case, "realisation", "time"), running,
                        {"long_name": "running estimate of lle", "units": unit}),
        "section": ((case, "realisation", "sample"), poincare,
                    {"long_name": f"{system.state_names[setup['response']]} on the section t = kT", "units": "1"}),
        "status": status_variable(sol.status.reshape(n_cases, R), (case, "realisation")),
    }
    if k > 1:
        coords["exponent"] = ("exponent", np.arange(1, k + 1), {"long_name": "exponent index, largest first"})
        data["exponents"] = ((case, "realisation", "exponent"), exps, {"long_name": "Lyapunov exponents",
                                                                       "units": unit})
        data["exponents_stderr"] = ((case, "realisation", "exponent"), errs,
                                    {"long_name": "standard errors of the exponents", "units": unit})
        data["exponent_sum"] = ((case, "realisation"), exps.sum(axis=-1),
                                {"long_name": "sum of the exponents", "units": unit})
        data["exponents_mean"] = ((case, "exponent"), exps.mean(axis=1),
                                  {"long_name": "exponents, mean over realisations", "units": unit})
    if zero_one:
        data["zero_one_K"] = ((case, "realisation"), zero_one_test(poincare, seed=seed),
                              {"long_name": "0-1 test K on the section samples (0 regular, 1 chaotic)"})
    attrs = {
        "title": f"stochgear Lyapunov exponents, {setup['model']}",
        "model": setup["model"], "period": T,
        "manifest": make_manifest("lyapunov", **setup["inputs"], noise=noise.describe(), realisations=R,
                                  seed=seed, transient=transient, periods=periods,
                                  steps_per_period=setup["steps_per_period"], method=setup["method"],
                                  vectors=k, warmup=warmup, batches=batches, confidence=confidence, bound=bound),
    }
    if setup["trace"] is not None:
        attrs["jacobian_trace"] = setup["trace"]
    return xr.Dataset(data, coords=coords, attrs=attrs)


def two_trajectory_lle(params: GearParams | None = None, eps=None, *, transient: int = 200, periods: int = 500,
                       steps_per_period: int = 256, separation: float = 1e-8, model="helical",
                       batches: int = BATCHES) -> dict:
    """The largest exponent of the deterministic gear by two nearby trajectories (Benettin), no Jacobian.

    A copy of each path starts ``separation`` away along a fixed direction; after
    every mesh period the distance ``d`` is measured, ``log(d / separation)``
    accumulated, and the copy pulled back to ``separation`` along the current
    difference. Returns ``lle`` (n_eps,) and ``stderr`` (batch means).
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
    y = x + separation * (direction / np.linalg.norm(direction))[:, None]
    logs = np.empty((periods, 1, n))
    for m in range(periods):
        t0 = (transient + m) * T
        end = solvers.solve(model.system, np.concatenate([x, y], axis=1), P, q, t_span=(t0, t0 + T),
                            dt=dt).final_state
        x, y = end[:, :n], end[:, n:]
        d = np.linalg.norm(y - x, axis=0)
        logs[m, 0] = np.log(d / separation)
        y = x + (y - x) * (separation / d)
    est = exponents_from_logs(logs, T, batches)
    return dict(lle=est["exponents"][0], stderr=est["stderr"][0])
