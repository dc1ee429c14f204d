"""The compiled per-step parts of the built-in recorders of the fixed-step kernel.

Each recorder of :mod:`solvers.recorders` that the engine records itself
(samples, maxima, moments, histograms) has here the small compiled functions
the chunk loop calls at every step point, and the kernel passes each its
arrays as one tuple, in the order below. A recorder with compiled functions
of its own instead (:class:`~solvers.recorders.StepRecorder`) needs nothing
here.

Arrays of a chunk: the states ``X`` (dim, lanes), lane ``j`` is path ``a + j``
of the batch, ``m`` lanes in use; the outputs have the path on the last axis.

* ``samples = (start (r,), interval (r,), count (r,), offset (r,), out (rows, dim, n))``:
  ``r`` uniform sample sets; set ``c``'s ``k``-th sample is row ``offset[c] + k``.
* ``maxima = (coordinate, start, value (M, n), time (M, n), count (n,))``: coordinate
  ``-1`` records nothing.
* ``moments = (observables, quantity (nq,), edges (batches + 1,), stride, out (batches, nq, 6, n),
  shift (nq, n))``: ``observables`` says whether a recorder counts an observable.
* ``histograms = (quantity (nh, 2), low (nh, 2, n), inverse width (nh, 2, n), bins (nh, 2),
  offset (nh,), begin (nh,), stride (nh,), out (cells, n))``.

Every output is written element by element: numba's parallel pipeline, under
which the kernel is compiled, drops a slice assignment to an array taken
from a tuple argument.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .compiled import kernel_part


@njit(inline="always")
def hermite_peak(x0, f0, x1, f1, h):
    """Maximum of the cubic Hermite interpolant on one step.

    ``p(s) = a s^3 + b s^2 + c s + d`` on ``s in [0, 1]`` with ``p(0)=x0``,
    ``p(1)=x1``, ``p'(0)=h f0 > 0``, ``p'(1)=h f1 <= 0``.

    Parameters
    ----------
    x0, x1 : float
        The coordinate at both ends of the step.
    f0, f1 : float
        Its derivative at both ends.
    h : float
        The step.

    Returns
    -------
    s : float
        The root of ``p'`` in ``[0, 1]`` (the derivative's linear interpolant's root where none is found).
    value : float
        ``p(s)``.
    """
    c = h * f0
    b = 3.0 * (x1 - x0) - 2.0 * h * f0 - h * f1
    a = 2.0 * (x0 - x1) + h * f0 + h * f1
    # p'(s) = 3a s^2 + 2b s + c
    s = -1.0
    if abs(a) < 1e-14 * (abs(b) + abs(c)):
        if b != 0.0:
            s = -c / (2.0 * b)
    else:
        disc = b * b - 3.0 * a * c
        if disc < 0.0:
            disc = 0.0
        sq = math.sqrt(disc)
        qq = -(b + sq) if b >= 0.0 else -(b - sq)
        r1 = qq / (3.0 * a)
        r2 = c / qq if qq != 0.0 else -1.0
        if 0.0 <= r1 <= 1.0:
            s = r1
        elif 0.0 <= r2 <= 1.0:
            s = r2
    if not (0.0 <= s <= 1.0):
        s = f0 / (f0 - f1)  # linear interpolation of the derivative
    return s, ((a * s + b) * s + c) * s + x0


@kernel_part
def record_samples(
    start, interval, count, offset, out, kc, X, K0, previous, t, h, it, n_steps, a, m
):  # numpydoc ignore=PR01
    """Store the samples due in ``(t - h, t]`` (at the first point: those at ``t0``; at the last: all
    the rest, which lie at ``t1`` to rounding): the state on a step point, else the cubic Hermite
    interpolant between ``previous = (state, drift)`` at ``t - h`` and ``(X, K0)`` at ``t``.
    ``kc (r,)`` counts each set's samples taken."""
    tol = 1e-9 * h
    dim = X.shape[0]
    for c in range(start.shape[0]):
        while kc[c] < count[c]:
            ts = start[c] + kc[c] * interval[c]
            if ts > t + tol and it < n_steps:
                break
            row = offset[c] + kc[c]
            if ts >= t - tol or it == 0:
                for k in range(dim):
                    for j in range(m):
                        out[row, k, a + j] = X[k, j]
            else:
                th = (ts - (t - h)) / h
                th2 = th * th
                th3 = th2 * th
                h00 = 2.0 * th3 - 3.0 * th2 + 1.0
                h10 = (th3 - 2.0 * th2 + th) * h
                h01 = -2.0 * th3 + 3.0 * th2
                h11 = (th3 - th2) * h
                for k in range(dim):
                    for j in range(m):
                        out[row, k, a + j] = (
                            h00 * previous[0, k, j] + h10 * previous[1, k, j] + h01 * X[k, j] + h11 * K0[k, j]
                        )
            kc[c] += 1


@kernel_part
def keep_step_start(start, interval, count, kc, X, K0, previous, t, h, m):  # numpydoc ignore=PR01
    """Copy the state and drift at ``t`` to ``previous (2, dim, lanes)`` when a sample falls strictly
    inside ``(t, t + h)``."""
    tol = 1e-9 * h
    need = False
    for c in range(start.shape[0]):
        if kc[c] < count[c]:
            if start[c] + kc[c] * interval[c] < t + h - tol:
                need = True
    if need:
        for k in range(X.shape[0]):
            for j in range(m):
                previous[0, k, j] = X[k, j]
                previous[1, k, j] = K0[k, j]


