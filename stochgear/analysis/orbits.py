r"""Periodic orbits of the deterministic gear, their Floquet multipliers, and continuation in eps.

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

from dataclasses import dataclass

import numpy as np
import xarray as xr

from solvers.checks import check_int, check_real
from solvers.periodic import Branch, PeriodMap, ShootingError, continue_branch, period_doubled_branch, shoot
from stochgear.core.manifest import make_manifest, stamp
from stochgear.core.model import Model
from stochgear.models.gear.forms import get_model
from stochgear.models.gear.kernels import P_EPS
from stochgear.models.gear.params import GearParams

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


def _target(system_or_params, parameter, model) -> _Target:
    if isinstance(system_or_params, Model):
        m = system_or_params
        if parameter is None:
            raise ValueError(f"a user model needs the continued parameter (one of {m.system.param_names})")
        if m.params.shape[0] != 1 or m.x0.shape[0] != 1:
            raise ValueError("the model must have one row of params and one x0 for periodic orbits")
        return _Target(
            m.system,
            m.params[0].copy(),
            m.constants,
            m.row(parameter),
            m.period,
            m.x0[0].copy(),
            m.response,
            parameter,
            (-np.inf, np.inf),
            dict(
                system=m.name,
                params=m.params[0],
                constants=m.constants,
                period=m.period,
                parameter=parameter,
                model=m.name,
            ),
        )
    params = GearParams() if system_or_params is None else system_or_params
    if not isinstance(params, GearParams):
        raise ValueError(f"params must be a GearParams or a stochgear.Model; got {type(params).__name__}")
    if parameter not in (None, "eps"):
        raise ValueError(f"the gear continues eps; got parameter={parameter!r}")
    gear = get_model(model)
    if gear.phase is not None:
        raise ValueError(
            f"model {gear.name!r} carries the mesh phase for a random frequency; periodic orbits and "
            "continuation are deterministic: use 'helical' or 'spur'"
        )
    return _Target(
        gear.system,
        gear.parameters(params, 0.0)[:, 0],
        gear.constants(params),
        P_EPS,
        params.period,
        gear.equilibrium(params),
        gear.response,
        "eps",
        (0.0, 1.0),
        dict(params=params.to_dict(), model=gear.name),
    )


def period_map(
    system_or_params=None,
    *,
    parameter: str | None = None,
    model="helical",
    phase: float = 0.0,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> PeriodMap:
    """The stroboscopic map at ``t = (j + phase) T`` with one parameter free.

    Parameters
    ----------
    system_or_params : GearParams, None or Model
        The gear (eps free) or a user :class:`~stochgear.core.model.Model` (``parameter`` free).
    parameter : str or None
        The free parameter of a user model.
    model : str or GearModel
        The gear model, ``"helical"`` or ``"spur"`` (the gear only).
    phase : float in [0, 1)
    rtol, atol : float
        ``dopri5`` tolerances of the map and its variational columns.

    Returns
    -------
    solvers.periodic.PeriodMap
    """
    return _period_map(_target(system_or_params, parameter, model), phase, rtol, atol)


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
    system_or_params=None,
    eps: float = None,
    *,
    period: int = 1,
    model="helical",
    x0=None,
    transient: int = 300,
    phase: float = 0.0,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    parameter: str | None = None,
):
    """The period-``period`` orbit at parameter value ``eps``, by Newton from a guess taken from simulation.

    Parameters
    ----------
    system_or_params : GearParams, None or Model
        The gear (``eps`` the stiffness amplitude) or a user model (``eps`` the value of ``parameter``).
    eps : float
        The parameter value.
    period : int
        The orbit's period in forcing periods.
    model : str or GearModel
        The gear model, ``"helical"`` or ``"spur"`` (the gear only).
    x0 : array (dim,) or None
        Start of the simulated guess (default: the gear's static equilibrium, or the model's ``x0``).
    transient : int
        Forcing periods simulated before Newton starts.
    phase : float
        Section phase in [0, 1): the map from ``t = (j + phase) T``.
    rtol : float
        Relative tolerance of ``dopri5`` (the map and its variational columns).
    atol : float
        Absolute tolerance of ``dopri5``.
    parameter : str or None
        The free parameter of a user model.

    Returns
    -------
    solvers.periodic.Orbit
        ``x`` the section point, ``multipliers`` by decreasing modulus, ``stable``.

    Raises
    ------
    solvers.periodic.ShootingError
        If Newton does not converge (the attractor found may have another period, or none).
    """
    target = _target(system_or_params, parameter, model)
    eps = check_real(eps, target.parameter, low=target.bounds[0], high=target.bounds[1])
    period = check_int(period, "period", 1, 64)
    transient = check_int(transient, "transient", 0)
    pmap = _period_map(target, phase, rtol, atol)
    return _orbit(pmap, target, eps, period, x0, transient)


def _orbit(pmap: PeriodMap, target: _Target, value: float, period: int, x0, transient: int):
    dim = target.system.dim
    x = target.x0 if x0 is None else np.asarray(x0, dtype=float)
    if x.shape != (dim,) or not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must be finite with shape ({dim},); got {x.shape}")
    if transient > 0:
        value_ = pmap(x, value, transient, derivatives=False)
        if not value_.ok:
            raise ShootingError(f"the simulated guess diverged at {target.parameter}={value}")
        x = value_.x_end
    return shoot(pmap, x, value, period)


def continuation(
    system_or_params=None,
    eps_range=(0.0, 1.0),
    *,
    model="helical",
    max_period: int = 4,
    ds: float = 0.01,
    ds_max: float = 0.05,
    max_points: int = 2000,
    phase: float = 0.0,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    locate_tol: float = 1e-10,
    parameter: str | None = None,
    x0=None,
    transient: int = 300,
) -> xr.Dataset:
    """Continue the period-1 branch over ``eps_range`` and the period-doubled branches born from it.

    The period-1 orbit at ``eps_range[0]`` is found from simulation (:func:`periodic_orbit`)
    and continued by pseudo-arclength (:func:`solvers.periodic.continue_branch`) through its
    folds until the parameter leaves the range. At each period-doubling point of a period-``k``
    branch with ``2k <= max_period`` the period-``2k`` branch is started and continued the
    same way (it stops when it leaves the range or falls back onto its parent).

    Parameters
    ----------
    system_or_params : GearParams, None or Model
        The gear (continued in eps, within [0, 1]) or a user model (continued in ``parameter``).
    eps_range : (low, high)
        The parameter range.
    model : str or GearModel
        The gear model, ``"helical"`` or ``"spur"`` (the gear only).
    max_period : int
        Period-doubled branches are followed up to this period.
    ds : float
        First arclength step.
    ds_max : float
        Largest arclength step.
    max_points : int
        Points per branch at most.
    phase : float
        Section phase in [0, 1): the map from ``t = (j + phase) T``.
    rtol : float
        Relative tolerance of ``dopri5`` (the map and its variational columns).
    atol : float
        Absolute tolerance of ``dopri5``.
    locate_tol : float
        Arclength tolerance of the located bifurcations.
    parameter : str or None
        The free parameter of a user model.
    x0, transient : array_like (dim,) or None, and int
        Start and length of the simulation that gives the first orbit's guess.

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
    """
    target = _target(system_or_params, parameter, model)
    low, high = target.bounds
    allowed = f"(low, high) with {low:g} <= low < high <= {high:g}"
    if not isinstance(eps_range, (tuple, list, np.ndarray)) or len(eps_range) != 2:
        raise ValueError(f"eps_range must be {allowed}; got {eps_range!r}")
    lo, hi = (check_real(v, "eps_range", low=low, high=high) for v in eps_range)
    if not lo < hi:
        raise ValueError(f"eps_range must be {allowed}; got {eps_range}")
    max_period = check_int(max_period, "max_period", 1, 64)
    ds, ds_max, locate_tol = (
        check_real(v, name, low=0.0, low_open=True)
        for v, name in ((ds, "ds"), (ds_max, "ds_max"), (locate_tol, "locate_tol"))
    )
    max_points = check_int(max_points, "max_points", 2)
    transient = check_int(transient, "transient", 0)
    pmap = _period_map(target, phase, rtol, atol)
    kw = dict(ds=ds, ds_max=ds_max, max_points=max_points, locate_tol=locate_tol)
    first = _orbit(pmap, target, lo, 1, x0, transient)
    branches = [continue_branch(pmap, first, (lo, hi), direction=1, **kw)]
    parents = [-1]
    failures = []
    b = 0
    while b < len(branches):
        for bif in branches[b].bifurcations:
            if bif.kind != "period-doubling" or 2 * bif.orbit.k > max_period:
                continue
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
            eps_range=[lo, hi],
            max_period=max_period,
            ds=ds,
            ds_max=ds_max,
            max_points=max_points,
            phase=phase,
            rtol=rtol,
            atol=atol,
            locate_tol=locate_tol,
            **target.inputs,
        ),
    )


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
