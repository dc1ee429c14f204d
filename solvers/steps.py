"""One step of each fixed-step scheme, state and tangent vectors together, as a small compiled function.

The fixed-step kernel (:mod:`solvers.engine`) composes one of these per
kernel: :func:`step_function` picks the builder for the scheme and the noise
kind, and the builder closes over the system's functions. Every step has the
same signature,

``step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)``

* ``t, tt, q, h``: the step's start, its time terms, the constants, the step;
* ``m`` lanes (paths) of the chunk, ``nv`` tangent vectors active;
* ``Pc`` (n_params, lanes) the parameters, ``X`` (dim, lanes) the state,
  ``V`` (vectors, dim, lanes) the tangent vectors, updated in place;
* ``work = (K, Y, W, VK, GV, GG, G, G2, Jb)``: the stage slopes ``K`` (stages, dim, lanes)
  with the drift at ``(t, X)`` already in ``K[0]`` and the tangent slopes in ``VK[0]``, the
  stage point ``Y``, the tangents' stage points ``W``, their diffusion terms ``GV``, and
  scratch (``GG``, ``G``, ``G2`` (dim, lanes), the Jacobian ``Jb``);
* ``draws = (sdW, mil, eta, eta_next, nbase)``: this step's diffusion weights
  ``s dW`` and ``s^2 (dW^2 - ITO h) / 2`` (white noise), the OU values at both ends of
  the step and the parameter's base value (OU);
* ``rows = (nz_param, tg_force)``: the perturbed parameter row and the parameter
  column of a variational recorder (``-1``: none).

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
    direction: object
    direction_jvp: object
    time_terms: object
    add_parameter_slope: object
    dim: int
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    stages: int
    vectors: int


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


def _euler_maruyama_or_milstein(parts, milstein: bool):
    """``X += h a + g s dW`` (``+ g' g s^2 (dW^2 - ITO h) / 2`` for Milstein); the tangents by the same
    linearised update (Milstein's term linearised as ``g'(g' v)``, the curvature of ``g`` dropped)."""
    direction, direction_jvp, DIM = parts.direction, parts.direction_jvp, parts.dim

    @njit(inline="always")
    def step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows):  # numpydoc ignore=GL08
        K, Y, W, VK, GV, GG, G, G2, Jb = work
        sdW, mil, eta, eta_next, nbase = draws
        nz_param, tg_force = rows
        K0 = K[0]
        for j in range(m):
            direction(t, tt, q, Pc, X, G, j, nz_param)
        if milstein:
            for j in range(m):
                direction_jvp(t, tt, q, Pc, X, G, G2, j, nz_param)
        for i in range(nv):  # the direction's derivative along each tangent vector, at the old X
            Vi = V[i]
            GVi = GV[i]
            for j in range(m):
                direction_jvp(t, tt, q, Pc, X, Vi, GVi, j, nz_param)
        for i in range(nv):
            Vi = V[i]
            GVi = GV[i]
            VK0i = VK[0, i]
            if milstein:
                for j in range(m):
                    direction_jvp(t, tt, q, Pc, X, GVi, GG, j, nz_param)
            diffusion_step(Vi, VK0i, GVi, sdW, GG, mil, h, DIM, m, milstein)
        diffusion_step(X, K0, G, sdW, G2, mil, h, DIM, m, milstein)

    return step


def euler_maruyama(parts):
    """Euler-Maruyama: ``X += h a(t, X) + g(t, X) s dW``.

    Parameters
    ----------
    parts : StepParts
        The composition's functions, tableau, dimension and tangent count.

    Returns
    -------
    numba dispatcher
        ``step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)`` (module docstring), inlined into the kernel.
    """
    return _euler_maruyama_or_milstein(parts, False)


def milstein(parts):
    """Milstein: Euler-Maruyama ``+ (dg/dx g)(t, X) s^2 (dW^2 - ITO h) / 2``.

    Parameters
    ----------
    parts : StepParts
        The composition's functions, tableau, dimension and tangent count.

    Returns
    -------
    numba dispatcher
        ``step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)`` (module docstring), inlined into the kernel.
    """
    return _euler_maruyama_or_milstein(parts, True)


def stochastic_heun(parts):
    """Stochastic Heun (Stratonovich): the trapezoidal predictor-corrector
    ``Y = X + h a + g s dW``, ``X += h (a(X) + a(Y)) / 2 + (g(X) + g(Y)) s dW / 2``, tangents linearised.

    Parameters
    ----------
    parts : StepParts
        The composition's functions, tableau, dimension and tangent count.

    Returns
    -------
    numba dispatcher
        ``step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)`` (module docstring), inlined into the kernel.
    """
    drift, tangent, direction, direction_jvp = parts.drift, parts.tangent, parts.direction, parts.direction_jvp
    time_terms, DIM = parts.time_terms, parts.dim

    @njit(inline="always")
    def step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows):  # numpydoc ignore=GL08
        K, Y, W, VK, GV, GG, G, G2, Jb = work
        sdW, mil, eta, eta_next, nbase = draws
        nz_param, tg_force = rows
        K0 = K[0]
        for j in range(m):
            direction(t, tt, q, Pc, X, G, j, nz_param)
        for i in range(nv):  # the direction's derivative along each tangent vector, at the old X
            Vi = V[i]
            GVi = GV[i]
            for j in range(m):
                direction_jvp(t, tt, q, Pc, X, Vi, GVi, j, nz_param)
        for k in range(DIM):
            for j in range(m):
                Y[k, j] = X[k, j] + h * K0[k, j] + G[k, j] * sdW[j]
        t1 = t + h
        tt1 = time_terms(t1, q)
        K1 = K[1]
        for j in range(m):
            drift(t1, tt1, q, Pc, Y, K1, j)
            direction(t1, tt1, q, Pc, Y, G2, j, nz_param)
        for i in range(nv):  # linearised predictor and corrector
            Vi = V[i]
            Wi = W[i]
            GVi = GV[i]
            VK0i = VK[0, i]
            VK1i = VK[1, i]
            for k in range(DIM):
                for j in range(m):
                    Wi[k, j] = Vi[k, j] + h * VK0i[k, j] + GVi[k, j] * sdW[j]
            for j in range(m):
                tangent(t1, tt1, q, Pc, Y, Wi, VK1i, j, Jb)
            for j in range(m):
                direction_jvp(t1, tt1, q, Pc, Y, Wi, GG, j, nz_param)
            for k in range(DIM):
                for j in range(m):
                    GVi[k, j] += GG[k, j]
        for k in range(DIM):
            for j in range(m):
                X[k, j] += 0.5 * h * (K0[k, j] + K1[k, j]) + 0.5 * (G[k, j] + G2[k, j]) * sdW[j]
        for i in range(nv):
            Vi = V[i]
            GVi = GV[i]
            VK0i = VK[0, i]
            VK1i = VK[1, i]
            for k in range(DIM):
                for j in range(m):
                    Vi[k, j] += 0.5 * h * (VK0i[k, j] + VK1i[k, j]) + 0.5 * GVi[k, j] * sdW[j]

    return step


def runge_kutta(parts, ou: bool = False):
    """The explicit Runge-Kutta step of the tableau (the ODE readings), the tangents by the same stages.

    Parameters
    ----------
    parts : StepParts
        The composition's functions, tableau, dimension and tangent count.
    ou : bool
        The OU parameter moves linearly from ``eta`` to ``eta_next`` through the step's stages.

    Returns
    -------
    numba dispatcher
        ``step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)`` (module docstring), inlined into the kernel.
    """
    drift, tangent, time_terms = parts.drift, parts.tangent, parts.time_terms
    add_parameter_slope, DIM = parts.add_parameter_slope, parts.dim
    A, B, C, S, NV = parts.A, parts.B, parts.C, parts.stages, parts.vectors

    @njit(inline="always")
    def step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows):  # numpydoc ignore=GL08
        K, Y, W, VK, GV, GG, G, G2, Jb = work
        sdW, mil, eta, eta_next, nbase = draws
        nz_param, tg_force = rows
        for s in range(1, S):
            stage_point(Y, X, K, A, s, h, DIM, m)
            ts = t + C[s] * h
            tts = time_terms(ts, q)
            if ou:  # the OU value interpolated linearly inside the step
                for j in range(m):
                    Pc[nz_param, j] = nbase[j] + eta[j] + C[s] * (eta_next[j] - eta[j])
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
        if ou:
            for j in range(m):
                eta[j] = eta_next[j]
                Pc[nz_param, j] = nbase[j] + eta[j]

    return step


