"""The compiled batch engine: Runge-Kutta and SDE kernels with in-kernel recording.

``solve`` composes a :class:`~solvers.system.System`, a method
(:mod:`solvers.schemes`), the noise (a piecewise redraw, white noise or an OU
parameter, :mod:`solvers.perturbations`) and the recorders into a numba
kernel, compiled once per combination and cached on disk
(:mod:`solvers.kernel_cache`). Random numbers are drawn inside the kernel
from counter-based streams (:mod:`solvers.random`). The kernel owns the time
loop and the recording; Python only splits the paths into batches (for
progress) and assembles the result. Each scheme's step, state and tangent
vectors together, is a small compiled function of its own
(:mod:`solvers.steps`), chosen when the fixed-step kernel is composed, as
are the :class:`~solvers.recorders.StepRecorder` s given to ``solve``.

Layout: states ``(dim, n_paths)``; paths are cut into chunks that run in
parallel (fixed step: a pool of threads over a ``nogil`` chunk function;
adaptive: ``numba.prange``); within a chunk the fixed-step kernel loops over
paths innermost, so the compiler vectorises across paths. The adaptive
kernel integrates the paths of a chunk one after another, each with its own
step-size control.

Per-path status codes (:data:`~solvers.kernels.STATUS_MEANINGS`): 0 ok, 1 non-finite state,
2 state beyond ``bound`` (both: diverged), 3 step-size underflow (adaptive:
the step fell below ``1e-14 (1 + |t|)``), 4 ``max_steps`` reached (adaptive),
5 a recorded output is not finite while the state is (a tangent vector or a
variational column that overflowed, a moment sum beyond the float range, a
value a user function left undefined). A path with a non-zero status has NaN
recorded outputs (and zero histogram counts); its final state is NaN for codes
1-4 and kept for 5. The other paths finish.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from . import development
from .arguments import Options, fold_legacy, sort_noise, sort_records
from .checks import check_int, check_memory, check_real
from .chunks import LANES, chunk_size_for
from .kernels import (
    STATUS_NONFINITE_OUTPUT,
    STATUS_OK,
    STATUS_STOPPED,
    Kernel,
    _adaptive_kernel,
    _fixed_step_kernel,
)
from .perturbations import OUParam, WhiteNoiseParam
from .recorders import Histogram, Maxima, Moments, Variational
from .schemes import METHOD_TABLE, check_method
from .solution import Solution
from .system import System

FIXED_STEP_METHODS = tuple(k for k, v in METHOD_TABLE.items() if not v.adaptive)


ADAPTIVE_METHODS = tuple(k for k, v in METHOD_TABLE.items() if v.adaptive)


METHODS = tuple(METHOD_TABLE)


@dataclass(frozen=True, eq=False)
class _Noises:
    """The noises of one :func:`solve` call, checked: white columns, OU parameters, piecewise redraws."""

    white: tuple
    ou: tuple
    piecewise: tuple

    @property
    def kinds(self) -> tuple:
        """The kinds present, in the order white, ou, piecewise (``("none",)`` for none).

        Returns
        -------
        tuple of str
        """
        present = tuple(
            k for k, group in zip(("white", "ou", "piecewise"), (self.white, self.ou, self.piecewise)) if group
        )
        return present or ("none",)

    @property
    def calculus(self) -> str | None:
        """The white noises' calculus (``None`` without white noise).

        Returns
        -------
        str or None
        """
        return self.white[0].calculus if self.white else None

    @property
    def rows(self) -> tuple:
        """Every noise's parameter row.

        Returns
        -------
        tuple of int
        """
        return tuple(int(x.param) for x in self.white + self.ou + self.piecewise)


def _checked_noises(system: System, method: str, noises: tuple, piecewise: tuple) -> tuple[_Noises, object]:
    """The run's noises (:func:`solvers.arguments.sort_noise`) and the method's
    :class:`~solvers.schemes.Method`, checked against them and against what the system defines: distinct
    parameter rows, one calculus, the directions the scheme uses."""
    found = _Noises(
        white=tuple(x for x in noises if isinstance(x, WhiteNoiseParam)),
        ou=tuple(x for x in noises if isinstance(x, OUParam)),
        piecewise=piecewise,
    )
    rows = found.rows
    if len(set(rows)) != len(rows):
        raise ValueError(f"two noises on one parameter row cannot be composed; the rows given are {list(rows)}")
    calculi = {x.calculus for x in found.white}
    if len(calculi) > 1:
        raise ValueError(f"the white noises of a run must share one calculus; got {sorted(calculi)}")
    spec = check_method(method, found.kinds, found.calculus)
    if found.white:
        needs = ["noise_direction"] + (["noise_direction_jvp"] if method in ("milstein", "srk") else [])
        for attr in needs:
            if getattr(system, attr) is None:
                raise ValueError(system.missing(attr, f"white noise with method {method!r}"))
    pieces = found.piecewise
    if any((p.interval, p.start) != (pieces[0].interval, pieces[0].start) for p in pieces):
        raise ValueError("the piecewise perturbations of a run must share their interval and start")
    return found, spec


def _tangent_arguments(system, tangent, variational, method, kind, t0, t1, dt, dim) -> tuple:
    """Check a :class:`~solvers.recorders.Tangent` or :class:`~solvers.recorders.Variational` recorder against the
    run; returns the kernel's
    ``(vectors, V0 (dim, vectors), begin step, interval steps, skipped intervals, parameter row or -1)``."""
    NV = 0 if tangent is None else int(tangent.vectors)
    tg_V0 = np.zeros((dim, 1))
    tg_begin, tg_interval, tg_skip, tg_force = 0, 1, 0, -1
    if variational is not None:
        if not isinstance(variational, Variational):
            raise ValueError(f"variational must be a Variational; got {type(variational).__name__}")
        if tangent is not None:
            raise ValueError("give either tangent or variational, not both")
        if kind == "white" or (method in FIXED_STEP_METHODS and dt is None):
            raise ValueError(
                f"variational needs a Runge-Kutta method (with dt for a fixed step), without white "
                f"noise; got method {method!r} with {kind} noise"
            )
        if system.tangent is None and system.jacobian is None:
            raise ValueError(f"variational needs system.tangent or system.jacobian; system {system.name!r} has neither")
        if variational.parameter is not None:
            if variational.parameter >= len(system.param_names):
                raise ValueError(
                    f"Variational.parameter must be a row < {len(system.param_names)} "
                    f"{system.param_names}; got {variational.parameter}"
                )
            if system.noise_direction is None:
                raise ValueError(system.missing("noise_direction", "Variational.parameter"))
            tg_force = int(variational.parameter)
        tg_V0 = variational.initial_columns(dim)
        NV = tg_V0.shape[1]
        if dt is not None:
            tg_interval = int(round((t1 - t0) / dt)) + 1  # never reached: no renormalisation
    if tangent is not None:
        if method not in FIXED_STEP_METHODS:
            raise ValueError(f"tangent needs a fixed-step method {FIXED_STEP_METHODS}; got {method!r}")
        if system.tangent is None and system.jacobian is None:
            raise ValueError(f"tangent needs system.tangent or system.jacobian; system {system.name!r} has neither")
        if kind == "white" and system.noise_direction_jvp is None:
            raise ValueError(system.missing("noise_direction_jvp", "a tangent under white noise"))
        tg_V0 = tangent.initial_vectors(dim)
        if dt is None:
            raise ValueError("tangent needs dt")
        tg_interval = int(round(tangent.interval / dt))
        skip = (tangent.start - t0) / tangent.interval
        tg_skip = int(round(skip))
        total = int(round((t1 - t0) / dt)) // max(tg_interval, 1)
        if tg_interval < 1 or abs(tg_interval * dt - tangent.interval) > 1e-9 * tangent.interval:
            raise ValueError(f"Tangent.interval must be a whole number of steps dt={dt}; got {tangent.interval}")
        if tg_skip < 0 or abs(skip - tg_skip) > 1e-6:
            raise ValueError(
                f"Tangent.start - t0 must be a whole number >= 0 of intervals {tangent.interval}; "
                f"got start {tangent.start}"
            )
        if tg_skip + tangent.count > total:
            raise ValueError(f"Tangent records {tangent.count} intervals after {tg_skip}, but t_span holds {total}")
        begin = t0 if tangent.begin is None else tangent.begin
        tg_begin = int(round((begin - t0) / dt))
        if abs(tg_begin * dt - (begin - t0)) > 1e-9 * (1 + abs(begin)) or not t0 <= begin <= tangent.start + 1e-9:
            raise ValueError(
                f"Tangent.begin must be a step time in [t0, start] = [{t0}, {tangent.start}]; got {tangent.begin}"
            )
    return NV, tg_V0, tg_begin, tg_interval, tg_skip, tg_force


@dataclass(frozen=True, eq=False)
class _Part:
    """One argument tuple of a kernel: ``shared`` settings passed as they are, then ``per_path`` arrays
    (the path on the last axis), cut into each batch's contiguous copies; the kernel gets
    ``shared + per_path``. With ``writes``, the batch copies are the kernel's outputs and go back."""

    shared: tuple
    per_path: tuple = ()
    writes: bool = False

    def cut(self, sl: slice) -> tuple:
        """The per-path arrays of the paths ``sl``, contiguous."""
        return tuple(np.ascontiguousarray(x[..., sl]) for x in self.per_path)

    def store(self, sl: slice, cut: tuple) -> None:
        """Copy a batch's outputs back into the whole arrays."""
        if self.writes:
            for whole, part in zip(self.per_path, cut):
                whole[..., sl] = part


