"""A system with its parameters, forcing period, initial state and response (:class:`Model`), and the cases
it is run for (:class:`Cases`): the gear's eps values, a swept parameter's values, or rows of parameters."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

import solvers
from solvers.checks import check_int, check_real
from stochgear.core.manifest import import_path
from stochgear.models.gear.forms import GearModel, get_model, with_mesh_phase
from stochgear.models.gear.params import GearParams, check_eps, eps_array
from stochgear.noise.combined import Combined

EPS_ATTRS = {"long_name": "mesh-stiffness variation amplitude", "units": "1"}


@dataclass(frozen=True, eq=False)
class Cases:
    """The system part of a :class:`Problem`: what is integrated, and its cases laid out.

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
    inputs : dict
        What identifies the system part in a manifest.
    gear : GearModel or None
    gear_params : GearParams or None
        As in :class:`Problem`.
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
    inputs: dict = field(repr=False)
    gear: GearModel | None = None
    gear_params: GearParams | None = None


def gear_cases(params: GearParams, eps, model, x0, on_phase: bool) -> Cases:
    """The gear's cases: one per eps, from the static equilibrium unless ``x0`` is given.

    Parameters
    ----------
    params : GearParams
    eps : float, array_like (n_cases,) or None
        ``None``: ``params.eps``.
    model : str or GearModel
    x0 : array_like (dim,) or (n_cases, dim) or None
    on_phase : bool
        Run the phase form (a random mesh frequency).

    Returns
    -------
    Cases
    """
    model = with_mesh_phase(get_model(model)) if on_phase else get_model(model)
    eps = eps_array(params.eps if eps is None else eps)
    if eps.ndim != 1:
        raise ValueError(f"eps must be a scalar or a 1-D array; got shape {eps.shape}")
    check_eps(eps)
    x0s = _gear_initial_states(model, params, x0, eps.size)
    return Cases(
        system=model.system,
        params=model.parameters(params, eps),
        constants=model.constants(params),
        x0=x0s,
        period=params.period,
        response=model.response,
        case_name="eps",
        cases=eps,
        case_attrs=EPS_ATTRS,
        model=model.name,
        gear=model,
        gear_params=params,
        inputs=dict(params=params.to_dict(), eps=eps, model=model.name, x0=x0s.T),
    )


def check_user_system(part: Cases, noise) -> None:
    """The first-use check of a user system's derivatives, at the cases' initial states (at most four) and
    the same states moved a little (off any special point), on the rows that carry white noise.

    Parameters
    ----------
    part : Cases
    noise : NoiseModel or Combined
    """
    from solvers.system_check import check_once

    models = noise.models if isinstance(noise, Combined) else (noise,)
    rows = sorted({m.target_row(part.system) for m in models if m.is_random and m.engine_kind == "white"})
    take = slice(0, min(4, part.x0.shape[1]))
    x, p = part.x0[:, take].T, part.params[:, take].T
    moved = x + 0.05 * (1.0 + np.abs(x)) * np.random.default_rng(7).standard_normal(x.shape)
    check_once(part.system, np.vstack([x, moved]), np.vstack([p, p]), part.constants, rows=rows)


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


def _gear_initial_states(model: GearModel, params: GearParams, x0, n_eps: int) -> np.ndarray:
    """``x0`` as (dim, n_eps); ``None`` is the static equilibrium of :meth:`GearModel.equilibrium`. A phase
    form takes the time-forced model's states too, with the phase 0."""
    dim = model.system.dim
    if x0 is None:
        return np.tile(model.equilibrium(params)[:, None], (1, n_eps))
    x0 = numbers(x0, "x0")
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


@dataclass(frozen=True)
class Model:
    """A user system with what every analysis needs: its parameters, constants, period and initial state.

    The gear gets these from :class:`GearParams` and its model; any other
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
    """

    system: solvers.System
    params: np.ndarray
    constants: tuple = ()
    period: float = 1.0
    x0: np.ndarray = None
    response: int = 0
    check: bool = True

    def __post_init__(self):
        system = self.system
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

        Returns
        -------
        str
        """
        return self.system.name

    def row(self, parameter: str) -> int:
        """The row of ``parameter`` in the system's parameters.

        Parameters
        ----------
        parameter : str
            One of ``system.param_names``.

        Returns
        -------
        int

        Raises
        ------
        ValueError
            Naming the allowed parameters.
        """
        if parameter not in self.system.param_names:
            raise ValueError(f"parameter must be one of {self.system.param_names}; got {parameter!r}")
        return self.system.param_names.index(parameter)

    def replace(self, **changes) -> Model:
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Fields and their new values.

        Returns
        -------
        Model
        """
        return dataclasses.replace(self, **changes)

    def cases(self, values=None, parameter: str | None = None) -> Cases:
        """The problem fields of this model: swept over ``values`` of ``parameter``, or its rows of ``params``.

        Parameters
        ----------
        values : array_like (n_cases,) or None
            Values of the swept parameter.
        parameter : str or None
            The swept parameter (default: the rows of a 2-d ``params`` are the cases).

        Returns
        -------
        Cases
            The per-case parameters ``(n_params, n_cases)``, initial states ``(dim, n_cases)``,
            the case coordinate's name, values and attributes, for :class:`Problem`.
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