def runge_kutta_ou(parts):
    """:func:`runge_kutta` with an exactly sampled OU parameter.

    Parameters
    ----------
    parts : StepParts
        The composition's functions, tableau, dimension and tangent count.

    Returns
    -------
    numba dispatcher
        ``step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)`` (module docstring), inlined into the kernel.
    """
    return runge_kutta(parts, ou=True)


def drift_rk_then_milstein(parts):
    """``srk``: the tableau's RK step for the drift, then a Milstein substep for the diffusion at the new
    point, ``X += g s dW + g' g s^2 (dW^2 - ITO h) / 2``, linearised for the tangents (``g' v``, ``g'(g' v)``).

    Parameters
    ----------
    parts : StepParts
        The composition's functions, tableau, dimension and tangent count.

    Returns
    -------
    numba dispatcher
        ``step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)`` (module docstring), inlined into the kernel.
    """
    drift_step = runge_kutta(parts)
    time_terms, direction, direction_jvp, DIM = parts.time_terms, parts.direction, parts.direction_jvp, parts.dim

    @njit(inline="always")
    def step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows):  # numpydoc ignore=GL08
        drift_step(t, tt, q, h, m, nv, Pc, X, V, work, draws, rows)
        K, Y, W, VK, GV, GG, G, G2, Jb = work
        sdW, mil = draws[0], draws[1]
        nz_param = rows[0]
        t1 = t + h
        tt1 = time_terms(t1, q)
        for j in range(m):
            direction(t1, tt1, q, Pc, X, G, j, nz_param)
        for j in range(m):
            direction_jvp(t1, tt1, q, Pc, X, G, G2, j, nz_param)
        for i in range(nv):  # the substep linearised at the same point: g' v, g'(g' v)
            Vi = V[i]
            GVi = GV[i]
            for j in range(m):
                direction_jvp(t1, tt1, q, Pc, X, Vi, GVi, j, nz_param)
            for j in range(m):
                direction_jvp(t1, tt1, q, Pc, X, GVi, GG, j, nz_param)
            for k in range(DIM):
                for j in range(m):
                    Vi[k, j] += GVi[k, j] * sdW[j] + GG[k, j] * mil[j]
        for k in range(DIM):
            for j in range(m):
                X[k, j] += G[k, j] * sdW[j] + G2[k, j] * mil[j]

    return step


