r"""Minimum-action escape from a stable periodic orbit, for every reading of "random perturbation": the
barrier ``Delta W`` that sets the Arrhenius law ``log tau ~ Delta W / sigma^2``, the most probable escape
path and the noise history that drives it.

For small noise of strength ``sigma`` the probability of a path is ``exp(-S / sigma^2)`` to leading order
(Freidlin-Wentzell), and the mean residence on an attractor grows as ``exp(Delta W / sigma^2)``, ``Delta W``
the least action of a path from the attractor to its basin's boundary. For a periodically forced system
the boundary is the stable manifold of the saddle-type periodic orbit between the attractors, and the least
action is that of a path from the stable orbit to the saddle orbit. Each reading defines its own action:

* **white noise** (``WhiteNoise(s, target=p)``, Ito or Stratonovich: the same at leading order), the
  optimal-control form ``S = 1/2 int |u|^2 dt`` subject to ``x' = f(x, t) + g(x, t) u``, ``g = df/dp``. The
  noise acts along one direction of the state: rank-deficient, which is why the control form is used rather
  than a metric on the state's velocity;
* **coloured noise** (``Coloured(sigma, tau)``): the state augmented by the OU offset ``y`` of the parameter,
  ``x' = f(x, t; p + y)``, ``y' = -y / tau + sqrt(2 / tau) u``, so that the white noise drives ``y`` alone;
  both ends have ``y = 0``;
* **per-cycle resampling** (``PerCycle(sigma)``): the discrete action ``1/2 sum_k eta_k^2``, one draw a
  forcing period held over it, ``x' = f(x, t; p + eta_k)``. The reading's draws are truncated at
  ``+-truncate sigma``, so a path whose largest draw is ``eta_max`` exists only for ``sigma >= eta_max /
  truncate`` (``largest_draw``): below that the truncated reading cannot escape at all;
* **a constant sample** (``ConstantSample(sigma)``, the paper's reading): the orbit survives a draw as long
  as ``p + eta`` stays short of the fold where it ends, so ``Delta W = eta*^2 / 2`` with ``eta* = |fold - p|``
  exactly (a Gaussian tail); the fraction of realisations off the orbit is that tail at each sigma
  (:func:`off_orbit_fraction`);
* **several noises at once** (a ``Combined`` of white and coloured noises): one path with a control for each,
  the action the sum of the parts' ``1/2 int u^2``, each scaled by its strength relative to the largest.

**The method** (:mod:`stochgear.analysis.action`): direct shooting on the control, which is held over each
RK4 step of the path; the end condition (the saddle orbit's state after the given number of forcing periods,
at the same phase) by an augmented Lagrangian; the gradient by the discrete adjoint of the same RK4 steps,
through the system's compiled drift, Jacobian and noise direction. Shooting handles a rank-deficient noise
and a time-periodic drift as they are (the control has as many entries as the noise), needs no metric on the
state, and the adjoint of the integrator is exact for the discrete path, kinks of the backlash included (the
vector field is continuous there; its Jacobian is taken on each side). The start is at ``t0 = phase T`` on the
stable orbit; as the horizon grows, the path rests on the stable orbit and near the saddle for free, so the
action converges to the barrier whatever the phase, and the escape's own phase is read off the noise history.
Under periodic forcing the least action depends on where in the forcing period the path crosses, and a path
held against the fixed end may sit in a local minimum at a poor phase; the noise history is therefore moved
earlier by fractions of a period and re-optimised (``shifts``), and the least converged action kept.

The reported barrier is per unit ``sigma^2`` of the reading (``intensity^2`` for white noise): the slope of
``log tau`` against ``1 / sigma^2``.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from solvers.checks import check_int, check_real
from solvers.periodic import Orbit
from stochgear.analysis.action import ActionPath, ActionProblem, Controls, HeldActionProblem, least_action
from stochgear.core.manifest import stamp
from stochgear.core.problem import build_problem
from stochgear.core.registry import analysis
from stochgear.core.run import Run, as_run
from stochgear.noise.combined import Combined
from stochgear.noise.readings import Coloured, ConstantSample, PerCycle, WhiteNoise


def _state(orbit, name: str, dim: int) -> np.ndarray:
    """The section state of an :class:`Orbit` or an array, checked."""
    x = np.asarray(orbit.x if isinstance(orbit, Orbit) else orbit, dtype=float)
    if x.shape != (dim,) or not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be a solvers.periodic.Orbit or a finite state of shape ({dim},)")
    return x


def _parts(noise) -> list:
    """The noise's parts, checked to be readings the escape covers, one kind of action among them."""
    parts = list(noise.models) if isinstance(noise, Combined) else [noise]
    for part in parts:
        if not isinstance(part, (WhiteNoise, Coloured, PerCycle, ConstantSample)):
            raise ValueError(f"escape covers WhiteNoise, Coloured, PerCycle and ConstantSample; got {part!r}")
    discrete = [p for p in parts if isinstance(p, (PerCycle, ConstantSample))]
    if discrete and len(parts) > 1:
        raise ValueError(
            "several noises at once: escape takes white and coloured noises together (one continuous path); "
            f"{type(discrete[0]).__name__} is computed on its own"
        )
    return parts


