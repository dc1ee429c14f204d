"""Time histories, bifurcation diagrams and hysteresis sweeps, for the gear or any system.

Each entry point builds a :class:`stochgear.core.problem.Problem` (every input
checked before any work), adds its recorders, runs it, and returns an
``xarray.Dataset`` with named dimensions, attributes and a manifest. The case
dimension is ``eps`` for the gear, the swept parameter's name for a user
system with ``parameter=...``, and ``case`` for rows of user parameters.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import xarray as xr

import solvers
from solvers.checks import check_int, check_real
from stochgear.analysis.chaos import MIN_SAMPLES, zero_one_test
from stochgear.analysis.exponents import BATCHES, TANGENT_WARMUP, exponents_from_logs, lle_variables
from stochgear.analysis.periodicity import classify_many
from stochgear.core.execution import ProgressBar
from stochgear.core.manifest import stamp
from stochgear.core.problem import Problem, build_problem
from stochgear.core.registry import analysis
from stochgear.core.run import Run, as_run
from stochgear.core.status import status_variable

INITIAL_MODES = ("fixed", "continue-up", "continue-down")


def _maxima_vars(sol: solvers.Solution, problem: Problem) -> dict:
    """``maxima``, ``maxima_time`` (case, realisation, peak) and ``maxima_count`` (case, realisation)."""
    case = problem.case_name
    return {
        "maxima": (
            (case, "realisation", "peak"),
            problem.split(sol.maxima_values, 1),
            {"long_name": f"local maxima of {problem.response_name} (NaN-padded)", "units": "1"},
        ),
        "maxima_time": (
            (case, "realisation", "peak"),
            problem.split(sol.maxima_times, 1),
            {"long_name": "time of each local maximum", "units": "1"},
        ),
        "maxima_count": (
            (case, "realisation"),
            problem.split(sol.maxima_count, 0),
            {"long_name": "number of local maxima found"},
        ),
    }


def _status_var(sol: solvers.Solution, problem: Problem) -> tuple:
    return status_variable(problem.split(sol.status, 0), (problem.case_name, "realisation"))


def _lle_tangent(lyapunov, problem: Problem, transient: int, record: int) -> solvers.Tangent | None:
    """The tangent recorder of ``lyapunov=True``: one vector over the last ``TANGENT_WARMUP`` transient
    periods and the ``record`` recorded ones, its growth logged once per period."""
    if not isinstance(lyapunov, bool):
        raise ValueError(f"lyapunov must be True or False; got {lyapunov!r}")
    if not lyapunov:
        return None
    if solvers.METHOD_TABLE[problem.method].adaptive:
        raise ValueError(f"lyapunov=True needs a fixed-step method; got {problem.method!r}")
    if problem.system.tangent is None and problem.system.jacobian is None:
        raise ValueError(f"lyapunov=True needs a jacobian or a tangent of system {problem.system.name!r}")
    T = problem.period
    return problem.tangent(1, start=transient * T, count=record, begin=max(0, transient - TANGENT_WARMUP) * T)


def _lle_vars(sol: solvers.Solution, problem: Problem) -> dict:
    """The largest Lyapunov exponent per path and its interval across realisations, when recorded."""
    if sol.tangent_log is None:
        return {}
    est = exponents_from_logs(sol.tangent_log, problem.period, BATCHES)
    return lle_variables(
        problem.split(est["exponents"][0], 0), problem.split(est["stderr"][0], 0), problem.case_name, BATCHES
    )


def _zero_one_vars(sol: solvers.Solution, problem: Problem, poincare: np.ndarray) -> dict:
    """With the LLE, the 0-1 test's K on the section samples (case, realisation), when there are 20 or more."""
    if sol.tangent_log is None or poincare.shape[-1] < MIN_SAMPLES:
        return {}
    return {
        "zero_one_K": (
            (problem.case_name, "realisation"),
            zero_one_test(poincare, seed=problem.seed),
            {"long_name": "0-1 test K on the section samples (0 regular, 1 chaotic)"},
        )
    }


