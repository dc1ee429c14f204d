"""One step of each fixed-step scheme, state and tangent vectors together, as a small compiled function.

The fixed-step kernel (:mod:`solvers.engine`) composes one of these per
kernel: :func:`step_function` picks the builder for the scheme, and the
builder closes over the system's functions. Every step has the same signature,

``step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)``

* ``t, tt, q, h``: the step's start, its time terms, the constants, the step;
* ``m`` lanes (paths) of the chunk, ``nv`` tangent vectors active;
* ``Pc`` (n_params, lanes) the parameters, ``X`` (dim, lanes) the state,
  ``V`` (vectors, dim, lanes) the tangent vectors, updated in place;
* ``work = (K, Y, W, VK, GV, GG, G, G2, Jb, GM, GYM, XE, VE)``: the stage slopes ``K``
  (stages, dim, lanes) with the drift at ``(t, X)`` already in ``K[0]`` and the tangent slopes
  in ``VK[0]``, the stage point ``Y``, the tangents' stage points ``W``, their diffusion terms
  ``GV``, scratch (``GG``, ``G``, ``G2`` (dim, lanes), the Jacobian ``Jb``), and for white
  noise of several columns the directions of columns ``1 ...`` at the step's start and at its
  predictor (``GM``, ``GYM`` (columns - 1, dim, lanes)) and the increments of those columns
  (``XE`` (dim, lanes), ``VE`` (vectors, dim, lanes));
* ``draws = (sdW, mil, eta, eta_next, obase, ou_rows)``: this step's diffusion weights
  ``s_c dW_c`` and ``(s_c^2 dW_c^2 - ITO h s_c^2) / 2`` of each white column ``c`` (columns, lanes),
  and the OU parameters' values at both ends of the step, their base values and their
  parameter rows (OU: (ou, lanes), (ou,));
* ``rows = (w_rows, tg_force)``: the parameter row of each white column (its direction
  ``d a / d P[row]``) and the parameter column of a variational recorder (``-1``: none).

White noise of ``nw`` columns is ``sum_c s_c (d a / d P[w_rows[c]]) dW_c``. Column 0 is
integrated by the scalar scheme's own update; the other columns add their
increments after it (``XE``, ``VE``), so that a run with one column gives the
bits of the scalar scheme. Milstein and ``srk`` take the commutative form
``1/2 sum_{c,d} L^c g_d (dW_c dW_d - ITO h delta_cd)`` of the iterated integrals,
right only for commutative noise (the engine checks that the columns commute
before it uses them).

An OU parameter moves linearly from ``eta`` to ``eta_next`` through the stages of a
Runge-Kutta step (``rk`` and the drift step of ``srk``); the single-stage SDE
schemes hold it at ``eta`` over the step. The kernel sets it to ``eta_next`` after
every step.

A new scheme is one builder here, registered in :data:`STEP_BUILDERS`, plus
its entry in :data:`solvers.schemes.METHOD_TABLE` (what it integrates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True, eq=False)
class StepParts:
    """What a step is built from: the system's compiled functions (through the zeroing calls), the
    tableau (``A`` (stages, stages), ``B``, ``C`` (stages,)), the dimension and the tangent count."""

    drift: object
    tangent: object
    directions: object
    direction_jvp: object
    time_terms: object
    add_parameter_slope: object
    dim: int
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    stages: int
    vectors: int
    ou: bool = False
    several: bool = False


def direction_lanes(direction):
    """The noise direction over a chunk's lanes, ``G[:, j] = d a / d P[k]`` for ``j < m``.

    Parameters
    ----------
    direction : numba dispatcher
        The per-lane ``direction(t, tt, q, P, X, G, j, k)`` (``inline="always"``).

    Returns
    -------
    numba dispatcher
        ``directions(t, tt, q, P, X, G, m, k)``, inlined into its caller.
    """

    @njit(inline="always")
    def directions(t, tt, q, P, X, G, m, k):  # numpydoc ignore=GL08
        for j in range(m):
            direction(t, tt, q, P, X, G, j, k)

    return directions


@njit(inline="always")
def stage_point(Y, X, K, A, s, h, dim, m):
    """``Y = X + h sum_{l < s} A[s, l] K[l]``: the point of RK stage ``s`` (state or tangent).

    Parameters
    ----------
    Y : ndarray (dim, lanes)
        Output.
    X : ndarray (dim, lanes)
        The step's start.
    K : ndarray (stages, dim, lanes)
        The stage slopes so far.
    A : ndarray (stages, stages)
        The tableau.
    s : int
        The stage.
    h : float
        The step.
    dim, m : int
        Rows and lanes in use.
    """
    for k in range(dim):
        for j in range(m):
            Y[k, j] = X[k, j]
        for l in range(s):
            cf = h * A[s, l]
            if cf != 0.0:
                for j in range(m):
                    Y[k, j] += cf * K[l, k, j]


@njit(inline="always")
def rk_combine(X, K, B, S, h, dim, m):
    """``X += h sum_l B[l] K[l]``: the RK step from the stage slopes.

    Parameters
    ----------
    X : ndarray (dim, lanes)
        The state, updated.
    K : ndarray (stages, dim, lanes)
    B : ndarray (stages,)
        The weights.
    S : int
        Stages.
    h : float
    dim, m : int
        Rows and lanes in use.
    """
    for k in range(dim):
        for l in range(S):
            cf = h * B[l]
            if cf != 0.0:
                for j in range(m):
                    X[k, j] += cf * K[l, k, j]


@njit(inline="always")
def diffusion_step(X, K0, G, sdW, G2, mil, h, dim, m, milstein):
    """``X += h K0 + G s dW`` (Euler-Maruyama), ``+ G2 s^2 (dW^2 - ITO h) / 2`` with ``milstein``.

    Parameters
    ----------
    X : ndarray (dim, lanes)
        The state (or a tangent vector), updated.
    K0 : ndarray (dim, lanes)
        The drift (or its linearisation) at the step's start.
    G, G2 : ndarray (dim, lanes)
        The diffusion ``g`` and ``g' g`` (or their linearisations).
    sdW, mil : ndarray (lanes,)
        The weights ``s dW`` and ``s^2 (dW^2 - ITO h) / 2``.
    h : float
    dim, m : int
        Rows and lanes in use.
    milstein : bool
        Add the Milstein term.
    """
    for k in range(dim):
        if milstein:
            for j in range(m):
                X[k, j] += h * K0[k, j] + G[k, j] * sdW[j] + G2[k, j] * mil[j]
        else:
            for j in range(m):
                X[k, j] += h * K0[k, j] + G[k, j] * sdW[j]


@njit(inline="always")
def _zero(A, dim, m):
    """``A[:dim, :m] = 0``."""
    for k in range(dim):
        for j in range(m):
            A[k, j] = 0.0


@njit(inline="always")
def _column(G, GM, c):
    """The direction of white column ``c``: ``G`` for column 0, ``GM[c - 1]`` for the others."""
    return G if c == 0 else GM[c - 1]


def _more_columns(parts, milstein: bool):
    """The increments of white columns ``1 ...`` at ``(t, X)``, for Euler-Maruyama, Milstein and the
    ``srk`` substep: ``XE = sum_{c >= 1} g_c dW_c`` (``+ 1/2 sum_{(c, d) != (0, 0)} L^c g_d (dW_c dW_d -
    ITO h delta_cd)`` with ``milstein``), ``VE[i]`` its linearisation along ``V[i]`` (the curvature of
    ``g`` dropped, as for column 0). Inlined: only the kernels composed for several columns (``several``)
    have it, and there it vectorises over the lanes as column 0 does (called, it ran 2-3 times slower)."""
    directions, direction_jvp, DIM = parts.directions, parts.direction_jvp, parts.dim

    @njit(inline="always")
    def add_levy(t, tt, q, Pc, X, along, GG, out, sdW, mil, c, d, m, row):
        """``out += (d g_d / dx) along`` weighted by the iterated integral of columns ``c``, ``d``: ``mil[c]``
        on the diagonal, ``dW_c dW_d / 2`` off it (the commutative form); ``GG`` the work array."""
        for j in range(m):
            direction_jvp(t, tt, q, Pc, X, along, GG, j, row)
        for k in range(DIM):
            for j in range(m):
                w = mil[c, j] if c == d else 0.5 * sdW[c, j] * sdW[d, j]
                out[k, j] += GG[k, j] * w

    @njit(inline="always")
    def more_columns(t, tt, q, m, nv, Pc, X, V, work, draws, w_rows):  # numpydoc ignore=GL08
        K, Y, W, VK, GV, GG, G, G2, Jb, GM, GYM, XE, VE = work
        sdW, mil = draws[0], draws[1]
        nw = w_rows.shape[0]
        for c in range(1, nw):
            directions(t, tt, q, Pc, X, GM[c - 1], m, w_rows[c])
        _zero(XE, DIM, m)
        for c in range(1, nw):
            Gc = GM[c - 1]
            for k in range(DIM):
                for j in range(m):
                    XE[k, j] += Gc[k, j] * sdW[c, j]
        if milstein:  # (d g_d / dx) g_c, weighted by the iterated integral's commutative form
            for c in range(nw):
                for d in range(nw):
                    if c + d > 0:
                        add_levy(t, tt, q, Pc, X, _column(G, GM, c), GG, XE, sdW, mil, c, d, m, w_rows[d])
        for i in range(nv):
            VEi = VE[i]
            _zero(VEi, DIM, m)
            for c in range(nw):
                for j in range(m):  # Y: (d g_c / dx) V[i]
                    direction_jvp(t, tt, q, Pc, X, V[i], Y, j, w_rows[c])
                if c > 0:
                    for k in range(DIM):
                        for j in range(m):
                            VEi[k, j] += Y[k, j] * sdW[c, j]
                if milstein:
                    for d in range(nw):
                        if c + d > 0:
                            add_levy(t, tt, q, Pc, X, Y, GG, VEi, sdW, mil, c, d, m, w_rows[d])

    return more_columns


@njit(inline="always")
def add_more(X, V, XE, VE, nv, dim, m):
    """``X += XE``, ``V[i] += VE[i]``: the increments of the white columns after the first.

    Parameters
    ----------
    X : ndarray (dim, lanes)
    V : ndarray (vectors, dim, lanes)
    XE : ndarray (dim, lanes)
    VE : ndarray (vectors, dim, lanes)
    nv : int
        Tangent vectors active.
    dim, m : int
        Rows and lanes in use.
    """
    for k in range(dim):
        for j in range(m):
            X[k, j] += XE[k, j]
    for i in range(nv):
        for k in range(dim):
            for j in range(m):
                V[i, k, j] += VE[i, k, j]


def _euler_maruyama_or_milstein(parts, milstein: bool):
    """``X += h a + sum_c g_c s_c dW_c`` (``+`` the commutative Milstein terms); the tangents by the same
    linearised update (Milstein's term linearised as ``g'(g' v)``, the curvature of ``g`` dropped)."""
    directions, direction_jvp, DIM = parts.directions, parts.direction_jvp, parts.dim
    more_columns, SEVERAL = _more_columns(parts, milstein), parts.several

    @njit(inline="always")
    def step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows):  # numpydoc ignore=GL08
        K, Y, W, VK, GV, GG, G, G2, Jb, GM, GYM, XE, VE = work
        sdW, mil = draws[0], draws[1]
        w_rows = rows[0]
        K0, sdW0, mil0, row0 = K[0], sdW[0], mil[0], w_rows[0]
        directions(t, tt, q, Pc, X, G, m, row0)
        if milstein:
            for j in range(m):
                direction_jvp(t, tt, q, Pc, X, G, G2, j, row0)
        for i in range(nv):  # the direction's derivative along each tangent vector, at the old X
            Vi = V[i]
            GVi = GV[i]
            for j in range(m):
                direction_jvp(t, tt, q, Pc, X, Vi, GVi, j, row0)
        if SEVERAL and w_rows.shape[0] > 1:  # the other columns, at the old X and V
            more_columns(t, tt, q, m, nv, Pc, X, V, work, draws, w_rows)
        for i in range(nv):
            Vi = V[i]
            GVi = GV[i]
            VK0i = VK[0, i]
            if milstein:
                for j in range(m):
                    direction_jvp(t, tt, q, Pc, X, GVi, GG, j, row0)
            diffusion_step(Vi, VK0i, GVi, sdW0, GG, mil0, h, DIM, m, milstein)
        diffusion_step(X, K0, G, sdW0, G2, mil0, h, DIM, m, milstein)
        if SEVERAL and w_rows.shape[0] > 1:
            add_more(X, V, XE, VE, nv, DIM, m)

    return step


def euler_maruyama(parts):
    """Euler-Maruyama: ``X += h a(t, X) + sum_c g_c(t, X) s_c dW_c``.

    Parameters and returns as :func:`step_function`.
    """
    return _euler_maruyama_or_milstein(parts, False)


def milstein(parts):
    """Milstein: Euler-Maruyama ``+ 1/2 sum_{c,d} (dg_d/dx g_c)(t, X) (dW_c dW_d - ITO h delta_cd)``.

    Parameters and returns as :func:`step_function`.
    """
    return _euler_maruyama_or_milstein(parts, True)


def _heun_more_columns(parts):
    """Stochastic Heun's increments of white columns ``1 ...``: the predictor's ``XE = sum g_c(X) dW_c`` and
    ``VE[i]`` along ``V[i]`` at ``(t, X)`` (``predict``), then the corrector's ``XE = 1/2 sum (g_c(X) +
    g_c(Y)) dW_c`` and ``VE[i] = 1/2 (VE[i] + sum (dg_c/dx)(Y) W[i] dW_c)`` at ``(t1, Y)`` (``correct``)."""
    directions, direction_jvp, DIM = parts.directions, parts.direction_jvp, parts.dim

    @njit(inline="always")  # inlined, as more_columns
    def predict(t, tt, q, m, nv, Pc, X, V, work, draws, w_rows):  # numpydoc ignore=GL08
        K, Y, W, VK, GV, GG, G, G2, Jb, GM, GYM, XE, VE = work
        sdW = draws[0]
        nw = w_rows.shape[0]
        _zero(XE, DIM, m)
        for c in range(1, nw):
            Gc = GM[c - 1]
            directions(t, tt, q, Pc, X, Gc, m, w_rows[c])
            for k in range(DIM):
                for j in range(m):
                    XE[k, j] += Gc[k, j] * sdW[c, j]
        for i in range(nv):
            VEi = VE[i]
            _zero(VEi, DIM, m)
            for c in range(1, nw):
                for j in range(m):
                    direction_jvp(t, tt, q, Pc, X, V[i], GG, j, w_rows[c])
                for k in range(DIM):
                    for j in range(m):
                        VEi[k, j] += GG[k, j] * sdW[c, j]

    @njit(inline="always")
    def correct(t1, tt1, q, m, nv, Pc, Y, W, work, draws, w_rows):  # numpydoc ignore=GL08
        K, Yw, Ww, VK, GV, GG, G, G2, Jb, GM, GYM, XE, VE = work
        sdW = draws[0]
        nw = w_rows.shape[0]
        _zero(XE, DIM, m)
        for c in range(1, nw):
            Gc, GYc = GM[c - 1], GYM[c - 1]
            directions(t1, tt1, q, Pc, Y, GYc, m, w_rows[c])
            for k in range(DIM):
                for j in range(m):
                    XE[k, j] += 0.5 * (Gc[k, j] + GYc[k, j]) * sdW[c, j]
        for i in range(nv):
            VEi = VE[i]
            for c in range(1, nw):
                for j in range(m):
                    direction_jvp(t1, tt1, q, Pc, Y, W[i], GG, j, w_rows[c])
                for k in range(DIM):
                    for j in range(m):
                        VEi[k, j] += GG[k, j] * sdW[c, j]
            for k in range(DIM):
                for j in range(m):
                    VEi[k, j] *= 0.5

    return predict, correct


def stochastic_heun(parts):
    """Stochastic Heun (Stratonovich): the trapezoidal predictor-corrector
    ``Y = X + h a + sum_c g_c s_c dW_c``, ``X += h (a(X) + a(Y)) / 2 + sum_c (g_c(X) + g_c(Y)) s_c dW_c / 2``,
    tangents linearised. Any noise structure (strong order 1 for commutative noise, 1/2 otherwise).

    Parameters and returns as :func:`step_function`.
    """
    drift, tangent, directions, direction_jvp = parts.drift, parts.tangent, parts.directions, parts.direction_jvp
    time_terms, DIM = parts.time_terms, parts.dim
    predict, correct = _heun_more_columns(parts)
    SEVERAL = parts.several

    @njit(inline="always")
    def step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows):  # numpydoc ignore=GL08
        K, Y, W, VK, GV, GG, G, G2, Jb, GM, GYM, XE, VE = work
        sdW = draws[0]
        w_rows = rows[0]
        K0, sdW0, row0 = K[0], sdW[0], w_rows[0]
        directions(t, tt, q, Pc, X, G, m, row0)
        for i in range(nv):  # the direction's derivative along each tangent vector, at the old X
            Vi = V[i]
            GVi = GV[i]
            for j in range(m):
                direction_jvp(t, tt, q, Pc, X, Vi, GVi, j, row0)
        if SEVERAL and w_rows.shape[0] > 1:
            predict(t, tt, q, m, nv, Pc, X, V, work, draws, w_rows)
        for k in range(DIM):
            for j in range(m):
                Y[k, j] = X[k, j] + h * K0[k, j] + G[k, j] * sdW0[j]
        if SEVERAL and w_rows.shape[0] > 1:
            for k in range(DIM):
                for j in range(m):
                    Y[k, j] += XE[k, j]
        t1 = t + h
        tt1 = time_terms(t1, q)
        K1 = K[1]
        for j in range(m):
            drift(t1, tt1, q, Pc, Y, K1, j)
        directions(t1, tt1, q, Pc, Y, G2, m, row0)
        for i in range(nv):  # linearised predictor and corrector
            Vi = V[i]
            Wi = W[i]
            GVi = GV[i]
            VK0i = VK[0, i]
            VK1i = VK[1, i]
            for k in range(DIM):
                for j in range(m):
                    Wi[k, j] = Vi[k, j] + h * VK0i[k, j] + GVi[k, j] * sdW0[j]
            if SEVERAL and w_rows.shape[0] > 1:
                VEi = VE[i]
                for k in range(DIM):
                    for j in range(m):
                        Wi[k, j] += VEi[k, j]
            for j in range(m):
                tangent(t1, tt1, q, Pc, Y, Wi, VK1i, j, Jb)
            for j in range(m):
                direction_jvp(t1, tt1, q, Pc, Y, Wi, GG, j, row0)
            for k in range(DIM):
                for j in range(m):
                    GVi[k, j] += GG[k, j]
        if SEVERAL and w_rows.shape[0] > 1:
            correct(t1, tt1, q, m, nv, Pc, Y, W, work, draws, w_rows)
        for k in range(DIM):
            for j in range(m):
                X[k, j] += 0.5 * h * (K0[k, j] + K1[k, j]) + 0.5 * (G[k, j] + G2[k, j]) * sdW0[j]
        for i in range(nv):
            Vi = V[i]
            GVi = GV[i]
            VK0i = VK[0, i]
            VK1i = VK[1, i]
            for k in range(DIM):
                for j in range(m):
                    Vi[k, j] += 0.5 * h * (VK0i[k, j] + VK1i[k, j]) + 0.5 * GVi[k, j] * sdW0[j]
        if SEVERAL and w_rows.shape[0] > 1:
            add_more(X, V, XE, VE, nv, DIM, m)

    return step