@dataclass(frozen=True, eq=False)
class _Run:
    """The checked inputs of one :func:`solve` call."""

    system: System
    x0: np.ndarray
    params: np.ndarray
    constants: tuple
    t0: float
    t1: float
    method: str
    fixed: bool  # a fixed-step method
    dt: float | None
    n_steps: int  # fixed step: steps of dt; adaptive: 0
    bound: float
    max_steps: int
    rtol: float
    atol: float


def _check_run(system, x0, params, constants, t_span, method, dt, bound, max_steps, rtol, atol) -> _Run:
    """The arrays, the time span and the step settings of a run, checked (``ValueError`` naming the argument)."""
    x0 = np.ascontiguousarray(np.asarray(x0, dtype=float))
    params = np.ascontiguousarray(np.asarray(params, dtype=float))
    constants = tuple(float(c) for c in constants)
    system.check_inputs(x0, params, constants)
    t0, t1 = (float(v) for v in t_span)
    if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
        raise ValueError(f"t_span must be finite with t1 > t0; got {t_span}")
    fixed = method in FIXED_STEP_METHODS
    if fixed or dt is not None:
        dt = check_real(dt, "dt", low=0.0, low_open=True)
    n_steps = 0
    if fixed:
        n_steps = int(round((t1 - t0) / dt))
        if n_steps < 1 or abs(n_steps * dt - (t1 - t0)) > 1e-9 * (t1 - t0):
            raise ValueError(f"t_span length {t1 - t0} must be a whole number of steps dt={dt}")
    else:
        rtol = check_real(rtol, "rtol", low=0.0, low_open=True)
        atol = check_real(atol, "atol", low=0.0, low_open=True)
    bound = check_real(bound, "bound", low=0.0, low_open=True, allow_inf=True)
    max_steps = check_int(max_steps, "max_steps", 1)
    return _Run(system, x0, params, constants, t0, t1, method, fixed, dt, n_steps, bound, max_steps, rtol, atol)


