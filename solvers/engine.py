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

Per-path status codes (:data:`STATUS_MEANINGS`): 0 ok, 1 non-finite state,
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
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

import numba
import numpy as np
from numba import njit, prange
from numba.core.cpu_options import ParallelOptions
from numba.core.errors import NumbaPerformanceWarning

from . import kernel_cache
from .checks import check_int, check_memory, check_real
from .compiled import FASTMATH, kernel_part
from .drawing import draw_ou, draw_white, redraw, settle_ou, start_ou
from .perturbations import OUParam, PiecewiseNormal, WhiteNoiseParam
from .random import truncated_normal
from .recorders import Histogram, Maxima, Moments, Samples, StepRecorder, Tangent, Variational
from .recording import (
    hermite_peak,
    keep_step_start,
    observables_due,
    record_histograms,
    record_maxima,
    record_moments,
    record_samples,
    reset_moments,
)
from .system import System, column_calls
from .tableau import Tableau

STATUS_OK, STATUS_NONFINITE, STATUS_BOUND, STATUS_UNDERFLOW, STATUS_MAX_STEPS = 0, 1, 2, 3, 4
STATUS_NONFINITE_OUTPUT = 5
# CF-convention flag meanings, one word per code 0, 1, 2, ...
STATUS_MEANINGS = "ok nonfinite beyond_bound step_underflow max_steps nonfinite_output"

from .schemes import METHOD_TABLE, check_method  # noqa: E402
from .steps import StepParts, direction_lanes, step_function  # noqa: E402

FIXED_STEP_METHODS = tuple(k for k, v in METHOD_TABLE.items() if not v.adaptive)
# numba's parallel pipeline with every transformation off: the chunk body then vectorises as it does inside a
# prange loop (compiled as a plain function it ran 1.4x slower), without the parallel lowering that took half
# of the compile time; the chunks run on a pool of threads (run_chunks). An options object, not a dict: numba
# empties a dict it is given, and every later kernel (or signature) would get the full parallel pipeline.
NO_PARFORS = ParallelOptions(
    dict(
        comprehension=False,
        prange=False,
        setitem=False,
        reduction=False,
        numpy=False,
        stencil=False,
        fusion=False,
        inplace_binop=False,
    )
)
ADAPTIVE_METHODS = tuple(k for k, v in METHOD_TABLE.items() if v.adaptive)
METHODS = tuple(METHOD_TABLE)


@dataclass
class Solution:
    """Raw engine output (numpy arrays; the gear layer turns them into xarray).

    Attributes
    ----------
    samples : list of ndarray, each (count, dim, n_paths)
        One entry per :class:`Samples` recorder, in the order given.
    sample_times : list of ndarray, each (count,)
    maxima_values, maxima_times : ndarray (max_count, n_paths) or None
        NaN-padded local maxima and their times.
    maxima_count : ndarray (n_paths,) or None
        Number of maxima found (may exceed ``max_count``; extras are not stored).
    final_state : ndarray (dim, n_paths)
    status : ndarray (n_paths,) int8
        :data:`STATUS_MEANINGS`: 0 ok; 1-4 the state diverged or the step control gave up (final state
        NaN); 5 a recorded output is not finite (final state kept). Flagged paths have NaN records.
    steps : ndarray (n_paths,) int64
        Accepted steps per path.
    tangent_log : ndarray (count, vectors, n_paths) or None
        With a :class:`Tangent` recorder: ``log R_ii`` of each recorded interval.
    variational : ndarray (dim, columns, n_paths) or None
        With a :class:`Variational` recorder: its columns at ``t1`` (the monodromy
        ``d x(t1) / d x(t0)`` and, with a parameter, ``d x(t1) / d P[k]`` last).
    moments : ndarray (batches, n_quantities, 6, n_paths) or None
        With a :class:`Moments` recorder: per batch ``[S1, S2, S3, S4, min, max]``,
        ``S_p = sum (y - c)^p`` over the batch's points, ``c = moment_shift``.
    moment_shift : ndarray (n_quantities, n_paths) or None
    moment_counts : ndarray (batches,) or None
        Points per batch.
    histograms : list of ndarray
        One per :class:`Histogram` recorder: counts (cells..., n_paths), int64.
    recorded : list
        One result per :class:`~solvers.recorders.StepRecorder` given, in order (its ``result``).
    """

    samples: list
    sample_times: list
    maxima_values: np.ndarray | None
    maxima_times: np.ndarray | None
    maxima_count: np.ndarray | None
    final_state: np.ndarray
    status: np.ndarray
    steps: np.ndarray
    tangent_log: np.ndarray | None = None
    variational: np.ndarray | None = None
    moments: np.ndarray | None = None
    moment_shift: np.ndarray | None = None
    moment_counts: np.ndarray | None = None
    histograms: list | None = None
    recorded: list | None = None


@njit(inline="always")
def _check_state(X, j, dim, bound):
    """Status code of column ``j``: 0 ok, 1 non-finite, 2 beyond bound."""
    for k in range(dim):
        v = X[k, j]
        if not math.isfinite(v):
            return 1
        if abs(v) > bound:
            return 2
    return 0


LANES = 128  # paths per chunk of the fixed-step kernel, at most


@njit(inline="always")
def _no_direction(t, tt, q, P, X, G, j, k):
    pass


@njit(inline="always")
def _no_direction_jvp(t, tt, q, P, X, V, out, j, k):
    pass


