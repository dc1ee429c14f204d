r"""The gear's frequency forms: the mesh frequency ``w`` as a per-path parameter, for continuation in ``w``.

In the mesh phase ``s = w t`` the time-forced pair reads

.. math:: \frac{dx}{ds} = \frac{1}{w}\, a\!\left(\frac{s}{w}, x; w\right),

with the forcing ``cos(s)``, ``sin(s + phi_h)`` and the error's amplitude ``Fe w^2``. The forcing period is ``2 pi``
whatever ``w``, so that the stroboscopic map, the Floquet multipliers and the continuation of
:mod:`stochgear.analysis.orbits` take ``w`` as their free parameter, as they take the Duffing oscillator's
``omega`` (:mod:`stochgear.models.examples`). The kernels are those of the time forms
(:mod:`stochgear.models.gear.kernels`) with the forcing terms ``(cos(s), (w / w0)^2 sin(s + phi_h))`` (the
kernels multiply by ``Fe w0^2``, ``w0`` the constant), each output divided by ``w``. A frequency form has no
noise directions for white noise (no ``noise_direction_jvp``): it is for the deterministic steady state, and its
``noise_direction`` gives continuation the parameters' derivatives, ``w``'s among them.
"""

from __future__ import annotations

import math

from numba import njit

from solvers import System
from stochgear.core.model import Model
from stochgear.models.gear.forms import HELICAL, HELICAL_STATES, OBSERVABLE_NAMES, SPUR, get_model, mesh_observer
from stochgear.models.gear.kernels import (
    HELICAL_CONSTANTS,
    P_FE,
    PARAM_NAMES,
    SPUR_CONSTANTS,
    helical_drift,
    helical_jacobian,
    helical_noise_direction,
    helical_tangent,
    spur_drift,
    spur_jacobian,
    spur_noise_direction,
    spur_tangent,
)
from stochgear.models.gear.params import GearParams

P_FREQUENCY = 5  # the frequency forms' extra per-path parameter: the mesh frequency w
FREQUENCY_PARAM_NAMES = PARAM_NAMES + ("w",)


@njit(inline="always")
def phase_time_terms(s, q):
    """The frequency forms' time terms ``(cos(s), sin(s + phi_h))`` of the mesh phase ``s``.

    Parameters
    ----------
    s : float
        The mesh phase, the frequency forms' time.
    q : tuple of float
        The time form's constants (``phi_h = q[1]``).

    Returns
    -------
    tuple of 2 float
    """
    return (math.cos(s), math.sin(s + q[1]))


@njit(inline="always")
def _scaled_terms(tt, q, P, j):
    """The time form's terms with the error's amplitude at ``P[w]``: ``(cos(s), (w / w0)^2 sin(s + phi_h))``."""
    w = P[P_FREQUENCY, j]
    return (tt[0], w * w / (q[0] * q[0]) * tt[1])