def _check_noise(run: _Run, noises: _Noises, samples: tuple, recorders: tuple) -> None:
    """Refuse noises, perturbations or recorders that do not fit the run."""
    n_params, n = len(run.system.param_names), run.x0.shape[1]
    for noise in noises.white + noises.ou:
        noise.check_paths(n_params, n)
    given = [getattr(w, "increments", None) is not None for w in noises.white]
    if any(given) and not all(given):
        raise ValueError("give noise.increments for every white noise of the run, or for none")
    for w in noises.white if all(given) else ():
        if not run.fixed or np.shape(w.increments) != (run.n_steps, n):
            raise ValueError(
                "noise.increments must have shape (n_steps, n_paths) for the fixed step dt; "
                f"got {np.shape(w.increments)}"
            )
    if noises.white or noises.ou:
        for smp in samples if run.fixed else ():
            for v in ((smp.start - run.t0) / run.dt, smp.interval / run.dt):
                if abs(v - round(v)) > 1e-6:
                    raise ValueError(
                        "with noise, samples must lie on the step grid (start and interval "
                        f"multiples of dt={run.dt}); got start {smp.start}, interval {smp.interval}"
                    )
    if recorders and not run.fixed:
        raise ValueError(f"recorders need a fixed-step method {FIXED_STEP_METHODS}; got {run.method!r}")
    for perturbation in noises.piecewise:
        perturbation.check_paths(n_params, n)
        if perturbation.start > run.t0 + 1e-9 * (1 + abs(run.t0)):
            raise ValueError(f"perturbation.start must be <= t0={run.t0}; got {perturbation.start}")
    run.system.check_noise_structure(
        run.t0, run.x0, run.params, run.constants, [int(w.param) for w in noises.white], run.method
    )