@analysis("simulate")
def simulate(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    periods: int = 100,
    transient: int = 0,
    stride: int = 1,
    lyapunov: bool = False,
) -> xr.Dataset:
    """Trajectories for one or more cases (the gear's ``eps``, or the cases of a user system).

    Integrates ``transient + periods`` forcing periods ``T`` (the gear: the mesh
    period ``2 pi / w``) and records, after the transient, the state every
    ``stride`` steps, the stroboscopic section at ``t = kT`` (a gear phase form,
    for a noise on the mesh frequency ``w``: where its phase reaches ``2 pi k``)
    and the local maxima of the response coordinate.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept parameter: :func:`~stochgear.core.problem.build_problem`.
    periods : int
        Forcing periods recorded (averaged over).
    transient : int
        Forcing periods discarded before recording.
    stride : int
        Record the state every ``stride`` steps.
    lyapunov : bool
        Also the largest Lyapunov exponent over the recorded periods, as
        :func:`bifurcation` computes it (fixed-step methods).

    Returns
    -------
    xarray.Dataset
        ``x`` (case, realisation, time, state); ``section`` (case, realisation,
        sample, state); ``maxima`` (case, realisation, peak); ``status``
        (case, realisation); ``noise_draws`` when the model draws; with
        ``lyapunov``, ``lle``, ``lle_stderr``, ``lle_mean``, ``lle_ci_low``,
        ``lle_ci_high``; attribute ``manifest``. The case dimension is ``eps``
        for the gear.
    """
    periods = check_int(periods, "periods", 1)
    transient = check_int(transient, "transient", 0)
    stride = check_int(stride, "stride", 1)
    run = as_run(run)
    problem = build_problem(system, values, run, parameter=parameter)
    T, h, spp = problem.period, problem.dt, problem.steps_per_period
    traj = solvers.Samples(transient * T, stride * h, periods * spp // stride + 1)
    section = problem.section(transient, periods + 1)
    maxima = solvers.Maxima(problem.response, transient * T, max_count=16 * periods)
    tangent = _lle_tangent(lyapunov, problem, transient, periods)
    bar = ProgressBar.open(run.progress, problem.n_paths, "simulate")
    sol = problem.run((transient + periods) * T, samples=[traj, section], maxima=maxima, tangent=tangent, progress=bar)
    if bar is not None:
        bar.close()
    case = problem.case_name
    coords = problem.coords()
    coords["time"] = ("time", traj.times, {"long_name": "dimensionless time", "units": "1"})
    coords["sample"] = ("sample", np.arange(periods + 1), {"long_name": "period index after the transient"})
    return stamp(
        xr.Dataset(
            {
                "x": (
                    (case, "realisation", "time", "state"),
                    problem.split(sol.samples[0], 2),
                    {"long_name": "state", "units": "1"},
                ),
                "section": (
                    (case, "realisation", "sample", "state"),
                    problem.split(sol.samples[1], 2),
                    {"long_name": "stroboscopic section " + problem.section_place("transient + k"), "units": "1"},
                ),
                **_maxima_vars(sol, problem),
                "status": _status_var(sol, problem),
                **problem.noise_draws(transient + periods),
                **_lle_vars(sol, problem),
            },
            coords=coords,
            attrs={
                **problem.attrs(
                    "simulate", "simulation", periods=periods, transient=transient, stride=stride, lyapunov=lyapunov
                ),
                "response": problem.response_name,
            },
        )
    )


@dataclass(frozen=True)
class DiagramPlan:
    """The validated recorders of a bifurcation diagram over a :class:`~stochgear.core.problem.Problem`.

    Attributes
    ----------
    problem : Problem
    transient, record : int
        Periods discarded, then recorded.
    phase : float
        Section at ``t = (k + phase) T``.
    max_maxima : int
        Room for local maxima per path.
    tol : float
        Periodicity tolerance.
    lyapunov : bool
    """

    problem: Problem
    transient: int
    record: int
    phase: float
    max_maxima: int
    tol: float
    lyapunov: bool

    @property
    def t_end(self) -> float:
        """The end of the run: ``(transient + record) T``.

        Returns
        -------
        float
            The end time of the run, ``(transient + record) T``.
        """
        return (self.transient + self.record) * self.problem.period

    def options(self) -> dict:
        """The diagram's options by name: every attribute but the problem, as a manifest records them.

        Returns
        -------
        dict
        """
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "problem"}

    def recorders(self) -> dict:
        """The engine keywords ``samples``, ``maxima`` and ``tangent`` of the diagram.

        Returns
        -------
        dict
            The keywords of ``solvers.solve`` for the section samples, the maxima and the tangent.
        """
        T, p = self.problem.period, self.problem
        return dict(
            samples=[p.section(self.transient + self.phase, self.record)],
            maxima=solvers.Maxima(p.response, self.transient * T, max_count=self.max_maxima),
            tangent=_lle_tangent(self.lyapunov, p, self.transient, self.record),
        )