def frequency_functions(drift, jacobian, tangent, direction, dim: int, mesh_row: int) -> tuple:
    r"""A time form's functions in the mesh phase: each with :func:`_scaled_terms`, over ``w``.

    The direction of a parameter ``P[k]`` is ``(d a / d P[k]) / w``, and that of ``w`` itself, for continuation,

    .. math:: \frac{\partial}{\partial w} \frac{a}{w} = -\frac{a}{w^2} + 2 F_e \sin(s + \phi_h)\, e_{mesh},

    ``e_mesh`` the mesh acceleration's row (the error's forcing ``Fe w^2 sin(s + phi_h)`` is the only term of
    ``a`` with ``w`` in it).

    Parameters
    ----------
    drift, jacobian, tangent, direction : numba dispatchers
        The time form's drift, Jacobian, tangent and noise direction.
    dim : int
        Its state dimension.
    mesh_row : int
        The row of the mesh acceleration.

    Returns
    -------
    tuple of 4 numba dispatchers
        ``(drift, jacobian, tangent, noise_direction)``.
    """

    @njit(inline="always")
    def scaled_drift(t, tt, q, P, X, D, j):  # numpydoc ignore=GL08
        drift(t, _scaled_terms(tt, q, P, j), q, P, X, D, j)
        inverse = 1.0 / P[P_FREQUENCY, j]
        for i in range(dim):
            D[i, j] *= inverse

    @njit(inline="always")
    def scaled_jacobian(t, tt, q, P, X, J, j):  # numpydoc ignore=GL08
        jacobian(t, _scaled_terms(tt, q, P, j), q, P, X, J, j)
        inverse = 1.0 / P[P_FREQUENCY, j]
        for r in range(dim):
            for c in range(dim):
                J[r, c, j] *= inverse

    @njit(inline="always")
    def scaled_tangent(t, tt, q, P, X, V, out, j):  # numpydoc ignore=GL08
        tangent(t, _scaled_terms(tt, q, P, j), q, P, X, V, out, j)
        inverse = 1.0 / P[P_FREQUENCY, j]
        for i in range(dim):
            out[i, j] *= inverse

    @njit(inline="always")
    def scaled_direction(t, tt, q, P, X, G, j, k):  # numpydoc ignore=GL08
        inverse = 1.0 / P[P_FREQUENCY, j]
        if k == P_FREQUENCY:
            drift(t, _scaled_terms(tt, q, P, j), q, P, X, G, j)
            for i in range(dim):
                G[i, j] *= -inverse * inverse
            G[mesh_row, j] += 2.0 * P[P_FE, j] * tt[1]
        else:
            direction(t, _scaled_terms(tt, q, P, j), q, P, X, G, j, k)
            for i in range(dim):
                G[i, j] *= inverse

    return scaled_drift, scaled_jacobian, scaled_tangent, scaled_direction


def _frequency_system(name: str, states: tuple, constants: tuple, kernels: tuple, response: int) -> System:
    drift, jacobian, tangent, direction = frequency_functions(*kernels, len(states), response + 1)
    return System(
        name=name,
        state_names=states,
        param_names=FREQUENCY_PARAM_NAMES,
        constant_names=constants,
        drift=drift,
        time_terms=phase_time_terms,
        jacobian=jacobian,
        tangent=tangent,
        noise_direction=direction,
        observe=mesh_observer(response),
        observable_names=OBSERVABLE_NAMES,
        writes_every_entry=frozenset({"drift", "jacobian", "tangent", "noise_direction", "observe"}),
    )


HELICAL_FREQUENCY_SYSTEM = _frequency_system(
    "helical-6dof-frequency",
    HELICAL_STATES,
    HELICAL_CONSTANTS,
    (helical_drift, helical_jacobian, helical_tangent, helical_noise_direction),
    8,
)
SPUR_FREQUENCY_SYSTEM = _frequency_system(
    "spur-1dof-frequency",
    ("x", "v"),
    SPUR_CONSTANTS,
    (spur_drift, spur_jacobian, spur_tangent, spur_noise_direction),
    0,
)


def frequency_model(params: GearParams, model="helical", x0=None) -> Model:
    """The gear pair as a model whose parameter ``w`` continuation may free (its cases are values of ``w``).

    ``sg.continuation(frequency_model(params), (0.2, 0.6), parameter="w")`` continues the periodic orbits of
    ``params`` (at its ``eps``) in the mesh frequency.

    Parameters
    ----------
    params : GearParams
        Every parameter, ``w`` the start's.
    model : {"helical", "spur"} or GearModel
        The time form.
    x0 : array_like (dim,) or None
        The initial state; ``None``: the static equilibrium.

    Returns
    -------
    stochgear.core.model.Model
        Period ``2 pi`` (the time is the mesh phase ``s = w t``), the response the mesh displacement.

    Raises
    ------
    ValueError
        For a phase form or an unknown model.
    """
    form = get_model(model)
    if form is not HELICAL and form is not SPUR:
        raise ValueError(f"a frequency form is built from the time form 'helical' or 'spur'; got {form.name!r}")
    system = HELICAL_FREQUENCY_SYSTEM if form is HELICAL else SPUR_FREQUENCY_SYSTEM
    P = list(form.parameters(params, [params.eps])[:, 0]) + [params.w]
    start = form.equilibrium(params) if x0 is None else x0
    return Model(
        system, params=P, constants=form.constants(params), period=2.0 * math.pi, x0=start, response=form.response
    )