def _sample_parts(run: _Run, samples: tuple, maxima: Maxima | None) -> tuple[_Part, _Part]:
    """The samples' and the maxima's kernel arguments, with their output arrays (NaN until written)."""
    dim, n = run.x0.shape
    for smp in samples:
        if smp.start < run.t0 - 1e-9 * (1 + abs(run.t0)) or smp.last > run.t1 + 1e-9 * (1 + abs(run.t1)):
            raise ValueError(f"samples must lie in t_span ({run.t0}, {run.t1}); got times {smp.start} .. {smp.last}")
    if maxima is not None and maxima.coordinate >= dim:
        raise ValueError(f"maxima.coordinate must be < dim={dim}; got {maxima.coordinate}")
    counts = np.array([smp.count for smp in samples], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64) if len(samples) else counts
    starts = np.array([smp.start for smp in samples], dtype=float)
    intervals = np.array([smp.interval for smp in samples], dtype=float)
    M = maxima.max_count if maxima is not None else 0
    check_memory({"samples": int(counts.sum()) * dim * n, "maxima": 2 * M * n})
    out = np.full((int(counts.sum()), dim, n), np.nan)
    sampled = _Part((starts, intervals, counts, offsets), (out,), True)
    k, start = (maxima.coordinate, maxima.start) if maxima is not None else (-1, 0.0)
    peaks = (np.full((M, n), np.nan), np.full((M, n), np.nan), np.zeros(n, dtype=np.int64))
    return sampled, _Part((k, start), peaks, True)


def _per_path(items: tuple, name: str, n: int, dtype=float) -> np.ndarray:
    """The attribute ``name`` of each item stacked, (len(items), n)."""
    return np.array([np.asarray(getattr(x, name), dtype=dtype) for x in items], dtype=dtype).reshape(len(items), n)


def _piecewise_part(run: _Run, pieces: tuple) -> _Part:
    """The piecewise perturbations' kernel arguments: ``(rows, steps per interval, offset in steps)`` for a
    fixed step (their edges must fall on steps), ``(rows, interval, start)`` for an adaptive one, then
    ``(seeds, streams, truncate)`` (pieces,) and the per-path ``(sigma, realisation)`` (pieces, n)."""
    n = run.x0.shape[1]
    where = (float(pieces[0].interval), float(pieces[0].start)) if pieces else (1.0, 0.0)
    if run.fixed and pieces:
        interval, start = where
        steps, offset = int(round(interval / run.dt)), int(round((run.t0 - start) / run.dt))
        if abs(steps * run.dt - interval) > 1e-9 * interval or abs(offset * run.dt - (run.t0 - start)) > 1e-9 * (
            1 + abs(run.t0)
        ):
            raise ValueError(
                f"the perturbation's edges (interval {interval}, start {start}) must fall on the "
                f"steps of dt={run.dt}: no step may straddle an edge"
            )
        where = (steps, offset)
    elif run.fixed:
        where = (1, 0)
    shared = (
        np.array([p.param for p in pieces], dtype=np.int64),
        *where,
        np.array([p.seed for p in pieces], dtype=np.uint64),
        np.array([p.draw_stream for p in pieces], dtype=np.int64),
        np.array([p.truncate for p in pieces], dtype=float),
    )
    return _Part(shared, (_per_path(pieces, "sigma", n), _per_path(pieces, "realisation", n, np.int64)))


def _noise_parts(run: _Run, noises: _Noises) -> tuple[_Part, _Part]:
    """The white columns' kernel arguments ``(rows, seeds, streams)``, per path ``(sigma, realisation, given
    increments (columns, n_steps or 0, n))``, and the OU parameters' ``(rows, seeds, streams, rho)``, per path
    ``(sigma, realisation)``."""
    n = run.x0.shape[1]

    def common(items):
        return (
            np.array([x.param for x in items], dtype=np.int64),
            np.array([x.seed for x in items], dtype=np.uint64),
            np.array([x.draw_stream for x in items], dtype=np.int64),
        )

    white = noises.white
    supplied = bool(white) and white[0].increments is not None
    given = (
        np.stack([np.asarray(w.increments, dtype=float) for w in white]) if supplied else np.zeros((len(white), 0, n))
    )
    white_part = _Part(
        common(white), (_per_path(white, "sigma", n), _per_path(white, "realisation", n, np.int64), given)
    )
    rho = np.array([math.exp(-run.dt / x.tau) for x in noises.ou], dtype=float)
    ou_part = _Part(
        common(noises.ou) + (rho,),
        (_per_path(noises.ou, "sigma", n), _per_path(noises.ou, "realisation", n, np.int64)),
    )
    return white_part, ou_part


def _batch_arguments(groups: tuple, sl: slice) -> tuple[tuple, list]:
    """The kernel's argument tuples for the paths ``sl`` (a group is a :class:`_Part` or a tuple of them,
    the step recorders), and the cut per-path arrays to store back."""
    args, cuts = [], []
    for group in groups:
        parts = group if isinstance(group, tuple) else (group,)
        cut = [part.cut(sl) for part in parts]
        cuts += zip(parts, cut)
        joined = tuple(part.shared + c for part, c in zip(parts, cut))
        args.append(joined if isinstance(group, tuple) else joined[0])
    return tuple(args), cuts