def diagram_plan(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    transient: int = 600,
    record: int = 100,
    phase: float = 0.0,
    max_maxima: int | None = None,
    tol: float = 1e-4,
    lyapunov: bool = False,
) -> DiagramPlan:
    """Check every input of :func:`bifurcation` (no integration) and return its :class:`DiagramPlan`.

    Every check that :func:`bifurcation` and :func:`hysteresis` make runs here, before a path is
    integrated; a :class:`stochgear.runs.sweep.SweepConfig` plans each of its diagrams the same way.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept parameter: :func:`~stochgear.core.problem.build_problem`.
    transient : int
        Forcing periods discarded before recording.
    record : int
        Forcing periods recorded after the transient (section samples per path).
    phase : float
        Section phase in [0, 1): the samples at ``t = (k + phase) T``.
    max_maxima : int or None
        Local maxima kept per path (default: two per period).
    tol : float
        Relative tolerance of the periodicity classification.
    lyapunov : bool
        Also the largest Lyapunov exponent of each path (``lle``, ``lle_stderr``, and across
        realisations ``lle_mean``, ``lle_ci_low``, ``lle_ci_high``).

    Returns
    -------
    DiagramPlan
        The problem, the recorders and the run's length.
    """
    transient = check_int(transient, "transient", 0)
    record = check_int(record, "record", 2)
    phase = check_real(phase, "phase", low=0.0, high=1.0, high_open=True)
    tol = check_real(tol, "tol", low=0.0, low_open=True)
    problem = build_problem(system, values, run, parameter=parameter)
    # a local maximum takes two steps at least: no path has more than this
    most = record * problem.steps_per_period // 2 + 1
    if max_maxima is None:
        max_maxima = min(16 * record, most)
    else:
        max_maxima = check_int(max_maxima, "max_maxima", 1)
        if max_maxima > most:
            raise ValueError(
                f"max_maxima must be at most {most}: one maximum per two steps over record={record} "
                f"periods of steps_per_period={problem.steps_per_period} steps; got {max_maxima}"
            )
    plan = DiagramPlan(problem, transient, record, phase, max_maxima, tol, lyapunov)
    plan.recorders()  # the tangent's checks
    return plan


