"""A system with its parameters, forcing period, initial state and response (:class:`Model`), and the cases
it is run for (:class:`Cases`): the gear's eps values, a swept parameter's values, or rows of parameters."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

import solvers
from solvers.checks import check_int, check_real
from solvers.profiles import drive_parameter
from stochgear.core.manifest import import_path
from stochgear.core.profile import Profile
from stochgear.noise.combined import Combined


class ModelBase:
    """What the problem layer asks of a model: its cases, and the hooks of its own rules.

    A model lays out its cases (:meth:`cases`) and may add rules of its own through the hooks below, whose
    defaults add nothing. :class:`Model` (any :class:`solvers.System`) and the gear
    (:class:`stochgear.models.gear.pair.Gear`) are the two in the package.
    """

    @property
    def name(self) -> str:
        """The model's name, for titles and manifests."""
        raise NotImplementedError

    @property
    def default_parameter(self) -> str | None:
        """The parameter the cases sweep when none is named (the gear: ``"eps"``), or ``None``."""
        return None

    @property
    def phase(self) -> int | None:
        """The state index of the forcing's phase (a phase form), or ``None`` for a time-forced system."""
        return None

    @property
    def phase_rate(self) -> float:
        """How fast the phase turns (a phase form's forcing frequency)."""
        raise NotImplementedError("a time-forced model has no phase")

    @property
    def contact_level(self) -> float | None:
        """A level the first-passage analysis crosses when given none (the gear: its half-backlash), or ``None``."""
        return None

    @property
    def state_units(self) -> str:
        """The unit of the state, as the figures write it (the gear: ``"dimensionless"``, its time too; ``""``:
        none given).

        Returns
        -------
        str
        """
        return ""

    @property
    def period_name(self) -> str:
        """What a figure calls the forcing period (the gear: ``"mesh period"``).

        Returns
        -------
        str
        """
        return "forcing period"

    @property
    def load_quantity(self) -> str | None:
        """The quantity whose fatigue damage the fatigue analysis counts when given none (the gear: its dynamic
        mesh force), or ``None``."""
        return None

    def driven(self, profile, parameter: str | None = None) -> ModelBase:
        """The model with a parameter following a profile in time (a run-up's speed).

        Parameters
        ----------
        profile : stochgear.core.profile.Profile
        parameter : str or None
            The parameter driven; ``None``: the model's own (the gear's mesh frequency).

        Returns
        -------
        ModelBase

        Raises
        ------
        ValueError
            By default: the model has none.
        """
        raise ValueError(f"model {self.name!r} has no parameter a profile can drive")

    def cases(self, values=None, parameter: str | None = None, noise=None) -> Cases:
        """The cases of a run.

        Parameters
        ----------
        values : array_like (n_cases,) or None
            Values of the swept parameter.
        parameter : str or None
            The swept parameter.
        noise : NoiseModel, Combined or None
            The run's noise (a model may choose its form by it).

        Returns
        -------
        Cases
        """
        raise NotImplementedError

    def row(self, parameter: str) -> int:
        """The row of ``parameter`` in the per-path parameters; a ``ValueError`` for a parameter the model does
        not have names those it has.

        Parameters
        ----------
        parameter : str

        Returns
        -------
        int
        """
        raise NotImplementedError

    def replace(self, **changes) -> ModelBase:
        """A copy with some fields changed (checked again).

        Parameters
        ----------
        **changes
            Fields and their new values.

        Returns
        -------
        ModelBase
        """
        raise NotImplementedError

    def parameter_bounds(self, parameter: str) -> tuple[float, float]:
        """The range a continuation of ``parameter`` stays in (default: unbounded).

        Parameters
        ----------
        parameter : str

        Returns
        -------
        tuple of float
        """
        self.row(parameter)
        return (-np.inf, np.inf)

    def check_problem(self, problem) -> None:
        """The model's own checks of a built problem (default none).

        Parameters
        ----------
        problem : stochgear.core.problem.Problem
        """

    def jacobian_trace(self) -> float | None:
        """A constant Jacobian trace (what a Lyapunov spectrum sums to), or ``None`` when it is not constant.

        Returns
        -------
        float or None
        """
        return None

    def observed(self, system: solvers.System, response: int) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """The quantities the stationary statistics always stream for this model, and the default joint pair.

        Parameters
        ----------
        system : solvers.System
        response : int

        Returns
        -------
        quantities, joint : tuple of str
            Both empty by default.
        """
        return (), ()

    def indicators(self, mean, variance, maximum, quantities, response: str, case: str) -> tuple[dict, dict]:
        """The model's own indicators from the streamed statistics (default none).

        Parameters
        ----------
        mean, variance, maximum : ndarray (n_cases, realisations, n_quantities)
        quantities : list of str
        response : str
        case : str

        Returns
        -------
        variables, coords : dict
        """
        return {}, {}


