"""The gear's phase forms: the mesh phase ``theta`` as a state with ``theta' = w``, the forcing read as
``cos(theta)`` and ``sin(theta + phi_h)``, for a perturbed mesh frequency ``w``.

The kernel arguments are those of :mod:`stochgear.models.gear.kernels` (its docstring), with ``tt`` empty
(:func:`no_time_terms`), ``P`` (6, lanes) with ``w`` last, and ``X`` (dim + 1, lanes) with the phase last.
"""

from __future__ import annotations

from numba import njit

from solvers.trig import sincos
from stochgear.models.gear.kernels import (
    H_COS_PHI,
    H_RG,
    H_RP,
    H_TANB,
    P_B,
    P_EPS,
    P_FE,
    PARAM_NAMES,
    S_COS_PHI,
    backlash,
    backlash_offset_slope,
    helical_drift,
    helical_jacobian,
    helical_noise_direction,
    helical_noise_direction_jvp,
    helical_tangent,
    spur_drift,
    spur_jacobian,
    spur_noise_direction,
    spur_noise_direction_jvp,
    spur_tangent,
    write_velocity_rows,
)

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


def helical_phase_functions(terms):
    """The helical pair driven by its mesh phase ``theta = x11``, its forcing terms given by ``terms``.

    Parameters
    ----------
    terms : numba dispatcher
        ``terms(t, tt, q, P, X, j) -> (cos(theta), s, sin(theta), ds/dtheta, theta')`` with ``s`` what multiplies
        ``Fe w^2`` in the mesh equation (``sin(theta + phi_h)`` at a constant speed): :func:`phase_terms` or
        :func:`driven_terms`.

    Returns
    -------
    tuple of 5 numba dispatchers
        ``(drift, jacobian, tangent, noise_direction, noise_direction_jvp)``: :func:`helical_drift` and its
        derivatives with the terms for ``cos(w t)``, ``sin(w t + phi_h)``, the phase column ``d a / d theta``, a
        zero phase row, and the unit phase vector ``e_theta`` as the direction of ``w`` (row 5).
    """

    @njit(inline="always")
    def drift(t, tt, q, P, X, D, j):
        """The helical pair's drift of lane ``j`` into ``D[:, j]``, driven by its mesh phase ``theta = x11``.

        Parameters
        ----------
        t, tt, q, P, X, D, j : the kernel arguments (the module docstring)
        """
        ph = terms(t, tt, q, P, X, j)
        helical_drift(t, ph, q, P, X, D, j)
        D[10, j] = ph[4]

    @njit(inline="always")
    def jacobian(t, tt, q, P, X, J, j):
        """The helical form's Jacobian (11 x 11): :func:`helical_jacobian`, the phase column ``d a / d theta`` and
        a zero phase row.

        Parameters
        ----------
        t, tt, q, P, X, J, j : the kernel arguments (the module docstring)
        """
        ph = terms(t, tt, q, P, X, j)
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
    def tangent(t, tt, q, P, X, V, out, j):
        """``out[:, j] = J V[:, j]`` of the helical form (the phase row zero: ``V[10]`` is constant).

        Parameters
        ----------
        t, tt, q, P, X, V, out, j : the kernel arguments (the module docstring)
        """
        ph = terms(t, tt, q, P, X, j)
        helical_tangent(t, ph, q, P, X, V, out, j)
        dkf, dfe = _phase_column(q, P, X, j, 8, ph)
        v = V[10, j]
        _add_helical_mesh_force_change(q, out, j, dkf * v, dfe * v)
        out[10, j] = 0.0

    @njit(inline="always")
    def noise_direction(t, tt, q, P, X, G, j, k):
        """``G[:, j] = d a / d P[k]``: :func:`helical_noise_direction` for the parameters of the time-forced pair,
        the unit phase vector ``e_theta`` for ``w`` (row 5).

        Parameters
        ----------
        t, tt, q, P, X, G, j, k : the kernel arguments (the module docstring)
        """
        helical_noise_direction(t, terms(t, tt, q, P, X, j), q, P, X, G, j, k)
        on_phase = k == P_W
        if on_phase:
            write_velocity_rows(G, j, 0.0, 0.0, 0.0, 0.0, 0.0)
        G[10, j] = 1.0 if on_phase else 0.0

    @njit(inline="always")
    def noise_direction_jvp(t, tt, q, P, X, V, out, j, k):
        """``out[:, j] = (d/dx  d a / d P[k]) V[:, j]`` of the helical form, the phase derivative included.

        Parameters
        ----------
        t, tt, q, P, X, V, out, j, k : the kernel arguments (the module docstring)
        """
        ph = terms(t, tt, q, P, X, j)
        helical_noise_direction_jvp(t, ph, q, P, X, V, out, j, k)
        d, extra = _phase_direction_derivative(q, P, X, j, 8, ph, k)
        v = V[10, j]
        _add_helical_mesh_force_change(q, out, j, d * v, extra * v)
        out[10, j] = 0.0

    return drift, jacobian, tangent, noise_direction, noise_direction_jvp