def _strength(part) -> float:
    return float(part.intensity if isinstance(part, WhiteNoise) else part.sigma)


@analysis("escape")
def escape(
    system,
    value: float | None = None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    start=None,
    target=None,
    periods: int = 20,
    phase: float = 0.0,
    shifts: int | None = None,
    guess=None,
    fold: float | None = None,
) -> xr.Dataset:
    """The least action of an escape from the orbit ``start`` to the saddle orbit ``target`` under ``run.noise``.

    Each reading's action is the module docstring's; the path starts on ``start`` at ``t0 = phase T`` and
    ends on ``target`` ``periods`` forcing periods later, at the same phase.

    Parameters
    ----------
    system, value, run, parameter
        The model, the swept parameter's value, the run (its ``noise``: one reading, or a ``Combined`` of white
        and coloured noises; its ``steps_per_period``, the RK4 steps a forcing period of the controlled path,
        at least 8) and the swept parameter (:func:`~stochgear.core.problem.build_problem`).
    start : solvers.periodic.Orbit or array_like (dim,)
        The stable orbit left, or its state on the section at ``phase`` (a fixed point of the period map).
    target : solvers.periodic.Orbit or array_like (dim,)
        The saddle-type orbit on the basin's boundary (from :func:`~stochgear.analysis.orbits.continued_orbit`
        on an unstable point of a continuation), or its state on the same section. Not needed for a constant
        sample. The white and coloured paths end on its state; per-cycle draws, given an ``Orbit``, end on the
        basin boundary's tangent plane at it (the normal from its monodromy's unstable left eigenvector; the
        Dataset's ``end_distance`` says how near the saddle the path ends), given a state, on the state.
    periods : int
        The escape's horizon in forcing periods (``>= 1``); the action converges as it grows.
    phase : float in [0, 1)
        The section phase of ``start`` and ``target``.
    shifts : int
        The escape's timing in the forcing period, for white and coloured noise. Both ends are fixed, so the
        first path found may be held against the end at a poor phase of the forcing (a local minimum); its
        noise history is moved earlier by ``j / shifts`` of a forcing period, ``j = 1 .. shifts``, each
        re-optimised, and the least action among the converged paths is kept (``0``: the first path only).
        ``None``: 4 for a forced system, 0 for an autonomous one (whose drift does not change with time at
        the start and the target), which needs none.
    guess : xarray.Dataset, array_like or None
        The first noise history: an earlier escape of the same reading (a shorter horizon or a coarser
        resolution: a warm start), or its ``noise_history`` array, ``(steps, noise)`` over the controlled
        steps or ``(periods, 1)`` over per-cycle draws. It is aligned with the end of the path: a shorter
        history is preceded by rest on ``start``, a longer one loses its beginning; a Dataset's is
        resampled to this run's steps, and its ``end_multiplier`` and ``end_penalty`` start the augmented
        Lagrangian (the manifest records the three as ``{"history", "multiplier", "penalty"}``, which
        ``guess`` also takes). Default: no noise, the path resting on ``start``.
    fold : float or None
        For a constant sample: the value of the swept parameter at which ``start``'s branch ends.

    Returns
    -------
    xarray.Dataset
        ``barrier`` (per unit sigma^2 of the reading; the Arrhenius slope), ``exponent`` (``barrier /
        sigma^2`` at the run's sigma), ``converged``, ``residual`` (the end condition's miss),
        ``escape_phase`` (the phase in the forcing period where the noise is strongest), and over ``time``
        ``path`` (time, state) and ``noise_history`` (time, noise) for the path-based readings, and for white
        and coloured noise ``trial_action`` and ``trial_converged`` over ``shift`` (each timing tried); attribute
        ``manifest``. A run that did not converge has ``converged = 0`` and ``barrier`` NaN, its residual kept.

    Raises
    ------
    ValueError
        Before any work: no noise or one escape does not cover, an unstable ``start``, a stable ``target``,
        a ``start`` equal to ``target``, or a reading without a noise direction.
    """
    run = as_run(run)
    if not run.noise.is_random:
        raise ValueError("run.noise is needed: the escape is driven by a noise")
    parts = _parts(run.noise)
    periods = check_int(periods, "periods", 1)
    shifts = None if shifts is None else check_int(shifts, "shifts", 0)
    steps_per_period = check_int(run.steps_per_period, "run.steps_per_period", 8)
    phase = check_real(phase, "phase", low=0.0, high=1.0, high_open=True)
    problem = build_problem(system, None if value is None else [value], run, parameter=parameter)
    sys_, T = problem.system, problem.period
    if isinstance(start, Orbit) and not start.stable:
        raise ValueError("start must be a stable orbit: the escape leaves an attractor")
    if isinstance(target, Orbit) and target.stable:
        raise ValueError("target must be the saddle-type orbit on the basin's boundary; it is stable")
    x_start = _state(start, "start", sys_.dim)
    x_end, monodromy = _saddle(target, sys_.dim)
    if shifts is None:
        shifts = 4 if _forced(problem, [x_start] if x_end is None else [x_start, x_end]) else 0
    history = None
    if isinstance(parts[0], ConstantSample):
        result = _constant(parts[0], problem, fold)
    else:
        if x_end is None:
            raise ValueError(f"target is needed for {parts[0]!r}: the saddle orbit on the basin's boundary")
        if np.allclose(x_start, x_end, rtol=1e-9, atol=1e-12):
            raise ValueError("target is start: give the saddle orbit on the basin's boundary")
        if sys_.noise_direction is None:
            raise ValueError(f"{sys_.name!r} defines no noise direction, which {parts[0]!r} needs")
        held = isinstance(parts[0], PerCycle)
        rows = periods if held else periods * steps_per_period
        history = _history(guess, rows, 1 if held else len(parts), 1.0 if held else T / steps_per_period)
        multiplier, penalty = _multiplier(guess)
        warm = (history, multiplier, penalty)
        if held:
            boundary = None if monodromy is None else _boundary_normal(monodromy)
            result = _per_cycle(parts[0], problem, x_start, x_end, boundary, periods, steps_per_period, phase, warm)
        else:
            result = _continuous(parts, problem, x_start, x_end, periods, steps_per_period, phase, shifts, warm)
    result.attrs["manifest"] = problem.manifest(
        "escape",
        start=x_start,
        target=x_end if monodromy is None else {"x": x_end, "monodromy": monodromy},
        periods=periods,
        phase=phase,
        shifts=shifts,
        guess=None if history is None else {"history": history, "multiplier": multiplier, "penalty": penalty},
        fold=fold,
    )
    result.attrs |= {
        "model": problem.model,
        "forcing_period": float(T),
        "period_name": problem.source.period_name,
        "state_units": problem.source.state_units,
        "response": problem.system.state_names[problem.response],
        "value": float(problem.cases[0]),
    }
    return stamp(result)