@dataclass(frozen=True, eq=False)
class Cases:
    """The system part of a :class:`~stochgear.core.problem.Problem`: what is integrated, and its cases laid out.

    Attributes
    ----------
    system : solvers.System
    params : ndarray (n_params, n_cases)
    constants : tuple
    x0 : ndarray (dim, n_cases)
    period : float
    response : int
    case_name : str
    cases : ndarray (n_cases,)
    case_attrs : dict
    model : str
        The model's name.
    source : ModelBase
        The model the cases came from (with its hooks).
    inputs : dict
        What identifies the system part in a manifest.
    """

    system: solvers.System
    params: np.ndarray
    constants: tuple
    x0: np.ndarray
    period: float
    response: int
    case_name: str
    cases: np.ndarray
    case_attrs: dict
    model: str
    source: ModelBase
    inputs: dict = field(repr=False)


def check_user_system(problem) -> None:
    """The first-use check of a user system's derivatives, at the cases' initial states (at most four) and
    the same states moved a little (off any special point), on the rows that carry white noise.

    Parameters
    ----------
    problem : stochgear.core.problem.Problem
    """
    from solvers.system_check import check_once

    noise, system = problem.noise, problem.system
    models = noise.models if isinstance(noise, Combined) else (noise,)
    rows = sorted({m.target_row(system) for m in models if m.is_random and m.engine_kind == "white"})
    take = slice(0, min(4, problem.x0.shape[1]))
    x, p = problem.x0[:, take], problem.params[:, take]
    moved = x + 0.05 * (1.0 + np.abs(x)) * np.random.default_rng(7).standard_normal(x.shape)
    check_once(system, np.hstack([x, moved]), np.hstack([p, p]), problem.constants, rows=rows)


def as_model(system) -> ModelBase:
    """``system`` as a :class:`ModelBase`: a model itself, or what stands for one (an object with an
    ``as_model()`` method: a ``GearParams`` stands for the helical gear).

    Parameters
    ----------
    system : ModelBase or an object with ``as_model()``

    Returns
    -------
    ModelBase

    Raises
    ------
    ValueError
        For anything else, naming what is allowed (a bare :class:`solvers.System` needs its parameters,
        constants, period and initial state: a :class:`Model`).
    """
    if isinstance(system, ModelBase):
        return system
    convert = getattr(system, "as_model", None)
    if callable(convert) and not isinstance(system, type):
        model = convert()
        if isinstance(model, ModelBase):
            return model
    if isinstance(system, solvers.System):
        raise ValueError(
            "a solvers.System needs its parameters, constants, forcing period and initial state: pass "
            "stochgear.Model(system, params=..., constants=..., period=..., x0=...)"
        )
    raise ValueError(
        "system must be a stochgear.Model, or the gear (stochgear.Gear, or its stochgear.GearParams); "
        f"got {type(system).__name__}"
    )


def numbers(value, name: str) -> np.ndarray:
    """``value`` as a float array, or a ``ValueError`` naming ``name`` when it holds something else.

    Parameters
    ----------
    value : array_like
    name : str
        The argument, for the error.

    Returns
    -------
    ndarray of float
    """
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        shown = repr(value) if len(repr(value)) < 80 else repr(value)[:77] + "..."
        raise ValueError(f"{name} must be a number or an array of numbers; got {shown}") from None