def _run_batches(kernel: Kernel, run: _Run, constants: tuple, groups: tuple, chunk_size: int | None, progress) -> None:
    """Call the kernel (with the ``constants`` it takes) on batches of paths (one batch without ``progress``;
    512 per thread with it, ``progress(n_done)`` after each) and store each batch's outputs into the whole
    arrays."""
    n = run.x0.shape[1]
    notice = kernel.compile_notice()
    if notice is not None:
        (getattr(progress, "compiling", None) or _print_notice)(notice)
    batch = n if progress is None else max(1, min(n, 8 * numba.get_num_threads() * 64))
    for a in range(0, n, batch):
        sl = slice(a, min(n, a + batch))
        chunk = chunk_size or chunk_size_for(sl.stop - a)
        x0, params = np.ascontiguousarray(run.x0[:, sl]), np.ascontiguousarray(run.params[:, sl])
        args, cuts = _batch_arguments(groups, sl)
        kernel(x0, params, constants, min(chunk, LANES) if run.fixed else chunk, args)
        for part, cut in cuts:
            part.store(sl, cut)
        if progress is not None:
            progress(sl.stop)


def _tangent_parts(run: _Run, tangent, variational, noises: _Noises) -> tuple[int, _Part]:
    """The tangent vectors (or variational columns) of a run: their number and the kernel's arguments,
    with the log ``(count, vectors, n)`` and the final columns ``(dim, columns, n)`` (NaN until written)."""
    dim, n = run.x0.shape
    kind = noises.kinds[0]  # white when there is white noise
    NV, V0, begin, interval, skip, force = _tangent_arguments(
        run.system, tangent, variational, run.method, kind, run.t0, run.t1, run.dt, dim
    )
    check_memory(
        {
            "tangent log": 0 if tangent is None else tangent.count * NV * n,
            "variational": 0 if variational is None else dim * NV * n,
        }
    )
    V_end = np.full((dim, NV, n) if variational is not None else (1, 1, 0), np.nan)
    if not run.fixed:
        return NV, _Part((V0, force), (V_end,), True)
    log = np.full((tangent.count if tangent is not None else 0, max(NV, 1), n), np.nan)
    return NV, _Part((V0, begin, interval, skip, force), (log, V_end), True)


def _mark_flagged(status: np.ndarray, outputs: tuple, histograms: np.ndarray, keep_before_stop: bool) -> np.ndarray:
    """Flag (:data:`STATUS_NONFINITE_OUTPUT`) the ok paths with a non-finite recorded value; then set every
    flagged path's records to NaN (its histogram counts to 0), but, with ``keep_before_stop``, the samples of
    a path stopped for its state (NaN from the stop on, by the kernel). Returns the flagged paths (n,) bool."""
    samples, values, times, count = outputs[:4]
    status[(status == STATUS_OK) & _nonfinite_records(samples, values, times, count, *outputs[4:])] = (
        STATUS_NONFINITE_OUTPUT
    )
    bad = status != STATUS_OK
    samples[..., bad & ~(keep_before_stop & np.isin(status, STATUS_STOPPED))] = np.nan
    for arr in (a for a in (values, times) + outputs[4:] if a is not None):
        arr[..., bad] = np.nan
    histograms[:, bad] = 0
    return bad