@kernel_part
def record_maxima(k, start, value, time, count, previous, X, K0, t, h, it, a, m):  # numpydoc ignore=PR01
    """Store each local maximum of coordinate ``k >= 0`` on ``(t - h, t]``, located on the step's Hermite
    interpolant where its derivative goes from > 0 to <= 0; ``previous (2, lanes)`` holds the
    coordinate and its derivative at ``t - h`` and is updated to ``t``."""
    tol = 1e-9 * h
    M = value.shape[0]
    if it > 0 and t - h >= start - tol:
        for j in range(m):
            f0 = previous[1, j]
            f1 = K0[k, j]
            if f0 > 0.0 and f1 <= 0.0:
                cnt = count[a + j]
                if cnt < M:
                    s, val = hermite_peak(previous[0, j], f0, X[k, j], f1, h)
                    value[cnt, a + j] = val
                    time[cnt, a + j] = t - h + s * h
                count[a + j] = cnt + 1
    for j in range(m):
        previous[0, j] = X[k, j]
        previous[1, j] = K0[k, j]


@njit(inline="always")
def quantity_row(X, OB, idx, dim):  # numpydoc ignore=PR01,RT01
    """Row of quantity ``idx``: the state coordinate ``X[idx]`` or the observable ``OB[idx - dim]``."""
    return X[idx] if idx < dim else OB[idx - dim]


@njit(inline="always")
def observables_due(it, begin, stride, hs_begin, hs_stride):  # numpydoc ignore=PR01,RT01
    """Whether a statistics recorder counts a point at step ``it``: the moments from ``begin`` every
    ``stride`` steps, histogram ``c`` from ``hs_begin[c]`` every ``hs_stride[c]``."""
    due = it >= begin and (it - begin) % stride == 0
    for c in range(hs_begin.shape[0]):
        due = due or (it >= hs_begin[c] and (it - hs_begin[c]) % hs_stride[c] == 0)
    return due


@kernel_part
def reset_moments(Acc, nq, m):  # numpydoc ignore=PR01
    """Zero the power sums ``Acc[i, 0..3]`` and reset the extremes ``Acc[i, 4..5]`` to ``+-inf``."""
    for i in range(nq):
        for j in range(m):
            for p in range(4):
                Acc[i, p, j] = 0.0
            Acc[i, 4, j] = np.inf
            Acc[i, 5, j] = -np.inf


@njit(inline="always")
def _accumulate_moments(Acc, Sh, X, OB, quantity, dim, m):
    """Add one point to the shifted power sums ``Acc[i, 0..3]`` and the extremes ``Acc[i, 4..5]``."""
    for i in range(quantity.shape[0]):
        src = quantity_row(X, OB, quantity[i], dim)
        A = Acc[i]
        for j in range(m):
            v = src[j]
            d = v - Sh[i, j]
            d2 = d * d
            A[0, j] += d
            A[1, j] += d2
            A[2, j] += d2 * d
            A[3, j] += d2 * d2
            A[4, j] = min(A[4, j], v)  # branch-free, so that the loop vectorises
            A[5, j] = max(A[5, j], v)


@kernel_part
def record_moments(
    quantity, edges, stride, out, shift, Acc, Sh, batch, X, OB, it, begin, a, m, dim
):  # numpydoc ignore=PR01,RT01
    """Count the point of step ``it >= begin`` in the streamed power sums (shifted by the batch's first
    value) and flush the batch at its last step; returns the current batch number."""
    nq = quantity.shape[0]
    if (it - begin) % stride == 0:
        if it == begin:
            for i in range(nq):
                src = quantity_row(X, OB, quantity[i], dim)
                for j in range(m):
                    Sh[i, j] = src[j]
                    shift[i, a + j] = src[j]
        _accumulate_moments(Acc, Sh, X, OB, quantity, dim, m)
    if it + 1 == edges[batch + 1]:  # the batch's last step: flush
        for i in range(nq):
            for p in range(6):
                for j in range(m):
                    out[batch, i, p, a + j] = Acc[i, p, j]
        reset_moments(Acc, nq, m)
        return batch + 1
    return batch


@njit(inline="always")
def _histogram_cells(src, lo, iw, bins, a, m, cell, scale):
    """``cell[j] = cell[j] * scale + c_j``, ``c_j`` the cell of ``src[j]`` on a uniform axis: 0 below ``lo``,
    ``1 + floor((v - lo) iw)`` inside, ``bins + 1`` at or above the top (NaN: 0). Branch-free: it vectorises."""
    top = bins + 1.0
    for j in range(m):
        w = (src[j] - lo[a + j]) * iw[a + j] + 1.0
        w = w if w > 0.0 else 0.0  # also NaN
        w = w if w < top else top
        cell[j] = cell[j] * scale + np.int64(w)


@kernel_part
def record_histograms(
    quantity, low, iw, bins, offset, begin, stride, out, cell, X, OB, it, a, m, dim
):  # numpydoc ignore=PR01
    """Count the point of step ``it`` of each lane in every histogram that has started (cells first,
    then the scattered increments); ``cell`` (lanes,) is int64 scratch."""
    for c in range(quantity.shape[0]):
        if it < begin[c] or (it - begin[c]) % stride[c] != 0:
            continue
        for j in range(m):
            cell[j] = 0
        _histogram_cells(quantity_row(X, OB, quantity[c, 0], dim), low[c, 0], iw[c, 0], bins[c, 0], a, m, cell, 1)
        if quantity[c, 1] >= 0:
            src = quantity_row(X, OB, quantity[c, 1], dim)
            _histogram_cells(src, low[c, 1], iw[c, 1], bins[c, 1], a, m, cell, bins[c, 1] + 2)
        off = offset[c]
        for j in range(m):
            out[off + cell[j], a + j] += 1