def _saddle(target, dim: int) -> tuple:
    """The target's section state and, for an :class:`Orbit` (or the manifest's record of one, ``{"x",
    "monodromy"}``), its monodromy; ``(None, None)`` for no target."""
    if target is None:
        return None, None
    if isinstance(target, dict):
        if set(target) != {"x", "monodromy"}:
            raise ValueError("target as a dict must be the manifest's record {'x': ..., 'monodromy': ...}")
        M = np.asarray(target["monodromy"], dtype=float)
        if M.shape != (dim, dim) or not np.all(np.isfinite(M)):
            raise ValueError(f"target's monodromy must be finite with shape ({dim}, {dim})")
        return _state(target["x"], "target", dim), M
    monodromy = np.asarray(target.monodromy, dtype=float) if isinstance(target, Orbit) else None
    return _state(target, "target", dim), monodromy


def _multiplier(guess) -> tuple:
    """A warm start's end multiplier and penalty: an escape Dataset's ``end_multiplier`` and ``end_penalty`` or
    the manifest's record of them, else ``(None, None)``."""
    if isinstance(guess, xr.Dataset) and "end_multiplier" in guess:
        return guess.end_multiplier.values.astype(float), float(guess.end_penalty)
    if isinstance(guess, dict) and guess.get("multiplier") is not None:
        return np.asarray(guess["multiplier"], dtype=float), float(guess["penalty"])
    return None, None


