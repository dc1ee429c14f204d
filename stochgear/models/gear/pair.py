"""The gear pair as a model like any other: :class:`Gear` gives the problem layer its cases (one per eps) and
the gear's own rules as hooks of :class:`~stochgear.core.model.ModelBase`.

The rules are the gear's alone: the fixed step is checked against the scheme's linear stability limit at the
stiffest mesh state; a perturbation that can make the mesh stiffness negative is warned about; a random mesh
frequency runs the phase form (the mesh phase a state); the contact level of the first-passage analysis is
the half-backlash ``b``; the Lyapunov spectrum sums to the constant Jacobian trace; the stationary
statistics stream the mesh observables and add the contact indicators.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

import solvers
from stochgear.core.model import Cases, ModelBase, numbers
from stochgear.core.profile import Profile
from stochgear.models.gear.checks import warn_if_stiffness_can_turn_negative
from stochgear.models.gear.forms import GearModel, driven_form, get_model, with_mesh_phase
from stochgear.models.gear.indicators import OBSERVED, contact_indicators
from stochgear.models.gear.kernels import PARAM_NAMES
from stochgear.models.gear.params import EPS_RANGE, GearParams, check_eps, eps_array
from stochgear.noise.combined import targets

EPS_ATTRS = {"long_name": "mesh-stiffness variation amplitude", "units": "1"}


@dataclass(frozen=True)
class Gear(ModelBase):
    """The gear pair: its parameters, its form and initial state; the cases are eps values.

    ``sg.bifurcation(sg.GearParams(), eps)`` runs ``Gear(sg.GearParams())``; ``Gear`` is what names the spur
    pair or a start off the static equilibrium: ``sg.bifurcation(Gear(params, "spur", x0=x0), eps)``.

    Attributes
    ----------
    params : GearParams
    model : str or GearModel
        ``"helical"`` (the default), ``"spur"``, or their phase forms (``"helical-phase"``, ...). A random
        mesh frequency (a noise on ``"w"``) runs the phase form of the time form given.
    x0 : array_like (dim,) or (n_cases, dim) or None
        Initial states; ``None`` is the static equilibrium (:meth:`GearModel.equilibrium`). A phase form
        takes the time form's states too, with the phase 0.
    speed : stochgear.core.profile.Profile or None
        The mesh frequency as a function of time, ``w(t) > 0`` (a run-up or coast-down): the phase form runs
        with ``theta' = w(t)`` and the error's forcing follows the speed
        (:func:`~stochgear.models.gear.forms.driven_form`). Only a phase form takes one; ``params.w`` is then
        the reference the kernels scale by, and the forcing period is that of the fastest speed.
    """

    params: GearParams = field(default_factory=GearParams)
    model: str | GearModel = "helical"
    x0: np.ndarray | None = None
    speed: Profile | None = None

    def __post_init__(self):
        if not isinstance(self.params, GearParams):
            raise ValueError(f"params must be a GearParams; got {type(self.params).__name__}")
        model = get_model(self.model)
        if self.speed is not None:
            if not isinstance(self.speed, Profile):
                raise ValueError(f"speed must be a stochgear.Profile or None; got {type(self.speed).__name__}")
            self.speed.check_positive("the mesh frequency w")
            model = driven_form(model, self.speed)
        object.__setattr__(self, "model", model)
        if self.x0 is not None:
            object.__setattr__(self, "x0", numbers(self.x0, "x0"))

    @property
    def name(self) -> str:
        """The form's name (``helical-6dof``, ...).

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.name`.
        """
        return self.model.name

    @property
    def default_parameter(self) -> str:
        """The gear's cases are eps values.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.default_parameter`.
        """
        return "eps"

    @property
    def phase(self) -> int | None:
        """The state index of the mesh phase in a phase form, else ``None``.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.phase`.
        """
        return self.model.phase

    @property
    def period(self) -> float:
        """The mesh period ``2 pi / w``: the forcing period of every time form (of the fastest speed of a profile).

        Returns
        -------
        float
        """
        return self.params.period if self.speed is None else 2.0 * math.pi / self.speed.extremes[1]

    @property
    def phase_rate(self) -> float:
        """The mesh frequency ``w``: how fast a phase form's phase turns (a profile's slowest).

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.phase_rate`.
        """
        return self.params.w if self.speed is None else self.speed.extremes[0]

    @property
    def state_units(self) -> str:
        """``"dimensionless"``: the gear's state is over the half-backlash, its time over ``1 / omega_n``.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.state_units`.
        """
        return "dimensionless"

    @property
    def period_name(self) -> str:
        """``"mesh period"``: the gear's word for its forcing period.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.period_name`.
        """
        return "mesh period"

    @property
    def contact_level(self) -> float:
        """The half-backlash ``b``: ``x9`` below it is contact loss.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.contact_level`.
        """
        return self.params.b

    @property
    def load_quantity(self) -> str:
        """The dynamic mesh force ``k55 f(x9) + 2 z55 x10``: what the fatigue analysis counts.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.load_quantity`.
        """
        return "mesh_force"

    def driven(self, profile, parameter: str | None = None) -> Gear:
        """The gear with its mesh frequency following ``profile`` (``speed=profile``; a phase form only).

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.driven`; ``parameter`` is ``None`` or
        ``"w"``.
        """
        if parameter not in (None, "w"):
            raise ValueError(f"a profile drives the gear's mesh frequency w; got parameter={parameter!r}")
        return self.replace(speed=profile)

    def replace(self, **changes) -> Gear:
        """A copy with some of ``params``, ``model``, ``x0``, ``speed`` changed (checked again).

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.replace`.
        """
        return dataclasses.replace(self, **changes)

    def parameter_bounds(self, parameter: str) -> tuple[float, float]:
        """The allowed range of eps, ``[0, 1]``.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.parameter_bounds`.
        """
        self.row(parameter)
        return EPS_RANGE

    def row(self, parameter: str) -> int:
        """The row of eps in the per-path parameters: the gear sweeps eps and no other parameter.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.row`.
        """
        if parameter != "eps":
            raise ValueError(f"the gear sweeps eps; got parameter={parameter!r}")
        return 0

    def cases(self, values=None, parameter: str | None = None, noise=None) -> Cases:
        """One case per eps (``values``; ``None``: ``params.eps``), from the static equilibrium unless ``x0`` is
        given; ``parameter`` is ``None`` or ``"eps"``, and a random mesh frequency (a noise on ``"w"``) runs the
        phase form.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.cases`.
        """
        if parameter not in (None, "eps"):
            self.row(parameter)
        on_phase = noise is not None and noise.is_random and "w" in targets(noise)
        if self.speed is not None and noise is not None and noise.is_random:
            off = [target for target in targets(noise) if target not in PARAM_NAMES]
            if off:
                raise ValueError(
                    f"a gear driven by a speed profile takes noise on {PARAM_NAMES}; got target {off[0]!r} "
                    "(its mesh frequency follows the profile)"
                )
        model = with_mesh_phase(self.model) if on_phase else self.model
        eps = eps_array(self.params.eps if values is None else values)
        if eps.ndim != 1:
            raise ValueError(f"eps must be a scalar or a 1-D array; got shape {eps.shape}")
        check_eps(eps)
        x0 = _initial_states(model, self.params, self.x0, eps.size)
        return Cases(
            system=model.system,
            params=model.parameters(self.params, eps),
            constants=model.constants(self.params),
            x0=x0,
            period=self.period,
            response=model.response,
            case_name="eps",
            cases=eps,
            case_attrs=EPS_ATTRS,
            model=model.name,
            source=self.replace(model=model),
            inputs=dict(params=self.params.to_dict(), eps=eps, model=model.name, x0=x0.T)
            | ({} if self.speed is None else {"speed": self.speed.describe()}),
        )

    def check_problem(self, problem) -> None:
        """The step against the scheme's stability limit, and the negative-stiffness warning.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.check_problem`.

        Raises
        ------
        ValueError
            For a fixed step beyond the stability limit of the method at the stiffest mesh state.
        """
        _check_step(problem, self)
        warn_if_stiffness_can_turn_negative(
            problem.noise, problem.cases, problem.realisation_ids, problem.seed, problem.noise_row
        )

    def jacobian_trace(self) -> float:
        """The gear's constant Jacobian trace: what a Lyapunov spectrum sums to.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.jacobian_trace`.
        """
        return self.model.jacobian_trace(self.params)

    def observed(self, system: solvers.System, response: int) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """What the stationary statistics always stream, and the default joint density.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.observed`.
        """
        names = system.quantity_names
        pair = (names[response], names[response + 1])  # the response is a displacement, then its velocity
        return pair + OBSERVED, pair

    def indicators(self, mean, variance, maximum, quantities, response: str, case: str) -> tuple[dict, dict]:
        """The contact indicators of the stationary statistics
        (:func:`stochgear.models.gear.indicators.contact_indicators`).

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.indicators`.
        """
        return contact_indicators(mean, variance, maximum, quantities, response, case)


def _initial_states(model: GearModel, params: GearParams, x0, n_eps: int) -> np.ndarray:
    """``x0`` as (dim, n_eps); ``None`` is the static equilibrium of :meth:`GearModel.equilibrium`. A phase
    form takes the time-forced model's states too, with the phase 0."""
    dim = model.system.dim
    if x0 is None:
        return np.tile(model.equilibrium(params)[:, None], (1, n_eps))
    if model.phase is not None and x0.shape in ((dim - 1,), (n_eps, dim - 1)):
        x0 = np.insert(x0, model.phase, 0.0, axis=-1)
    if x0.shape == (dim,):
        x0 = np.tile(x0[:, None], (1, n_eps))
    elif x0.shape == (n_eps, dim):
        x0 = x0.T.copy()
    else:
        raise ValueError(f"x0 must have shape ({dim},) or (n_eps={n_eps}, {dim}); got {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise ValueError("x0 must be finite")
    return x0


def _check_step(problem, gear: Gear) -> None:
    """Refuse a fixed step beyond the scheme's linear stability limit for the gear.

    The limit uses the eigenvalues of the Jacobian in contact at the largest
    stiffness ``1 + eps_max`` and out of contact (:meth:`GearModel.stiffest_eigenvalues`).
    """
    spec = solvers.METHOD_TABLE[problem.method]
    if spec.adaptive:
        return
    eps_max = float(problem.cases.max())
    h_max = solvers.max_stable_step(spec.tableau, gear.model.stiffest_eigenvalues(gear.params, eps_max))
    minimum = math.ceil(problem.period / h_max)
    if problem.steps_per_period < minimum:
        raise ValueError(
            f"steps_per_period={problem.steps_per_period} is beyond the stability limit of {problem.method!r} "
            f"for the {problem.model} model (eps up to {eps_max}); use at least {minimum}"
            + (" (256 recommended)" if minimum <= 256 else "")
        )