def _tangent_function(system: System):
    """``tangent(t, tt, q, P, X, V, out, j, Jb)``: ``out[:, j] = J V[:, j]``, by the system's own
    ``tangent`` or, without one, through its ``jacobian`` written into the scratch ``Jb`` (dim, dim, lanes);
    both through the zeroing calls (:func:`~solvers.system.column_calls`)."""
    calls = column_calls(system)
    if calls.tangent is not None:
        fn = calls.tangent

        @njit(inline="always")
        def tangent(t, tt, q, P, X, V, out, j, Jb):
            fn(t, tt, q, P, X, V, out, j)

        return tangent
    if calls.jacobian is None:
        return None
    jac = calls.jacobian
    dim = system.dim

    @njit(inline="always")
    def tangent_by_jacobian(t, tt, q, P, X, V, out, j, Jb):
        jac(t, tt, q, P, X, Jb, j)
        for r in range(dim):
            acc = 0.0
            for c in range(dim):
                acc += Jb[r, c, j] * V[c, j]
            out[r, j] = acc

    return tangent_by_jacobian


@njit(inline="always")
def _no_tangent(t, tt, q, P, X, V, out, j, Jb):
    pass


@njit(inline="always")
def _no_observe(t, tt, q, P, X, out, j):
    pass


@njit(inline="always")
def _lane_dot(a, b, dot, dim, m):
    """``dot[j] = sum_k a[k, j] b[k, j]`` for each lane ``j < m``."""
    for j in range(m):
        dot[j] = 0.0
    for k in range(dim):
        for j in range(m):
            dot[j] += a[k, j] * b[k, j]


@njit(inline="always")
def _orthonormalise(V, nv, dim, m, dot, logs):
    """Modified Gram-Schmidt on the vectors ``V[i, :, j]``, ``i < nv``, of each lane ``j < m``:
    ``logs[i, j] = log R_ii`` and ``V`` becomes ``Q``."""
    for i in range(nv):
        Vi = V[i]
        for l in range(i):
            Vl = V[l]
            _lane_dot(Vi, Vl, dot, dim, m)
            for k in range(dim):
                for j in range(m):
                    Vi[k, j] -= dot[j] * Vl[k, j]
        _lane_dot(Vi, Vi, dot, dim, m)
        for j in range(m):
            nrm = math.sqrt(dot[j])
            logs[i, j] = math.log(nrm)
            dot[j] = 1.0 / nrm if nrm > 0.0 else 0.0
        for k in range(dim):
            for j in range(m):
                Vi[k, j] *= dot[j]


@dataclass(frozen=True)
class Kernel:
    """A composed kernel: ``run(*arguments)`` integrates, ``dispatcher`` is the numba function compiled for it."""

    run: object
    dispatcher: object
    description: str

    def __call__(self, *args):
        return self.run(*args)

    def compile_notice(self) -> str | None:
        """What to tell the user before the first call when it will compile.

        Returns
        -------
        str or None
            A one-line notice, or ``None`` when the kernel is already compiled in this
            process or stored in the disk cache (:mod:`solvers.kernel_cache`).
        """
        if self.dispatcher.signatures or kernel_cache.is_stored(self.dispatcher):
            return None
        where = (
            "first use on this machine; loaded from the disk cache afterwards"
            if kernel_cache.usable_directory() is not None
            else "the kernel cache is off: every process compiles"
        )
        typical = kernel_cache.typical_compile_seconds(kernel_cache.function_name(self.dispatcher))
        took = f"about {typical:.0f} s here before" if typical is not None else "usually 10-60 s"
        return f"compiling the {self.description} ({where}; {took})"


def run_chunks(run_chunk, n: int, chunk: int, args: tuple) -> None:
    """Call ``run_chunk(a, e, *args)`` for the chunks ``[a, e)`` of ``n`` paths on ``numba.get_num_threads()``
    threads (``run_chunk`` is compiled with ``nogil=True``, so they run side by side).

    The first call compiles ``run_chunk`` here, in the calling thread, with numba's note that the parallel
    options found nothing to transform silenced (they are set for the code generation, see NO_PARFORS).

    Parameters
    ----------
    run_chunk : numba dispatcher
        The compiled chunk function, ``run_chunk(a, e, *args)`` for the paths ``a:e``.
    n : int
        Number of paths.
    chunk : int
        Paths per chunk (the last chunk may be shorter).
    args : tuple
        The remaining arguments, the same for every chunk.
    """
    starts = list(range(0, n, chunk))
    if not run_chunk.signatures and starts:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NumbaPerformanceWarning)
            run_chunk(starts[0], min(n, starts[0] + chunk), *args)
        starts = starts[1:]
    threads = min(numba.get_num_threads(), len(starts))
    if threads <= 1:
        for a in starts:
            run_chunk(a, min(n, a + chunk), *args)
        return
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for future in [pool.submit(run_chunk, a, min(n, a + chunk), *args) for a in starts]:
            future.result()


@njit(inline="always")
def _no_step_record(it, t, h, X, a, m, arrays):
    pass


def _record_then(record, index: int, rest):
    """``record(..., arrays[index])`` and then ``rest(..., arrays)``: one link of the recorders' chain."""

    @njit(inline="always")
    def record_and_rest(it, t, h, X, a, m, arrays):
        record(it, t, h, X, a, m, arrays[index])
        rest(it, t, h, X, a, m, arrays)

    return record_and_rest


def _compose_step_records(records: tuple):
    """One compiled function that calls each :class:`~solvers.recorders.StepRecorder` ``record`` in turn,
    the ``i``-th with ``arrays[i]``: ``record_all(it, t, h, X, a, m, arrays)``."""
    composed = _no_step_record
    for index in range(len(records) - 1, -1, -1):
        composed = _record_then(records[index], index, composed)
    return composed


@kernel_part
def _renormalise(interval, skip, log_out, V, nv, it, a, m, dim, dot, logs):
    """The QR step of the tangent vectors at step ``it`` (a multiple of ``interval``, the kernel calls it
    every ``interval`` steps after they start); records ``log R_ii`` (``log_out (count, nv, n)``) of the
    intervals after the ``skip`` first."""
    _orthonormalise(V, nv, dim, m, dot, logs)
    row = it // interval - 1 - skip
    if 0 <= row < log_out.shape[0]:
        for i in range(nv):
            for j in range(m):
                log_out[row, i, a + j] = logs[i, j]