def solve(
    system: System,
    x0: np.ndarray,
    params: np.ndarray,
    constants: tuple,
    *,
    t_span: tuple[float, float],
    method: str = "rk4",
    dt: float | None = None,
    record=(),
    noise=None,
    options: Options = Options(),
    progress=None,
    **legacy,
) -> Solution:
    """Integrate ``n_paths`` paths of ``system`` from ``t_span[0]`` to ``t_span[1]``.

    Parameters
    ----------
    system : System
    x0 : ndarray (dim, n_paths)
        Initial states.
    params : ndarray (n_params, n_paths)
        Per-path parameters.
    constants : tuple of float
        Shared constants (``system.constant_names``).
    t_span : (t0, t1)
    method : str
        One of :data:`solvers.METHOD_TABLE` (what each integrates is declared
        there and checked). ``rk4``: classic fixed step ``dt`` (``t1 - t0`` must
        be a whole number of steps); ``em``, ``milstein``, ``heun``, ``srk``: fixed-step
        SDE schemes for ``noise=WhiteNoiseParam``. ``dopri5``: Dormand-Prince 5(4),
        per-path step control with error norm
        ``sqrt(mean((e_k / (atol + rtol max(|x_k|, |x_k_new|)))^2)) <= 1``, first step
        ``dt`` (or ``(t1 - t0) / 1000``); steps land on every sample time and edge.
    dt : float or None
        The fixed step (fixed-step methods, required), or the first step of ``dopri5``.
    record : recorder or sequence of recorders
        What is recorded (:mod:`solvers.recorders`), each told by its type
        (:func:`solvers.arguments.sort_records`): :class:`~solvers.recorders.Samples`, times at which the state is
        stored
        (Hermite-interpolated between steps of an ODE method); :class:`~solvers.recorders.Maxima`, local maxima of one
        coordinate (value and time) from the step's cubic interpolant; :class:`~solvers.recorders.Tangent`, tangent
        vectors
        integrated with the state by the linearisation of the same scheme (fixed-step methods; needs
        ``system.tangent`` or ``system.jacobian``, and ``noise_direction_jvp`` under white noise);
        :class:`~solvers.recorders.Variational`, the variational equations from ``t0`` to ``t1`` (not renormalised): the
        derivative of the flow map with respect to the initial state and, optionally, one parameter
        (Runge-Kutta methods without white noise, not together with ``tangent``; fixed step, the exact
        derivative of the discrete map, or ``dopri5``, whose error norm then includes the columns);
        :class:`~solvers.recorders.Moments`, streamed power sums (and extremes) of chosen quantities, and
        :class:`~solvers.recorders.Histogram`,
        streamed occupation counts of one quantity or a pair (fixed-step methods); a
        :class:`~solvers.recorders.StepRecorder` (:class:`~solvers.recorders.FirstPassage`, ...) with
        compiled functions of its own, called at every step point (fixed-step methods), whose results
        are ``Solution.recorded``.
    noise : WhiteNoiseParam, OUParam, PiecewiseNormal, a sequence of them, or None
        White noise on parameters (methods ``srk``, ``milstein``, ``em``, ``heun``; see
        :mod:`solvers.schemes`; several white noises are the columns of a vector Wiener
        process, and Milstein and ``srk`` need them to commute), Ornstein-Uhlenbeck
        parameters (``rk4``, or alongside white noise) and parameters redrawn on every interval
        (:class:`~solvers.perturbations.PiecewiseNormal`, the ODE between the edges; several share their interval and
        start).
        Every noise of a run has a parameter row of its own and draws from that row's stream
        (:func:`solvers.random.target_stream`). Samples must then lie on the step grid.
    options : Options or None
        The tolerances of ``dopri5``, its step limit, the bound beyond which a path is stopped and flagged,
        and the paths per compiled call (:class:`solvers.arguments.Options`; ``None``: the defaults).
    progress : callable(n_done_paths) or None
        Called after each batch of paths. Before a kernel compiles (its first
        use on this machine, :mod:`solvers.kernel_cache`; not when it is loaded
        from the disk cache) a one-line notice goes to ``progress.compiling(message)``
        where ``progress`` has that method (a progress bar shows it), else to
        standard error.
    **legacy
        The keywords of the earlier signature, for one release (:mod:`solvers.arguments`).

    Returns
    -------
    Solution
        The records, the final states ``(dim, n_paths)``, the per-path ``status``
        (:data:`~solvers.kernels.STATUS_MEANINGS`; a flagged path's records are NaN, the others are kept)
        and the steps taken.
    """
    options = Options() if options is None else options
    if not isinstance(options, Options):
        raise ValueError(f"options must be a solvers.Options or None; got {type(options).__name__}")
    record, noise, options = fold_legacy(record, noise, options, legacy)
    samples, maxima, tangent, variational, moments, histograms, recorders = sort_records(record)
    noises, spec = _checked_noises(system, method, *sort_noise(noise))
    o = options
    compile_mode = development.check_compile(o.compile)
    run = _check_run(system, x0, params, constants, t_span, method, dt, o.bound, o.max_steps, o.rtol, o.atol)
    chunk_size = o.chunk_size
    _check_noise(run, noises, samples, recorders)
    dim, n = run.x0.shape
    NV, tangents = _tangent_parts(run, tangent, variational, noises)
    stats = _statistics_args(system, moments, histograms, method, run.t0, run.t1, run.dt, n)
    sampled, peaks = _sample_parts(run, samples, maxima)
    piecewise = _piecewise_part(run, noises.piecewise)
    X_end, status, steps = np.empty_like(run.x0), np.zeros(n, dtype=np.int8), np.full(n, run.n_steps, np.int64)
    step_parts = ()
    if run.fixed:

        def build(kernel_system):  # numpydoc ignore=GL08
            return _fixed_step_kernel(
                kernel_system,
                spec.tableau,
                method if noises.white else "rk",  # the redraw and the OU parameter run the RK kernel
                noises.calculus == "stratonovich",
                NV,
                tuple(rec.record for rec in recorders),
                bool(noises.ou),
                len(noises.white) > 1,
            )

        step_parts = tuple(_Part(*rec.arrays(dim, n, run.t0, run.dt), True) for rec in recorders)
        ends = _Part((run.bound, 16), (X_end, status), True)
        grid = _Part((run.t0, run.dt, run.n_steps))
        groups = (grid, sampled, peaks, piecewise, _noise_parts(run, noises), tangents)
        groups += (stats.moments, stats.histograms, step_parts, ends)
    else:

        def build(kernel_system):  # numpydoc ignore=GL08
            return _adaptive_kernel(kernel_system, spec.tableau, NV if variational is not None else 0)

        h0 = run.dt if run.dt is not None else (run.t1 - run.t0) / 1000.0
        grid = _Part((run.t0, run.t1, h0, run.rtol, run.atol, run.max_steps))
        groups = (grid, sampled, peaks, piecewise, _Part((run.bound,), (X_end, status, steps), True), tangents)
    needed = _called_functions(run, noises, NV, tangents, stats)
    kernel, constants = development.kernel_and_constants(run.system, run.constants, compile_mode, build, needed)
    _run_batches(kernel, run, constants, groups, chunk_size, progress)
    (S_out,), (mx_val, mx_time, mx_cnt) = sampled.per_path, peaks.per_path
    tangent_log = tangents.per_path[0] if tangent is not None else None
    V_end = tangents.per_path[-1] if variational is not None else None
    mo_out, mo_shift = stats.moments.per_path
    hs_out = stats.histograms.per_path[-1]
    recorded = (S_out, mx_val, mx_time, mx_cnt, tangent_log, V_end) + ((mo_out, mo_shift) if moments else ())
    bad = _mark_flagged(status, recorded, hs_out, o.keep_before_stop)
    offsets = sampled.shared[3]
    return Solution(
        samples=[S_out[o : o + smp.count] for o, smp in zip(offsets, samples)],
        sample_times=[smp.times for smp in samples],
        maxima_values=mx_val if maxima is not None else None,
        maxima_times=mx_time if maxima is not None else None,
        maxima_count=mx_cnt if maxima is not None else None,
        final_state=X_end,
        status=status,
        steps=steps,
        tangent_log=tangent_log,
        variational=V_end,
        moments=mo_out if moments is not None else None,
        moment_shift=mo_shift if moments is not None else None,
        moment_counts=stats.counts if moments is not None else None,
        histograms=[
            hs_out[o : o + int(np.prod(hst.shape))].reshape(hst.shape + (n,))
            for hst, o in zip(histograms, stats.histograms.shared[2])
        ],
        recorded=[rec.result(part.per_path, bad) for rec, part in zip(recorders, step_parts)],
    )


