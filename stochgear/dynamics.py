"""Time histories and bifurcation diagrams of the gear models (deterministic readings).

Both entry points validate every input before any work, build the per-path
parameters and the in-kernel recorders, call :func:`solvers.solve`, and return
an ``xarray.Dataset`` with named dimensions, attributes and a manifest.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import xarray as xr

import solvers
from solvers.checks import check_int, check_memory, check_real
from solvers.random import check_seed

from .manifest import make_manifest
from .models import GearModel, get_model
from .noise import check_noise, warn_if_stiffness_can_turn_negative
from .params import GearParams, check_eps, eps_array
from .periodicity import classify_many
from .status import status_variable

INITIAL_MODES = ("fixed", "continue-up", "continue-down")
MAX_REALISATION = 2**62  # realisation indices stay well inside int64


def check_steps_per_period(model: GearModel, params: GearParams, method: str,
                           steps_per_period: int, eps_max: float) -> None:
    """Refuse a fixed step beyond the scheme's linear stability limit for this model.

    The limit uses the eigenvalues of the Jacobian in contact at the largest
    stiffness ``1 + eps_max`` and out of contact (:meth:`GearModel.stiffest_eigenvalues`).
    """
    spec = solvers.METHOD_TABLE[method]
    if spec.adaptive:
        return
    h_max = solvers.max_stable_step(spec.tableau, model.stiffest_eigenvalues(params, eps_max))
    minimum = math.ceil(params.period / h_max)
    if steps_per_period < minimum:
        raise ValueError(
            f"steps_per_period={steps_per_period} is beyond the stability limit of {method!r} for the "
            f"{model.name} model (eps up to {eps_max}); use at least {minimum}"
            + (" (256 recommended)" if minimum <= 256 else "")
        )


def _common_checks(params, eps, steps_per_period, method, model, noise):
    """Validate the shared inputs; ``method=None`` is the noise model's default. Returns the checked values."""
    if method is not None and not isinstance(method, str):
        raise ValueError(f"method must be a method name or None; got {method!r}")
    if not isinstance(params, GearParams):
        raise ValueError(f"params must be a GearParams; got {type(params).__name__}")
    model = get_model(model)
    eps = eps_array(eps)
    if eps.ndim != 1:
        raise ValueError(f"eps must be a scalar or a 1-D array; got shape {eps.shape}")
    check_eps(eps)
    method = noise.default_method if method is None else method
    solvers.check_method(method, noise.engine_kind, noise.calculus)
    steps_per_period = check_int(steps_per_period, "steps_per_period", 1)
    check_steps_per_period(model, params, method, steps_per_period, float(eps.max()))
    return model, eps, steps_per_period, method