@njit(inline="always")
def redraw_lane(rows, sigma, realisation, seeds, streams, truncate, P, Pc, cycle, a, j):
    """The adaptive kernel's redraw of lane ``j`` on interval ``cycle``: ``Pc[rows[p], j] = P[rows[p], a + j] +
    sigma[p, a + j] z``.

    Parameters
    ----------
    rows, sigma, realisation, seeds, streams, truncate : ndarray
        The piecewise perturbations, as :func:`solvers.drawing.redraw` takes them.
    P : ndarray (n_params, n)
        The paths' parameters without the perturbations.
    Pc : ndarray (n_params, lanes)
        The chunk's parameters, updated.
    cycle : int
        The interval.
    a, j : int
        The chunk's first path and the lane.
    """
    for p in range(rows.shape[0]):
        z = truncated_normal(seeds[p], realisation[p, a + j], streams[p], cycle, truncate[p])
        Pc[rows[p], j] = P[rows[p], a + j] + sigma[p, a + j] * z


@kernel_part
def _check_paths(X, st, bound, dim, m):
    """Flag (``st[j]``, :data:`STATUS_MEANINGS`) and stop (NaN state) the lanes that left ``|x| <= bound``
    or are not finite."""
    for j in range(m):
        if st[j] == 0:
            st[j] = _check_state(X, j, dim, bound)
            if st[j] != 0:
                for k in range(dim):
                    X[k, j] = np.nan