@analysis("bifurcation")
def bifurcation(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    transient: int = 600,
    record: int = 100,
    initial: str = "fixed",
    phase: float = 0.0,
    max_maxima: int | None = None,
    tol: float = 1e-4,
    lyapunov: bool = False,
) -> xr.Dataset:
    """Bifurcation diagram over the cases: Poincare samples, local maxima and periodicity.

    Each case and realisation runs ``transient + record`` periods ``T``; the section samples
    ``x(t_k)``, ``t_k = (transient + k + phase) T`` for ``k < record``, are classified as period-``p``
    for the smallest ``p`` with ``max_k |x(t_{k+p}) - x(t_k)| <= tol`` (else quasi-periodic or irregular:
    :mod:`stochgear.analysis.periodicity`), and the local maxima of the response coordinate after the
    transient are kept.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept parameter: :func:`~stochgear.core.problem.build_problem`.
    transient, record : int
        Periods discarded, then recorded.
    initial : {"fixed", "continue-up", "continue-down"}
        ``fixed``: every case starts from ``x0``. ``continue-up``/``-down``: cases
        taken in increasing/decreasing order of their value, each starting from the
        final state of the previous one (per realisation; the first from ``x0``;
        after a diverged path, from ``x0`` again). Continuation follows one attractor
        through a jump and shows hysteresis.
    phase : float in [0, 1)
        Section at ``t = (k + phase) T``.
    max_maxima : int or None
        Room for local maxima per path (default ``16 * record``); the ``peak``
        dimension is trimmed to the most found.
    tol : float
        Periodicity tolerance (see :mod:`stochgear.analysis.periodicity`).
    lyapunov : bool
        Also the largest Lyapunov exponent over the recorded periods, from a
        tangent vector integrated with each path over the last 100 transient
        periods and the recorded ones (as :func:`stochgear.lyapunov` computes it;
        fixed-step methods).

    Returns
    -------
    xarray.Dataset
        ``poincare`` (case, realisation, sample): the response at ``t = (transient + k + phase) T``;
        ``section`` (case, realisation, sample, state): the full state there;
        ``maxima``/``maxima_time`` (case, realisation, peak), NaN-padded;
        ``periodicity`` (label) and ``period`` (case, realisation); ``status``;
        ``final_state`` (case, realisation, state); ``noise_draws`` when the model
        draws; with ``lyapunov``, ``lle``, ``lle_stderr`` (case, realisation) and
        ``lle_mean``, ``lle_ci_low``, ``lle_ci_high`` (case) and, with 20 or more recorded
        periods, the 0-1 test's ``zero_one_K`` (so :func:`stochgear.critical_eps` takes the
        diagram); attribute ``manifest``. The case dimension is ``eps`` for the gear.
    """
    if initial not in INITIAL_MODES:
        raise ValueError(f"initial must be one of {INITIAL_MODES}; got {initial!r}")
    run = as_run(run)
    plan = diagram_plan(
        system,
        values,
        run,
        parameter=parameter,
        transient=transient,
        record=record,
        phase=phase,
        max_maxima=max_maxima,
        tol=tol,
        lyapunov=lyapunov,
    )
    if initial == "fixed":
        bar = ProgressBar.open(run.progress, plan.problem.n_paths, "bifurcation")
        sol = plan.problem.run(plan.t_end, progress=bar, **plan.recorders())
        if bar is not None:
            bar.close()
    else:
        (sol,) = _continuation(plan, [initial], run.progress)
    return diagram_dataset(plan, sol, initial)


@analysis("hysteresis", stamps=False)
def hysteresis(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    transient: int = 600,
    record: int = 100,
    phase: float = 0.0,
    max_maxima: int | None = None,
    tol: float = 1e-4,
    lyapunov: bool = False,
) -> tuple[xr.Dataset, xr.Dataset]:
    """Continuation sweeps up and down over the cases, computed side by side.

    The options are :func:`bifurcation`'s (without ``initial``). Returns ``(sweep_up, sweep_down)``, each as
    :func:`bifurcation` with ``initial="continue-up"`` / ``"continue-down"`` would return it.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept parameter: :func:`~stochgear.core.problem.build_problem`.
    transient, record, phase, max_maxima, tol, lyapunov
        As in :func:`bifurcation`.

    Returns
    -------
    sweep_up, sweep_down : xarray.Dataset
        Each as :func:`bifurcation` with ``initial="continue-up"`` / ``"continue-down"`` returns it.
    """
    run = as_run(run)
    plan = diagram_plan(
        system,
        values,
        run,
        parameter=parameter,
        transient=transient,
        record=record,
        phase=phase,
        max_maxima=max_maxima,
        tol=tol,
        lyapunov=lyapunov,
    )
    directions = ["continue-up", "continue-down"]
    sols = _continuation(plan, directions, run.progress)
    return tuple(diagram_dataset(plan, sol, d) for sol, d in zip(sols, directions))