def runge_kutta(parts):
    """The explicit Runge-Kutta step of the tableau (the ODE readings), the tangents by the same stages;
    the OU parameters (``draws``) move linearly from ``eta`` to ``eta_next`` through the stages.

    Parameters and returns as :func:`step_function`.
    """
    drift, tangent, time_terms = parts.drift, parts.tangent, parts.time_terms
    add_parameter_slope, DIM = parts.add_parameter_slope, parts.dim
    A, B, C, S, NV, OU = parts.A, parts.B, parts.C, parts.stages, parts.vectors, parts.ou

    @njit(inline="always")
    def step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows):  # numpydoc ignore=GL08
        K, Y, W, VK, GV, GG, G, G2, Jb, GM, GYM, XE, VE = work
        eta, eta_next, obase, ou_rows = draws[2], draws[3], draws[4], draws[5]
        tg_force = rows[1]
        for s in range(1, S):
            stage_point(Y, X, K, A, s, h, DIM, m)
            ts = t + C[s] * h
            tts = time_terms(ts, q)
            for r in range(ou_rows.shape[0] if OU else 0):  # the OU values, linear inside the step
                row = ou_rows[r]
                for j in range(m):
                    Pc[row, j] = obase[r, j] + eta[r, j] + C[s] * (eta_next[r, j] - eta[r, j])
            for i in range(nv):  # the same stage for the variational equation dv/dt = J v
                stage_point(W[i], V[i], VK[:, i], A, s, h, DIM, m)
            Ks = K[s]
            if nv == 1:  # one pass: the state's and the tangent's slope share their loads
                W0 = W[0]
                O0 = VK[s, 0]
                for j in range(m):
                    drift(ts, tts, q, Pc, Y, Ks, j)
                    tangent(ts, tts, q, Pc, Y, W0, O0, j, Jb)
            else:
                for j in range(m):
                    drift(ts, tts, q, Pc, Y, Ks, j)
                for i in range(nv):
                    Wi = W[i]
                    Oi = VK[s, i]
                    for j in range(m):
                        tangent(ts, tts, q, Pc, Y, Wi, Oi, j, Jb)
            if nv > 0 and tg_force >= 0:
                add_parameter_slope(ts, tts, q, Pc, Y, G, VK[s, NV - 1], tg_force, m)
        rk_combine(X, K, B, S, h, DIM, m)
        for i in range(nv):
            rk_combine(V[i], VK[:, i], B, S, h, DIM, m)

    return step