@cache
def _fixed_step_kernel(
    system: System,
    tableau: Tableau,
    scheme: str = "rk",
    stratonovich: bool = False,
    tangent_vectors: int = 0,
    step_records: tuple = (),
    ou: bool = False,
    several: bool = False,
):
    """Fixed-step kernel: the explicit RK ``tableau`` (``scheme="rk"``: the ODE readings, between
    piecewise redraws) or an SDE scheme (``em``, ``milstein``, ``heun``, ``srk``) for white noise on
    parameter rows; with ``tangent_vectors > 0``, that many tangent vectors integrated by the same
    scheme's linearisation; with ``ou``, OU parameters beside them; with ``several``, white noise of
    several columns. The noises' rows and numbers are arguments of the kernel: one kernel serves every
    target of a system. What a run does not use is not compiled in (a kernel for one white column
    compiles no code for the others, a kernel without ``ou`` none for OU parameters).
    ``step_records``: the ``record`` functions of the :class:`~solvers.recorders.StepRecorder` s,
    called in order at every step point.

    The chunk function's arguments, after the paths ``a:e``, ``X0`` (dim, n), ``P`` (n_params, n) and
    the constants ``q``: ``grid = (t0, h, n_steps)``, the recorders' tuples of :mod:`solvers.recording`
    (samples, maxima), ``piecewise = (rows (pieces,), steps per interval, offset in steps, seeds,
    streams, truncate (pieces,), sigma, realisation (pieces, n))``, ``noise = (white, ou)`` with
    ``white = (rows, seeds, streams (columns,), sigma, realisation (columns, n), given increments
    (columns, n_steps or 0, n))`` and ``ou = (rows, seeds, streams, rho (ou,), sigma, realisation (ou, n))``
    (:mod:`solvers.drawing`), ``tangents`` (see ``_renormalise``), the statistics recorders' tuples
    (moments, histograms), the step recorders' arrays and ``ends = (bound, check interval, X_end
    (dim, n), status (n,))``.
    """
    calls = column_calls(system)  # the output rule: user functions get a zeroed output column
    WHITE, OU = scheme != "rk", ou
    drift = calls.drift
    time_terms = system.time_terms
    DIM = system.dim
    S = len(tableau.b)
    ITO = 0.0 if stratonovich else 1.0  # Milstein term (dW^2 - ITO h) / 2
    NV = tangent_vectors
    NV1 = max(NV, 1)  # array extents must be compile-time constants (see LANES)
    tangent = (_tangent_function(system) or _no_tangent) if NV > 0 else _no_tangent
    JB = 0 if NV == 0 or system.tangent is not None else DIM  # Jacobian scratch only without a tangent
    observe = calls.observe or _no_observe
    NOB1 = max(len(system.observable_names), 1)
    record_steps = _compose_step_records(step_records)
    direction = calls.noise_direction or _no_direction

    @kernel_part  # called, not inlined: only a Variational recorder with a parameter column uses it
    def add_parameter_slope(t, tt, q, Pc, Y, G, O, k, m):
        """``O[:, j] += d a / d P[k]`` at ``(t, Y[:, j])``: the forcing of the parameter column of Variational."""
        for j in range(m):
            direction(t, tt, q, Pc, Y, G, j, k)
        for i in range(DIM):
            for j in range(m):
                O[i, j] += G[i, j]

    parts = StepParts(
        drift,
        tangent,
        direction_lanes(direction),
        calls.noise_direction_jvp or _no_direction_jvp,
        time_terms,
        add_parameter_slope,
        DIM,
        tableau.A.copy(),
        tableau.b.copy(),
        tableau.c.copy(),
        S,
        NV,
        ou,
        several,
    )
    step = step_function(scheme, parts)

    @njit(inline="always")
    def first_slopes(t, tt, q, Pc, X, K0, V, VK0, G, Jb, nv, force, m):
        """The drift at ``(t, X)`` into ``K0`` and the tangent slopes into ``VK0``: every scheme's first stage."""
        for j in range(m):
            drift(t, tt, q, Pc, X, K0, j)
        for i in range(nv):
            Vi = V[i]
            Oi = VK0[i]
            for j in range(m):
                tangent(t, tt, q, Pc, X, Vi, Oi, j, Jb)
        if nv > 0 and force >= 0:
            add_parameter_slope(t, tt, q, Pc, X, G, VK0[NV - 1], force, m)

    @njit(inline="always")
    def base_rows(Pc, rows, m):
        """``Pc[rows[r], :m]`` for each ``r``, (len(rows), LANES): the rows' values before their noise."""
        base = np.empty((max(rows.shape[0], 1), LANES))
        for r in range(rows.shape[0]):
            for j in range(m):
                base[r, j] = Pc[rows[r], j]
        return base

    @njit(nogil=True, parallel=NO_PARFORS, fastmath=FASTMATH)
    def run_chunk(a, e, X0, P, q, grid, samples, maxima, piecewise, noise, tangents, moments, histograms, steps, ends):
        """Integrate the paths a:e (one chunk, at most LANES) over all the steps."""
        # every tuple is taken apart here, once: an array taken from a tuple inside the loop costs a
        # reference count per step, on memory the threads share
        t0, h, n_steps = grid
        sm_start, sm_interval, sm_count, sm_offset, sm_out = samples
        mx_k, mx_start, mx_value, mx_time, mx_count = maxima
        pw_rows, pw_steps, pw_offset, pw_seeds, pw_streams, pw_truncate, pw_sigma, pw_real = piecewise
        white, ou = noise
        w_rows, w_seeds, w_streams, w_sigma, w_real, w_given = white
        ou_rows, ou_seeds, ou_streams, ou_rho, ou_sigma, ou_real = ou
        tg_V0, tg_begin, tg_interval, tg_skip, force, tg_log, V_end = tangents
        ob_need, mo_q, mo_edges, mo_stride, mo_out, mo_shift = moments
        hs_q, hs_nb, hs_off, hs_begin, hs_stride, hs_lo, hs_iw, hs_out = histograms
        bound, check_every, X_end, status = ends
        m = e - a
        npw, nw, nou = pw_rows.shape[0], w_rows.shape[0], ou_rows.shape[0]
        # LANES-wide rows: a compile-time row stride lets the compiler vectorise the drift over j
        X = np.empty((DIM, LANES))
        X[:, :m] = X0[:, a:e]
        Pc = np.empty((P.shape[0], LANES))
        Pc[:, :m] = P[:, a:e]
        # what user functions write starts at zero (the output rule of solvers.system)
        K = np.zeros((S, DIM, LANES))
        K0 = K[0]
        Y, G, G2, GG = np.empty((DIM, LANES)), np.zeros((DIM, LANES)), np.zeros((DIM, LANES)), np.zeros((DIM, LANES))
        # the white columns after the first: their directions and increments
        GM, GYM = np.zeros((max(nw - 1, 1), DIM, LANES)), np.zeros((max(nw - 1, 1), DIM, LANES))
        XE = np.zeros((DIM, LANES))
        previous = np.empty((2, DIM, LANES))  # the state and drift at the step's start, for the samples
        mx_previous = np.empty((2, LANES))  # the maxima's coordinate and its slope at the last point
        Zw, Zo = np.empty((max(nw, 1), 4, LANES)), np.empty((max(nou, 1), 4, LANES))  # normals of each noise
        Cw = np.empty((4, LANES), np.uint64)  # Philox lanes
        sdW, mil = np.zeros((max(nw, 1), m)), np.zeros((max(nw, 1), m))
        eta, eta_next = np.empty((max(nou, 1), m)), np.empty((max(nou, 1), m))
        st = np.zeros(m, np.int8)
        n_sets = sm_start.shape[0]
        kc = np.zeros(n_sets, np.int64)
        # tangent vectors V[i] (dim, lanes), their stage slopes VK[s, i], stage points W[i]
        V = np.zeros((NV1, DIM, LANES))
        VK = np.zeros((S, NV1, DIM, LANES))
        VK0 = VK[0]
        W, GV, VE = np.empty((NV1, DIM, LANES)), np.zeros((NV1, DIM, LANES)), np.zeros((NV1, DIM, LANES))
        Jb = np.zeros((JB, JB, LANES))
        dot, logs = np.empty(LANES), np.empty((NV1, LANES))
        for i in range(NV):
            for k in range(DIM):
                for j in range(m):
                    V[i, k, j] = tg_V0[k, i]
        # streamed statistics: observables, shifted power sums of the current batch, their shifts
        nq = mo_q.shape[0]
        OB = np.zeros((NOB1, LANES))
        Acc, Sh = np.empty((max(nq, 1), 6, LANES)), np.empty((max(nq, 1), LANES))
        hcell = np.empty(LANES, np.int64)
        reset_moments(Acc, nq, m)
        mo_begin = mo_edges[0] if nq > 0 else n_steps + 1
        ob_begin = min(mo_begin, hs_begin.min()) if hs_begin.shape[0] > 0 else mo_begin
        batch = 0
        pbase, obase = base_rows(Pc, pw_rows, m), base_rows(Pc, ou_rows, m)
        if npw > 0:
            redraw(
                pw_rows, pw_sigma, pw_real, pw_seeds, pw_streams, pw_truncate, Pc, pbase, pw_offset // pw_steps, a, m
            )
        if OU and nou > 0:
            start_ou(ou_rows, ou_seeds, ou_streams, ou_sigma, ou_real, Pc, obase, Zo, Cw, eta, a, m)
        work = (K, Y, W, VK, GV, GG, G, G2, Jb, GM, GYM, XE, VE)
        draws = (sdW, mil, eta, eta_next, obase, ou_rows)
        rows = (w_rows, force)
        for it in range(n_steps + 1):
            t = t0 + it * h
            tt = time_terms(t, q)
            nv = NV if it >= tg_begin else 0  # the tangent vectors start at step tg_begin
            if nv > 0 and it > tg_begin and it % tg_interval == 0:
                _renormalise(tg_interval, tg_skip, tg_log, V, NV, it, a, m, DIM, dot, logs)
            first_slopes(t, tt, q, Pc, X, K0, V, VK0, G, Jb, nv, force, m)
            if n_sets > 0:
                record_samples(
                    sm_start, sm_interval, sm_count, sm_offset, sm_out, kc, X, K0, previous, t, h, it, n_steps, a, m
                )
            if mx_k >= 0:
                record_maxima(mx_k, mx_start, mx_value, mx_time, mx_count, mx_previous, X, K0, t, h, it, a, m)
            if it >= ob_begin:
                if ob_need and observables_due(it, mo_begin, mo_stride, hs_begin, hs_stride):
                    for j in range(m):
                        observe(t, tt, q, Pc, X, OB, j)
                if it >= mo_begin:
                    batch = record_moments(
                        mo_q, mo_edges, mo_stride, mo_out, mo_shift, Acc, Sh, batch, X, OB, it, mo_begin, a, m, DIM
                    )
                record_histograms(
                    hs_q, hs_lo, hs_iw, hs_nb, hs_off, hs_begin, hs_stride, hs_out, hcell, X, OB, it, a, m, DIM
                )
            record_steps(it, t, h, X, a, m, steps)
            if it % check_every == 0 or it == n_steps:
                _check_paths(X, st, bound, DIM, m)
            if it == n_steps:
                break
            # a new interval of the piecewise perturbations starts here: redraw, re-evaluate
            if npw > 0 and it > 0 and (pw_offset + it) % pw_steps == 0:
                cycle = (pw_offset + it) // pw_steps
                redraw(pw_rows, pw_sigma, pw_real, pw_seeds, pw_streams, pw_truncate, Pc, pbase, cycle, a, m)
                first_slopes(t, tt, q, Pc, X, K0, V, VK0, G, Jb, nv, force, m)
            # a called part is called only where it has work to do (each call costs, every step)
            if n_sets > 0:
                keep_step_start(sm_start, sm_interval, sm_count, kc, X, K0, previous, t, h, m)
            if WHITE:
                draw_white(w_seeds, w_streams, w_sigma, w_real, w_given, it, Zw, Cw, sdW, mil, ITO, h, a, m)
            if OU and nou > 0:
                draw_ou(ou_seeds, ou_streams, ou_rho, ou_sigma, ou_real, it, Zo, Cw, eta, eta_next, a, m)
            step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)
            if OU and nou > 0:
                settle_ou(ou_rows, eta, eta_next, obase, Pc, m)
        for j in range(m):
            status[a + j] = st[j]
            for k in range(DIM):
                X_end[k, a + j] = X[k, j]
        if V_end.shape[2] > 0:
            for i in range(NV):
                for k in range(DIM):
                    for j in range(m):
                        V_end[k, i, a + j] = V[i, k, j]

    scheme_name = "" if scheme == "rk" else f", {scheme} white noise" + (" of several columns" if several else "")
    scheme_name += ", OU parameters" if ou else ""
    tangents = f", {NV} tangent vector{'s' if NV > 1 else ''}" if NV else ""
    extra = "".join(f", {fn.py_func.__name__.strip('_')}" for fn in step_records)
    description = f"fixed-step {tableau.name}{scheme_name}{tangents}{extra} kernel for {system.name!r}"
    kernel_cache.attach(run_chunk, description=description)

    def kernel(X0, P, q, chunk, groups):
        run_chunks(run_chunk, X0.shape[1], chunk, (X0, P, q) + groups)

    return Kernel(kernel, run_chunk, description)