def _initial_states(model: GearModel, params: GearParams, x0, n_eps: int) -> np.ndarray:
    """``x0`` as (dim, n_eps); ``None`` is the static equilibrium of :meth:`GearModel.equilibrium`."""
    dim = model.system.dim
    if x0 is None:
        return np.tile(model.equilibrium(params)[:, None], (1, n_eps))
    x0 = np.asarray(x0, dtype=float)
    if x0.shape == (dim,):
        x0 = np.tile(x0[:, None], (1, n_eps))
    elif x0.shape == (n_eps, dim):
        x0 = x0.T.copy()
    else:
        raise ValueError(f"x0 must have shape ({dim},) or (n_eps={n_eps}, {dim}); got {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise ValueError("x0 must be finite")
    return x0


def _integrate(model, params, eps, x0, *, progress=None, **run) -> solvers.Solution:
    """Run ``len(eps) * R`` paths, eps-major: path ``e * R + r`` is (eps[e], realisation ``first + r``)."""
    R = run["realisations"]
    real = np.tile(_realisation_ids(run.get("first_realisation", 0), R), eps.size)
    return _run_paths(model, params, np.repeat(eps, R), real, np.repeat(x0, R, axis=1), run, progress)


def _realisation_ids(first: int, R: int) -> np.ndarray:
    """The realisation indices ``first, ..., first + R - 1`` (int64)."""
    return np.arange(first, first + R, dtype=np.int64)


def _run_paths(model, params, eps_paths, real, x0_paths, run, progress=None) -> solvers.Solution:
    """Paths with explicit per-path eps (n,), realisation index (n,) and initial state (dim, n)."""
    P, engine = run["noise"].prepare(model.parameters(params, eps_paths), real, run["seed"], params.period)
    return solvers.solve(model.system, x0_paths, P, model.constants(params), t_span=(0.0, run["t_end"]),
                         method=run["method"], dt=params.period / run["steps_per_period"], samples=run["samples"],
                         maxima=run["maxima"], rtol=run["rtol"], atol=run["atol"], bound=run["bound"],
                         tangent=run.get("tangent"), progress=progress, **engine)


def _tolerances(rtol, atol, bound) -> tuple[float, float, float]:
    return (check_real(rtol, "rtol", low=0.0, low_open=True), check_real(atol, "atol", low=0.0, low_open=True),
            check_real(bound, "bound", low=0.0, low_open=True, allow_inf=True))


def _check_noise_inputs(noise, realisations, seed, eps, first_realisation=0):
    eps = eps_array(eps)
    check_eps(eps)
    noise = check_noise(noise)
    realisations = check_int(realisations, "realisations", 1)
    first_realisation = check_int(first_realisation, "first_realisation", 0, MAX_REALISATION - realisations)
    seed = check_seed(seed)
    # the per-path state, parameters and indices, before any is built
    check_memory({"per-path inputs": eps.size * realisations * 32})
    warn_if_stiffness_can_turn_negative(noise, eps, _realisation_ids(first_realisation, realisations), seed)
    return noise, realisations, seed


def _by_path(arr: np.ndarray, axis: int, n_eps: int, R: int) -> np.ndarray:
    """Move the path axis of ``arr`` to the front and split it into (eps, realisation)."""
    arr = np.moveaxis(arr, axis, 0)
    return arr.reshape((n_eps, R) + arr.shape[1:])


class _BarUpdate:
    """The engine's progress callback on a tqdm bar; a compile notice shows in the bar until the first batch."""

    def __init__(self, bar, desc: str):
        self.bar, self.desc = bar, desc

    def __call__(self, done: int) -> None:
        if self.bar.desc != self.desc:
            self.bar.set_description_str(self.desc, refresh=False)
        self.bar.n = done
        self.bar.refresh()

    def compiling(self, message: str) -> None:
        self.bar.set_description_str(f"{self.desc}: {message}")


def _progress_bar(enabled: bool, total: int, desc: str):
    if not enabled:
        return None, None
    from tqdm.auto import tqdm

    bar = tqdm(total=total, desc=desc, unit="path")
    return bar, _BarUpdate(bar, desc)


def _base_coords(model: GearModel, eps: np.ndarray, R: int, first_realisation: int = 0) -> dict:
    return {
        "eps": ("eps", eps, {"long_name": "mesh-stiffness variation amplitude", "units": "1"}),
        "realisation": ("realisation", _realisation_ids(first_realisation, R), {"long_name": "realisation index"}),
        "state": ("state", list(model.state_names), {"long_name": "state coordinate"}),
    }


def _status_var(status: np.ndarray, n_eps: int, R: int) -> tuple:
    return status_variable(status.reshape(n_eps, R), ("eps", "realisation"))


def _maxima_vars(sol, coord_name: str, n_eps: int, R: int) -> dict:
    return {
        "maxima": (("eps", "realisation", "peak"), _by_path(sol.maxima_values, 1, n_eps, R),
                   {"long_name": f"local maxima of {coord_name} (NaN-padded)", "units": "1"}),
        "maxima_time": (("eps", "realisation", "peak"), _by_path(sol.maxima_times, 1, n_eps, R),
                        {"long_name": "time of each local maximum", "units": "1"}),
        "maxima_count": (("eps", "realisation"), sol.maxima_count.reshape(n_eps, R),
                         {"long_name": "number of local maxima found"}),
    }


def _noise_vars(noise, R: int, seed: int, n_cycles: int, first_realisation: int = 0) -> dict:
    drawn = noise.inspect(_realisation_ids(first_realisation, R), seed, n_cycles)
    return {} if drawn is None else {"noise_draws": drawn}


def simulate(params: GearParams | None = None, eps=None, *, periods: int = 100, transient: int = 0,
             steps_per_period: int = 256, method: str | None = None, x0=None, stride: int = 1,
             noise=None, realisations: int = 1, seed: int = 0,
             model="helical", rtol: float = 1e-9, atol: float = 1e-11, bound: float = 1e6,
             lyapunov: bool = False, progress: bool = False) -> xr.Dataset:
    """Trajectories of the gear for one or more ``eps``.

    Integrates ``transient + periods`` mesh periods ``T = 2 pi / w`` and records,
    after the transient, the state every ``stride`` steps, the stroboscopic
    section at ``t = kT`` and the local maxima of the mesh displacement.

    Parameters
    ----------
    noise : NoiseModel or None
        How the perturbation is drawn (:mod:`stochgear.noise`); ``None`` is deterministic.
    realisations : int
        Realisations per eps (realisation ``r`` uses the same noise at every eps).
    seed : int
        Seed of the counter-based streams.
    lyapunov : bool
        Also the largest Lyapunov exponent over the recorded periods, as
        :func:`bifurcation` computes it (fixed-step methods).

    Returns
    -------
    xarray.Dataset
        ``x`` (eps, realisation, time, state); ``section`` (eps, realisation,
        sample, state); ``maxima`` (eps, realisation, peak); ``status``
        (eps, realisation); ``noise_draws`` when the model draws; with
        ``lyapunov``, ``lle``, ``lle_stderr``, ``lle_mean``, ``lle_ci_low``,
        ``lle_ci_high``; attribute ``manifest``.
    """
    params = GearParams() if params is None else params
    eps = params.eps if eps is None else eps
    noise, R, seed = _check_noise_inputs(noise, realisations, seed, eps)
    model, eps, steps_per_period, method = _common_checks(params, eps, steps_per_period, method, model, noise)
    periods = check_int(periods, "periods", 1)
    transient = check_int(transient, "transient", 0)
    stride = check_int(stride, "stride", 1)
    rtol, atol, bound = _tolerances(rtol, atol, bound)
    x0s = _initial_states(model, params, x0, eps.size)
    T = params.period
    h = T / steps_per_period
    n_time = periods * steps_per_period // stride + 1
    traj = solvers.Samples(transient * T, stride * h, n_time)
    section = solvers.Samples(transient * T, T, periods + 1)
    maxima = solvers.Maxima(model.response, transient * T, max_count=16 * periods)
    tangent = _lle_tangent(lyapunov, method, transient, periods, T)
    bar, update = _progress_bar(progress, eps.size * R, "simulate")
    sol = _integrate(model, params, eps, x0s, noise=noise, realisations=R, seed=seed,
                     t_end=(transient + periods) * T, steps_per_period=steps_per_period, method=method,
                     samples=[traj, section], maxima=maxima, rtol=rtol, atol=atol, bound=bound, tangent=tangent,
                     progress=update)
    if bar is not None:
        bar.close()
    n = eps.size
    coords = _base_coords(model, eps, R)
    coords["time"] = ("time", traj.times, {"long_name": "dimensionless time omega_n tau", "units": "1"})
    coords["sample"] = ("sample", np.arange(periods + 1), {"long_name": "mesh period index after the transient"})
    resp = model.state_names[model.response]
    return xr.Dataset(
        {
            "x": (("eps", "realisation", "time", "state"), _by_path(sol.samples[0], 2, n, R),
                  {"long_name": "state (displacements over the half-backlash)", "units": "1"}),
            "section": (("eps", "realisation", "sample", "state"), _by_path(sol.samples[1], 2, n, R),
                        {"long_name": "stroboscopic section at t = (transient + k) T", "units": "1"}),
            **_maxima_vars(sol, resp, n, R),
            "status": _status_var(sol.status, n, R),
            **_noise_vars(noise, R, seed, transient + periods),
            **_lle_vars(sol, T, n, R),
        },
        coords=coords,
        attrs={
            "title": f"stochgear simulation, {model.name}",
            "model": model.name, "response": resp, "mesh_period": T,
            "manifest": make_manifest("simulate", params=params.to_dict(), eps=eps, periods=periods,
                                      transient=transient, steps_per_period=steps_per_period,
                                      method=method, x0=x0s.T, stride=stride, model=model.name,
                                      noise=noise.describe(), realisations=R, seed=seed,
                                      rtol=rtol, atol=atol, bound=bound, lyapunov=lyapunov),
        },
    )



def bifurcation(params: GearParams, eps, *, transient: int = 600, record: int = 100,
                steps_per_period: int = 256, method: str | None = None, x0=None, initial: str = "fixed",
                noise=None, realisations: int = 1, seed: int = 0, first_realisation: int = 0,
                model="helical", phase: float = 0.0, max_maxima: int | None = None,
                tol: float = 1e-4, rtol: float = 1e-9, atol: float = 1e-11, bound: float = 1e6,
                lyapunov: bool = False, progress: bool = False) -> xr.Dataset:
    """Bifurcation diagram over ``eps``: Poincare samples, local maxima and periodicity.

    Parameters
    ----------
    params : GearParams
    eps : array (n_eps,)
        Stiffness-variation amplitudes, each in [0, 1].
    transient, record : int
        Mesh periods discarded, then recorded.
    steps_per_period : int
        Fixed steps per mesh period (``rk4``); first-step guess for ``dopri5``.
    method : str or None
        ``rk4`` or ``dopri5`` for the ODE readings, ``rk4`` for coloured noise,
        ``srk`` (default), ``milstein``, ``em`` or ``heun`` for white noise
        (:data:`solvers.METHOD_TABLE`); ``None`` picks the noise model's default.
    x0 : None, array (dim,) or (n_eps, dim)
        Initial state; ``None`` is the static equilibrium of the mean system
        (``f(x9) = FT``, bearing deflections from the static loads, velocities 0).
    initial : {"fixed", "continue-up", "continue-down"}
        ``fixed``: every eps starts from ``x0``. ``continue-up``/``-down``: eps
        taken in increasing/decreasing order, each starting from the final
        state of the previous one (per realisation; the first from ``x0``; after
        a diverged path, from ``x0`` again). Continuation follows one attractor
        through a jump and shows hysteresis.
    noise : NoiseModel or None
        How the perturbation is drawn (:mod:`stochgear.noise`); ``None`` is deterministic.
    realisations : int
        Realisations per eps (realisation ``r`` uses the same noise at every eps).
    seed : int
        Seed of the counter-based streams.
    first_realisation : int
        Index of the first realisation: the run holds realisations
        ``first_realisation ... first_realisation + realisations - 1`` of ``seed``
        (so a set of realisations can be computed in parts, bitwise as in one run).
    phase : float in [0, 1)
        Section at ``t = (k + phase) T``.
    max_maxima : int or None
        Room for local maxima per path (default ``16 * record``); the ``peak``
        dimension is trimmed to the most found.
    tol : float
        Periodicity tolerance (see :mod:`stochgear.periodicity`).
    lyapunov : bool
        Also the largest Lyapunov exponent over the recorded periods, from a
        tangent vector integrated with each path over the last 100 transient
        periods and the recorded ones (as :func:`stochgear.lyapunov` computes it;
        fixed-step methods).

    Returns
    -------
    xarray.Dataset
        ``poincare`` (eps, realisation, sample): the response at ``t = (transient + k + phase) T``;
        ``section`` (eps, realisation, sample, state): the full state there;
        ``maxima``/``maxima_time`` (eps, realisation, peak), NaN-padded;
        ``periodicity`` (label) and ``period`` (eps, realisation); ``status``;
        ``final_state`` (eps, realisation, state); ``noise_draws`` when the model
        draws; with ``lyapunov``, ``lle``, ``lle_stderr`` (eps, realisation) and
        ``lle_mean``, ``lle_ci_low``, ``lle_ci_high`` (eps) and, with 20 or more recorded
        periods, the 0-1 test's ``zero_one_K`` (so :func:`stochgear.critical_eps` takes the
        diagram); attribute ``manifest``.
    """
    if initial not in INITIAL_MODES:
        raise ValueError(f"initial must be one of {INITIAL_MODES}; got {initial!r}")
    setup = _diagram_setup(params, eps, transient=transient, record=record, steps_per_period=steps_per_period,
                           method=method, x0=x0, noise=noise, realisations=realisations, seed=seed,
                           first_realisation=first_realisation, model=model, phase=phase, max_maxima=max_maxima,
                           tol=tol, rtol=rtol, atol=atol, bound=bound, lyapunov=lyapunov)
    if initial == "fixed":
        bar, update = _progress_bar(progress, setup["eps"].size * setup["R"], "bifurcation")
        sol = _integrate(setup["model"], params, setup["eps"], setup["x0"], progress=update, **setup["run"])
        if bar is not None:
            bar.close()
    else:
        (sol,) = _continuation(setup, [initial], progress)
    return _diagram_dataset(setup, sol, initial)



def hysteresis(params: GearParams, eps, *, progress: bool = False, **kwargs) -> tuple[xr.Dataset, xr.Dataset]:
    """Continuation sweeps up and down over ``eps``, computed side by side.

    Same keywords as :func:`bifurcation` (without ``initial``). Returns
    ``(sweep_up, sweep_down)``, each as :func:`bifurcation` with
    ``initial="continue-up"`` / ``"continue-down"`` would return it.
    """
    if "initial" in kwargs:
        raise ValueError("hysteresis runs both continuation sweeps; do not pass initial")
    setup = _diagram_setup(params, eps, **kwargs)
    directions = ["continue-up", "continue-down"]
    sols = _continuation(setup, directions, progress)
    return tuple(_diagram_dataset(setup, sol, d) for sol, d in zip(sols, directions))


def _lle_tangent(lyapunov, method: str, transient: int, record: int, T: float) -> solvers.Tangent | None:
    """The tangent recorder of ``lyapunov=True``: one vector over the last ``TANGENT_WARMUP`` transient
    periods and the ``record`` recorded ones, its growth logged once per mesh period."""
    if not isinstance(lyapunov, bool):
        raise ValueError(f"lyapunov must be True or False; got {lyapunov!r}")
    if not lyapunov:
        return None
    if solvers.METHOD_TABLE[method].adaptive:
        raise ValueError(f"lyapunov=True needs a fixed-step method; got {method!r}")
    from .lyapunov import TANGENT_WARMUP

    return solvers.Tangent(vectors=1, interval=T, start=transient * T, count=record,
                           begin=max(0, transient - TANGENT_WARMUP) * T)


def _diagram_setup(params, eps, *, transient=600, record=100, steps_per_period=256, method=None, x0=None,
                   noise=None, realisations=1, seed=0, first_realisation=0, model="helical", phase=0.0,
                   max_maxima=None, tol=1e-4, rtol=1e-9, atol=1e-11, bound=1e6, lyapunov=False):
    """Validate the diagram inputs and build the recorders (no integration)."""
    noise, R, seed = _check_noise_inputs(noise, realisations, seed, eps, first_realisation)
    first_realisation = int(first_realisation)
    model, eps, steps_per_period, method = _common_checks(params, eps, steps_per_period, method, model, noise)
    transient = check_int(transient, "transient", 0)
    record = check_int(record, "record", 2)
    phase = check_real(phase, "phase", low=0.0, high=1.0, high_open=True)
    tol = check_real(tol, "tol", low=0.0, low_open=True)
    rtol, atol, bound = _tolerances(rtol, atol, bound)
    # a local maximum takes two steps at least: no path has more than this
    most = record * steps_per_period // 2 + 1
    if max_maxima is None:
        max_maxima = min(16 * record, most)
    else:
        max_maxima = check_int(max_maxima, "max_maxima", 1)
        if max_maxima > most:
            raise ValueError(f"max_maxima must be at most {most}: one maximum per two steps over record={record} "
                             f"periods of steps_per_period={steps_per_period} steps; got {max_maxima}")
    x0s = _initial_states(model, params, x0, eps.size)
    T = params.period
    samples = [solvers.Samples((transient + phase) * T, T, record)]
    maxima = solvers.Maxima(model.response, transient * T, max_count=max_maxima)
    tangent = _lle_tangent(lyapunov, method, transient, record, T)
    run = dict(noise=noise, realisations=R, seed=seed, first_realisation=first_realisation,
               t_end=(transient + record) * T, steps_per_period=steps_per_period, method=method, samples=samples,
               maxima=maxima,
               rtol=rtol, atol=atol, bound=bound, tangent=tangent)
    inputs = dict(params=params.to_dict(), eps=eps, transient=transient, record=record,
                  steps_per_period=steps_per_period, method=method, x0=x0s.T, model=model.name, phase=phase,
                  noise=noise.describe(), realisations=R, seed=seed, first_realisation=first_realisation,
                  max_maxima=max_maxima, tol=tol, rtol=rtol, atol=atol, bound=bound, lyapunov=lyapunov)
    return dict(model=model, params=params, eps=eps, x0=x0s, R=R, first=first_realisation, noise=noise, seed=seed,
                record=record, n_cycles=transient + record, tol=tol, run=run, inputs=inputs)


def _diagram_dataset(setup, sol: solvers.Solution, initial: str) -> xr.Dataset:
    """Assemble the bifurcation Dataset (classification included) from an engine solution."""
    model, eps, R, record, tol = setup["model"], setup["eps"], setup["R"], setup["record"], setup["tol"]
    n = eps.size
    section = _by_path(sol.samples[0], 2, n, R)  # (eps, realisation, sample, state)
    labels, periods = classify_many(section, tol=tol)
    n_peaks = max(1, int(sol.maxima_count.max(initial=0)))
    sol = dataclasses.replace(sol, maxima_values=sol.maxima_values[:n_peaks],
                              maxima_times=sol.maxima_times[:n_peaks])
    coords = _base_coords(model, eps, R, setup["first"])
    coords["sample"] = ("sample", np.arange(record), {"long_name": "mesh period index after the transient"})
    resp = model.state_names[model.response]
    return xr.Dataset(
        {
            "poincare": (("eps", "realisation", "sample"), section[..., model.response],
                         {"long_name": f"{resp} at t = (transient + k + phase) T", "units": "1"}),
            "section": (("eps", "realisation", "sample", "state"), section,
                        {"long_name": "full state on the stroboscopic section", "units": "1"}),
            **_maxima_vars(sol, resp, n, R),
            "periodicity": (("eps", "realisation"), labels,
                            {"long_name": "periodicity class (period-k, quasi-periodic, irregular, diverged)",
                             "tolerance": tol}),
            "period": (("eps", "realisation"), periods, {"long_name": "period in mesh periods (0: none)"}),
            "status": _status_var(sol.status, n, R),
            "final_state": (("eps", "realisation", "state"), _by_path(sol.final_state, 1, n, R),
                            {"long_name": "state at the end of the run", "units": "1"}),
            **_noise_vars(setup["noise"], R, setup["seed"], setup["n_cycles"], setup["first"]),
            **_lle_vars(sol, setup["params"].period, n, R),
            **_zero_one_vars(sol, section[..., model.response], setup["seed"]),
        },
        coords=coords,
        attrs={
            "title": f"stochgear bifurcation diagram, {model.name}",
            "model": model.name, "response": resp, "mesh_period": setup["params"].period,
            "initial": initial,
            "manifest": make_manifest("bifurcation", initial=initial, **setup["inputs"]),
        },
    )


def _lle_vars(sol: solvers.Solution, period: float, n_eps: int, R: int) -> dict:
    """The largest Lyapunov exponent per path and its interval across realisations, when recorded."""
    if sol.tangent_log is None:
        return {}
    from .lyapunov import BATCHES, exponents_from_logs, lle_variables

    est = exponents_from_logs(sol.tangent_log, period, BATCHES)
    return lle_variables(est["exponents"][0].reshape(n_eps, R), est["stderr"][0].reshape(n_eps, R), "eps", BATCHES)


def _zero_one_vars(sol: solvers.Solution, poincare: np.ndarray, seed: int) -> dict:
    """With the LLE, the 0-1 test's K on the section samples (eps, realisation), when there are 20 or more."""
    if sol.tangent_log is None or poincare.shape[-1] < 20:
        return {}
    from .chaos import zero_one_test

    return {"zero_one_K": (("eps", "realisation"), zero_one_test(poincare, seed=seed),
                           {"long_name": "0-1 test K on the section samples (0 regular, 1 chaotic)"})}


def _continuation(setup, directions, progress) -> list[solvers.Solution]:
    """Sequential sweeps, one per direction (``"continue-up"``/``"continue-down"``), run in lockstep.

    Each eps starts, realisation by realisation, from the final state at the
    previous eps of its sweep; the sweeps advance together, so one engine call
    integrates ``R`` paths per direction.
    """
    model, params, eps, x0s, R = setup["model"], setup["params"], setup["eps"], setup["x0"], setup["R"]
    ascending = np.argsort(eps, kind="stable")
    orders = [ascending if d == "continue-up" else ascending[::-1] for d in directions]
    parts = [dict() for _ in orders]
    ends = [None] * len(orders)  # (dim, R) per sweep
    bar, _ = _progress_bar(progress, eps.size * len(orders) * R, "/".join(directions))
    for step in range(eps.size):
        idx = [order[step] for order in orders]
        starts = []
        for end, i in zip(ends, idx):
            start = np.repeat(x0s[:, i:i + 1], R, axis=1)
            if end is not None:
                ok = np.all(np.isfinite(end), axis=0)
                start[:, ok] = end[:, ok]
            starts.append(start)
        # one call: eps of each sweep repeated per realisation, the realisation indices once per sweep
        sol = _run_paths(model, params, np.repeat(eps[idx], R),
                         np.tile(_realisation_ids(setup["first"], R), len(idx)), np.concatenate(starts, axis=1),
                         setup["run"])
        for k, i in enumerate(idx):
            part = _paths(sol, slice(k * R, (k + 1) * R))
            parts[k][i] = part
            ends[k] = part.final_state
        if bar is not None:
            bar.update(len(orders) * R)
    if bar is not None:
        bar.close()
    return [_stack([p[i] for i in range(eps.size)]) for p in parts]


def _paths(sol: solvers.Solution, sl: slice) -> solvers.Solution:
    """The paths ``sl`` of a solution."""
    return solvers.Solution(
        samples=[s[..., sl] for s in sol.samples], sample_times=sol.sample_times,
        maxima_values=sol.maxima_values[:, sl], maxima_times=sol.maxima_times[:, sl],
        maxima_count=sol.maxima_count[sl], final_state=sol.final_state[:, sl],
        status=sol.status[sl], steps=sol.steps[sl],
        tangent_log=None if sol.tangent_log is None else sol.tangent_log[:, :, sl],
    )


def _stack(seq: list[solvers.Solution]) -> solvers.Solution:
    """Concatenate solutions along the path axis."""
    return solvers.Solution(
        samples=[np.concatenate([s.samples[c] for s in seq], axis=2) for c in range(len(seq[0].samples))],
        sample_times=seq[0].sample_times,
        maxima_values=np.concatenate([s.maxima_values for s in seq], axis=1),
        maxima_times=np.concatenate([s.maxima_times for s in seq], axis=1),
        maxima_count=np.concatenate([s.maxima_count for s in seq]),
        final_state=np.concatenate([s.final_state for s in seq], axis=1),
        status=np.concatenate([s.status for s in seq]),
        steps=np.concatenate([s.steps for s in seq]),
        tangent_log=(None if seq[0].tangent_log is None
                     else np.concatenate([s.tangent_log for s in seq], axis=2)),
    )
