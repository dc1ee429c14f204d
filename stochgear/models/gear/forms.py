"""The gear models: the compiled systems of the helical and spur pairs (time and phase forms) and
:class:`GearModel`, which lays out their parameters, constants, static equilibrium and mesh observables."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from solvers import System
from solvers.system import COLUMN_FUNCTIONS
from solvers.trig import sincos
from stochgear.models.gear.kernels import (
    H_COS_PHI,
    HELICAL_CONSTANTS,
    P_B,
    P_EPS,
    P_FE,
    P_FT,
    P_Z55,
    PARAM_NAMES,
    PHASE_TRIG,
    S_COS_PHI,
    SPUR_CONSTANTS,
    backlash,
    helical_drift,
    helical_jacobian,
    helical_noise_direction,
    helical_noise_direction_jvp,
    helical_tangent,
    mesh_time_terms,
    spur_drift,
    spur_jacobian,
    spur_noise_direction,
    spur_noise_direction_jvp,
    spur_tangent,
)
from stochgear.models.gear.params import GearParams
from stochgear.models.gear.phase_kernels import (
    P_W,
    PHASE_PARAM_NAMES,
    driven_terms,
    helical_phase_drift,
    helical_phase_functions,
    helical_phase_jacobian,
    helical_phase_noise_direction,
    helical_phase_noise_direction_jvp,
    helical_phase_tangent,
    no_time_terms,
    spur_phase_drift,
    spur_phase_functions,
    spur_phase_jacobian,
    spur_phase_noise_direction,
    spur_phase_noise_direction_jvp,
    spur_phase_tangent,
)

OBSERVABLE_NAMES = ("mesh_force", "drive_contact", "back_contact")


def mesh_observer(response: int, phase: int | None = None):
    """The gear's ``observe``: for ``q = x[response]``, the dynamic mesh force ``k55 f(q) + 2 z55 q'`` and the
    contact indicators ``1[q > b]`` (drive flank) and ``1[q < -b]`` (back flank), whose time means are the
    fractions of time in contact on each flank.

    Parameters
    ----------
    response : int
        The state row of the mesh displacement.
    phase : int or None
        The row of the mesh phase: ``k55 = 1 - eps cos(x[phase])``; ``None``: ``1 - eps tt[0]`` (the time terms'
        ``cos(w t)``).

    Returns
    -------
    numba dispatcher
        ``observe(t, tt, q, P, X, out, j)``.
    """

    if phase is None:

        @njit(inline="always")
        def mesh_cosine(tt, X, j):
            return tt[0]

    else:

        @njit(inline="always")
        def mesh_cosine(tt, X, j):
            return sincos(X[phase, j])[1]

    @njit(inline="always")
    def observe(t, tt, q, P, X, out, j):  # numpydoc ignore=GL08
        u = X[response, j]
        b = P[P_B, j]
        k55 = 1.0 - P[P_EPS, j] * mesh_cosine(tt, X, j)
        out[0, j] = k55 * backlash(u, b) + 2.0 * P[P_Z55, j] * X[response + 1, j]
        out[1, j] = 1.0 if u > b else 0.0
        out[2, j] = 1.0 if u < -b else 0.0

    return observe


def _gear_system(name: str, state_names: tuple, constants: tuple, kernels: tuple, phase: int | None = None) -> System:
    """One form of the gear: its kernels with the gear's parameters, observables and phase convention.

    Parameters
    ----------
    name : str
    state_names : tuple of str
        The state without the mesh phase (a phase form appends ``theta``).
    constants : tuple of str
        The constants' names without the phase form's ``PHASE_TRIG``.
    kernels : tuple of callable
        ``(drift, jacobian, tangent, noise_direction, noise_direction_jvp)``.
    phase : int or None
        The row of the mesh phase ``theta`` in a phase form; ``None``: the time-forced form.

    Returns
    -------
    solvers.System
    """
    drift, jacobian, tangent, direction, direction_jvp = kernels
    timed = phase is None
    return System(
        name=name,
        state_names=state_names if timed else state_names + ("theta",),
        param_names=PARAM_NAMES if timed else PHASE_PARAM_NAMES,
        constant_names=constants if timed else constants + PHASE_TRIG,
        drift=drift,
        time_terms=mesh_time_terms if timed else no_time_terms,
        jacobian=jacobian,
        tangent=tangent,
        noise_direction=direction,
        noise_direction_jvp=direction_jvp,
        observe=mesh_observer(len(state_names) - 2, phase=phase),
        observable_names=OBSERVABLE_NAMES,
        writes_every_entry=frozenset(COLUMN_FUNCTIONS),  # checked on both sides of each contact (tests)
    )


HELICAL_STATES = tuple(f"x{i}" for i in range(1, 11))
HELICAL_SYSTEM = _gear_system(
    "helical-6dof",
    HELICAL_STATES,
    HELICAL_CONSTANTS,
    (helical_drift, helical_jacobian, helical_tangent, helical_noise_direction, helical_noise_direction_jvp),
)
SPUR_SYSTEM = _gear_system(
    "spur-1dof",
    ("x", "v"),
    SPUR_CONSTANTS,
    (spur_drift, spur_jacobian, spur_tangent, spur_noise_direction, spur_noise_direction_jvp),
)
HELICAL_PHASE_SYSTEM = _gear_system(
    "helical-6dof-phase",
    HELICAL_STATES,
    HELICAL_CONSTANTS,
    (
        helical_phase_drift,
        helical_phase_jacobian,
        helical_phase_tangent,
        helical_phase_noise_direction,
        helical_phase_noise_direction_jvp,
    ),
    phase=10,
)
SPUR_PHASE_SYSTEM = _gear_system(
    "spur-1dof-phase",
    ("x", "v"),
    SPUR_CONSTANTS,
    (
        spur_phase_drift,
        spur_phase_jacobian,
        spur_phase_tangent,
        spur_phase_noise_direction,
        spur_phase_noise_direction_jvp,
    ),
    phase=2,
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
    profile : stochgear.core.profile.Profile or None
        A driven form's speed profile ``w(t)`` (:func:`driven_form`), whose knots follow the five parameters of
        the time form; ``None``: a constant mesh frequency.
    """

    system: System
    response: int
    long_names: tuple[str, ...]
    phase: int | None = None
    profile: object = None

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
        ndarray (5, n), (6, n) for a phase form, (5 + 2 k, n) for a driven form of ``k`` knots
            Rows ``eps, FT, Fe, z55, b`` (and ``w``, or the profile's knots).
        """
        eps = np.atleast_1d(np.asarray(eps, dtype=float))
        P = np.empty((len(self.system.param_names), eps.size))
        P[P_EPS] = eps
        P[P_FT] = params.FT
        P[P_FE] = params.Fe
        P[P_Z55] = params.z55
        P[P_B] = params.b
        if self.profile is not None:
            P[len(PARAM_NAMES) :] = self.profile.rows(eps.size)
        elif self.phase is not None:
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


_DRIVEN: dict = {}


def driven_form(model: GearModel, profile) -> GearModel:
    """The gear driven through a speed profile: the phase form of ``model`` with ``theta' = w(t)``.

    The mesh equation's error forcing follows the speed: ``Fe (w^2 sin(theta + phi_h) - w' cos(theta + phi_h))``
    (:func:`stochgear.models.gear.phase_kernels.driven_terms`). The per-path parameters are the time form's
    five, then the profile's knots; the system is one per form and profile kind (every ramp shares one, a
    table of ``n`` knots one per ``n``, a compiled function one of its own).

    Parameters
    ----------
    model : GearModel
        A phase form.
    profile : stochgear.core.profile.Profile

    Returns
    -------
    GearModel

    Raises
    ------
    ValueError
        For a time-forced form, with the phase form to use.
    """
    if model.phase is None:
        phase_name = next(k for k, v in MODELS.items() if v is PHASE_FORMS[model.name])
        raise ValueError(
            f"a speed profile drives the mesh phase, a state of the phase forms: use model={phase_name!r} "
            f"for the {model.name} pair"
        )
    fn, rows = profile.engine()
    base = HELICAL_PHASE if model.response == 8 else SPUR_PHASE  # a phase or a driven form: its pair's phase form
    key = (base.name, fn)
    if key not in _DRIVEN:
        helical = base.response == 8
        cos_index = H_COS_PHI if helical else S_COS_PHI
        terms = driven_terms(base.phase, cos_index, fn, len(PARAM_NAMES))
        kernels = (helical_phase_functions if helical else spur_phase_functions)(terms)
        constants = HELICAL_CONSTANTS if helical else SPUR_CONSTANTS
        states = HELICAL_STATES if helical else ("x", "v")
        system = _gear_system(base.name.replace("-phase", "-driven"), states, constants, kernels, phase=base.phase)
        names = PARAM_NAMES + profile.row_names()
        _DRIVEN[key] = dataclasses.replace(system, param_names=names)
    system = _DRIVEN[key]
    return GearModel(system, base.response, base.long_names, phase=base.phase, profile=profile)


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