@cache
def _adaptive_kernel(system: System, tableau: Tableau, variational_columns: int = 0):
    """Adaptive embedded RK ``tableau`` (first same as last), one path after another within a chunk;
    with ``variational_columns > 0``, that many columns of the variational equations integrated by the
    same stages and included in the error norm (so the step also shrinks where the Jacobian jumps).

    The kernel's arguments: ``X0`` (dim, n), ``P`` (n_params, n), the constants ``q``, ``grid = (t0, t1,
    first step, rtol, atol, max_steps, chunk)``, ``samples`` and ``maxima`` as the fixed-step kernel
    takes them, ``piecewise = (param, interval, start, seed, stream, truncate, sigma (n,), realisation (n,))``,
    ``ends = (bound, X_end (dim, n), status (n,), steps (n,))`` and ``variational = (V0 (dim, columns),
    parameter row, V_end (dim, columns, n))``.
    """
    calls = column_calls(system)  # the output rule: user functions get a zeroed output column
    drift = calls.drift
    time_terms = system.time_terms
    direction = calls.noise_direction or _no_direction
    DIM = system.dim
    NV = variational_columns
    NV1 = max(NV, 1)
    tangent = (_tangent_function(system) or _no_tangent) if NV > 0 else _no_tangent
    JB = 0 if NV == 0 or system.tangent is not None else DIM
    S = len(tableau.b)
    A = tableau.A.copy()
    C = tableau.c.copy()
    E = (tableau.b - tableau.b_hat).copy()
    EXPO = -1.0 / (min(tableau.order, 4) + 1.0)  # error of the embedded order-4 solution

    @njit(inline="always")
    def slopes(t, q, P, X, V, K0, VK0, G, Jb, j, force):
        """The drift of path ``j`` into ``K0`` and, with variational columns, ``VK0[i] = J V[i]``; the last
        gains ``d a / d P[force]`` when ``force >= 0`` (the parameter column of Variational)."""
        tt = time_terms(t, q)
        drift(t, tt, q, P, X, K0, j)
        for i in range(NV):
            tangent(t, tt, q, P, X, V[i], VK0[i], j, Jb)
        if NV > 0 and force >= 0:
            direction(t, tt, q, P, X, G, j, force)
            last = VK0[NV - 1]
            for k in range(DIM):
                last[k, j] += G[k, j]

    @njit(inline="always")
    def trial(t, hs, q, Pc, X, K, Y, V, VK, W, G, Jb, j, force, tolerances):
        """The stages of a step ``hs`` from ``t`` (the new point in ``Y`` and ``W[S - 1]``) and its RMS
        error norm over the state and the columns, ``tolerances = (rtol, atol)``; returns
        ``(norm, every new value finite)``."""
        rtol, atol = tolerances
        for s in range(1, S):
            for k in range(DIM):
                acc = X[k, j]
                for l in range(s):
                    acc += hs * A[s, l] * K[l, k, j]
                Y[k, j] = acc
            Ws = W[s]
            for i in range(NV):
                for k in range(DIM):
                    acc = V[i, k, j]
                    for l in range(s):
                        acc += hs * A[s, l] * VK[l, i, k, j]
                    Ws[i, k, j] = acc
            slopes(t + C[s] * hs, q, Pc, Y, Ws, K[s], VK[s], G, Jb, j, force)
        err = 0.0
        finite = True
        for k in range(DIM):
            ek = 0.0
            for l in range(S):
                ek += E[l] * K[l, k, j]
            yk = Y[k, j]
            finite = finite and math.isfinite(yk)
            err += (hs * ek / (atol + rtol * max(abs(X[k, j]), abs(yk)))) ** 2
        for i in range(NV):
            for k in range(DIM):
                ek = 0.0
                for l in range(S):
                    ek += E[l] * VK[l, i, k, j]
                wk = W[S - 1, i, k, j]
                finite = finite and math.isfinite(wk)
                err += (hs * ek / (atol + rtol * max(abs(V[i, k, j]), abs(wk)))) ** 2
        return math.sqrt(err / (DIM * (1 + NV))), finite

    @njit(inline="always")
    def advance(X, K, Y, V, VK, W, j):
        """Move path ``j`` to the accepted point (first same as last: the last stage is the next first)."""
        for k in range(DIM):
            X[k, j] = Y[k, j]
            K[0, k, j] = K[S - 1, k, j]
        for i in range(NV):
            for k in range(DIM):
                V[i, k, j] = W[S - 1, i, k, j]
                VK[0, i, k, j] = VK[S - 1, i, k, j]

    @njit
    def integrate_path(j, a, q, P, Pc, work, grid, samples, maxima, piecewise, ends, force):
        """Integrate path ``a + j`` (lane ``j``) from ``t0`` to ``t1``; returns ``(status, steps)``."""
        t0, t1, h0, rtol, atol, max_steps = grid[0], grid[1], grid[2], grid[3], grid[4], grid[5]
        sm_start, sm_interval, sm_count, sm_offset, sm_out = samples
        mx_k, mx_start, mx_value, mx_time, mx_count = maxima
        pw_rows, pw_interval, pw_start, pw_seeds, pw_streams, pw_truncate, pw_sigma, pw_real = piecewise
        X, K, Y, V, VK, W, G, Jb = work
        bound = ends[0]
        tol_t = 1e-12 * (1.0 + abs(t1))
        kc = np.zeros(sm_start.shape[0], np.int64)
        t = t0
        cyc = 0
        next_edge = np.inf
        if pw_rows.shape[0] > 0:
            cyc = int(math.floor((t0 - pw_start) / pw_interval + 1e-9))
            redraw_lane(pw_rows, pw_sigma, pw_real, pw_seeds, pw_streams, pw_truncate, P, Pc, cyc, a, j)
            next_edge = pw_start + (cyc + 1) * pw_interval
        slopes(t, q, Pc, X, V, K[0], VK[0], G, Jb, j, force)
        stj = 0
        steps = 0
        h = h0
        while True:
            # record samples due at t (at t1: all the rest, which lie at t1 to rounding)
            for c in range(sm_start.shape[0]):
                while kc[c] < sm_count[c]:
                    ts = sm_start[c] + kc[c] * sm_interval[c]
                    if ts > t + tol_t and t < t1 - tol_t:
                        break
                    for k in range(DIM):
                        sm_out[sm_offset[c] + kc[c], k, a + j] = X[k, j]
                    kc[c] += 1
            if t >= t1 - tol_t:
                break
            te = min(t1, next_edge)  # the step lands on the next sample time or edge
            for c in range(sm_start.shape[0]):
                if kc[c] < sm_count[c]:
                    te = min(te, sm_start[c] + kc[c] * sm_interval[c])
            accepted = False
            while not accepted:
                land = t + h >= te - tol_t
                hs = te - t if land else h
                err, finite = trial(t, hs, q, Pc, X, K, Y, V, VK, W, G, Jb, j, force, (rtol, atol))
                if not finite:
                    stj = STATUS_NONFINITE
                    break
                if err <= 1.0:
                    accepted = True
                    hn = hs * (5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**EXPO)))
                    h = max(hn, h) if land else hn  # after a step shortened to land, keep the longer proposal
                else:
                    h = hs * max(0.2, 0.9 * err**EXPO)
                if h < 1e-14 * (1.0 + abs(t)):
                    stj = STATUS_UNDERFLOW
                    break
            if stj != 0:
                break
            # local maximum inside the accepted step [t, t + hs]
            if mx_k >= 0 and t >= mx_start - tol_t:
                f0 = K[0, mx_k, j]
                f1 = K[S - 1, mx_k, j]
                if f0 > 0.0 and f1 <= 0.0:
                    cnt = mx_count[a + j]
                    if cnt < mx_value.shape[0]:
                        s_, val = hermite_peak(X[mx_k, j], f0, Y[mx_k, j], f1, hs)
                        mx_value[cnt, a + j] = val
                        mx_time[cnt, a + j] = t + s_ * hs
                    mx_count[a + j] = cnt + 1
            advance(X, K, Y, V, VK, W, j)
            t = te if land else t + hs
            steps += 1
            stj = _check_state(X, j, DIM, bound)
            if stj != 0:
                break
            if t >= next_edge - tol_t:  # landed on an edge: redraw, re-evaluate
                t = next_edge
                cyc += 1
                redraw_lane(pw_rows, pw_sigma, pw_real, pw_seeds, pw_streams, pw_truncate, P, Pc, cyc, a, j)
                next_edge = pw_start + (cyc + 1) * pw_interval
                slopes(t, q, Pc, X, V, K[0], VK[0], G, Jb, j, force)
            if steps >= max_steps and t < t1 - tol_t:
                stj = STATUS_MAX_STEPS
                break
        return stj, steps

    @njit(parallel=True)
    def adaptive(X0, P, q, grid, samples, maxima, piecewise, ends, variational):
        X_end, status, n_acc = ends[1], ends[2], ends[3]
        V0, force, V_end = variational
        chunk = grid[6]
        n = X0.shape[1]
        for ci in prange((n + chunk - 1) // chunk):
            a = ci * chunk
            m = min(n, a + chunk) - a
            X = X0[:, a : a + m].copy()
            Pc = P[:, a : a + m].copy()
            # what user functions write starts at zero (the output rule of solvers.system)
            K = np.zeros((S, DIM, m))
            Y = np.empty((DIM, m))
            # variational columns V[i] (dim, paths), their stage slopes VK[s, i], stage points W[s, i]
            V = np.zeros((NV1, DIM, m))
            VK = np.zeros((S, NV1, DIM, m))
            W = np.empty((S, NV1, DIM, m))
            work = (X, K, Y, V, VK, W, np.zeros((DIM, m)), np.zeros((JB, JB, m)))
            for j in range(m):
                for i in range(NV):
                    for k in range(DIM):
                        V[i, k, j] = V0[k, i]
                stj, steps = integrate_path(j, a, q, P, Pc, work, grid, samples, maxima, piecewise, ends, force)
                if stj != 0:
                    for k in range(DIM):
                        X[k, j] = np.nan
                status[a + j] = stj
                n_acc[a + j] = steps
                if V_end.shape[2] > 0:
                    for i in range(NV):
                        for k in range(DIM):
                            V_end[k, i, a + j] = V[i, k, j]
            for k in range(DIM):
                for j in range(m):
                    X_end[k, a + j] = X[k, j]

    columns = f", {NV} variational column{'s' if NV > 1 else ''}" if NV else ""
    description = f"adaptive {tableau.name}{columns} kernel for {system.name!r}"
    kernel_cache.attach(adaptive, description=description)

    def kernel(X0, P, q, chunk, groups):
        adaptive(X0, P, q, groups[0] + (chunk,), *groups[1:])

    return Kernel(kernel, adaptive, description)


def chunk_size_for(n_paths: int, max_chunk: int = LANES) -> int:
    """Chunk length that splits ``n_paths`` evenly over the threads, at most ``max_chunk``.

    Parameters
    ----------
    n_paths : int
        Number of paths of the batch.
    max_chunk : int
        Upper limit (the kernel's lane count :data:`LANES`).

    Returns
    -------
    int
        ``ceil(n_paths / (threads * groups))`` with the fewest ``groups`` that keep it ``<= max_chunk``.
    """
    threads = numba.get_num_threads()
    groups = max(1, math.ceil(n_paths / (threads * max_chunk)))
    return max(1, math.ceil(n_paths / (threads * groups)))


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


def _as_tuple(value, types: tuple, name: str) -> tuple:
    """``value`` (one object of ``types``, a sequence of them, or ``None``) as a tuple."""
    items = () if value is None else tuple(value) if isinstance(value, (list, tuple)) else (value,)
    for item in items:
        if not isinstance(item, types):
            allowed = " or ".join(t.__name__ for t in types)
            raise ValueError(f"{name} must be {allowed}, a sequence of them, or None; got {type(item).__name__}")
    return items


def _checked_noises(system: System, method: str, noise, perturbation) -> tuple[_Noises, object]:
    """The run's noises and the method's :class:`~solvers.schemes.Method`, checked against them and
    against what the system defines: distinct parameter rows, one calculus, the directions the scheme uses."""
    noises = _as_tuple(noise, (WhiteNoiseParam, OUParam), "noise")
    found = _Noises(
        white=tuple(x for x in noises if isinstance(x, WhiteNoiseParam)),
        ou=tuple(x for x in noises if isinstance(x, OUParam)),
        piecewise=_as_tuple(perturbation, (PiecewiseNormal,), "perturbation"),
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
                raise ValueError(
                    f"white noise with method {method!r} needs system.{attr}; system {system.name!r} does not define it"
                )
    pieces = found.piecewise
    if any((p.interval, p.start) != (pieces[0].interval, pieces[0].start) for p in pieces):
        raise ValueError("the piecewise perturbations of a run must share their interval and start")
    return found, spec


def _tangent_arguments(system, tangent, variational, method, kind, t0, t1, dt, dim) -> tuple:
    """Check a :class:`Tangent` or :class:`Variational` recorder against the run; returns the kernel's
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
                raise ValueError(
                    f"Variational.parameter needs system.noise_direction (d a / d P[k]); system "
                    f"{system.name!r} does not define it"
                )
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
            raise ValueError(
                "tangent under white noise needs system.noise_direction_jvp "
                f"(the diffusion's derivative); system {system.name!r} does not define it"
            )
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
    for rec in recorders:
        if not isinstance(rec, StepRecorder):
            raise ValueError(f"recorders must be StepRecorder objects (FirstPassage, ...); got {type(rec).__name__}")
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


def _run_batches(kernel: Kernel, run: _Run, groups: tuple, chunk_size: int | None, progress) -> None:
    """Call the kernel on batches of paths (one batch without ``progress``; 512 per thread with it,
    ``progress(n_done)`` after each) and store each batch's outputs into the whole arrays."""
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
        kernel(x0, params, run.constants, min(chunk, LANES) if run.fixed else chunk, args)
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


def _mark_flagged(status: np.ndarray, outputs: tuple, histograms: np.ndarray) -> np.ndarray:
    """Flag (:data:`STATUS_NONFINITE_OUTPUT`) the ok paths with a non-finite recorded value; then set every
    flagged path's records to NaN (its histogram counts to 0). Returns the flagged paths (n,) bool."""
    samples, values, times, count = outputs[:4]
    status[(status == STATUS_OK) & _nonfinite_records(samples, values, times, count, *outputs[4:])] = (
        STATUS_NONFINITE_OUTPUT
    )
    bad = status != STATUS_OK
    if bad.any():
        for arr in (samples, values, times) + outputs[4:]:
            if arr is not None:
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
    samples: tuple[Samples, ...] | list[Samples] = (),
    maxima: Maxima | None = None,
    perturbation: PiecewiseNormal | tuple | None = None,
    noise: WhiteNoiseParam | OUParam | tuple | None = None,
    tangent: Tangent | None = None,
    variational: Variational | None = None,
    moments: Moments | None = None,
    histograms: tuple[Histogram, ...] | list[Histogram] = (),
    recorders: tuple[StepRecorder, ...] | list[StepRecorder] = (),
    rtol: float = 1e-8,
    atol: float = 1e-10,
    max_steps: int = 50_000_000,
    bound: float = 1e6,
    chunk_size: int | None = None,
    progress=None,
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
    samples : sequence of Samples
        Times at which the state is stored (Hermite-interpolated between steps of an ODE method).
    maxima : Maxima or None
        Local maxima of one coordinate (value and time), from the step's cubic interpolant.
    perturbation : PiecewiseNormal, sequence of them, or None
        Parameters redrawn on every interval (the ODE between the edges); several share
        their interval and start.
    noise : WhiteNoiseParam, OUParam, a sequence of them, or None
        White noise on parameters (methods ``srk``, ``milstein``, ``em``, ``heun``; see
        :mod:`solvers.schemes`; several white noises are the columns of a vector Wiener
        process, and Milstein and ``srk`` need them to commute) and Ornstein-Uhlenbeck
        parameters (``rk4``, or alongside white noise). Every noise and perturbation of a
        run has a parameter row of its own and draws from that row's stream
        (:func:`solvers.random.target_stream`). Samples must then lie on the step grid.
    tangent : Tangent or None
        Tangent vectors integrated with the state by the linearisation of the
        same scheme (fixed-step methods; needs ``system.tangent`` or
        ``system.jacobian``, and ``noise_direction_jvp`` under white noise).
    variational : Variational or None
        The variational equations from ``t0`` to ``t1`` (not renormalised): the
        derivative of the flow map with respect to the initial state and,
        optionally, one parameter. Runge-Kutta methods without white noise, not
        together with ``tangent``: fixed step (the exact derivative of the
        discrete map) or ``dopri5``, whose error norm then includes the columns.
    moments : Moments or None
        Streamed power sums (and extremes) of chosen quantities (fixed-step methods).
    histograms : sequence of Histogram
        Streamed occupation counts of one quantity or a pair (fixed-step methods).
    recorders : sequence of StepRecorder
        Recorders with compiled functions of their own (:class:`~solvers.recorders.FirstPassage`, ...),
        called at every step point (fixed-step methods); their results are ``Solution.recorded``.
    rtol, atol : float
        Relative and absolute tolerances of ``dopri5``.
    max_steps : int
        Steps a ``dopri5`` path may take before it is stopped and flagged ``max_steps``.
    bound : float
        A path whose state leaves ``|x_k| <= bound`` is stopped and flagged.
    chunk_size : int or None
        Paths per compiled call (default: :func:`chunk_size_for`; at most :data:`LANES` for fixed steps).
    progress : callable(n_done_paths) or None
        Called after each batch of paths. Before a kernel compiles (its first
        use on this machine, :mod:`solvers.kernel_cache`; not when it is loaded
        from the disk cache) a one-line notice goes to ``progress.compiling(message)``
        where ``progress`` has that method (a progress bar shows it), else to
        standard error.

    Returns
    -------
    Solution
        The records, the final states ``(dim, n_paths)``, the per-path ``status``
        (:data:`STATUS_MEANINGS`; a flagged path's records are NaN, the others are kept)
        and the steps taken.
    """
    noises, spec = _checked_noises(system, method, noise, perturbation)
    run = _check_run(system, x0, params, constants, t_span, method, dt, bound, max_steps, rtol, atol)
    samples, histograms, recorders = tuple(samples), tuple(histograms), tuple(recorders)
    _check_noise(run, noises, samples, recorders)
    dim, n = run.x0.shape
    NV, tangents = _tangent_parts(run, tangent, variational, noises)
    stats = _statistics_args(system, moments, histograms, method, run.t0, run.t1, run.dt, n)
    sampled, peaks = _sample_parts(run, samples, maxima)
    piecewise = _piecewise_part(run, noises.piecewise)
    X_end, status, steps = np.empty_like(run.x0), np.zeros(n, dtype=np.int8), np.full(n, run.n_steps, np.int64)
    step_parts = ()
    if run.fixed:
        kernel = _fixed_step_kernel(
            system,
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
        kernel = _adaptive_kernel(system, spec.tableau, NV if variational is not None else 0)
        h0 = run.dt if run.dt is not None else (run.t1 - run.t0) / 1000.0
        grid = _Part((run.t0, run.t1, h0, run.rtol, run.atol, run.max_steps))
        groups = (grid, sampled, peaks, piecewise, _Part((run.bound,), (X_end, status, steps), True), tangents)
    _run_batches(kernel, run, groups, chunk_size, progress)
    (S_out,), (mx_val, mx_time, mx_cnt) = sampled.per_path, peaks.per_path
    tangent_log = tangents.per_path[0] if tangent is not None else None
    V_end = tangents.per_path[-1] if variational is not None else None
    mo_out, mo_shift = stats.moments.per_path
    hs_out = stats.histograms.per_path[-1]
    recorded = (S_out, mx_val, mx_time, mx_cnt, tangent_log, V_end) + ((mo_out, mo_shift) if moments else ())
    bad = _mark_flagged(status, recorded, hs_out)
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
