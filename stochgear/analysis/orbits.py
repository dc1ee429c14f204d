r"""Periodic orbits of a deterministic model, their Floquet multipliers, and continuation in one parameter.

A brute-force diagram shows where the regimes change only to its grid and only
for the attractor its initial state finds. Here the period-``k`` orbits are
solved for directly (shooting on the stroboscopic map at ``t = (j + phase) T``,
:mod:`solvers.periodic`), stable or not, and continued in ``eps`` by
pseudo-arclength; the fold (multiplier ``+1``: the jump), period-doubling (``-1``)
and Neimark-Sacker (a complex pair on the unit circle: the onset of
quasi-periodic motion) points are located on them.

The map is integrated by ``dopri5`` with the variational equations in its error
norm: the backlash makes the Jacobian jump where the teeth separate or meet, and
a fixed step there makes the monodromy wrong by O(h) (measured: the fixed-step
Newton iteration stalls once the orbit loses contact).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import xarray as xr

from solvers.checks import check_int, check_real
from solvers.periodic import (
    ArcSteps,
    Branch,
    Orbit,
    PeriodMap,
    ShootingError,
    continue_branch,
    period_doubled_branch,
    shoot,
)
from stochgear.core.manifest import make_manifest, stamp
from stochgear.core.model import as_model
from stochgear.core.registry import analysis

KIND_LABELS = {"fold": "F", "period-doubling": "PD", "neimark-sacker": "NS", "branch-point": "BP"}


@dataclass(frozen=True)
class _Target:
    """What the shooting needs of the gear or of a user :class:`~stochgear.core.model.Model`."""

    system: object
    base: np.ndarray  # (n_params,)
    constants: tuple
    row: int  # the free parameter's row
    period: float
    x0: np.ndarray  # (dim,): the default start of the simulated guess
    response: int
    parameter: str
    bounds: tuple  # the allowed range of the parameter
    inputs: dict


def _target(system, parameter) -> _Target:
    """What the shooting needs of a model: its system, base parameters, the free parameter's row and range,
    and the default start of the simulated guess (the model's initial state; the gear's static equilibrium)."""
    model = as_model(system)
    parameter = model.default_parameter if parameter is None else parameter
    if parameter is None:
        raise ValueError("a user model needs the continued parameter: parameter= one of its param_names")
    row = model.row(parameter)
    # the model's own swept parameter (the gear's eps) is set by the shooting; a user model keeps its row
    part = model.cases([0.0], parameter) if parameter == model.default_parameter else model.cases()
    if model.phase is not None or part.source.phase is not None:
        raise ValueError(
            f"model {model.name!r} carries the forcing phase as a state (for a random frequency); periodic "
            "orbits and continuation are deterministic: use its time-forced form"
        )
    if part.params.shape[1] != 1:
        raise ValueError("the model must have one row of params and one x0 for periodic orbits")
    inputs = {k: v for k, v in part.inputs.items() if k not in ("eps", "values")}
    return _Target(
        part.system,
        part.params[:, 0].copy(),
        part.constants,
        row,
        part.period,
        part.x0[:, 0].copy(),
        part.response,
        parameter,
        model.parameter_bounds(parameter),
        inputs | {"parameter": parameter} if "system" in inputs else inputs,
    )


def period_map(
    system,
    *,
    parameter: str | None = None,
    phase: float = 0.0,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> PeriodMap:
    """The stroboscopic map at ``t = (j + phase) T`` with one parameter free.

    ``P(x, p)`` takes the state at ``t0 = phase T`` to the state one forcing period ``T`` later
    (``dopri5``), with the monodromy ``dP/dx`` and the parameter derivative ``dP/dp`` from the
    variational equations integrated alongside.

    Parameters
    ----------
    system : Model, Gear or GearParams
        What is run, as :func:`~stochgear.core.model.as_model` takes it (a ``GearParams``: the helical gear).
    parameter : str or None
        The free parameter, one of the system's ``param_names`` (default: the model's, the gear's eps;
        required for a user model).
    phase : float in [0, 1)
    rtol, atol : float
        ``dopri5`` tolerances of the map and its variational columns.

    Returns
    -------
    solvers.periodic.PeriodMap
    """
    return _period_map(_target(system, parameter), phase, rtol, atol)


def _period_map(target: _Target, phase, rtol, atol) -> PeriodMap:
    phase = check_real(phase, "phase", low=0.0, high=1.0, high_open=True)
    rtol = check_real(rtol, "rtol", low=0.0, low_open=True)
    atol = check_real(atol, "atol", low=0.0, low_open=True)
    return PeriodMap(
        target.system,
        target.base,
        target.constants,
        target.row,
        target.period,
        t0=phase * target.period,
        rtol=rtol,
        atol=atol,
    )


def periodic_orbit(
    system,
    value: float | None = None,
    *,
    parameter: str | None = None,
    period: int = 1,
    transient: int = 300,
    phase: float = 0.0,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> Orbit:
    """The period-``period`` orbit at parameter value ``eps``, by Newton from a guess taken from simulation.

    Newton's method solves ``P^k(x) - x = 0`` (``k = period``, ``P`` the :func:`period_map`) from the
    state after ``transient`` simulated periods. The multipliers are the eigenvalues of the monodromy
    ``dP^k/dx`` at the solution; the orbit is stable when every one lies inside the unit circle.

    Parameters
    ----------
    system : Model, Gear or GearParams
        What is run, as :func:`~stochgear.core.model.as_model` takes it (a ``GearParams``: the helical gear).
    value : float
        The free parameter's value at the orbit.
    parameter : str or None
        The free parameter, one of the system's ``param_names`` (default: the model's, the gear's eps;
        required for a user model).
    period : int
        The orbit's period in forcing periods.
    transient : int
        Forcing periods simulated before Newton starts.
    phase : float
        Section phase in [0, 1): the map from ``t = (j + phase) T``.
    rtol : float
        Relative tolerance of ``dopri5`` (the map and its variational columns).
    atol : float
        Absolute tolerance of ``dopri5``.

    Returns
    -------
    solvers.periodic.Orbit
        ``x`` the section point, ``multipliers`` by decreasing modulus, ``stable``.

    Raises
    ------
    solvers.periodic.ShootingError
        If Newton does not converge (the attractor found may have another period, or none).
    """
    target = _target(system, parameter)
    if value is None:
        raise ValueError(f"value is required: the value of {target.parameter} the orbit is at")
    value = check_real(value, target.parameter, low=target.bounds[0], high=target.bounds[1])
    period = check_int(period, "period", 1, 64)
    transient = check_int(transient, "transient", 0)
    pmap = _period_map(target, phase, rtol, atol)
    return _orbit(pmap, target, value, period, transient)


def _orbit(pmap: PeriodMap, target: _Target, value: float, period: int, transient: int):
    x = target.x0
    if transient > 0:
        value_ = pmap(x, value, transient, derivatives=False)
        if not value_.ok:
            raise ShootingError(f"the simulated guess diverged at {target.parameter}={value}")
        x = value_.x_end
    return shoot(pmap, x, value, period)


def continued_orbit(system, continued: xr.Dataset, point: int) -> Orbit:
    """The orbit at one point of a :func:`continuation` result, as :func:`periodic_orbit` returns it.

    Newton starts from the point's ``fixed_point`` at its parameter value, on the result's own section and
    tolerances (from its manifest), so it stops at once on the branch; the orbit then carries the monodromy
    and the parameter derivative the analyses of an orbit need (:func:`stochgear.linear_response`).

    Parameters
    ----------
    system : Model, System or GearParams
        The system ``continued`` was computed for.
    continued : xarray.Dataset
        A :func:`continuation` result.
    point : int
        The index along its ``point`` dimension (any branch, stable or not).

    Returns
    -------
    solvers.periodic.Orbit

    Raises
    ------
    ValueError
        Before any integration, when ``continued`` is not a continuation result of a system of this size, or
        ``point`` is out of range.
    """
    record = json.loads(continued.attrs.get("manifest", "{}"))
    if record.get("analysis") != "continuation":
        raise ValueError("continued must be a stochgear.continuation result (its manifest names the analysis)")
    point = check_int(point, "point", 0, continued.sizes["point"] - 1)
    inputs, name = record["inputs"], continued.attrs["parameter"]
    target = _target(system, name)
    if target.system.dim != continued.sizes["state"]:
        raise ValueError(
            f"continued has {continued.sizes['state']} states; the system given has {target.system.dim}: "
            "pass the system it was computed for"
        )
    pmap = _period_map(target, inputs["phase"], inputs["rtol"], inputs["atol"])
    at = continued.isel(point=point)
    return shoot(pmap, at.fixed_point.values, float(at[name]), int(at.period))


class ContinuationStartError(ValueError):
    """The first orbit of a continuation was not found (its message says what to try)."""


# the arclength steps' flat keywords of the earlier signature, and of every manifest
STEP_KEYWORDS = {"ds": "ds", "ds_max": "ds_max", "max_points": "max_points"}


def _replay(inputs: dict) -> dict:
    """A manifest's inputs as :func:`continuation` takes them: the span under its name, the steps as one
    :class:`~solvers.periodic.ArcSteps`."""
    steps = ArcSteps(**{name: inputs[name] for name in (*STEP_KEYWORDS, "ds_min") if name in inputs})
    rest = {k: v for k, v in inputs.items() if k not in STEP_KEYWORDS and k != "ds_min"}
    return rest | {"span": tuple(inputs["eps_range"]), "steps": steps}


@analysis("continuation", replay=_replay, groups={"steps": (ArcSteps, STEP_KEYWORDS)})
def continuation(
    system,
    span=(0.0, 1.0),
    *,
    parameter: str | None = None,
    max_period: int = 4,
    steps: ArcSteps = ArcSteps(),
    phase: float = 0.0,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    locate_tol: float = 1e-10,
    transient: int = 300,
    start="low",
    direction: int | None = None,
) -> xr.Dataset:
    """Continue the period-1 branch over ``span`` and the period-doubled branches born from it.

    The first orbit (``start``: the period-1 orbit at either end of ``span``, found from simulation as
    :func:`periodic_orbit` does, or a given orbit or point) is continued by pseudo-arclength
    (:func:`solvers.periodic.continue_branch`) through its folds, up or down in the parameter, until the
    parameter leaves the range. At each period-doubling point of a period-``k``
    branch with ``2k <= max_period`` the period-``2k`` branch is started and continued the
    same way (it stops when it leaves the range or falls back onto its parent).

    Parameters
    ----------
    system : Model, Gear or GearParams
        What is run, as :func:`~stochgear.core.model.as_model` takes it (a ``GearParams``: the helical gear).
    span : (float, float)
        The parameter's range, ``low < high`` (the gear's eps within [0, 1]).
    parameter : str or None
        The free parameter, one of the system's ``param_names`` (default: the model's, the gear's eps;
        required for a user model).
    max_period : int
        Period-doubled branches are followed up to this period.
    steps : solvers.periodic.ArcSteps
        The first, smallest and largest arclength step and the points per branch at most (``ds``,
        ``ds_max``, ``max_points`` of the earlier signature fold into it, for one release).
    phase, rtol, atol
        As :func:`periodic_orbit` takes them.
    locate_tol : float
        Arclength tolerance of the located bifurcations.
    transient : int
        Forcing periods simulated from the model's initial state (the gear's static equilibrium) for the first
        orbit's guess.
    start : {"low", "high"}, solvers.periodic.Orbit, array_like (dim,) or dict
        Where the first branch starts: the period-1 orbit at ``span[0]`` (``"low"``) or ``span[1]``
        (``"high"``), found by simulation then Newton; an orbit (:func:`periodic_orbit`, or ``{"x", "value",
        "period"}``, its record in a manifest) at a value inside ``span``, of any period; or a state on the
        section, Newton's guess for the period-1 orbit at the end the continuation leaves from.
    direction : {1, -1} or None
        Up (``1``) or down (``-1``) in the parameter from the start; ``None``: into the span, up from
        ``"low"`` (and from an orbit or a point), down from ``"high"``.

    Returns
    -------
    xarray.Dataset
        Per continuation ``point``: the parameter (variable ``eps`` for the gear, else named
        after ``parameter``), ``on_branch``, ``period``, ``stable``, ``fixed_point``
        (point, state) on the section, ``section`` (point, sample, state) all ``period``
        section points (NaN-padded), ``multiplier_real``/``_imag`` (point, multiplier) and
        ``max_modulus``. Per ``branch``: ``branch_period``, ``branch_parent`` (-1 for the
        period-1 branch), ``branch_stop``. Per located ``bifurcation``: ``bifurcation_kind``
        (fold, period-doubling, neimark-sacker, branch-point), ``bifurcation_<parameter>``,
        ``bifurcation_branch``, ``bifurcation_period``, ``critical_real``/``_imag`` (the
        multiplier on the unit circle), ``bifurcation_state``. Attributes: ``parameter``,
        ``response``, ``map_evaluations``, ``failures`` (branches that could not be started)
        and the manifest.

    Raises
    ------
    ValueError
        For a bad span, start, direction or steps, before any work.
    ContinuationStartError
        Where the first orbit is not found, with what to try (the other end, a longer transient, a given
        orbit).
    """
    target = _target(system, parameter)
    low, high = target.bounds
    allowed = f"(low, high) with {low:g} <= low < high <= {high:g}"
    if not isinstance(span, (tuple, list, np.ndarray)) or len(span) != 2:
        raise ValueError(f"span must be {allowed}; got {span!r}")
    lo, hi = (check_real(v, "span", low=low, high=high) for v in span)
    if not lo < hi:
        raise ValueError(f"span must be {allowed}; got {span}")
    max_period = check_int(max_period, "max_period", 1, 64)
    if not isinstance(steps, ArcSteps):
        raise ValueError(f"steps must be a solvers.periodic.ArcSteps; got {type(steps).__name__}")
    locate_tol = check_real(locate_tol, "locate_tol", low=0.0, low_open=True)
    check_int(steps.max_points, "steps.max_points", 2)
    transient = check_int(transient, "transient", 0)
    guess, value, period, direction, recorded = _start(start, direction, (lo, hi), target)
    pmap = _period_map(target, phase, rtol, atol)
    kw = dict(steps=steps, locate_tol=locate_tol)
    try:
        first = _orbit(pmap, target, value, 1, transient) if guess is None else shoot(pmap, guess, value, period)
    except ShootingError as err:
        other = "'high'" if value == lo else "'low'"
        raise ContinuationStartError(
            f"continuation could not start: {err}. Try start={other} (the other end of the span), a longer "
            f"transient (now {transient}), or start= an orbit of sg.periodic_orbit at a {target.parameter} where "
            "the response is periodic"
        ) from None
    branches = [continue_branch(pmap, first, (lo, hi), direction=direction, **kw)]
    parents = [-1]
    failures = []
    b = 0
    while b < len(branches):
        for bif in branches[b].bifurcations:
            if bif.kind != "period-doubling" or 2 * bif.orbit.k > max_period or not lo < bif.p < hi:
                continue  # (a branch's last step may locate a doubling just past the span: not followed)
            # a period-doubled branch often joins two period-doublings of its parent: started once
            if any(_passes_by(br, bif) for br, par in zip(branches, parents) if par == b):
                continue
            try:
                child = period_doubled_branch(pmap, bif, (lo, hi), **kw)
            except ShootingError as err:
                failures.append(f"period-{2 * bif.orbit.k} branch at {target.parameter}={bif.p:.6f}: {err}")
                continue
            siblings = [br for br, par in zip(branches, parents) if par == b]
            if not any(_runs_through(child, br.orbits[0]) or _runs_through(br, child.orbits[0]) for br in siblings):
                branches.append(child)  # (a sibling that left the range may hold the same bubble: not twice)
                parents.append(b)
        b += 1
    return _dataset(
        branches,
        parents,
        target,
        pmap,
        failures,
        dict(
            eps_range=[lo, hi],  # the span, under its name of the first manifests
            transient=transient,
            max_period=max_period,
            ds=steps.ds,
            ds_max=steps.ds_max,
            max_points=steps.max_points,
            **({} if steps.ds_min == ArcSteps.ds_min else {"ds_min": steps.ds_min}),  # earlier manifests hold
            phase=phase,
            rtol=rtol,
            atol=atol,
            locate_tol=locate_tol,
            **recorded,
            **target.inputs,
        ),
    )


def _start(start, direction, span: tuple, target) -> tuple:
    """The first orbit's Newton guess (``None``: from simulation), value, period and the continuation's
    direction, and what the manifest records of them (nothing for the default, so earlier manifests hold)."""
    lo, hi = span
    if isinstance(direction, bool) or (direction is not None and direction not in (1, -1)):
        raise ValueError(f"direction must be 1 (up), -1 (down) or None; got {direction!r}")
    recorded = {} if direction is None else {"direction": int(direction)}
    if isinstance(start, str):
        if start not in ("low", "high"):
            raise ValueError(f"start must be 'low', 'high', an Orbit, a state (dim,) or a dict; got {start!r}")
        default = 1 if start == "low" else -1
        recorded |= {} if start == "low" else {"start": start}
        return None, lo if start == "low" else hi, 1, default if direction is None else direction, recorded
    if isinstance(start, Orbit):
        start = {"x": start.x, "value": start.p, "period": start.k}
    if isinstance(start, dict):
        if set(start) != {"x", "value", "period"}:
            raise ValueError(f"start as a dict must hold 'x', 'value' and 'period'; got keys {sorted(start)}")
        value = check_real(start["value"], "start's value", low=lo, high=hi)
        period = check_int(start["period"], "start's period", 1)
        guess = _state_of(start["x"], target.system.dim)
        recorded |= {"start": {"x": guess.tolist(), "value": value, "period": period}}
        return guess, value, period, 1 if direction is None else direction, recorded
    guess = _state_of(start, target.system.dim)
    direction = 1 if direction is None else direction
    recorded |= {"start": guess.tolist()}
    return guess, lo if direction == 1 else hi, 1, direction, recorded


def _state_of(x, dim: int) -> np.ndarray:
    """A state (dim,) of finite numbers, or a ValueError naming ``start``."""
    try:
        state = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        state = None
    if state is None or state.shape != (dim,) or not np.all(np.isfinite(state)):
        raise ValueError(f"start must be a state of {dim} finite numbers on the section; got {x!r}")
    return state


def _passes_by(child: Branch, bif) -> bool:
    """The period-2k ``child`` ends on its parent at the period-doubling ``bif`` (the merge lies between
    its last two points), or comes within 1e-3 of it."""
    if child.stop == "merged" and len(child.orbits) > 1:
        a, b = sorted((child.orbits[-2].p, child.orbits[-1].p))
        if a - 1e-9 <= bif.p <= b + 1e-9:
            return True
    twice = np.concatenate([bif.orbit.section, bif.orbit.section])
    scale = 1e-3 * (1.0 + np.max(np.abs(twice)))
    return any(
        abs(o.p - bif.p) < 1e-3
        and min(np.max(np.abs(o.section - np.roll(twice, j, axis=0))) for j in range(o.k)) < scale
        for o in child.orbits
    )


def _runs_through(branch: Branch, orbit, tol: float = 2e-3) -> bool:
    """``orbit`` (a period-k orbit, any of its k section points first) lies within ``tol`` of a chord
    between consecutive points of ``branch``, in (eps, section) space."""
    if orbit.k != branch.k or len(branch.orbits) < 2:
        return False
    z = [np.concatenate([[orbit.p], np.roll(orbit.section, j, axis=0).ravel()]) for j in range(orbit.k)]
    pts = np.array([np.concatenate([[o.p], o.section.ravel()]) for o in branch.orbits])
    for a, b in zip(pts[:-1], pts[1:]):
        d = b - a
        for zj in z:
            t = np.clip((zj - a) @ d / max(d @ d, 1e-300), 0.0, 1.0)
            if np.linalg.norm(a + t * d - zj) < tol:
                return True
    return False


def _dataset(
    branches: list[Branch], parents: list[int], target: _Target, pmap: PeriodMap, failures: list, inputs: dict
) -> xr.Dataset:
    orbits = [(b, o) for b, br in enumerate(branches) for o in br.orbits]
    dim = target.system.dim
    name = target.parameter
    kmax = max(br.k for br in branches)
    section = np.full((len(orbits), kmax, dim), np.nan)
    for i, (_, o) in enumerate(orbits):
        section[i, : o.k] = o.section
    mu = np.array([o.multipliers for _, o in orbits])
    bifs = [(b, f) for b, br in enumerate(branches) for f in br.bifurcations]
    names = list(target.system.state_names)
    ds = xr.Dataset(
        {
            name: (
                "point",
                np.array([o.p for _, o in orbits]),
                {"long_name": "mesh-stiffness variation amplitude" if name == "eps" else f"parameter {name}"},
            ),
            "on_branch": ("point", np.array([b for b, _ in orbits], dtype=np.int64)),
            "period": (
                "point",
                np.array([o.k for _, o in orbits], dtype=np.int64),
                {"long_name": "period in forcing periods"},
            ),
            "stable": (
                "point",
                np.array([o.stable for _, o in orbits], dtype=np.int8),
                {"long_name": "all Floquet multipliers inside the unit circle"},
            ),
            "fixed_point": (
                ("point", "state"),
                np.array([o.x for _, o in orbits]),
                {"long_name": "fixed point of the period-k map (section state)"},
            ),
            "section": (
                ("point", "sample", "state"),
                section,
                {"long_name": "the k section points of the orbit, NaN-padded"},
            ),
            "multiplier_real": (("point", "multiplier"), mu.real),
            "multiplier_imag": (("point", "multiplier"), mu.imag),
            "max_modulus": ("point", np.abs(mu).max(axis=1), {"long_name": "largest Floquet multiplier modulus"}),
            "branch_period": ("branch", np.array([br.k for br in branches], dtype=np.int64)),
            "branch_parent": ("branch", np.array(parents, dtype=np.int64)),
            "branch_stop": ("branch", np.array([br.stop for br in branches], dtype=object)),
            "bifurcation_kind": ("bifurcation", np.array([f.kind for _, f in bifs], dtype=object)),
            f"bifurcation_{name}": ("bifurcation", np.array([f.p for _, f in bifs], dtype=float)),
            "bifurcation_branch": ("bifurcation", np.array([b for b, _ in bifs], dtype=np.int64)),
            "bifurcation_period": ("bifurcation", np.array([f.orbit.k for _, f in bifs], dtype=np.int64)),
            "critical_real": ("bifurcation", np.array([f.critical.real for _, f in bifs], dtype=float)),
            "critical_imag": ("bifurcation", np.array([f.critical.imag for _, f in bifs], dtype=float)),
            "bifurcation_state": (
                ("bifurcation", "state"),
                np.array([f.orbit.x for _, f in bifs], dtype=float).reshape(len(bifs), dim),
            ),
        },
        coords={
            "state": names,
            "point": np.arange(len(orbits)),
            "branch": np.arange(len(branches)),
            "bifurcation": np.arange(len(bifs)),
            "sample": np.arange(kmax),
            "multiplier": np.arange(dim),
        },
        attrs={
            "parameter": name,
            "response": names[target.response],
            "map_evaluations": int(pmap.evaluations[0]),
            "failures": "; ".join(failures),
            "manifest": make_manifest("continuation", **inputs),
        },
    )
    return stamp(ds)


def bifurcation_points(ds: xr.Dataset, kind: str) -> list[float]:
    """The parameter values of the located points of one kind in a :func:`continuation` result.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`continuation` result.
    kind : str
        One of :data:`KIND_LABELS` (``"fold"``, ``"period-doubling"``, ``"neimark-sacker"``,
        ``"branch-point"``).

    Returns
    -------
    list of float
        In increasing order.

    Raises
    ------
    ValueError
        For another ``kind``.
    """
    if kind not in KIND_LABELS:
        raise ValueError(f"kind must be one of {tuple(KIND_LABELS)}; got {kind!r}")
    name = ds.attrs.get("parameter", "eps")
    return sorted(row[name] for row in bifurcation_table(ds) if row["kind"] == kind)


def bifurcation_table(ds: xr.Dataset) -> list[dict]:
    """The located points of a :func:`continuation` result as rows, by parameter value.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`continuation` result.

    Returns
    -------
    list of dict
        ``kind``, the parameter (by its name), ``period``, ``branch``, ``critical`` (the multiplier
        that crossed).
    """
    name = ds.attrs.get("parameter", "eps")
    values = ds[f"bifurcation_{name}"].values
    rows = [
        {
            "kind": str(ds.bifurcation_kind.values[i]),
            name: float(values[i]),
            "period": int(ds.bifurcation_period.values[i]),
            "branch": int(ds.bifurcation_branch.values[i]),
            "critical": complex(ds.critical_real.values[i], ds.critical_imag.values[i]),
        }
        for i in range(ds.sizes["bifurcation"])
    ]
    return sorted(rows, key=lambda r: r[name])