def _history(guess, rows: int, columns: int, h: float) -> np.ndarray | None:
    """``guess`` as a noise history of ``(rows, columns)``, aligned with the path's end, or None.

    A Dataset's ``noise_history`` is resampled (linearly, by its time before the end) onto steps of ``h``;
    an array's rows are taken as they are, rest (0) put before a short one and a long one's first rows
    dropped.
    """
    if guess is None:
        return None
    if isinstance(guess, dict):  # the manifest's record of a warm start
        guess = guess.get("history")
    if isinstance(guess, xr.Dataset):
        if "noise_history" not in guess:
            raise ValueError("guess must be an escape result with a noise_history (or that history as an array)")
        old = guess.noise_history.values
        times = guess.noise_history[guess.noise_history.dims[0]].values.astype(float)
        if old.ndim != 2 or old.shape[1] != columns:
            raise ValueError(f"guess has {old.shape[-1]} noise columns; this escape has {columns}")
        if guess.noise_history.dims[0] == "time_" and old.shape[0] > 1:
            before = times[-1] + 0.5 * (times[-1] - times[-2]) - times  # the old midpoints' time before the end
            new = h * (np.arange(rows)[::-1] + 0.5)
            return np.stack([np.interp(new, before[::-1], old[::-1, c], left=0.0) for c in range(columns)], 1)
        guess = old
    history = np.asarray(guess, dtype=float)
    if history.ndim == 1:
        history = history[:, None]
    if history.ndim != 2 or history.shape[1] != columns or not np.all(np.isfinite(history)):
        raise ValueError(f"guess must be a finite noise history of shape (steps, {columns})")
    if history.shape[0] >= rows:
        return history[history.shape[0] - rows :].copy()
    return np.vstack([np.zeros((rows - history.shape[0], columns)), history])


def _continuous(parts, problem, x_start, x_end, periods, steps_per_period, phase, shifts, warm) -> xr.Dataset:
    """White and coloured noises: the controlled path over ``periods`` forcing periods, its timing tried at
    ``shifts`` offsets (:func:`_retimed`)."""
    sys_, T = problem.system, problem.period
    white = [p for p in parts if isinstance(p, WhiteNoise)]
    coloured = [p for p in parts if isinstance(p, Coloured)]
    ordered = white + coloured
    reference = max(_strength(p) for p in ordered)
    controls = Controls(
        white_rows=tuple(p.target_row(sys_) for p in white),
        coloured_rows=tuple(p.target_row(sys_) for p in coloured),
        taus=tuple(float(p.tau) for p in coloured),
        gains=tuple(_strength(p) / reference for p in ordered),
    )
    extra = np.zeros(len(coloured))  # the OU offsets: 0 on both orbits
    steps = periods * steps_per_period
    h = T / steps_per_period
    t0 = phase * T
    action = ActionProblem(
        sys_,
        problem.params[:, 0].copy(),
        problem.constants,
        controls,
        np.r_[x_start, extra],
        np.r_[x_end, extra],
        t0,
        h,
        steps,
    )
    scales = np.asarray(controls.arrays()[-1])
    history, multiplier, penalty = warm
    first = least_action(action, None if history is None else history / scales, multiplier, penalty)
    found, trials = _retimed(action, first, steps_per_period, shifts)
    times = t0 + h * np.arange(steps + 1)
    strongest = int(np.argmax(np.sum(found.controls**2, axis=1)))
    names = list(problem.system.state_names) + [f"y_{p.target}" for p in coloured]
    labels = [f"{type(p).__name__}@{p.target}" for p in ordered]
    return _dataset(
        found,
        reference,
        ((times[strongest] + 0.5 * h) % T) / T,
        {
            "path": (("time", "coordinate"), found.path),
            "noise_history": (("time_", "noise"), found.controls * scales),
            "trial_action": ("shift", [t.action for t in trials], {"long_name": "action of each timing tried"}),
            "trial_converged": ("shift", np.array([t.converged for t in trials], dtype=np.int8)),
        },
        {
            "shift": ("shift", np.arange(shifts + 1) / max(shifts, 1), {"units": "forcing periods earlier"}),
            "time": times,
            "coordinate": names,
            "time_": times[:-1] + 0.5 * h,
            "noise": labels,
        },
    )