def drift_rk_then_milstein(parts):
    """``srk``: the tableau's RK step for the drift, then a Milstein substep for the diffusion at the new
    point, ``X += sum_c g_c s_c dW_c +`` the commutative Milstein terms, linearised for the tangents.

    Parameters and returns as :func:`step_function`.
    """
    drift_step = runge_kutta(parts)
    more_columns, SEVERAL = _more_columns(parts, True), parts.several
    time_terms, directions, direction_jvp = parts.time_terms, parts.directions, parts.direction_jvp
    DIM = parts.dim

    @njit(inline="always")
    def step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows):  # numpydoc ignore=GL08
        drift_step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)
        K, Y, W, VK, GV, GG, G, G2, Jb, GM, GYM, XE, VE = work
        sdW, mil = draws[0], draws[1]
        w_rows = rows[0]
        sdW0, mil0, row0 = sdW[0], mil[0], w_rows[0]
        t1 = t + h
        tt1 = time_terms(t1, q)
        directions(t1, tt1, q, Pc, X, G, m, row0)
        for j in range(m):
            direction_jvp(t1, tt1, q, Pc, X, G, G2, j, row0)
        if SEVERAL and w_rows.shape[0] > 1:  # the other columns at the same point, before it moves
            more_columns(t1, tt1, q, m, nv, Pc, X, V, work, draws, w_rows)
        for i in range(nv):  # the substep linearised at the same point: g' v, g'(g' v)
            Vi = V[i]
            GVi = GV[i]
            for j in range(m):
                direction_jvp(t1, tt1, q, Pc, X, Vi, GVi, j, row0)
            for j in range(m):
                direction_jvp(t1, tt1, q, Pc, X, GVi, GG, j, row0)
            for k in range(DIM):
                for j in range(m):
                    Vi[k, j] += GVi[k, j] * sdW0[j] + GG[k, j] * mil0[j]
        for k in range(DIM):
            for j in range(m):
                X[k, j] += G[k, j] * sdW0[j] + G2[k, j] * mil0[j]
        if SEVERAL and w_rows.shape[0] > 1:
            add_more(X, V, XE, VE, nv, DIM, m)

    return step


#: scheme -> the builder of its step (``rk``: the ODE readings, the piecewise redraw and the OU parameter)
STEP_BUILDERS = {
    "rk": runge_kutta,
    "em": euler_maruyama,
    "milstein": milstein,
    "heun": stochastic_heun,
    "srk": drift_rk_then_milstein,
}


def step_function(scheme: str, parts):
    """The compiled step of ``scheme``.

    Parameters
    ----------
    scheme : str
        ``rk`` (no white noise) or the SDE scheme under white noise (``em``, ``milstein``, ``heun``, ``srk``).
    parts : StepParts
        The composition's functions, tableau, dimension and tangent count.

    Returns
    -------
    numba dispatcher
        ``step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)`` (module docstring), inlined into the kernel.

    Raises
    ------
    ValueError
        For a scheme without a builder in :data:`STEP_BUILDERS`.
    """
    if scheme not in STEP_BUILDERS:
        raise ValueError(f"no fixed-step scheme {scheme!r}; known: {sorted(STEP_BUILDERS)}")
    return STEP_BUILDERS[scheme](parts)