def spur_phase_functions(terms):
    """The spur form driven by its mesh phase ``theta = X[2]``, its forcing terms given by ``terms``.

    Parameters
    ----------
    terms : numba dispatcher
        As for :func:`helical_phase_functions`.

    Returns
    -------
    tuple of 5 numba dispatchers
        ``(drift, jacobian, tangent, noise_direction, noise_direction_jvp)`` of the spur form (3 x 3).
    """

    @njit(inline="always")
    def drift(t, tt, q, P, X, D, j):
        """The spur form's drift of lane ``j`` into ``D[:, j]``, driven by its mesh phase ``theta = X[2]``.

        Parameters
        ----------
        t, tt, q, P, X, D, j : the kernel arguments (the module docstring)
        """
        ph = terms(t, tt, q, P, X, j)
        spur_drift(t, ph, q, P, X, D, j)
        D[2, j] = ph[4]

    @njit(inline="always")
    def jacobian(t, tt, q, P, X, J, j):
        """The spur form's Jacobian (3 x 3): :func:`spur_jacobian`, the phase column, a zero phase row.

        Parameters
        ----------
        t, tt, q, P, X, J, j : the kernel arguments (the module docstring)
        """
        ph = terms(t, tt, q, P, X, j)
        spur_jacobian(t, ph, q, P, X, J, j)
        dkf, dfe = _phase_column(q, P, X, j, 0, ph)
        J[0, 2, j] = 0.0
        J[1, 2, j] = dfe - dkf
        J[2, 0, j] = 0.0
        J[2, 1, j] = 0.0
        J[2, 2, j] = 0.0

    @njit(inline="always")
    def tangent(t, tt, q, P, X, V, out, j):
        """``out[:, j] = J V[:, j]`` of the spur form.

        Parameters
        ----------
        t, tt, q, P, X, V, out, j : the kernel arguments (the module docstring)
        """
        ph = terms(t, tt, q, P, X, j)
        spur_tangent(t, ph, q, P, X, V, out, j)
        dkf, dfe = _phase_column(q, P, X, j, 0, ph)
        out[1, j] += (dfe - dkf) * V[2, j]
        out[2, j] = 0.0

    @njit(inline="always")
    def noise_direction(t, tt, q, P, X, G, j, k):
        """``G[:, j] = d a / d P[k]`` of the spur form (``e_theta`` for ``w``, row 5).

        Parameters
        ----------
        t, tt, q, P, X, G, j, k : the kernel arguments (the module docstring)
        """
        spur_noise_direction(t, terms(t, tt, q, P, X, j), q, P, X, G, j, k)
        on_phase = k == P_W
        if on_phase:
            G[1, j] = 0.0
        G[2, j] = 1.0 if on_phase else 0.0

    @njit(inline="always")
    def noise_direction_jvp(t, tt, q, P, X, V, out, j, k):
        """``out[:, j] = (d/dx  d a / d P[k]) V[:, j]`` of the spur form, the phase derivative included.

        Parameters
        ----------
        t, tt, q, P, X, V, out, j, k : the kernel arguments (the module docstring)
        """
        ph = terms(t, tt, q, P, X, j)
        spur_noise_direction_jvp(t, ph, q, P, X, V, out, j, k)
        d, extra = _phase_direction_derivative(q, P, X, j, 0, ph, k)
        out[1, j] += (extra - d) * V[2, j]
        out[2, j] = 0.0

    return drift, jacobian, tangent, noise_direction, noise_direction_jvp


def phase_terms(phase: int, i: int):
    """The phase forms' terms at a constant speed: :func:`mesh_phase_terms` of ``X[phase]`` and ``theta' = P[w]``.

    Parameters
    ----------
    phase : int
        The state row of ``theta``.
    i : int
        The index of ``cos(phi_h)`` in the constants.

    Returns
    -------
    numba dispatcher
        ``terms(t, tt, q, P, X, j)`` for :func:`helical_phase_functions`.
    """

    @njit(inline="always")
    def terms(t, tt, q, P, X, j):  # numpydoc ignore=GL08
        c, s, si, co = mesh_phase_terms(X[phase, j], q, i)
        return (c, s, si, co, P[P_W, j])

    return terms


def driven_terms(phase: int, i: int, profile, first: int):
    r"""The driven forms' terms: the mesh frequency follows a profile ``w(t)``, and the error's forcing its speed.

    With ``theta' = w(t)``, the transmission error ``e = Fe sin(theta + phi_h)`` forces the mesh equation with
    ``-e'' = Fe (w^2 sin(theta + phi_h) - w' cos(theta + phi_h))``. The terms divide that by the nominal
    ``w0^2 = q[0]^2``, which the kernels multiply back (:func:`helical_drift` reads ``Fe w0^2 s``).

    Parameters
    ----------
    phase : int
        The state row of ``theta``.
    i : int
        The index of ``cos(phi_h)`` in the constants.
    profile : numba dispatcher
        ``profile(t, P, j, first) -> (w, w')`` (:mod:`solvers.profiles`).
    first : int
        The profile's first parameter row.

    Returns
    -------
    numba dispatcher
        ``terms(t, tt, q, P, X, j)`` for :func:`helical_phase_functions`.
    """

    @njit(inline="always")
    def terms(t, tt, q, P, X, j):  # numpydoc ignore=GL08
        w, dw = profile(t, P, j, first)
        c, sin_f, si, cos_f = mesh_phase_terms(X[phase, j], q, i)
        a = w * w / (q[0] * q[0])
        b = dw / (q[0] * q[0])
        return (c, a * sin_f - b * cos_f, si, a * cos_f + b * sin_f, w)

    return terms


(
    helical_phase_drift,
    helical_phase_jacobian,
    helical_phase_tangent,
    helical_phase_noise_direction,
    helical_phase_noise_direction_jvp,
) = helical_phase_functions(phase_terms(10, H_COS_PHI))

(
    spur_phase_drift,
    spur_phase_jacobian,
    spur_phase_tangent,
    spur_phase_noise_direction,
    spur_phase_noise_direction_jvp,
) = spur_phase_functions(phase_terms(2, S_COS_PHI))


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
