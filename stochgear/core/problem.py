r"""A validated batch of runs: :class:`Problem`, built by :func:`build_problem` from a model, its cases and
a :class:`~stochgear.core.run.Run`.

Every analysis is a short function over a :class:`Problem`: build it (every input is checked here or where
it entered, once, before any work), add the analysis' recorders, :meth:`Problem.run` it, and shape the
result with :meth:`Problem.split` and :meth:`Problem.coords`.

A problem holds ``n_cases`` cases (the values of a swept parameter, such as the gear's eps, or rows of a
user system's parameters), each run for ``R`` realisations. The engine sees ``n_cases * R`` paths,
case-major: path ``c R + r`` is case ``c`` with realisation ``first_realisation + r``, so results split to
``(case, realisation, ...)``.

The model is a :class:`~stochgear.core.model.ModelBase`: a :class:`~stochgear.core.model.Model` (any
:class:`solvers.System` with its parameters, constants, period and initial state) or the gear
(:class:`stochgear.models.gear.pair.Gear`; a ``GearParams`` stands for it). The model lays out the cases
and adds its own rules through its hooks (the gear checks its step against the scheme's stability limit).
The noise model's ``target`` (a parameter name or row index) is resolved against the system's parameter
names here.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

import solvers
from solvers.checks import check_int, check_memory, check_real
from stochgear.core.manifest import make_manifest
from stochgear.core.model import ModelBase, as_model
from stochgear.core.run import as_run
from stochgear.noise.base import NoiseModel
from stochgear.noise.combined import Combined

# the fields of a Run that a Problem keeps as they are (its noise and method are resolved by build_problem)
RUN_FIELDS = ("steps_per_period", "realisations", "first_realisation", "seed", "rtol", "atol", "bound", "compile")


@dataclass(frozen=True)
class Problem:
    """A validated batch of runs: ``n_cases`` cases x ``realisations`` realisations of one system.

    Attributes
    ----------
    system : solvers.System
    params : ndarray (n_params, n_cases)
        Per-case parameters, before the noise model perturbs its target row.
    constants : tuple
        The system's shared constants.
    x0 : ndarray (dim, n_cases)
        Initial state of each case (shared by its realisations).
    period : float
        The forcing period ``T``: the section and renormalisation interval.
    noise : NoiseModel or Combined
        The reading of the perturbation (``Deterministic`` for none; :class:`~stochgear.noise.combined.Combined`
        for several at once).
    noise_row : int or tuple of int
        The parameter row the noise model perturbs (one per model of a ``Combined``).
    method : str
        The engine method (:data:`solvers.METHOD_TABLE`).
    steps_per_period : int
        Fixed steps per period (the first-step guess of the adaptive methods).
    realisations, first_realisation, seed : int
        Realisations ``first_realisation ... first_realisation + realisations - 1`` of ``seed``.
    response : int
        State index of the response coordinate (the gear: x9).
    case_name : str
        Name of the case dimension (``eps``, the swept parameter, or ``case``).
    cases : ndarray (n_cases,)
        Coordinate values of the cases.
    case_attrs : dict
        Attributes of the case coordinate.
    rtol, atol, bound : float
        Adaptive tolerances; a path leaving ``|x_k| <= bound`` is stopped and flagged.
    compile : str
        The engine's compile mode (:class:`~stochgear.core.run.Run`).
    model : str
        The model's (or the user system's) name.
    inputs : dict
        What identifies the system part in a manifest.
    source : ModelBase
        The model the problem came from, with its hooks (the gear's, or a user system's).
    """

    system: solvers.System
    params: np.ndarray
    constants: tuple
    x0: np.ndarray
    period: float
    noise: NoiseModel | Combined
    noise_row: int | tuple
    method: str
    steps_per_period: int
    realisations: int
    first_realisation: int
    seed: int
    response: int
    case_name: str
    cases: np.ndarray
    case_attrs: dict
    rtol: float
    atol: float
    bound: float
    compile: str
    model: str
    source: ModelBase
    inputs: dict = field(repr=False)

    @property
    def n_cases(self) -> int:
        """The number of cases.

        Returns
        -------
        int
        """
        return self.cases.size

    @property
    def n_paths(self) -> int:
        """The number of engine paths, ``n_cases * realisations``.

        Returns
        -------
        int
        """
        return self.n_cases * self.realisations

    @property
    def dt(self) -> float:
        """The fixed step ``period / steps_per_period``.

        Returns
        -------
        float
        """
        return self.period / self.steps_per_period

    @property
    def realisation_ids(self) -> np.ndarray:
        """The realisation indices.

        Returns
        -------
        ndarray of int64 (realisations,)
            ``first_realisation, first_realisation + 1, ...``.
        """
        return np.arange(self.first_realisation, self.first_realisation + self.realisations, dtype=np.int64)

    @property
    def phase(self) -> int | None:
        """The state index of the forcing's phase (a gear phase form's ``theta``), or ``None`` (time-forced).

        Returns
        -------
        int or None
        """
        return self.source.phase

    @property
    def tangent_dim(self) -> int:
        """The dimension the Lyapunov exponents live in: ``dim``, less the neutral phase direction of a phase form.

        Returns
        -------
        int
        """
        return self.system.dim - (self.phase is not None)

    def section(self, start: float, count: int) -> solvers.Samples | solvers.PhaseSection:
        """The stroboscopic (Poincare) section: ``count`` states, one per forcing period from ``start`` periods.

        Time-forced systems sample at ``t = (start + i) T``; a phase form samples where its phase
        reaches ``2 pi (start + i)`` (:class:`solvers.PhaseSection`), so that a random mesh frequency
        does not smear the section. :meth:`run` takes either among its ``samples``.

        Parameters
        ----------
        start : float
            Forcing periods before the first sample.
        count : int
            Samples.

        Returns
        -------
        solvers.Samples or solvers.PhaseSection
        """
        if self.phase is None:
            return solvers.Samples(start * self.period, self.period, count)
        return solvers.PhaseSection(self.phase, 2.0 * math.pi * start, 2.0 * math.pi, count)

    def phase_overrun(self, t_end: float) -> float:
        """How long a phase form must run past ``t_end`` for its phase to reach ``w t_end`` on every path.

        A constant-type offset ``dw >= -d`` of the frequency (a per-run or per-cycle draw, an OU value:
        their extreme offsets) turns the phase at ``w - d`` at the slowest; white noise of intensity
        ``s`` holds it back by ``s W(t)``, bounded by six standard deviations ``L = 6 s sqrt(t_end)``.
        The overrun is ``(d t_end + L) / (w - d)``, at most ``t_end`` (a frequency that can reach zero
        leaves the later levels unreached: NaN). :meth:`run` adds it when it records a phase section.

        Parameters
        ----------
        t_end : float
            The end of the run.

        Returns
        -------
        float
            0 without noise on ``w``.
        """
        models = self.noise.models if isinstance(self.noise, Combined) else (self.noise,)
        rows = self.noise_row if isinstance(self.noise_row, tuple) else (self.noise_row,)
        deficit, lag = 0.0, 0.0
        for model, row in zip(models, rows):
            if not model.is_random or model.target != "w":
                continue
            if model.engine_kind == "white":
                lag += 6.0 * model.intensity * math.sqrt(t_end)
            else:
                deficit += max(0.0, -float(np.min(model.offset_range(self.realisation_ids, self.seed, row))))
        w = self.source.phase_rate
        if deficit >= w:
            return t_end
        return min(t_end, (deficit * t_end + lag) / (w - deficit))

    def section_place(self, k: str) -> str:
        """Where the section's sample ``k`` lies, for long names: ``"at t = (k) T"`` or, for a phase form,
        ``"where the mesh phase reaches 2 pi (k)"``.

        Parameters
        ----------
        k : str
            The sample's period, as written in the name (``"transient + k"``).

        Returns
        -------
        str
        """
        return f"at t = ({k}) T" if self.phase is None else f"where the mesh phase reaches 2 pi ({k})"

    def restart_states(self, states: np.ndarray) -> np.ndarray:
        """Final states as the initial states of a run that starts again at ``t = 0``: a phase form's phase
        taken modulo ``2 pi`` (the time-forced models end on a whole number of periods).

        Parameters
        ----------
        states : ndarray (dim, n)

        Returns
        -------
        ndarray (dim, n)
        """
        if self.phase is None:
            return states
        states = states.copy()
        states[self.phase] = np.mod(states[self.phase], 2.0 * math.pi)
        return states

    def without_phase(self, states: np.ndarray) -> np.ndarray:
        """``states`` (..., dim) without a phase form's phase coordinate (on a section it only counts periods).

        Parameters
        ----------
        states : ndarray (..., dim)

        Returns
        -------
        ndarray (..., tangent_dim)
        """
        return states if self.phase is None else np.delete(states, self.phase, axis=-1)

    def tangent(self, vectors: int, start: float, count: int, begin: float) -> solvers.Tangent:
        """The tangent recorder renormalised once per forcing period.

        A phase form's vectors start (and stay) with a zero phase component: the phase direction
        is neutral (its exponent is 0) and not a direction of the gear's dynamics.

        Parameters
        ----------
        vectors : int
            Tangent vectors (at most :attr:`tangent_dim`).
        start, begin : float
            The times the logs start and the vectors start (:class:`solvers.Tangent`).
        count : int
            Periods logged.

        Returns
        -------
        solvers.Tangent
        """
        initial = None
        if self.phase is not None:
            # the default vectors of the time-forced model, with a zero phase row
            reduced = np.random.default_rng(solvers.recorders.TANGENT_SEED).standard_normal((self.tangent_dim, vectors))
            initial = np.insert(reduced, self.phase, 0.0, axis=0)
        return solvers.Tangent(
            vectors=vectors, interval=self.period, start=start, count=count, initial=initial, begin=begin
        )

    @property
    def response_name(self) -> str:
        """The name of the response coordinate.

        Returns
        -------
        str
        """
        return self.system.state_names[self.response]

    @property
    def jacobian_trace(self) -> float | None:
        """The model's constant Jacobian trace (what a Lyapunov spectrum sums to; the gear's).

        Returns
        -------
        float or None
            ``None`` when the model has none.
        """
        return self.source.jacobian_trace()

    def run(
        self,
        t_end: float,
        *,
        samples=(),
        maxima=None,
        tangent=None,
        moments=None,
        histograms=(),
        recorders=(),
        progress=None,
        cases=None,
        x0=None,
        keep_before_stop: bool = False,
    ) -> solvers.Solution:
        """Integrate the paths of ``cases`` over ``[0, t_end]`` with the given recorders.

        Parameters
        ----------
        t_end : float
            End time (a whole number of fixed steps).
        samples, maxima, tangent, moments, histograms, recorders
            The engine's recorders (:mod:`solvers`; ``recorders``: its :class:`solvers.StepRecorder` s);
            ``samples`` may hold :class:`solvers.PhaseSection` s (:meth:`section`), whose states come back
            in ``Solution.samples`` in their place; the run then goes on past ``t_end`` by the
            :meth:`phase_overrun` (and two steps), so that every level is reached.
        progress : callable or None
            The engine's progress callback.
        cases : array of int (k,) or None
            The cases to run, in this order (default all); the paths are
            ``k * R``, case-major.
        x0 : ndarray (dim, k * R) or None
            Initial states per path (default: each case's ``x0``).
        keep_before_stop : bool
            A diverged path keeps its samples up to the stop (:class:`solvers.Options`).

        Returns
        -------
        solvers.Solution
            With ``k * R`` paths.
        """
        idx = np.arange(self.n_cases) if cases is None else np.asarray(cases, dtype=int)
        P, engine = self.path_parameters(idx)
        start = np.repeat(self.x0[:, idx], self.realisations, axis=1) if x0 is None else x0
        on_phase = [isinstance(s, solvers.PhaseSection) for s in samples]
        if any(on_phase):  # run on until the phase has reached every level, however far the noise held it back
            t_end += (math.ceil(self.phase_overrun(t_end) / self.dt) + 2) * self.dt
        sol = solvers.solve(
            self.system,
            start,
            P,
            self.constants,
            t_span=(0.0, t_end),
            method=self.method,
            dt=self.dt,
            record=[*samples, maxima, tangent, moments, *histograms, *recorders],
            noise=[x for key in ("noise", "perturbation") for x in _as_sequence(engine.get(key))],
            options=solvers.Options(
                rtol=self.rtol,
                atol=self.atol,
                bound=self.bound,
                compile=self.compile,
                keep_before_stop=keep_before_stop,
            ),
            progress=progress,
        )
        if any(on_phase):  # the phase sections back among the samples, in the order given (no fixed times)
            n = sum(on_phase)
            timed, times, phased = iter(sol.samples), iter(sol.sample_times), iter(sol.recorded[:n])
            sol.samples = [next(phased) if phase else next(timed) for phase in on_phase]
            sol.sample_times = [
                np.full(s.count, np.nan) if phase else next(times) for s, phase in zip(samples, on_phase)
            ]
            sol.recorded = sol.recorded[n:]
        return sol

    def realisation_chunks(self, size: int) -> list[Problem]:
        """The problem cut into problems of at most ``size`` consecutive realisations each.

        The engine draws each realisation's noise from its own counter-based streams, so the pieces
        run anywhere (a Dask worker, in any order) give the bits of the whole.

        Parameters
        ----------
        size : int
            Realisations per piece (>= 1).

        Returns
        -------
        list of Problem
            Covering ``first_realisation ... first_realisation + realisations - 1`` in order.
        """
        size = check_int(size, "chunk", 1)
        starts = range(self.first_realisation, self.first_realisation + self.realisations, size)
        end = self.first_realisation + self.realisations
        return [dataclasses.replace(self, first_realisation=f, realisations=min(size, end - f)) for f in starts]

    def path_parameters(self, cases=None) -> tuple[np.ndarray, dict]:
        """The per-path parameters of some cases after the noise model's offsets, and the engine keywords of
        its perturbation.

        Parameters
        ----------
        cases : array_like of int (k,) or None
            Case indices (default all).

        Returns
        -------
        P : ndarray (n_params, k * realisations)
            Paths ordered case-major: path ``c * realisations + r``.
        noise : dict
            ``{}``, ``{"perturbation": ...}`` or ``{"noise": ...}``, the keyword of ``solvers.solve``.
        """
        idx = np.arange(self.n_cases) if cases is None else np.asarray(cases, dtype=int)
        real = np.tile(self.realisation_ids, idx.size)
        return self.noise.prepare(
            np.repeat(self.params[:, idx], self.realisations, axis=1), real, self.seed, self.period, row=self.noise_row
        )

    def split(self, a: np.ndarray, axis: int = -1) -> np.ndarray:
        """Move the path axis of ``a`` to the front and split it into (case, realisation).

        Parameters
        ----------
        a : ndarray
            An engine output with a path axis of length ``n_paths``.
        axis : int
            The path axis.

        Returns
        -------
        ndarray (n_cases, realisations, ...)
            The other axes in their order.
        """
        a = np.moveaxis(a, axis, 0)
        return a.reshape((self.n_cases, self.realisations) + a.shape[1:])

    def coords(self) -> dict:
        """The case, realisation and state coordinates of a result.

        Returns
        -------
        dict
            ``{name: (dim, values, attrs)}`` for ``xarray.Dataset(coords=...)``.
        """
        return {
            self.case_name: (self.case_name, self.cases, self.case_attrs),
            "realisation": ("realisation", self.realisation_ids, {"long_name": "realisation index"}),
            "state": ("state", list(self.system.state_names), {"long_name": "state coordinate"}),
        }

    def noise_draws(self, n_cycles: int) -> dict:
        """The noise model's draws for the result, when it draws per realisation.

        Parameters
        ----------
        n_cycles : int
            Forcing periods of the run.

        Returns
        -------
        dict
            ``{"noise_draws": DataArray}``, or ``{}`` (several models: ``noise_draws_<target>`` for each that
            draws per realisation).
        """
        drawn = self.noise.inspect(self.realisation_ids, self.seed, n_cycles, self.noise_row)
        if isinstance(self.noise, Combined):
            return {f"noise_draws_{target}": values for target, values in drawn.items()}
        return {} if drawn is None else {"noise_draws": drawn}

    def manifest(self, analysis: str, **extra) -> str:
        """The manifest text: the system part, the run part and ``extra``.

        Parameters
        ----------
        analysis : str
            The analysis's name.
        **extra
            Its own settings.

        Returns
        -------
        str
            JSON.
        """
        run = {name: getattr(self, name) for name in RUN_FIELDS}  # the keys are sorted in the text
        if run["compile"] == "optimised":  # recorded only where it is not the default (earlier digests hold)
            del run["compile"]
        return make_manifest(analysis, **self.inputs, noise=self.noise.describe(), method=self.method, **run, **extra)

    def attrs(self, analysis: str, title: str, **extra) -> dict:
        """The attributes every analysis's Dataset starts from: its title, the model, the forcing period, the case
        dimension and the manifest.

        Parameters
        ----------
        analysis : str
            The analysis's name, as :meth:`manifest` records it.
        title : str
            What the Dataset holds; the title reads ``"stochgear <title>, <model>"``.
        **extra
            The analysis's own settings, for :meth:`manifest`.

        Returns
        -------
        dict
            ``{"title", "model", "forcing_period", "period_name", "state_units", "case_dimension", "manifest"}``
            (``forcing_period``: the period of the forcing, the section's interval; ``period_name``: what the
            figures call it, the gear's "mesh period"; ``state_units``: the unit of the state, the gear's
            "dimensionless", empty where none is given;
            ``case_dimension``: the name of the cases' dimension, the swept parameter's or ``case``); the
            analysis adds its own attributes to it.
        """
        return {
            "title": f"stochgear {title}, {self.model}",
            "model": self.model,
            "forcing_period": float(self.period),
            "period_name": self.source.period_name,
            "state_units": self.source.state_units,
            "case_dimension": self.case_name,
            "manifest": self.manifest(analysis, **extra),
        }


def build_problem(system, values=None, run=None, *, parameter: str | None = None) -> Problem:
    """Check the inputs of a run and lay out its cases; raises ``ValueError`` naming the argument.

    Parameters
    ----------
    system : ModelBase or an object with ``as_model()``
        A :class:`~stochgear.core.model.Model`, the gear (:class:`~stochgear.models.gear.pair.Gear`), or what
        stands for one (a ``GearParams``: the helical gear from its static equilibrium).
    values : array_like (n_cases,) or None
        The values of the swept ``parameter`` (the gear: eps; ``None``: ``GearParams.eps``).
    run : Run or None
        How the paths are integrated (:class:`~stochgear.core.run.Run`; ``None``: the default run).
    parameter : str or None
        The swept parameter (default: the model's, the gear's eps; a user system without one runs the rows
        of its ``params``).

    Returns
    -------
    Problem
    """
    model = as_model(system)
    run = as_run(run)
    noise = run.noise
    part = model.cases(values, parameter, noise)
    row = noise.target_row(part.system) if noise.is_random else 0
    method = noise.default_method if run.method is None else run.method
    solvers.check_method(method, noise.engine_kind, noise.calculus)
    check_memory({"per-path inputs": part.cases.size * run.realisations * 32})
    # the problem is the cases' fields, the run's integration fields, and what was resolved here
    taken = {f.name: getattr(part, f.name) for f in dataclasses.fields(part)}
    taken |= {name: getattr(run, name) for name in RUN_FIELDS}
    problem = Problem(**taken, noise=noise, noise_row=row, method=method)
    part.source.check_problem(problem)
    return problem


def check_averaging(transient, periods, batches, warmup, confidence) -> tuple[int, int, int, int, float]:
    """The averaging inputs of the per-path analyses, checked.

    Parameters
    ----------
    transient : int
        Forcing periods discarded (>= 0).
    periods : int
        Periods averaged over (>= 2).
    batches : int
        Batches for the batch-means interval (>= 2).
    warmup : int
        Periods the tangent vectors align before the exponents count (>= 0).
    confidence : float
        Level of the intervals, in (0, 1).

    Returns
    -------
    tuple
        ``(transient, periods, batches, warmup, confidence)``.
    """
    return (
        check_int(transient, "transient", 0),
        check_int(periods, "periods", 2),
        check_int(batches, "batches", 2),
        check_int(warmup, "warmup", 0),
        check_real(confidence, "confidence", low=0.0, high=1.0, low_open=True, high_open=True),
    )


def _as_sequence(value) -> tuple:
    """An engine keyword's value (one object, a sequence of them, or ``None``) as a tuple."""
    return () if value is None else tuple(value) if isinstance(value, (list, tuple)) else (value,)
