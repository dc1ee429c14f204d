"""The compiled kernels of the engine: the fixed-step and adaptive chunk loops, composed from the small
compiled parts of each scheme, recorder and noise (:mod:`solvers.steps`, :mod:`solvers.recording`,
:mod:`solvers.drawing`), the path status codes they set, and the chunk runner. :func:`solvers.solve`
packs the arguments and calls them."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
from numba import njit, prange
from numba.core.cpu_options import ParallelOptions

from . import kernel_cache
from .chunks import LANES, run_chunks
from .compiled import FASTMATH, kernel_part
from .drawing import draw_ou, draw_white, redraw, settle_ou, start_ou
from .random import truncated_normal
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
# the codes of a path stopped for its state (NaN from the stop on)
STATUS_STOPPED = (STATUS_NONFINITE, STATUS_BOUND)


from .steps import StepParts, direction_lanes, step_function  # noqa: E402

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


@njit(inline="always")
def _store_ends(st, X, V, status, X_end, V_end, nv, dim, a, m):
    """The chunk's status and final states (and tangent vectors, when ``V_end`` has room) into the paths
    ``a .. a + m - 1`` of the whole arrays."""
    for j in range(m):
        status[a + j] = st[j]
        for k in range(dim):
            X_end[k, a + j] = X[k, j]
    if V_end.shape[2] > 0:
        for i in range(nv):
            for k in range(dim):
                for j in range(m):
                    V_end[k, i, a + j] = V[i, k, j]


def _fixed_step_loop(
    DIM, S, NV, NV1, JB, NOB1, WHITE, OU, ITO, first_slopes, base_rows, step, observe, record_steps, time_terms
):
    """The fixed-step chunk loop over the parts :func:`_fixed_step_kernel` composed (its closure: the
    dimensions, the flags of the noises a run uses, the first-stage slopes, the scheme's step, the observer,
    the step recorders and the time terms); the arguments of the chunk function are documented there."""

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
        _store_ends(st, X, V, status, X_end, V_end, NV, DIM, a, m)

    return run_chunk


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

    run_chunk = _fixed_step_loop(
        DIM, S, NV, NV1, JB, NOB1, WHITE, OU, ITO, first_slopes, base_rows, step, observe, record_steps, time_terms
    )

    scheme_name = "" if scheme == "rk" else f", {scheme} white noise" + (" of several columns" if several else "")
    scheme_name += ", OU parameters" if ou else ""
    tangents = f", {NV} tangent vector{'s' if NV > 1 else ''}" if NV else ""
    extra = "".join(f", {fn.py_func.__name__.strip('_')}" for fn in step_records)
    description = f"fixed-step {tableau.name}{scheme_name}{tangents}{extra} kernel for {system.name!r}"
    kernel_cache.attach(run_chunk, description=description)

    def kernel(X0, P, q, chunk, groups):
        run_chunks(run_chunk, X0.shape[1], chunk, (X0, P, q) + groups)

    return Kernel(kernel, run_chunk, description)


def _adaptive_stages(drift, time_terms, direction, DIM, NV, tangent, S, A, C, E):
    """The adaptive scheme's parts for one path: the first-stage slopes (state and variational columns), a trial
    step with its error norm, and the advance to the accepted point (:func:`_adaptive_kernel`'s closure)."""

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

    return slopes, trial, advance


def _adaptive_path(DIM, S, EXPO, slopes, trial, advance):
    """One path integrated by the adaptive scheme from its first point to ``t1``, its samples, maxima and piecewise
    redraws recorded on the way (:func:`_adaptive_kernel`'s closure)."""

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

    return integrate_path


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

    slopes, trial, advance = _adaptive_stages(drift, time_terms, direction, DIM, NV, tangent, S, A, C, E)

    integrate_path = _adaptive_path(DIM, S, EXPO, slopes, trial, advance)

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