def _called_functions(run: _Run, noises: _Noises, NV: int, tangents: _Part, stats: _Statistics) -> frozenset:
    """The functions of the system a run calls: the drift; the linearisation with tangent vectors or
    variational columns; the noise direction under white noise or with a parameter column; its derivative
    under white noise for every scheme but Euler-Maruyama, and with tangent vectors; the observables when a
    statistics recorder asks for one."""
    needed = {"drift"}
    force = tangents.shared[-1]
    if NV > 0:
        needed |= {"tangent", "jacobian"}
    if noises.white or (NV > 0 and force >= 0):
        needed.add("noise_direction")
    if noises.white and (run.method != "em" or NV > 0):
        needed.add("noise_direction_jvp")
    if stats.moments.shared[0]:
        needed.add("observe")
    return frozenset(needed)


def _print_notice(message: str) -> None:
    print(f"solvers: {message}", file=sys.stderr, flush=True)


def _nonfinite_records(samples, maxima_values, maxima_times, maxima_count, *others) -> np.ndarray:
    """Paths (n_paths,) with a non-finite recorded value: a sample, one of the ``min(count, max_count)``
    stored maxima, or any entry of the other arrays (path axis last; ``None`` skipped)."""
    bad = ~np.all(np.isfinite(samples), axis=(0, 1))
    stored = np.arange(maxima_values.shape[0])[:, None] < maxima_count[None, :]
    bad |= np.any(stored & ~(np.isfinite(maxima_values) & np.isfinite(maxima_times)), axis=0)
    for arr in others:
        if arr is not None:
            bad |= ~np.all(np.isfinite(arr.reshape(-1, arr.shape[-1])), axis=0)
    return bad


