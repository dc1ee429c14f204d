r"""The gear models, each written once as compiled drift and Jacobian (README, "The model").

Helical 6-DOF pair, state ``x = [x1..x10] = [y1, y1', z1, z1', y2, y2', z2, z2', q, q']``
(``q`` the relative mesh displacement along the line of action), dimensionless::

    x2'  = -2 z11 x2 - 2 z15 x10       - k11 x1 - k15(t)      f(x9) - Fb1
    x4'  = -2 z22 x4 - 2 z25 tanB x10  - k22 x3 - k25(t) tanB f(x9)
    x6'  = -2 z33 x6 + 2 z35 x10       - k33 x5 + k35(t)      f(x9) + Fb2
    x8'  = -2 z44 x8 + 2 z45 tanB x10  - k44 x7 - k45(t) tanB f(x9)
    x10' = x2' - x6' - 2 z55 x10 - k55(t) f(x9) + FT + Fe w^2 sin(w t + phi_h)

with ``k55(t) = 1 - eps cos(w t)``, ``k15 = k25 = rp k55``, ``k35 = k45 = rg k55``
(``rp, rg`` the inferred coupling ratios) and the backlash dead zone ``f``.

Spur 1-DOF form, state ``[q, q']``::

    q'' + 2 z55 q' + k55(t) f(q) = FT + Fe w^2 sin(w t + phi_h).

Per-path parameters (may differ between paths): ``eps, FT, Fe, z55, b`` — the swept
amplitude and the quantities a noise model may perturb (the backlash ``b`` among them). Everything else is a
constant shared by the paths of one call.

Phase forms (a random mesh frequency): the mesh phase ``theta`` is one state more (last), with
``theta' = w`` (a per-path parameter ``w``, row 5, that a noise model perturbs: ``theta' = w + s xi`` is
random phase modulation), and ``cos(theta)``, ``sin(theta + phi_h)`` take the place of ``cos(w t)``,
``sin(w t + phi_h)``; the error's amplitude ``Fe w^2`` keeps the nominal ``w``. Their Jacobian has the phase
column ``d a / d theta`` and a zero phase row, so the phase direction is neutral (a zero Lyapunov exponent,
left out of the analyses' tangent vectors). Without noise a phase form is the time-forced model with
``theta = w t``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from solvers import System
from solvers.system import COLUMN_FUNCTIONS
from solvers.trig import sincos

from .params import GearParams

# per-path parameter rows
P_EPS, P_FT, P_FE, P_Z55, P_B = 0, 1, 2, 3, 4
PARAM_NAMES = ("eps", "FT", "Fe", "z55", "b")

# helical constants
(
    H_W,
    H_PHI,
    H_FB1,
    H_FB2,
    H_Z11,
    H_Z22,
    H_Z33,
    H_Z44,
    H_Z15,
    H_Z25,
    H_Z35,
    H_Z45,
    H_K11,
    H_K22,
    H_K33,
    H_K44,
    H_RP,
    H_RG,
    H_TANB,
) = range(19)
HELICAL_CONSTANTS = (
    "w",
    "phi_h",
    "Fb1",
    "Fb2",
    "z11",
    "z22",
    "z33",
    "z44",
    "z15",
    "z25",
    "z35",
    "z45",
    "k11",
    "k22",
    "k33",
    "k44",
    "coupling_pinion",
    "coupling_gear",
    "tan_beta",
)
S_W, S_PHI = 0, 1
SPUR_CONSTANTS = ("w", "phi_h")
# the phase forms' constants: the time-forced model's, then cos(phi_h) and sin(phi_h)
PHASE_TRIG = ("cos_phi_h", "sin_phi_h")
H_COS_PHI, S_COS_PHI = len(HELICAL_CONSTANTS), len(SPUR_CONSTANTS)


@njit(inline="always")
def backlash(u, b):
    """Dead zone: ``u - b`` for ``u > b``, 0 for ``|u| <= b``, ``u + b`` for ``u < -b`` (branch-free).

    Parameters
    ----------
    u : float
        The mesh displacement.
    b : float
        Half the backlash.

    Returns
    -------
    float
    """
    return max(u - b, 0.0) + min(u + b, 0.0)


@njit(inline="always")
def backlash_slope(u, b):
    """``df/du`` of :func:`backlash`: 1 outside the backlash band, 0 inside (0 on the edges).

    Parameters
    ----------
    u : float
    b : float

    Returns
    -------
    float
    """
    return 1.0 if abs(u) > b else 0.0


@njit(inline="always")
def backlash_offset_slope(u, b):
    """``df/db`` of :func:`backlash`: -1 above the backlash band, +1 below it, 0 inside (0 on the edges).

    Its derivative along ``u`` is zero away from the edges: a noise on ``b`` adds no Milstein term.

    Parameters
    ----------
    u : float
    b : float

    Returns
    -------
    float
    """
    return (-1.0 if u > b else 0.0) + (1.0 if u < -b else 0.0)


@njit(inline="always")
def mesh_time_terms(t, q):
    """The time terms of both models: ``(cos(w t), sin(w t + phi_h))``.

    Parameters
    ----------
    t : float
    q : tuple of float
        The constants; ``w = q[0]``, ``phi_h = q[1]``.

    Returns
    -------
    tuple of 2 float
    """
    return (math.cos(q[0] * t), math.sin(q[0] * t + q[1]))


@njit(inline="always")
def helical_drift(t, tt, q, P, X, D, j):
    """The helical pair's drift (module docstring) of lane ``j`` into ``D[:, j]``.

    Parameters
    ----------
    t : float
        Time.
    tt : tuple of float
        The time terms ``(cos(w t), sin(w t + phi_h))`` (:func:`mesh_time_terms`).
    q : tuple of float
        The system's constants.
    P : ndarray (5, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b``.
    X : ndarray (dim, lanes)
        States.
    D : ndarray (10, lanes)
        Output.
    j : int
        The lane (path) written.
    """
    cwt = tt[0]
    swt = tt[1]
    w = q[H_W]
    tb = q[H_TANB]
    rp = q[H_RP]
    rg = q[H_RG]
    x1 = X[0, j]
    x2 = X[1, j]
    x3 = X[2, j]
    x4 = X[3, j]
    x5 = X[4, j]
    x6 = X[5, j]
    x7 = X[6, j]
    x8 = X[7, j]
    x9 = X[8, j]
    x10 = X[9, j]
    k55 = 1.0 - P[P_EPS, j] * cwt
    kf = k55 * backlash(x9, P[P_B, j])
    a2 = -2.0 * q[H_Z11] * x2 - 2.0 * q[H_Z15] * x10 - q[H_K11] * x1 - rp * kf - q[H_FB1]
    a4 = -2.0 * q[H_Z22] * x4 - 2.0 * q[H_Z25] * tb * x10 - q[H_K22] * x3 - rp * tb * kf
    a6 = -2.0 * q[H_Z33] * x6 + 2.0 * q[H_Z35] * x10 - q[H_K33] * x5 + rg * kf + q[H_FB2]
    a8 = -2.0 * q[H_Z44] * x8 + 2.0 * q[H_Z45] * tb * x10 - q[H_K44] * x7 - rg * tb * kf
    D[0, j] = x2
    D[1, j] = a2
    D[2, j] = x4
    D[3, j] = a4
    D[4, j] = x6
    D[5, j] = a6
    D[6, j] = x8
    D[7, j] = a8
    D[8, j] = x10
    D[9, j] = a2 - a6 - 2.0 * P[P_Z55, j] * x10 - kf + P[P_FT, j] + P[P_FE, j] * w * w * swt


@njit(inline="always")
def helical_jacobian(t, tt, q, P, X, J, j):
    """The helical pair's Jacobian ``d a / d x`` of lane ``j`` into ``J[:, :, j]``.

    Parameters
    ----------
    t : float
        Time.
    tt : tuple of float
        The time terms ``(cos(w t), sin(w t + phi_h))`` (:func:`mesh_time_terms`).
    q : tuple of float
        The system's constants.
    P : ndarray (5, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b``.
    X : ndarray (dim, lanes)
        States.
    J : ndarray (10, 10, lanes)
        Output.
    j : int
        The lane (path) written.
    """
    for r in range(10):
        for c in range(10):
            J[r, c, j] = 0.0
    tb = q[H_TANB]
    rp = q[H_RP]
    rg = q[H_RG]
    kd = (1.0 - P[P_EPS, j] * tt[0]) * backlash_slope(X[8, j], P[P_B, j])  # d(k55 f)/dx9
    for r in (0, 2, 4, 6, 8):
        J[r, r + 1, j] = 1.0
    J[1, 0, j] = -q[H_K11]
    J[1, 1, j] = -2.0 * q[H_Z11]
    J[1, 8, j] = -rp * kd
    J[1, 9, j] = -2.0 * q[H_Z15]
    J[3, 2, j] = -q[H_K22]
    J[3, 3, j] = -2.0 * q[H_Z22]
    J[3, 8, j] = -rp * tb * kd
    J[3, 9, j] = -2.0 * q[H_Z25] * tb
    J[5, 4, j] = -q[H_K33]
    J[5, 5, j] = -2.0 * q[H_Z33]
    J[5, 8, j] = rg * kd
    J[5, 9, j] = 2.0 * q[H_Z35]
    J[7, 6, j] = -q[H_K44]
    J[7, 7, j] = -2.0 * q[H_Z44]
    J[7, 8, j] = -rg * tb * kd
    J[7, 9, j] = 2.0 * q[H_Z45] * tb
    # x10' = x2' - x6' - 2 z55 x10 - k55 f + ...
    for c in range(10):
        J[9, c, j] = J[1, c, j] - J[5, c, j]
    J[9, 8, j] -= kd
    J[9, 9, j] -= 2.0 * P[P_Z55, j]


@njit(inline="always")
def helical_tangent(t, tt, q, P, X, V, out, j):
    """``out[:, j] = J(t, X[:, j]) V[:, j]``: the drift linearised along ``V`` (backlash slope 0 or 1).

    Parameters
    ----------
    t : float
        Time.
    tt : tuple of float
        The time terms ``(cos(w t), sin(w t + phi_h))`` (:func:`mesh_time_terms`).
    q : tuple of float
        The system's constants.
    P : ndarray (5, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b``.
    X : ndarray (dim, lanes)
        States.
    V : ndarray (dim, lanes)
        The vectors the derivative is taken along.
    out : ndarray (10, lanes)
        Output.
    j : int
        The lane (path) written.
    """
    tb = q[H_TANB]
    rp = q[H_RP]
    rg = q[H_RG]
    v10 = V[9, j]
    dkf = (1.0 - P[P_EPS, j] * tt[0]) * backlash_slope(X[8, j], P[P_B, j]) * V[8, j]
    b2 = -2.0 * q[H_Z11] * V[1, j] - 2.0 * q[H_Z15] * v10 - q[H_K11] * V[0, j] - rp * dkf
    b4 = -2.0 * q[H_Z22] * V[3, j] - 2.0 * q[H_Z25] * tb * v10 - q[H_K22] * V[2, j] - rp * tb * dkf
    b6 = -2.0 * q[H_Z33] * V[5, j] + 2.0 * q[H_Z35] * v10 - q[H_K33] * V[4, j] + rg * dkf
    b8 = -2.0 * q[H_Z44] * V[7, j] + 2.0 * q[H_Z45] * tb * v10 - q[H_K44] * V[6, j] - rg * tb * dkf
    out[0, j] = V[1, j]
    out[1, j] = b2
    out[2, j] = V[3, j]
    out[3, j] = b4
    out[4, j] = V[5, j]
    out[5, j] = b6
    out[6, j] = V[7, j]
    out[7, j] = b8
    out[8, j] = v10
    out[9, j] = b2 - b6 - 2.0 * P[P_Z55, j] * v10 - dkf


@njit(inline="always")
def helical_noise_direction(t, tt, q, P, X, G, j, k):
    """``G[:, j] = d a / d P[k]`` for the targets eps, FT, Fe, z55 (each enters the drift affinely) and b.

    Only the velocity rows can be non-zero; each row is written once (so the loop over j vectorises).

    Parameters
    ----------
    t : float
        Time.
    tt : tuple of float
        The time terms ``(cos(w t), sin(w t + phi_h))`` (:func:`mesh_time_terms`).
    q : tuple of float
        The system's constants.
    P : ndarray (5, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b``.
    X : ndarray (dim, lanes)
        States.
    G : ndarray (10, lanes)
        Output.
    j : int
        The lane (path) written.
    k : int
        The perturbed parameter row.
    """
    # every candidate is computed and the row selects (no branch: the loop over j stays vectorised)
    force = (k == P_EPS) or (k == P_B)  # the targets that act through the mesh force k55 f(x9)
    x9, b = X[8, j], P[P_B, j]
    dkf_eps = -tt[0] * backlash(x9, b)  # d(k55 f)/d eps
    dkf_b = (1.0 - P[P_EPS, j] * tt[0]) * backlash_offset_slope(x9, b)  # d(k55 f)/d b
    dkf = dkf_eps if k == P_EPS else dkf_b
    v10 = X[9, j]
    g2 = -q[H_RP] * dkf if force else 0.0
    g4 = -q[H_RP] * q[H_TANB] * dkf if force else 0.0
    g6 = q[H_RG] * dkf if force else 0.0
    g8 = -q[H_RG] * q[H_TANB] * dkf if force else 0.0
    g_other = 1.0 if k == P_FT else (q[H_W] * q[H_W] * tt[1] if k == P_FE else -2.0 * v10)  # FT, Fe, z55
    g10 = g2 - g6 - dkf if force else g_other
    _write_velocity_rows(G, j, g2, g4, g6, g8, g10)


@njit(inline="always")
def helical_noise_direction_jvp(t, tt, q, P, X, V, out, j, k):
    """``out[:, j] = (d/dx  d a / d P[k]) V[:, j]``.

    Parameters
    ----------
    t : float
        Time.
    tt : tuple of float
        The time terms ``(cos(w t), sin(w t + phi_h))`` (:func:`mesh_time_terms`).
    q : tuple of float
        The system's constants.
    P : ndarray (5, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b``.
    X : ndarray (dim, lanes)
        States.
    V : ndarray (dim, lanes)
        The vectors the derivative is taken along.
    out : ndarray (10, lanes)
        Output.
    j : int
        The lane (path) written.
    k : int
        The perturbed parameter row.
    """
    o2 = 0.0
    o4 = 0.0
    o6 = 0.0
    o8 = 0.0
    o10 = 0.0
    if k == P_EPS:
        d = -tt[0] * backlash_slope(X[8, j], P[P_B, j]) * V[8, j]
        o2 = -q[H_RP] * d
        o4 = -q[H_RP] * q[H_TANB] * d
        o6 = q[H_RG] * d
        o8 = -q[H_RG] * q[H_TANB] * d
        o10 = -q[H_RP] * d - q[H_RG] * d - d
    elif k == P_Z55:
        o10 = -2.0 * V[9, j]
    _write_velocity_rows(out, j, o2, o4, o6, o8, o10)


@njit(inline="always")
def _write_velocity_rows(G, j, g2, g4, g6, g8, g10):
    """Column ``j`` of a helical state-shaped array: zero displacements, the given velocities."""
    G[0, j] = 0.0
    G[1, j] = g2
    G[2, j] = 0.0
    G[3, j] = g4
    G[4, j] = 0.0
    G[5, j] = g6
    G[6, j] = 0.0
    G[7, j] = g8
    G[8, j] = 0.0
    G[9, j] = g10


@njit(inline="always")
def spur_noise_direction(t, tt, q, P, X, G, j, k):
    """The spur form's ``G[:, j] = d a / d P[k]``.

    Parameters
    ----------
    t : float
        Time.
    tt : tuple of float
        The time terms ``(cos(w t), sin(w t + phi_h))`` (:func:`mesh_time_terms`).
    q : tuple of float
        The system's constants.
    P : ndarray (5, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b``.
    X : ndarray (dim, lanes)
        States.
    G : ndarray (2, lanes)
        Output.
    j : int
        The lane (path) written.
    k : int
        The perturbed parameter row.
    """
    # every candidate is computed and the row selects (no branch: the loop over j stays vectorised)
    x, b = X[0, j], P[P_B, j]
    g_eps = tt[0] * backlash(x, b)
    g_b = -(1.0 - P[P_EPS, j] * tt[0]) * backlash_offset_slope(x, b)
    v = X[1, j]
    g_other = 1.0 if k == P_FT else (q[S_W] * q[S_W] * tt[1] if k == P_FE else -2.0 * v)  # FT, Fe, z55
    G[0, j] = 0.0
    G[1, j] = g_eps if k == P_EPS else (g_b if k == P_B else g_other)


@njit(inline="always")
def spur_noise_direction_jvp(t, tt, q, P, X, V, out, j, k):
    """The spur form's ``out[:, j] = (d/dx  d a / d P[k]) V[:, j]``.

    Parameters
    ----------
    t : float
        Time.
    tt : tuple of float
        The time terms ``(cos(w t), sin(w t + phi_h))`` (:func:`mesh_time_terms`).
    q : tuple of float
        The system's constants.
    P : ndarray (5, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b``.
    X : ndarray (dim, lanes)
        States.
    V : ndarray (dim, lanes)
        The vectors the derivative is taken along.
    out : ndarray (2, lanes)
        Output.
    j : int
        The lane (path) written.
    k : int
        The perturbed parameter row.
    """
    out[0, j] = 0.0
    out[1, j] = 0.0
    if k == P_EPS:
        out[1, j] = tt[0] * backlash_slope(X[0, j], P[P_B, j]) * V[0, j]
    elif k == P_Z55:
        out[1, j] = -2.0 * V[1, j]


@njit(inline="always")
def spur_drift(t, tt, q, P, X, D, j):
    """The spur form's drift of lane ``j`` into ``D[:, j]``.

    Parameters
    ----------
    t : float
        Time.
    tt : tuple of float
        The time terms ``(cos(w t), sin(w t + phi_h))`` (:func:`mesh_time_terms`).
    q : tuple of float
        The system's constants.
    P : ndarray (5, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b``.
    X : ndarray (dim, lanes)
        States.
    D : ndarray (2, lanes)
        Output.
    j : int
        The lane (path) written.
    """
    w = q[S_W]
    x = X[0, j]
    v = X[1, j]
    k55 = 1.0 - P[P_EPS, j] * tt[0]
    D[0, j] = v
    D[1, j] = -2.0 * P[P_Z55, j] * v - k55 * backlash(x, P[P_B, j]) + P[P_FT, j] + P[P_FE, j] * w * w * tt[1]


@njit(inline="always")
def spur_jacobian(t, tt, q, P, X, J, j):
    """The spur form's Jacobian of lane ``j`` into ``J[:, :, j]``.

    Parameters
    ----------
    t : float
        Time.
    tt : tuple of float
        The time terms ``(cos(w t), sin(w t + phi_h))`` (:func:`mesh_time_terms`).
    q : tuple of float
        The system's constants.
    P : ndarray (5, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b``.
    X : ndarray (dim, lanes)
        States.
    J : ndarray (2, 2, lanes)
        Output.
    j : int
        The lane (path) written.
    """
    J[0, 0, j] = 0.0
    J[0, 1, j] = 1.0
    J[1, 0, j] = -(1.0 - P[P_EPS, j] * tt[0]) * backlash_slope(X[0, j], P[P_B, j])
    J[1, 1, j] = -2.0 * P[P_Z55, j]


@njit(inline="always")
def spur_tangent(t, tt, q, P, X, V, out, j):
    """The spur form's ``out[:, j] = J V[:, j]``.

    Parameters
    ----------
    t : float
        Time.
    tt : tuple of float
        The time terms ``(cos(w t), sin(w t + phi_h))`` (:func:`mesh_time_terms`).
    q : tuple of float
        The system's constants.
    P : ndarray (5, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b``.
    X : ndarray (dim, lanes)
        States.
    V : ndarray (dim, lanes)
        The vectors the derivative is taken along.
    out : ndarray (2, lanes)
        Output.
    j : int
        The lane (path) written.
    """
    kd = (1.0 - P[P_EPS, j] * tt[0]) * backlash_slope(X[0, j], P[P_B, j])  # d(k55 f)/dx
    out[0, j] = V[1, j]
    out[1, j] = -2.0 * P[P_Z55, j] * V[1, j] - kd * V[0, j]


# --- the random mesh phase: ``theta' = w`` (+ the noise of a reading on ``w``) in place of ``w t`` ---------

P_W = 5  # the phase forms' extra per-path parameter: the mesh frequency of ``theta' = w``
PHASE_PARAM_NAMES = PARAM_NAMES + ("w",)


@njit(inline="always")
def no_time_terms(t, q):
    """The phase forms' time terms: none (their forcing reads the phase state).

    Parameters
    ----------
    t : float
    q : tuple of float

    Returns
    -------
    tuple
        Empty.
    """
    return ()


@njit(inline="always")
def mesh_phase_terms(theta, q, i):
    """The phase forms' forcing terms ``(cos(theta), sin(theta + phi_h), sin(theta), cos(theta + phi_h))``.

    The first two take the place of the time-forced models' ``(cos(w t), sin(w t + phi_h))``; the last two
    are their derivatives' factors. One :func:`solvers.trig.sincos` (vectorised over the paths) and the
    constants ``q[i] = cos(phi_h)``, ``q[i + 1] = sin(phi_h)``.

    Parameters
    ----------
    theta : float
        The mesh phase.
    q : tuple of float
        The constants.
    i : int
        The index of ``cos(phi_h)`` in ``q``.

    Returns
    -------
    tuple of 4 float
    """
    s, c = sincos(theta)
    cp, sp = q[i], q[i + 1]
    return (c, s * cp + c * sp, s, c * cp - s * sp)


@njit(inline="always")
def _phase_column(q, P, X, j, response, ph):
    """``(d(k55 f)/d theta, d(Fe w^2 sin(theta + phi_h))/d theta)`` for the mesh displacement ``X[response]``,
    ``ph`` the :func:`mesh_phase_terms`."""
    dkf = P[P_EPS, j] * ph[2] * backlash(X[response, j], P[P_B, j])
    return dkf, P[P_FE, j] * q[0] * q[0] * ph[3]


@njit(inline="always")
def _add_helical_mesh_force_change(q, out, j, dkf, extra):
    """Add to column ``j`` what a change ``dkf`` of the mesh force ``k55 f(x9)`` changes in the helical
    drift (``a2 -= rp dkf``, ``a4 -= rp tanB dkf``, ``a6 += rg dkf``, ``a8 -= rg tanB dkf``,
    ``a10 = a2 - a6 - dkf``), and ``extra`` to ``x10'``."""
    rp, rg, tb = q[H_RP], q[H_RG], q[H_TANB]
    out[1, j] -= rp * dkf
    out[3, j] -= rp * tb * dkf
    out[5, j] += rg * dkf
    out[7, j] -= rg * tb * dkf
    out[9, j] += extra - (rp + rg + 1.0) * dkf


@njit(inline="always")
def helical_phase_drift(t, tt, q, P, X, D, j):
    """The helical pair driven by its mesh phase ``theta = x11``: :func:`helical_drift` with ``cos(theta)``,
    ``sin(theta + phi_h)`` for ``cos(w t)``, ``sin(w t + phi_h)``, and ``theta' = P[w]``.

    Parameters
    ----------
    t : float
        Time.
    tt : tuple
        Empty (:func:`no_time_terms`).
    q : tuple of float
        The system's constants.
    P : ndarray (6, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b, w``.
    X : ndarray (11, lanes)
        States (``x1 .. x10, theta``).
    D : ndarray (11, lanes)
        Output.
    j : int
        The lane (path) written.
    """
    helical_drift(t, mesh_phase_terms(X[10, j], q, H_COS_PHI), q, P, X, D, j)
    D[10, j] = P[P_W, j]


@njit(inline="always")
def helical_phase_jacobian(t, tt, q, P, X, J, j):
    """The helical phase form's Jacobian (11 x 11): :func:`helical_jacobian`, the phase column
    ``d a / d theta`` and a zero phase row.

    Parameters
    ----------
    t : float
    tt : tuple
        Empty.
    q : tuple of float
    P : ndarray (6, lanes)
    X : ndarray (11, lanes)
    J : ndarray (11, 11, lanes)
        Output.
    j : int
    """
    ph = mesh_phase_terms(X[10, j], q, H_COS_PHI)
    helical_jacobian(t, ph, q, P, X, J, j)
    for c in range(11):
        J[10, c, j] = 0.0
    for r in range(10):
        J[r, 10, j] = 0.0
    dkf, dfe = _phase_column(q, P, X, j, 8, ph)
    J[1, 10, j] = -q[H_RP] * dkf
    J[3, 10, j] = -q[H_RP] * q[H_TANB] * dkf
    J[5, 10, j] = q[H_RG] * dkf
    J[7, 10, j] = -q[H_RG] * q[H_TANB] * dkf
    J[9, 10, j] = J[1, 10, j] - J[5, 10, j] - dkf + dfe


@njit(inline="always")
def helical_phase_tangent(t, tt, q, P, X, V, out, j):
    """``out[:, j] = J V[:, j]`` of the helical phase form (the phase row zero: ``V[10]`` is constant).

    Parameters
    ----------
    t : float
    tt : tuple
        Empty.
    q : tuple of float
    P : ndarray (6, lanes)
    X : ndarray (11, lanes)
    V : ndarray (11, lanes)
    out : ndarray (11, lanes)
        Output.
    j : int
    """
    ph = mesh_phase_terms(X[10, j], q, H_COS_PHI)
    helical_tangent(t, ph, q, P, X, V, out, j)
    dkf, dfe = _phase_column(q, P, X, j, 8, ph)
    v = V[10, j]
    _add_helical_mesh_force_change(q, out, j, dkf * v, dfe * v)
    out[10, j] = 0.0


@njit(inline="always")
def helical_phase_noise_direction(t, tt, q, P, X, G, j, k):
    """``G[:, j] = d a / d P[k]`` of the helical phase form: :func:`helical_noise_direction` for the
    parameters of the time-forced pair, the unit phase vector ``e_theta`` for ``w`` (row 5).

    Parameters
    ----------
    t : float
    tt : tuple
        Empty.
    q : tuple of float
    P : ndarray (6, lanes)
    X : ndarray (11, lanes)
    G : ndarray (11, lanes)
        Output.
    j : int
    k : int
        The perturbed parameter row.
    """
    helical_noise_direction(t, mesh_phase_terms(X[10, j], q, H_COS_PHI), q, P, X, G, j, k)
    on_phase = k == P_W
    if on_phase:
        _write_velocity_rows(G, j, 0.0, 0.0, 0.0, 0.0, 0.0)
    G[10, j] = 1.0 if on_phase else 0.0


@njit(inline="always")
def helical_phase_noise_direction_jvp(t, tt, q, P, X, V, out, j, k):
    """``out[:, j] = (d/dx  d a / d P[k]) V[:, j]`` of the helical phase form, the phase derivative included.

    Parameters
    ----------
    t : float
    tt : tuple
        Empty.
    q : tuple of float
    P : ndarray (6, lanes)
    X : ndarray (11, lanes)
    V : ndarray (11, lanes)
    out : ndarray (11, lanes)
        Output.
    j : int
    k : int
        The perturbed parameter row.
    """
    ph = mesh_phase_terms(X[10, j], q, H_COS_PHI)
    helical_noise_direction_jvp(t, ph, q, P, X, V, out, j, k)
    d, extra = _phase_direction_derivative(q, P, X, j, 8, ph, k)
    v = V[10, j]
    _add_helical_mesh_force_change(q, out, j, d * v, extra * v)
    out[10, j] = 0.0


@njit(inline="always")
def _phase_direction_derivative(q, P, X, j, response, ph, k):
    """``d/d theta`` of the noise direction of row ``k``: ``(d/d theta of d(k55 f)/d P[k],
    d/d theta of the direct term of P[k] in the mesh equation)``, ``ph`` the :func:`mesh_phase_terms`."""
    u, b = X[response, j], P[P_B, j]
    if k == P_EPS:  # d(k55 f)/d eps = -cos(theta) f
        return ph[2] * backlash(u, b), 0.0
    if k == P_B:  # d(k55 f)/d b = (1 - eps cos(theta)) df/db
        return P[P_EPS, j] * ph[2] * backlash_offset_slope(u, b), 0.0
    if k == P_FE:  # w^2 sin(theta + phi_h)
        return 0.0, q[0] * q[0] * ph[3]
    return 0.0, 0.0


@njit(inline="always")
def spur_phase_drift(t, tt, q, P, X, D, j):
    """The spur form driven by its mesh phase ``theta = X[2]``: :func:`spur_drift` with the phase terms
    and ``theta' = P[w]``.

    Parameters
    ----------
    t : float
    tt : tuple
        Empty (:func:`no_time_terms`).
    q : tuple of float
    P : ndarray (6, lanes)
        Per-path parameters ``eps, FT, Fe, z55, b, w``.
    X : ndarray (3, lanes)
        States (``x, v, theta``).
    D : ndarray (3, lanes)
        Output.
    j : int
    """
    spur_drift(t, mesh_phase_terms(X[2, j], q, S_COS_PHI), q, P, X, D, j)
    D[2, j] = P[P_W, j]


@njit(inline="always")
def spur_phase_jacobian(t, tt, q, P, X, J, j):
    """The spur phase form's Jacobian (3 x 3): :func:`spur_jacobian`, the phase column, a zero phase row.

    Parameters
    ----------
    t : float
    tt : tuple
        Empty.
    q : tuple of float
    P : ndarray (6, lanes)
    X : ndarray (3, lanes)
    J : ndarray (3, 3, lanes)
        Output.
    j : int
    """
    ph = mesh_phase_terms(X[2, j], q, S_COS_PHI)
    spur_jacobian(t, ph, q, P, X, J, j)
    dkf, dfe = _phase_column(q, P, X, j, 0, ph)
    J[0, 2, j] = 0.0
    J[1, 2, j] = dfe - dkf
    J[2, 0, j] = 0.0
    J[2, 1, j] = 0.0
    J[2, 2, j] = 0.0


@njit(inline="always")
def spur_phase_tangent(t, tt, q, P, X, V, out, j):
    """``out[:, j] = J V[:, j]`` of the spur phase form.

    Parameters
    ----------
    t : float
    tt : tuple
        Empty.
    q : tuple of float
    P : ndarray (6, lanes)
    X : ndarray (3, lanes)
    V : ndarray (3, lanes)
    out : ndarray (3, lanes)
        Output.
    j : int
    """
    ph = mesh_phase_terms(X[2, j], q, S_COS_PHI)
    spur_tangent(t, ph, q, P, X, V, out, j)
    dkf, dfe = _phase_column(q, P, X, j, 0, ph)
    out[1, j] += (dfe - dkf) * V[2, j]
    out[2, j] = 0.0


@njit(inline="always")
def spur_phase_noise_direction(t, tt, q, P, X, G, j, k):
    """``G[:, j] = d a / d P[k]`` of the spur phase form (``e_theta`` for ``w``, row 5).

    Parameters
    ----------
    t : float
    tt : tuple
        Empty.
    q : tuple of float
    P : ndarray (6, lanes)
    X : ndarray (3, lanes)
    G : ndarray (3, lanes)
        Output.
    j : int
    k : int
        The perturbed parameter row.
    """
    spur_noise_direction(t, mesh_phase_terms(X[2, j], q, S_COS_PHI), q, P, X, G, j, k)
    on_phase = k == P_W
    if on_phase:
        G[1, j] = 0.0
    G[2, j] = 1.0 if on_phase else 0.0


@njit(inline="always")
def spur_phase_noise_direction_jvp(t, tt, q, P, X, V, out, j, k):
    """``out[:, j] = (d/dx  d a / d P[k]) V[:, j]`` of the spur phase form, the phase derivative included.

    Parameters
    ----------
    t : float
    tt : tuple
        Empty.
    q : tuple of float
    P : ndarray (6, lanes)
    X : ndarray (3, lanes)
    V : ndarray (3, lanes)
    out : ndarray (3, lanes)
        Output.
    j : int
    k : int
        The perturbed parameter row.
    """
    ph = mesh_phase_terms(X[2, j], q, S_COS_PHI)
    spur_noise_direction_jvp(t, ph, q, P, X, V, out, j, k)
    d, extra = _phase_direction_derivative(q, P, X, j, 0, ph, k)
    out[1, j] += (extra - d) * V[2, j]
    out[2, j] = 0.0


OBSERVABLE_NAMES = ("mesh_force", "drive_contact", "back_contact")


def _mesh_observer(response, phase=None):
    """``observe`` writing, for ``q = x[response]``: the dynamic mesh force ``k55 f(q) + 2 z55 q'``,
    and the contact indicators ``1[q > b]`` (drive flank) and ``1[q < -b]`` (back flank), whose time
    means are the fractions of time in contact on each flank. ``k55 = 1 - eps cos(w t)``, or
    ``1 - eps cos(x[phase])`` for a phase form."""

    if phase is None:

        @njit(inline="always")
        def mesh_cosine(tt, X, j):
            return tt[0]

    else:

        @njit(inline="always")
        def mesh_cosine(tt, X, j):
            return sincos(X[phase, j])[1]

    @njit(inline="always")
    def observe(t, tt, q, P, X, out, j):
        u = X[response, j]
        b = P[P_B, j]
        k55 = 1.0 - P[P_EPS, j] * mesh_cosine(tt, X, j)
        out[0, j] = k55 * backlash(u, b) + 2.0 * P[P_Z55, j] * X[response + 1, j]
        out[1, j] = 1.0 if u > b else 0.0
        out[2, j] = 1.0 if u < -b else 0.0

    return observe


HELICAL_SYSTEM = System(
    name="helical-6dof",
    state_names=tuple(f"x{i}" for i in range(1, 11)),
    param_names=PARAM_NAMES,
    constant_names=HELICAL_CONSTANTS,
    drift=helical_drift,
    time_terms=mesh_time_terms,
    jacobian=helical_jacobian,
    tangent=helical_tangent,
    noise_direction=helical_noise_direction,
    noise_direction_jvp=helical_noise_direction_jvp,
    observe=_mesh_observer(8),
    observable_names=OBSERVABLE_NAMES,
    writes_every_entry=frozenset(COLUMN_FUNCTIONS),  # checked on both sides of each contact (tests)
)

SPUR_SYSTEM = System(
    name="spur-1dof",
    state_names=("x", "v"),
    param_names=PARAM_NAMES,
    constant_names=SPUR_CONSTANTS,
    drift=spur_drift,
    time_terms=mesh_time_terms,
    jacobian=spur_jacobian,
    tangent=spur_tangent,
    noise_direction=spur_noise_direction,
    noise_direction_jvp=spur_noise_direction_jvp,
    observe=_mesh_observer(0),
    observable_names=OBSERVABLE_NAMES,
    writes_every_entry=frozenset(COLUMN_FUNCTIONS),  # checked on both sides of each contact (tests)
)

HELICAL_PHASE_SYSTEM = System(
    name="helical-6dof-phase",
    state_names=HELICAL_SYSTEM.state_names + ("theta",),
    param_names=PHASE_PARAM_NAMES,
    constant_names=HELICAL_CONSTANTS + PHASE_TRIG,
    drift=helical_phase_drift,
    time_terms=no_time_terms,
    jacobian=helical_phase_jacobian,
    tangent=helical_phase_tangent,
    noise_direction=helical_phase_noise_direction,
    noise_direction_jvp=helical_phase_noise_direction_jvp,
    observe=_mesh_observer(8, phase=10),
    observable_names=OBSERVABLE_NAMES,
    writes_every_entry=frozenset(COLUMN_FUNCTIONS),
)

SPUR_PHASE_SYSTEM = System(
    name="spur-1dof-phase",
    state_names=SPUR_SYSTEM.state_names + ("theta",),
    param_names=PHASE_PARAM_NAMES,
    constant_names=SPUR_CONSTANTS + PHASE_TRIG,
    drift=spur_phase_drift,
    time_terms=no_time_terms,
    jacobian=spur_phase_jacobian,
    tangent=spur_phase_tangent,
    noise_direction=spur_phase_noise_direction,
    noise_direction_jvp=spur_phase_noise_direction_jvp,
    observe=_mesh_observer(0, phase=2),
    observable_names=OBSERVABLE_NAMES,
    writes_every_entry=frozenset(COLUMN_FUNCTIONS),
)


@dataclass(frozen=True)
class GearModel:
    """A gear system together with how :class:`GearParams` map onto it.

    Attributes
    ----------
    system : solvers.System
    response : int
        Index of the relative mesh displacement (``x9`` helical, ``x`` spur).
    long_names : tuple of str
        Physical meaning of each state coordinate.
    phase : int or None
        Index of the mesh phase ``theta`` in the phase forms (``theta' = w``, forcing ``cos(theta)``,
        ``sin(theta + phi_h)``); ``None``: the forcing is ``cos(w t)``, ``sin(w t + phi_h)``.
    """

    system: System
    response: int
    long_names: tuple[str, ...]
    phase: int | None = None

    @property
    def name(self) -> str:
        """The model's name (its system's).

        Returns
        -------
        str
        """
        return self.system.name

    @property
    def state_names(self) -> tuple[str, ...]:
        """The state coordinates' names.

        Returns
        -------
        tuple of str
        """
        return self.system.state_names

    def constants(self, params: GearParams) -> tuple:
        """The shared constants of the model's system for ``params``.

        Parameters
        ----------
        params : GearParams

        Returns
        -------
        tuple of float
            In the order of ``system.constant_names``.
        """
        phi = params.phi_h
        values = dict(params.to_dict(), tan_beta=params.tan_beta, cos_phi_h=math.cos(phi), sin_phi_h=math.sin(phi))
        return tuple(float(values[name]) for name in self.system.constant_names)

    def parameters(self, params: GearParams, eps) -> np.ndarray:
        """The per-path parameter array for the amplitudes ``eps``.

        Parameters
        ----------
        params : GearParams
            ``FT, Fe, z55`` of every path.
        eps : array_like (n,)
            The stiffness amplitude of each path.

        Returns
        -------
        ndarray (5, n), or (6, n) for a phase form
            Rows ``eps, FT, Fe, z55, b`` (and ``w``).
        """
        eps = np.atleast_1d(np.asarray(eps, dtype=float))
        P = np.empty((len(self.system.param_names), eps.size))
        P[P_EPS] = eps
        P[P_FT] = params.FT
        P[P_FE] = params.Fe
        P[P_Z55] = params.z55
        P[P_B] = params.b
        if self.phase is not None:
            P[P_W] = params.w
        return P

    def equilibrium(self, params: GearParams) -> np.ndarray:
        """Static equilibrium of the mean system (``k55 = 1``, no error): ``f(x9) = FT``, velocities 0
        (and the phase 0).

        Parameters
        ----------
        params : GearParams

        Returns
        -------
        ndarray (dim,)
        """
        q = params.b + params.FT if params.FT >= 0 else -params.b + params.FT
        if self.response == 0:  # the spur forms
            return np.array([q, 0.0] + ([0.0] if self.phase is not None else []))
        tb, rp, rg, F = params.tan_beta, params.coupling_pinion, params.coupling_gear, params.FT
        x = np.zeros(10)
        x[0] = -(rp * F + params.Fb1) / params.k11
        x[2] = -(rp * tb * F) / params.k22
        x[4] = (rg * F + params.Fb2) / params.k33
        x[6] = -(rg * tb * F) / params.k44
        x[8] = q
        return x if self.phase is None else np.append(x, 0.0)

    def jacobian_trace(self, params: GearParams) -> float:
        """Constant divergence of the drift, ``trace J`` (the Lyapunov sum).

        Parameters
        ----------
        params : GearParams

        Returns
        -------
        float
            The phase forms': the same (the phase row of their Jacobian is zero).
        """
        if self.response == 0:  # the spur forms
            return -2.0 * params.z55
        return -2.0 * (params.z11 + params.z22 + params.z33 + params.z44 + params.z55 + params.z15 + params.z35)

    def stiffest_eigenvalues(self, params: GearParams, eps_max: float) -> np.ndarray:
        """Eigenvalues of the Jacobian in contact at the largest stiffness ``1 + eps_max``, and out of contact.

        Parameters
        ----------
        params : GearParams
        eps_max : float
            The largest stiffness amplitude of a run.

        Returns
        -------
        ndarray of complex (2 dim,)
        """
        q = self.constants(params)
        P = self.parameters(params, [eps_max, eps_max])
        x = np.tile(self.equilibrium(params)[:, None], (1, 2))
        x[self.response, 0] = params.b + 0.5  # in contact
        x[self.response, 1] = 0.0  # inside the backlash band
        t = math.pi / params.w  # cos(w t) = -1: k55 = 1 + eps
        if self.phase is not None:
            x[self.phase] = math.pi
        J = self.system.evaluate_jacobian(t, x, P, q)
        return np.concatenate([np.linalg.eigvals(J[:, :, i]) for i in range(2)])


HELICAL = GearModel(
    system=HELICAL_SYSTEM,
    response=8,
    long_names=(
        "pinion displacement y1",
        "pinion velocity y1'",
        "pinion axial displacement z1",
        "pinion axial velocity z1'",
        "gear displacement y2",
        "gear velocity y2'",
        "gear axial displacement z2",
        "gear axial velocity z2'",
        "relative mesh displacement",
        "relative mesh velocity",
    ),
)
SPUR = GearModel(system=SPUR_SYSTEM, response=0, long_names=("relative mesh displacement", "relative mesh velocity"))
HELICAL_PHASE = GearModel(
    system=HELICAL_PHASE_SYSTEM, response=8, long_names=HELICAL.long_names + ("mesh phase",), phase=10
)
SPUR_PHASE = GearModel(system=SPUR_PHASE_SYSTEM, response=0, long_names=SPUR.long_names + ("mesh phase",), phase=2)
MODELS = {"helical": HELICAL, "spur": SPUR, "helical-phase": HELICAL_PHASE, "spur-phase": SPUR_PHASE}
PHASE_FORMS = {HELICAL.name: HELICAL_PHASE, SPUR.name: SPUR_PHASE}


def with_mesh_phase(model: GearModel) -> GearModel:
    """The phase form of a gear model (itself if it is one): the same pair with the mesh phase as a state.

    Parameters
    ----------
    model : GearModel

    Returns
    -------
    GearModel
    """
    return model if model.phase is not None else PHASE_FORMS[model.name]


def get_model(model) -> GearModel:
    """The gear model named by ``model``.

    Parameters
    ----------
    model : {"helical", "spur", "helical-phase", "spur-phase"} or GearModel

    Returns
    -------
    GearModel

    Raises
    ------
    ValueError
        Naming the models.
    """
    if isinstance(model, GearModel):
        return model
    if not isinstance(model, str) or model not in MODELS:
        raise ValueError(f"model must be one of {sorted(MODELS)} or a GearModel; got {model!r}")
    return MODELS[model]