#: (noise kind, scheme) -> the builder of its step; the ODE readings and the piecewise redraw use ``rk``
STEP_BUILDERS = {
    ("none", "rk"): runge_kutta,
    ("ou", "rk"): runge_kutta_ou,
    ("white", "em"): euler_maruyama,
    ("white", "milstein"): milstein,
    ("white", "heun"): stochastic_heun,
    ("white", "srk"): drift_rk_then_milstein,
}


def step_function(noise_kind: str, scheme: str, parts):
    """The compiled step of ``scheme`` under ``noise_kind``.

    Parameters
    ----------
    noise_kind : {"none", "ou", "white"}
    scheme : str
        The SDE scheme under white noise (``em``, ``milstein``, ``heun``, ``srk``); otherwise ignored.
    parts : StepParts
        The composition's functions, tableau, dimension and tangent count.

    Returns
    -------
    numba dispatcher
        The step (module docstring).

    Raises
    ------
    ValueError
        For a pair without a builder in :data:`STEP_BUILDERS`.
    """
    key = (noise_kind, scheme if noise_kind == "white" else "rk")
    if key not in STEP_BUILDERS:
        raise ValueError(f"no fixed-step scheme {scheme!r} for {noise_kind} noise; known: {sorted(STEP_BUILDERS)}")
    return STEP_BUILDERS[key](parts)
