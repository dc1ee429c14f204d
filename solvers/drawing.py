"""The random draws of the fixed-step kernel's noises: one called part per kind, run over a chunk's lanes.

A run carries any number of noises, each on a parameter row of its own and
drawing from the stream of its kind and its row
(:func:`solvers.random.target_stream`), so that adding a noise to a run leaves
the draws of the others as they were:

* white noise, one column ``c`` per noise: the weights ``sdW[c] = s_c dW_c`` and
  ``mil[c] = (sdW_c^2 - ITO h s_c^2) / 2`` of every step (:func:`draw_white`);
* Ornstein-Uhlenbeck parameters ``r``: the stationary start (:func:`start_ou`) and
  the exact transition over every step (:func:`draw_ou`);
* piecewise redraws ``p``: a truncated normal on every interval (:func:`redraw`).

Four steps share one Philox block of four normals per lane (normal ``it % 4``
of block ``1 + it // 4``; block 0 is the OU start), as
:func:`solvers.random.wiener_increments` and :func:`solvers.random.ou_path`
reproduce outside the kernel.
"""

from __future__ import annotations

import math

from .compiled import kernel_part
from .random import normal_quads, truncated_normal


@kernel_part
def draw_white(seeds, streams, sigma, realisation, given, it, Z, Cw, sdW, mil, ito, h, a, m):
    """The weights of step ``it`` of every white column.

    Parameters
    ----------
    seeds : ndarray of uint64 (columns,)
    streams : ndarray of int64 (columns,)
        Each column's stream id.
    sigma : ndarray (columns, n)
        The intensities ``s_c`` of the paths.
    realisation : ndarray of int64 (columns, n)
    given : ndarray (columns, n_steps or 0, n)
        Wiener increments supplied instead of drawn (0 steps: none).
    it : int
        The step.
    Z : ndarray (columns, 4, lanes)
        The current block of normals of each column (refilled every fourth step).
    Cw : ndarray of uint64 (4, lanes)
        Scratch for the counters.
    sdW, mil : ndarray (columns, >= m)
        Output: ``s_c dW_c`` and ``(s_c^2 dW_c^2 - ito h s_c^2) / 2``.
    ito : float
        1 (Ito) or 0 (Stratonovich).
    h : float
        The step.
    a, m : int
        The chunk's first path and its lanes.
    """
    supplied = given.shape[1] > 0
    sqrt_h = math.sqrt(h)
    zi = it % 4
    for c in range(sdW.shape[0]):
        Zc = Z[c]
        if zi == 0 and not supplied:
            normal_quads(Zc, Cw, seeds[c], realisation[c], a, m, streams[c], 1 + it // 4)
        for j in range(m):
            s = sigma[c, a + j]
            dw = given[c, it, a + j] if supplied else sqrt_h * Zc[zi, j]
            sdW[c, j] = s * dw
            mil[c, j] = 0.5 * (sdW[c, j] * sdW[c, j] - ito * h * s * s)


@kernel_part
def start_ou(rows, seeds, streams, sigma, realisation, Pc, base, Z, Cw, eta, a, m):
    """Every OU parameter's stationary start ``eta = sigma z`` (normal 0 of block 0 of its stream), in ``Pc``.

    Parameters
    ----------
    rows : ndarray of int64 (ou,)
        The parameter rows.
    seeds : ndarray of uint64 (ou,)
    streams : ndarray of int64 (ou,)
    sigma : ndarray (ou, n)
        Stationary standard deviations.
    realisation : ndarray of int64 (ou, n)
    Pc : ndarray (n_params, lanes)
        The chunk's parameters, rows ``rows`` set to ``base + eta``.
    base : ndarray (ou, lanes)
        The rows' values without the perturbation.
    Z : ndarray (ou, 4, lanes)
        Blocks of normals.
    Cw : ndarray of uint64 (4, lanes)
        Scratch.
    eta : ndarray (ou, >= m)
        Output.
    a, m : int
        The chunk's first path and its lanes.
    """
    for r in range(rows.shape[0]):
        Zr = Z[r]
        normal_quads(Zr, Cw, seeds[r], realisation[r], a, m, streams[r], 0)
        for j in range(m):
            eta[r, j] = sigma[r, a + j] * Zr[0, j]
            Pc[rows[r], j] = base[r, j] + eta[r, j]


@kernel_part
def draw_ou(seeds, streams, rho, sigma, realisation, it, Z, Cw, eta, eta_next, a, m):
    """Every OU value at the end of step ``it``: ``eta_next = rho eta + sigma sqrt(1 - rho^2) z``.

    Parameters
    ----------
    seeds : ndarray of uint64 (ou,)
    streams : ndarray of int64 (ou,)
    rho : ndarray (ou,)
        ``exp(-h / tau)`` of each.
    sigma : ndarray (ou, n)
    realisation : ndarray of int64 (ou, n)
    it : int
        The step.
    Z : ndarray (ou, 4, lanes)
        The current block of normals of each (refilled every fourth step).
    Cw : ndarray of uint64 (4, lanes)
        Scratch.
    eta : ndarray (ou, >= m)
        The values at the step's start.
    eta_next : ndarray (ou, >= m)
        Output.
    a, m : int
        The chunk's first path and its lanes.
    """
    zi = it % 4
    for r in range(eta.shape[0]):
        Zr = Z[r]
        if zi == 0:
            normal_quads(Zr, Cw, seeds[r], realisation[r], a, m, streams[r], 1 + it // 4)
        for j in range(m):
            eta_next[r, j] = rho[r] * eta[r, j] + sigma[r, a + j] * math.sqrt(1.0 - rho[r] * rho[r]) * Zr[zi, j]


@kernel_part
def settle_ou(rows, eta, eta_next, base, Pc, m):
    """After a step: ``eta = eta_next`` and ``Pc[rows] = base + eta``.

    Parameters
    ----------
    rows : ndarray of int64 (ou,)
    eta, eta_next : ndarray (ou, >= m)
    base : ndarray (ou, lanes)
    Pc : ndarray (n_params, lanes)
    m : int
        Lanes in use.
    """
    for r in range(rows.shape[0]):
        row = rows[r]
        for j in range(m):
            eta[r, j] = eta_next[r, j]
            Pc[row, j] = base[r, j] + eta[r, j]


@kernel_part
def redraw(rows, sigma, realisation, seeds, streams, truncate, Pc, base, cycle, a, m):
    """The piecewise perturbations' values on interval ``cycle``: ``P[rows[p]] = base[p] + sigma[p] z``, ``z``
    the truncated normal of (seed, realisation, stream, cycle).

    Parameters
    ----------
    rows : ndarray of int64 (pieces,)
    sigma : ndarray (pieces, n)
    realisation : ndarray of int64 (pieces, n)
    seeds : ndarray of uint64 (pieces,)
    streams : ndarray of int64 (pieces,)
    truncate : ndarray (pieces,)
        ``|z| <= truncate`` by resampling.
    Pc : ndarray (n_params, lanes)
        The chunk's parameters, updated.
    base : ndarray (pieces, lanes)
        The rows' values without the perturbation.
    cycle : int
        The interval.
    a, m : int
        The chunk's first path and its lanes.
    """
    for p in range(rows.shape[0]):
        row = rows[p]
        for j in range(m):
            z = truncated_normal(seeds[p], realisation[p, a + j], streams[p], cycle, truncate[p])
            Pc[row, j] = base[p, j] + sigma[p, a + j] * z