@dataclass(frozen=True)
class Model(ModelBase):
    """A user system with what every analysis needs: its parameters, constants, period and initial state.

    The gear gets these from :class:`~stochgear.models.gear.params.GearParams` and its model; any other
    :class:`solvers.System` declares them here, once, and then takes every
    analysis: ``sg.bifurcation(model, values, parameter="gamma")``,
    ``sg.continuation(model, (lo, hi), parameter="omega")``, ...

    Attributes
    ----------
    system : solvers.System
    params : array (n_params,) or (n_cases, n_params), or dict
        Parameter values in the order of ``system.param_names`` (a dict names them all).
    constants : sequence
        The system's shared constants, in the order of ``system.constant_names``.
    period : float
        The forcing period ``T`` (section, renormalisation and continuation
        interval; an autonomous system takes any interval it should be sampled at).
    x0 : array (dim,) or (n_cases, dim)
        Initial state(s).
    response : int or str
        The response coordinate (state index or name): the Poincare and maxima coordinate.
    check : bool
        Check the system's Jacobian, tangent and noise directions against central differences of its
        drift, with bounds-checked copies of its functions, the first time this system is used on this
        machine (:func:`solvers.system_check.check_once`; a wrong derivative is a
        :class:`~solvers.system_check.SystemCheckError` before any work). ``False`` skips it.
    units : str
        The unit of the state, as the figures label it (``"x (m)"``; default ``""``: the names alone).
    """

    system: solvers.System
    params: np.ndarray
    constants: tuple = ()
    period: float = 1.0
    x0: np.ndarray = None
    response: int = 0
    check: bool = True
    units: str = ""

    def __post_init__(self):
        system = self.system
        if not isinstance(self.units, str):
            raise ValueError(f"units must be a string (the figures' label of the state's unit); got {self.units!r}")
        if not isinstance(system, solvers.System):
            raise ValueError(f"system must be a solvers.System; got {type(system).__name__}")
        dim, names = system.dim, system.param_names
        params = self.params
        if isinstance(params, dict):
            unknown = set(params) - set(names)
            if unknown or len(params) != len(names):
                raise ValueError(f"params as a dict must name each of {names} once; got {sorted(params)}")
            params = [params[n] for n in names]
        if self.x0 is None or params is None:
            raise ValueError("a user-defined system needs x0, params and constants, and its forcing period")
        x0 = np.atleast_2d(numbers(self.x0, "x0"))
        P = np.atleast_2d(numbers(params, "params"))
        if x0.ndim != 2 or x0.shape[1] != dim:
            raise ValueError(f"x0 must have shape ({dim},) or (n_cases, {dim}); got {np.shape(self.x0)}")
        if P.ndim != 2 or P.shape[1] != len(names):
            raise ValueError(
                f"params must have shape ({len(names)},) or (n_cases, {len(names)}) for the "
                f"parameters {names}; got {np.shape(params)}"
            )
        if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(P))):
            raise ValueError("x0 and params must be finite")
        n = max(x0.shape[0], P.shape[0])
        if x0.shape[0] not in (1, n) or P.shape[0] not in (1, n):
            raise ValueError(f"x0 and params must have the same number of cases; got {x0.shape[0]} and {P.shape[0]}")
        if len(tuple(self.constants)) != len(system.constant_names):
            raise ValueError(
                f"constants must hold the {len(system.constant_names)} values "
                f"{system.constant_names}; got {len(tuple(self.constants))}"
            )
        response = state_index(system, self.response, "response")
        object.__setattr__(self, "params", P)
        object.__setattr__(self, "x0", x0)
        object.__setattr__(self, "constants", tuple(self.constants))
        object.__setattr__(self, "period", check_real(self.period, "period", low=0.0, low_open=True))
        object.__setattr__(self, "response", response)

    @property
    def name(self) -> str:
        """The system's name.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.name`.
        """
        return self.system.name

    @property
    def state_units(self) -> str:
        """The model's ``units``.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.state_units`.
        """
        return self.units

    def row(self, parameter: str) -> int:
        """The row of ``parameter`` in the system's parameters, any of its ``param_names``.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.row`.
        """
        if parameter not in self.system.param_names:
            raise ValueError(self.system.not_a_parameter(parameter, "parameter"))
        return self.system.param_names.index(parameter)

    def check_problem(self, problem) -> None:
        """The first-use check of the system's derivatives (:func:`check_user_system`), unless ``check`` is off.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.check_problem`.
        """
        if self.check:
            check_user_system(problem)

    def driven(self, profile, parameter: str | None = None) -> Model:
        """The model with ``parameter`` following ``profile`` (:func:`solvers.profiles.drive_parameter`).

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.driven`; ``parameter`` is required, one
        of the system's ``param_names``. The profile's knots are appended to every case's parameters.
        """
        if not isinstance(profile, Profile):
            raise ValueError(f"profile must be a stochgear.Profile; got {type(profile).__name__}")
        if parameter is None:
            raise ValueError(f"driving a user model needs parameter= one of {self.system.param_names}")
        row = self.row(parameter)
        fn, rows = profile.engine()
        system = drive_parameter(self.system, row, fn, rows)
        P = np.hstack([self.params, profile.rows(self.params.shape[0]).T])
        P[:, row] = profile.evaluate(0.0)[0]
        return dataclasses.replace(self, system=system, params=P)

    def replace(self, **changes) -> Model:
        """A copy with some fields changed (validated again).

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.replace`.
        """
        return dataclasses.replace(self, **changes)

    def cases(self, values=None, parameter: str | None = None, noise=None) -> Cases:
        """The problem fields of this model: swept over ``values`` of ``parameter``, or its rows of ``params``.

        Parameters and returns as :meth:`stochgear.core.model.ModelBase.cases`.
        """
        names = self.system.param_names
        P, x0 = self.params, self.x0
        if parameter is not None:
            row = self.row(parameter)
            if values is None:
                raise ValueError(f"sweeping {parameter!r} needs its values")
            cases = np.atleast_1d(np.asarray(values, dtype=float))
            if cases.ndim != 1 or cases.size == 0 or not np.all(np.isfinite(cases)):
                raise ValueError(f"the values of {parameter!r} must be a non-empty finite 1-D array; got {values!r}")
            if P.shape[0] != 1:
                raise ValueError(f"with a swept parameter, params must be one row of shape ({len(names)},)")
            P = np.repeat(P, cases.size, axis=0)
            P[:, row] = cases
            case_name, case_attrs = parameter, {"long_name": f"swept parameter {parameter}"}
        else:
            if values is not None:
                raise ValueError("values need a swept parameter (parameter=...) for a user-defined system")
            cases = None
            case_name, case_attrs = "case", {"long_name": "case index"}
        n = max(x0.shape[0], P.shape[0])
        if x0.shape[0] not in (1, n):
            raise ValueError(f"x0 must have one row or one per case ({n}); got {x0.shape[0]}")
        return Cases(
            system=self.system,
            params=np.broadcast_to(P, (n, len(names))).T.copy(),
            constants=self.constants,
            x0=np.broadcast_to(x0, (n, self.system.dim)).T.copy(),
            period=self.period,
            response=self.response,
            case_name=case_name,
            cases=np.arange(n) if cases is None else cases,
            case_attrs=case_attrs,
            model=self.name,
            source=self,
            inputs=dict(
                system=self.name,
                system_path=import_path(self.system),
                x0=self.x0,
                params=self.params,
                constants=self.constants,
                period=self.period,
                response=self.response,
                parameter=parameter,
                values=None if cases is None else cases,
            ),
        )


def state_index(system: solvers.System, value, argument: str) -> int:
    """The state index that ``value`` names.

    Parameters
    ----------
    system : solvers.System
    value : str or int
        One of ``system.state_names``, or an index ``0 .. dim - 1``.
    argument : str
        The argument's name, for the error message.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        Naming ``argument`` and the states.
    """
    if isinstance(value, str):
        if value not in system.state_names:
            raise ValueError(f"{argument} must be one of the states {system.state_names}; got {value!r}")
        return system.state_names.index(value)
    return check_int(value, argument, 0, system.dim - 1)