class _Statistics(NamedTuple):
    """The statistics recorders of a run: the moments' and the histograms' kernel arguments (with their
    outputs, ``(batches, nq, 6, n)`` sums, ``(nq, n)`` shifts and ``(cells, n)`` counts) and the points
    per moment batch."""

    moments: _Part
    histograms: _Part
    counts: np.ndarray


def _first_point(start: float, t0: float, dt: float) -> int:
    """Index of the first step grid point ``t0 + k dt >= start`` (to rounding)."""
    return max(0, int(math.ceil((start - t0) / dt - 1e-9)))


def _statistics_args(
    system: System,
    moments: Moments | None,
    histograms: tuple,
    method: str,
    t0: float,
    t1: float,
    dt: float | None,
    n: int,
) -> _Statistics:
    """Validate the statistics recorders; their kernel arguments and output arrays for ``n`` paths."""
    n_quantities = len(system.quantity_names)
    recorders = ((moments,) if moments is not None else ()) + histograms
    if recorders and (method not in FIXED_STEP_METHODS or dt is None):
        raise ValueError(f"moments and histograms need a fixed-step method {FIXED_STEP_METHODS} and dt; got {method!r}")
    for rec in recorders:
        if not isinstance(rec, (Moments, Histogram)):
            raise ValueError(f"expected a Moments or Histogram recorder; got {type(rec).__name__}")
        for i in rec.quantities:
            if i >= n_quantities:
                raise ValueError(
                    f"{type(rec).__name__}.quantities must be < {n_quantities} (the state "
                    f"{system.state_names} and observables {system.observable_names}); got {i}"
                )
        if not t0 - 1e-9 * (1 + abs(t0)) <= rec.start <= t1:
            raise ValueError(f"{type(rec).__name__}.start must lie in t_span [{t0}, {t1}]; got {rec.start}")
    n_steps = int(round((t1 - t0) / dt)) if recorders else 0
    ob_need = any(i >= system.dim for rec in recorders for i in rec.quantities)
    if ob_need and system.observe is None:
        raise ValueError(f"system {system.name!r} defines no observables")
    if moments is not None:
        first = _first_point(moments.start, t0, dt)
        points = (n_steps - first) // moments.stride + 1  # grid points first, first + stride, ...
        if points < moments.batches:
            raise ValueError(
                f"Moments records {points} points after start={moments.start}, fewer than batches={moments.batches}"
            )
        point_edges = (np.arange(moments.batches + 1) * points) // moments.batches
        edges = first + point_edges * moments.stride  # batch b: steps [edges[b], edges[b + 1])
        edges[-1] = n_steps + 1
        counts = np.diff(point_edges)
        mo_q = np.array(moments.quantities, dtype=np.int64)
        mo_out = np.full((moments.batches, mo_q.size, 6, n), np.nan)
    else:
        edges, mo_q, mo_out = np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros((0, 0, 6, n))
        counts = np.zeros(0, dtype=np.int64)
    nh = len(histograms)
    hs_q = np.full((nh, 2), -1, dtype=np.int64)
    hs_lo = np.zeros((nh, 2, n))  # per path
    hs_iw = np.ones((nh, 2, n))
    hs_nb = np.ones((nh, 2), dtype=np.int64)
    hs_begin = np.zeros(nh, dtype=np.int64)
    hs_stride = np.array([hst.stride for hst in histograms], dtype=np.int64)
    sizes = np.array([int(np.prod(hst.shape)) for hst in histograms], dtype=np.int64)
    hs_off = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64) if nh else sizes
    for c, hst in enumerate(histograms):
        for k in range(len(hst.quantities)):
            hs_q[c, k] = hst.quantities[k]
            for v in (hst.low[k], hst.high[k]):
                if np.ndim(v) and np.shape(v) != (n,):
                    raise ValueError(f"a per-path Histogram range must have shape (n_paths={n},); got {np.shape(v)}")
            lo, hi = (np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in (hst.low[k], hst.high[k]))
            hs_lo[c, k] = lo
            hs_iw[c, k] = hst.bins[k] / (hi - lo)
            hs_nb[c, k] = hst.bins[k]
        hs_begin[c] = _first_point(hst.start, t0, dt)
    mo_shift = np.full((mo_q.size, n), np.nan)
    stride = moments.stride if moments is not None else 1
    hs_out = np.zeros((int(sizes.sum()), n), dtype=np.int64)
    return _Statistics(
        _Part((ob_need, mo_q, edges.astype(np.int64), stride), (mo_out, mo_shift), True),
        _Part((hs_q, hs_nb, hs_off, hs_begin, hs_stride), (hs_lo, hs_iw, hs_out), True),
        counts,
    )
