r"""The gear models, each written once as compiled drift and Jacobian (the documentation, "The model").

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

Kernel arguments. Every kernel function here and in :mod:`stochgear.models.gear.phase_kernels` takes, in
this order, some of:

* ``t`` (float): the time;
* ``tt`` (tuple of float): the time terms ``(cos(w t), sin(w t + phi_h))`` of :func:`mesh_time_terms`
  (the phase forms' are empty);
* ``q`` (tuple of float): the system's constants, :data:`HELICAL_CONSTANTS` or :data:`SPUR_CONSTANTS`;
* ``P`` (ndarray (5, lanes)): the per-path parameters ``eps, FT, Fe, z55, b`` (the phase forms' are
  (6, lanes), ``w`` last);
* ``X`` (ndarray (dim, lanes)): the states, ``dim`` 10 (helical) or 2 (spur), one more for a phase form;
* the array written, column ``j`` only: ``D`` (dim, lanes) the drift, ``J`` (dim, dim, lanes) the
  Jacobian, ``G`` (dim, lanes) the noise direction ``d a / d P[k]``, or ``out`` (dim, lanes) a derivative
  along the vectors ``V`` (dim, lanes);
* ``j`` (int): the lane (path) written;
* ``k`` (int): the perturbed parameter row.
"""

from __future__ import annotations

import math

from numba import njit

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

    Parameters and returns as :func:`backlash`.
    """
    return 1.0 if abs(u) > b else 0.0


@njit(inline="always")
def backlash_offset_slope(u, b):
    """``df/db`` of :func:`backlash`: -1 above the backlash band, +1 below it, 0 inside (0 on the edges).

    Its derivative along ``u`` is zero away from the edges: a noise on ``b`` adds no Milstein term.

    Parameters and returns as :func:`backlash`.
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
    t, tt, q, P, X, D, j : the kernel arguments (the module docstring lists them)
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
    t, tt, q, P, X, J, j : the kernel arguments (the module docstring lists them)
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
    t, tt, q, P, X, V, out, j : the kernel arguments (the module docstring lists them)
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
    t, tt, q, P, X, G, j, k : the kernel arguments (the module docstring lists them)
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
    write_velocity_rows(G, j, g2, g4, g6, g8, g10)


@njit(inline="always")
def helical_noise_direction_jvp(t, tt, q, P, X, V, out, j, k):
    """``out[:, j] = (d/dx  d a / d P[k]) V[:, j]``.

    Parameters
    ----------
    t, tt, q, P, X, V, out, j, k : the kernel arguments (the module docstring lists them)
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
    write_velocity_rows(out, j, o2, o4, o6, o8, o10)


@njit(inline="always")
def write_velocity_rows(G, j, g2, g4, g6, g8, g10):
    """Column ``j`` of a helical state-shaped array: zero displacements, the given velocities.

    Parameters
    ----------
    G : ndarray (10, n)
        Written in place.
    j : int
    g2, g4, g6, g8, g10 : float
        The velocity rows.
    """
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
    t, tt, q, P, X, G, j, k : the kernel arguments (the module docstring lists them)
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
    t, tt, q, P, X, V, out, j, k : the kernel arguments (the module docstring lists them)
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
    t, tt, q, P, X, D, j : the kernel arguments (the module docstring lists them)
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
    t, tt, q, P, X, J, j : the kernel arguments (the module docstring lists them)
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
    t, tt, q, P, X, V, out, j : the kernel arguments (the module docstring lists them)
    """
    kd = (1.0 - P[P_EPS, j] * tt[0]) * backlash_slope(X[0, j], P[P_B, j])  # d(k55 f)/dx
    out[0, j] = V[1, j]
    out[1, j] = -2.0 * P[P_Z55, j] * V[1, j] - kd * V[0, j]