def _forced(problem, states) -> bool:
    """Whether the problem's drift changes with time at the given states (dim,) over a forcing period, evaluated
    in Python (the system's functions uncompiled; a system whose functions cannot be so called counts as forced)."""
    system = problem.system
    P = np.ascontiguousarray(problem.path_parameters()[0][:, :1])
    q = tuple(float(c) for c in problem.constants)
    try:
        values = []
        for t in np.array([0.0, 0.23, 0.51, 0.77]) * problem.period:
            tt = system.time_terms.py_func(t, q)
            for x in states:
                D = np.zeros((system.dim, 1))
                system.drift.py_func(t, tt, q, P, np.asarray(x, dtype=float).reshape(-1, 1), D, 0)
                values.append(D[:, 0])
    except Exception:  # noqa: BLE001 - a function that is not plain Python: keep the forced default
        return True
    values = np.array(values).reshape(4, len(states), -1)
    return not np.allclose(values, values[:1], rtol=1e-12, atol=1e-14)


def _retimed(action: ActionProblem, first: ActionPath, steps_per_period: int, shifts: int):
    """The least-action path over the first one and its noise history moved earlier by ``j / shifts`` of a
    forcing period (the tail filled with no noise), each re-optimised.

    Returns
    -------
    best : ActionPath
        The converged trial of least action (the first path where none converged).
    trials : list of ActionPath
        Every trial, the first path first.
    """
    trials = [first]
    for j in range(1, shifts + 1):
        k = min(round(j * steps_per_period / shifts), action.steps - 1)
        guess = np.vstack([first.controls[k:], np.zeros((k, first.controls.shape[1]))])
        trials.append(least_action(action, guess))
    converged = [t for t in trials if t.converged]
    return (min(converged, key=lambda t: t.action) if converged else first), trials


def _boundary_normal(monodromy: np.ndarray) -> np.ndarray:  # numpydoc ignore=GL08
    """The saddle orbit's left eigenvector of its one unstable multiplier, ``(1, dim)`` of unit length: the
    normal of the basin boundary (the saddle's stable manifold) at the saddle's section point."""
    values, vectors = np.linalg.eig(np.asarray(monodromy, dtype=float).T)
    top = int(np.argmax(np.abs(values)))
    if abs(values[top]) <= 1.0 or abs(values[top].imag) > 1e-12:
        raise ValueError("target must be a saddle orbit with one real unstable multiplier (a fold's saddle)")
    normal = np.real(vectors[:, top])
    return (normal / np.linalg.norm(normal))[None, :]


def _per_cycle(part, problem, x_start, x_end, boundary, periods, steps_per_period, phase, warm) -> xr.Dataset:
    """Per-cycle draws: one control a forcing period, held over it (:class:`HeldActionProblem`), to the basin
    boundary's tangent plane at the saddle (``boundary``; None: to the saddle's point). With one draw a period
    the path cannot steer the saddle's strongly stable directions onto its point, and need not: past the
    boundary the flow itself carries it on."""
    sys_, T = problem.system, problem.period
    controls = Controls(held_rows=(part.target_row(sys_),))
    inner = ActionProblem(
        sys_,
        problem.params[:, 0].copy(),
        problem.constants,
        controls,
        x_start,
        x_end,
        phase * T,
        T / steps_per_period,
        periods * steps_per_period,
        project=boundary,
    )
    found = least_action(HeldActionProblem(inner, steps_per_period), *warm)
    draws = found.controls[:, 0]
    distance = float(np.linalg.norm(found.path[-1] - x_end))
    return _dataset(
        found,
        _strength(part),
        phase,
        {
            "path": (("period", "coordinate"), found.path),
            "noise_history": (("draw", "noise"), found.controls),
            "largest_draw": ((), float(np.max(np.abs(draws))), {"long_name": "largest |eta_k| of the path"}),
            "end_distance": ((), distance, {"long_name": "|x_N - saddle|: how near the saddle the path ends"}),
        },
        {
            "period": phase * T + np.arange(periods + 1) * T,
            "coordinate": list(sys_.state_names),
            "draw": np.arange(periods),
            "noise": [f"PerCycle@{part.target}"],
        },
    )