def diagram_dataset(plan: DiagramPlan, sol: solvers.Solution, initial: str) -> xr.Dataset:
    """Assemble the bifurcation Dataset (classification included) from an engine solution of ``plan``.

    Parameters
    ----------
    plan : DiagramPlan
        The checked inputs (:func:`diagram_plan`).
    sol : solvers.Solution
        The engine's result for ``plan``.
    initial : str
        The initial-state mode of the run (see :func:`bifurcation`).

    Returns
    -------
    xarray.Dataset
        As :func:`bifurcation` returns it.
    """
    problem = plan.problem
    case = problem.case_name
    section = problem.split(sol.samples[0], 2)  # (case, realisation, sample, state)
    labels, periods = classify_many(problem.without_phase(section), tol=plan.tol)
    n_peaks = max(1, int(sol.maxima_count.max(initial=0)))
    sol = dataclasses.replace(sol, maxima_values=sol.maxima_values[:n_peaks], maxima_times=sol.maxima_times[:n_peaks])
    coords = problem.coords()
    coords["sample"] = ("sample", np.arange(plan.record), {"long_name": "period index after the transient"})
    resp = problem.response_name
    poincare = section[..., problem.response]
    return stamp(
        xr.Dataset(
            {
                "poincare": (
                    (case, "realisation", "sample"),
                    poincare,
                    {"long_name": f"{resp} " + problem.section_place("transient + k + phase"), "units": "1"},
                ),
                "section": (
                    (case, "realisation", "sample", "state"),
                    section,
                    {"long_name": "full state on the stroboscopic section", "units": "1"},
                ),
                **_maxima_vars(sol, problem),
                "periodicity": (
                    (case, "realisation"),
                    labels,
                    {
                        "long_name": "periodicity class (period-k, quasi-periodic, irregular, diverged)",
                        "tolerance": plan.tol,
                    },
                ),
                "period": ((case, "realisation"), periods, {"long_name": "period in forcing periods (0: none)"}),
                "status": _status_var(sol, problem),
                "final_state": (
                    (case, "realisation", "state"),
                    problem.split(sol.final_state, 1),
                    {"long_name": "state at the end of the run", "units": "1"},
                ),
                **problem.noise_draws(plan.transient + plan.record),
                **_lle_vars(sol, problem),
                **_zero_one_vars(sol, problem, poincare),
            },
            coords=coords,
            attrs={
                **problem.attrs("bifurcation", "bifurcation diagram", initial=initial, **plan.options()),
                "response": resp,
                "initial": initial,
            },
        )
    )


def _continuation(plan: DiagramPlan, directions, progress) -> list[solvers.Solution]:
    """Sequential sweeps, one per direction (``"continue-up"``/``"continue-down"``), run in lockstep.

    Each case starts, realisation by realisation, from the final state at the
    previous case of its sweep; the sweeps advance together, so one engine call
    integrates ``R`` paths per direction.
    """
    problem = plan.problem
    R, values = problem.realisations, problem.cases
    ascending = np.argsort(values, kind="stable")
    orders = [ascending if d == "continue-up" else ascending[::-1] for d in directions]
    parts = [dict() for _ in orders]
    ends = [None] * len(orders)  # (dim, R) per sweep
    bar = ProgressBar.open(progress, problem.n_paths * len(orders), "/".join(directions))
    recorders = plan.recorders()
    for step in range(values.size):
        idx = [order[step] for order in orders]
        starts = []
        for end, i in zip(ends, idx):
            start = np.repeat(problem.x0[:, i : i + 1], R, axis=1)
            if end is not None:
                ok = np.all(np.isfinite(end), axis=0)
                start[:, ok] = problem.restart_states(end[:, ok])
            starts.append(start)
        sol = problem.run(plan.t_end, cases=idx, x0=np.concatenate(starts, axis=1), **recorders)
        for k, i in enumerate(idx):
            part = sol.take(slice(k * R, (k + 1) * R))
            parts[k][i] = part
            ends[k] = part.final_state
        if bar is not None:
            bar.update(len(orders) * R)
    if bar is not None:
        bar.close()
    return [solvers.Solution.concat([p[i] for i in range(values.size)]) for p in parts]