def _constant(part, problem, fold) -> xr.Dataset:
    """A constant sample: the Gaussian tail past the fold."""
    if fold is None:
        raise ValueError("a constant sample's escape needs fold=: the value where the start orbit's branch ends")
    fold = check_real(fold, "fold")
    distance = abs(fold - float(problem.cases[0]))
    if distance == 0:
        raise ValueError("fold is the value itself: the orbit has no margin to leave")
    sigma = _strength(part)
    barrier = 0.5 * distance**2
    ds = xr.Dataset(
        {
            "barrier": ((), barrier, {"long_name": "least action per unit sigma^2: eta*^2 / 2"}),
            "exponent": ((), barrier / sigma**2 if sigma > 0 else np.inf),
            "eta_star": ((), distance, {"long_name": "the smallest draw that passes the fold"}),
            "off_fraction": ((), off_orbit_fraction(distance, sigma, part.truncate)),
            "converged": ((), np.int8(1)),
            "residual": ((), 0.0),
        }
    )
    ds.attrs |= {"reading": "ConstantSample", "fold": float(fold), "sigma": sigma, "truncate": float(part.truncate)}
    return ds


def off_orbit_fraction(eta_star: float, sigma, truncate: float = 3.0):
    """The fraction of constant-sample realisations whose draw passes the fold, ``P(eta > eta*)``.

    The draw is ``sigma z`` with ``z`` the standard normal truncated to ``[-a, a]`` by resampling:
    ``P = (Phi(a) - Phi(eta* / sigma)) / (2 Phi(a) - 1)`` for ``eta* / sigma < a``, else 0.

    Parameters
    ----------
    eta_star : float
        The distance to the fold, ``> 0``.
    sigma : float or array_like
        The draw's sigma.
    truncate : float
        ``a`` (``inf`` for none).

    Returns
    -------
    float or ndarray
    """
    sigma = np.asarray(sigma, dtype=float)
    cdf = np.vectorize(lambda z: 0.5 * (1.0 + math.erf(z / math.sqrt(2.0))))
    a = float(truncate)
    with np.errstate(divide="ignore"):
        z = np.where(sigma > 0, eta_star / np.where(sigma > 0, sigma, 1.0), np.inf)
    top = 1.0 if math.isinf(a) else float(cdf(a))
    mass = 2.0 * top - 1.0
    out = np.where(z < a, (top - cdf(np.minimum(z, 40.0))) / mass, 0.0)
    return float(out) if out.ndim == 0 else out


def _dataset(found, sigma, escape_phase, variables, coords) -> xr.Dataset:
    barrier = found.action if found.converged else np.nan
    ds = xr.Dataset(
        {
            "barrier": ((), barrier, {"long_name": "least action per unit sigma^2 (the Arrhenius slope)"}),
            "action": ((), found.action, {"long_name": "the action of the path found, converged or not"}),
            "exponent": ((), barrier / sigma**2 if sigma > 0 else np.inf),
            "converged": ((), np.int8(found.converged)),
            "residual": ((), found.residual, {"long_name": "miss of the end condition"}),
            "iterations": ((), found.iterations),
            "end_multiplier": ("end_condition", found.multiplier, {"long_name": "the end condition's multiplier"}),
            "end_penalty": ((), found.penalty, {"long_name": "the augmented Lagrangian's last penalty weight"}),
            "escape_phase": ((), escape_phase, {"long_name": "phase of the strongest noise in the forcing period"}),
            **variables,
        },
        coords=coords,
    )
    ds.attrs |= {"sigma": sigma, "message": found.message}
    return ds


def perturbation_history(ds) -> tuple[np.ndarray, np.ndarray, bool]:
    """The perturbation of the noisy parameter along an escape, per unit strength of the reading.

    White noise: the control ``u(t)`` (per unit intensity); coloured noise: the OU offset ``y(t)`` of the
    parameter (per unit sigma), from the path; per-cycle draws: ``eta_k``, held over each period.

    Parameters
    ----------
    ds : xarray.Dataset
        A path-based :func:`stochgear.escape` result (one noise).

    Returns
    -------
    time : ndarray (n,)
        In forcing periods from the path's start.
    value : ndarray (n,)
    held : bool
        Whether the values are held over each period (draw a step).
    """
    T = float(ds.attrs["forcing_period"])
    if "draw" in ds.noise_history.dims:
        t0 = float(ds.period.values[0])
        return (ds.period.values[:-1] - t0) / T, ds.noise_history.values[:, 0], True
    t0 = float(ds.time.values[0])
    offsets = [str(c) for c in ds.coordinate.values if str(c).startswith("y_")]
    if offsets:
        return (ds.time.values - t0) / T, ds.path.sel(coordinate=offsets[0]).values, False
    return (ds.time_.values - t0) / T, ds.noise_history.values[:, 0], False
