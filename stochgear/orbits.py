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

import numpy as np
import xarray as xr

from solvers.checks import check_int, check_real
from solvers.periodic import (Branch, PeriodMap, ShootingError, continue_branch, period_doubled_branch,
                              shoot)

from .manifest import make_manifest
from .models import P_EPS, GearModel, get_model
from .params import GearParams

KIND_LABELS = {"fold": "F", "period-doubling": "PD", "neimark-sacker": "NS", "branch-point": "BP"}


def period_map(params: GearParams, *, model="helical", phase: float = 0.0, rtol: float = 1e-10,
               atol: float = 1e-12) -> PeriodMap:
    """The stroboscopic map of the gear at ``t = (j + phase) T`` with eps free (``p`` = eps)."""
    if not isinstance(params, GearParams):
        raise ValueError(f"params must be a GearParams; got {type(params).__name__}")
    model = get_model(model)
    phase = check_real(phase, "phase", low=0.0, high=1.0, high_open=True)
    rtol = check_real(rtol, "rtol", low=0.0, low_open=True)
    atol = check_real(atol, "atol", low=0.0, low_open=True)
    return PeriodMap(model.system, model.parameters(params, 0.0)[:, 0], model.constants(params), P_EPS,
                     params.period, t0=phase * params.period, rtol=rtol, atol=atol)


def periodic_orbit(params: GearParams, eps: float, *, period: int = 1, model="helical", x0=None,
                   transient: int = 300, phase: float = 0.0, rtol: float = 1e-10, atol: float = 1e-12):
    """The period-``period`` orbit at ``eps``, by Newton from a guess taken from simulation.

    The guess is the state on the section after ``transient`` mesh periods from ``x0``
    (default: the static equilibrium). Returns a :class:`solvers.periodic.Orbit`
    (``x`` the section point, ``multipliers`` by decreasing modulus, ``stable``).
    Raises :class:`solvers.periodic.ShootingError` if Newton does not converge (the
    attractor found may have another period, or none).
    """
    eps = check_real(eps, "eps", low=0.0, high=1.0)
    period = check_int(period, "period", 1, 64)
    transient = check_int(transient, "transient", 0)
    pmap = period_map(params, model=model, phase=phase, rtol=rtol, atol=atol)
    model = get_model(model)
    x = model.equilibrium(params) if x0 is None else np.asarray(x0, dtype=float)
    if x.shape != (model.system.dim,) or not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must be finite with shape ({model.system.dim},); got {x.shape}")
    if transient > 0:
        value = pmap(x, eps, transient, derivatives=False)
        if not value.ok:
            raise ShootingError(f"the simulated guess diverged at eps={eps}")
        x = value.x_end
    return shoot(pmap, x, eps, period)


def continuation(params: GearParams | None = None, eps_range=(0.0, 1.0), *, model="helical",
                 max_period: int = 4, ds: float = 0.01, ds_max: float = 0.05, max_points: int = 2000,
                 phase: float = 0.0, rtol: float = 1e-10, atol: float = 1e-12,
                 locate_tol: float = 1e-10) -> xr.Dataset:
    """Continue the period-1 branch over ``eps_range`` and the period-doubled branches born from it.

    The period-1 orbit at ``eps_range[0]`` is found from simulation (:func:`periodic_orbit`)
    and continued by pseudo-arclength (:func:`solvers.periodic.continue_branch`) through its
    folds until eps leaves the range. At each period-doubling point of a period-``k``
    branch with ``2k <= max_period`` the period-``2k`` branch is started and continued the
    same way (it stops when it leaves the range or falls back onto its parent).

    Returns
    -------
    xarray.Dataset
        Per continuation ``point``: ``eps``, ``on_branch``, ``period``, ``stable``, ``fixed_point``
        (point, state) on the section, ``section`` (point, sample, state) all ``period``
        section points (NaN-padded), ``multiplier_real``/``_imag`` (point, multiplier) and
        ``max_modulus``. Per ``branch``: ``branch_period``, ``branch_parent`` (-1 for the
        period-1 branch), ``branch_stop``. Per located ``bifurcation``: ``bifurcation_kind``
        (fold, period-doubling, neimark-sacker, branch-point), ``bifurcation_eps``,
        ``bifurcation_branch``, ``bifurcation_period``, ``critical_real``/``_imag`` (the
        multiplier on the unit circle), ``bifurcation_state``. Attributes: ``response``,
        ``map_evaluations``, ``failures`` (branches that could not be started) and the manifest.
    """
    params = GearParams() if params is None else params
    if not isinstance(params, GearParams):
        raise ValueError(f"params must be a GearParams; got {type(params).__name__}")
    if not isinstance(eps_range, (tuple, list, np.ndarray)) or len(eps_range) != 2:
        raise ValueError(f"eps_range must be (low, high) with 0 <= low < high <= 1; got {eps_range!r}")
    lo, hi = (check_real(v, "eps_range", low=0.0, high=1.0) for v in eps_range)
    if not lo < hi:
        raise ValueError(f"eps_range must be (low, high) with 0 <= low < high <= 1; got {eps_range}")
    max_period = check_int(max_period, "max_period", 1, 64)
    ds, ds_max, locate_tol = (check_real(v, name, low=0.0, low_open=True)
                              for v, name in ((ds, "ds"), (ds_max, "ds_max"), (locate_tol, "locate_tol")))
    max_points = check_int(max_points, "max_points", 2)
    pmap = period_map(params, model=model, phase=phase, rtol=rtol, atol=atol)
    gear = get_model(model)
    kw = dict(ds=ds, ds_max=ds_max, max_points=max_points, locate_tol=locate_tol)
    first = periodic_orbit(params, lo, model=gear, phase=phase, rtol=rtol, atol=atol)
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
                failures.append(f"period-{2 * bif.orbit.k} branch at eps={bif.p:.6f}: {err}")
                continue
            siblings = [br for br, par in zip(branches, parents) if par == b]
            if not any(_runs_through(child, br.orbits[0]) or _runs_through(br, child.orbits[0]) for br in siblings):
                branches.append(child)  # (a sibling that left the range may hold the same bubble: not twice)
                parents.append(b)
        b += 1
    return _dataset(branches, parents, gear, params, pmap, failures,
                    dict(eps_range=[lo, hi], model=gear.name, max_period=max_period, ds=ds, ds_max=ds_max,
                         max_points=max_points, phase=phase, rtol=rtol, atol=atol, locate_tol=locate_tol,
                         params=params.to_dict()))


def _passes_by(child: Branch, bif) -> bool:
    """The period-2k ``child`` ends on its parent at the period-doubling ``bif`` (the merge lies between
    its last two points), or comes within 1e-3 of it."""
    if child.stop == "merged" and len(child.orbits) > 1:
        a, b = sorted((child.orbits[-2].p, child.orbits[-1].p))
        if a - 1e-9 <= bif.p <= b + 1e-9:
            return True
    twice = np.concatenate([bif.orbit.section, bif.orbit.section])
    scale = 1e-3 * (1.0 + np.max(np.abs(twice)))
    return any(abs(o.p - bif.p) < 1e-3 and min(np.max(np.abs(o.section - np.roll(twice, j, axis=0)))
                                              for j in range(o.k)) < scale
               for o in child.orbits)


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


def _dataset(branches: list[Branch], parents: list[int], gear: GearModel, params: GearParams, pmap: PeriodMap,
             failures: list, inputs: dict) -> xr.Dataset:
    orbits = [(b, o) for b, br in enumerate(branches) for o in br.orbits]
    dim = gear.system.dim
    kmax = max(br.k for br in branches)
    section = np.full((len(orbits), kmax, dim), np.nan)
    for i, (_, o) in enumerate(orbits):
        section[i, :o.k] = o.section
    mu = np.array([o.multipliers for _, o in orbits])
    bifs = [(b, f) for b, br in enumerate(branches) for f in br.bifurcations]
    names = list(gear.state_names)
    ds = xr.Dataset(
        {
            "eps": ("point", np.array([o.p for _, o in orbits]), {"long_name": "mesh-stiffness variation amplitude"}),
            "on_branch": ("point", np.array([b for b, _ in orbits], dtype=np.int64)),
            "period": ("point", np.array([o.k for _, o in orbits], dtype=np.int64),
                       {"long_name": "period in mesh periods"}),
            "stable": ("point", np.array([o.stable for _, o in orbits], dtype=np.int8),
                       {"long_name": "all Floquet multipliers inside the unit circle"}),
            "fixed_point": (("point", "state"), np.array([o.x for _, o in orbits]),
                      {"long_name": "fixed point of the period-k map (section state)"}),
            "section": (("point", "sample", "state"), section,
                        {"long_name": "the k section points of the orbit, NaN-padded"}),
            "multiplier_real": (("point", "multiplier"), mu.real),
            "multiplier_imag": (("point", "multiplier"), mu.imag),
            "max_modulus": ("point", np.abs(mu).max(axis=1), {"long_name": "largest Floquet multiplier modulus"}),
            "branch_period": ("branch", np.array([br.k for br in branches], dtype=np.int64)),
            "branch_parent": ("branch", np.array(parents, dtype=np.int64)),
            "branch_stop": ("branch", np.array([br.stop for br in branches], dtype=object)),
            "bifurcation_kind": ("bifurcation", np.array([f.kind for _, f in bifs], dtype=object)),
            "bifurcation_eps": ("bifurcation", np.array([f.p for _, f in bifs], dtype=float)),
            "bifurcation_branch": ("bifurcation", np.array([b for b, _ in bifs], dtype=np.int64)),
            "bifurcation_period": ("bifurcation", np.array([f.orbit.k for _, f in bifs], dtype=np.int64)),
            "critical_real": ("bifurcation", np.array([f.critical.real for _, f in bifs], dtype=float)),
            "critical_imag": ("bifurcation", np.array([f.critical.imag for _, f in bifs], dtype=float)),
            "bifurcation_state": (("bifurcation", "state"),
                                  np.array([f.orbit.x for _, f in bifs], dtype=float).reshape(len(bifs), dim)),
        },
        coords={"state": names, "point": np.arange(len(orbits)), "branch": np.arange(len(branches)),
                "bifurcation": np.arange(len(bifs)), "sample": np.arange(kmax), "multiplier": np.arange(dim)},
        attrs={"response": names[gear.response], "map_evaluations": int(pmap.evaluations[0]),
               "failures": "; ".join(failures),
               "manifest": make_manifest("continuation", **inputs)},
    )
    return ds


def bifurcation_table(ds: xr.Dataset) -> list[dict]:
    """The located points of a :func:`continuation` result as rows (kind, eps, period, critical multiplier),
    by eps."""
    rows = [{"kind": str(ds.bifurcation_kind.values[i]), "eps": float(ds.bifurcation_eps.values[i]),
             "period": int(ds.bifurcation_period.values[i]), "branch": int(ds.bifurcation_branch.values[i]),
             "critical": complex(ds.critical_real.values[i], ds.critical_imag.values[i])}
            for i in range(ds.sizes["bifurcation"])]
    return sorted(rows, key=lambda r: r["eps"])


# the paper's landmarks (DESIGN.md 1.2) and the type of bifurcation that would make each
PAPER_LANDMARKS = ((0.32, "jump (period-1 ends)", "fold"),
                   (0.5, "periodic again (the quasi-periodic window ends)", "neimark-sacker"),
                   (0.63, "first period-doubling", "period-doubling"))


def located_points_report(ds: xr.Dataset, diagram: xr.Dataset | None = None) -> str:
    """Markdown: for each of the paper's landmarks 0.32 / 0.5 / 0.63, the located points of the matching
    type within 0.15 of it and the nearest; then every located point (type, period, eps, critical
    multiplier) and, with ``diagram``, the brute-force regime one grid step either side."""
    rows = bifurcation_table(ds)
    lines = ["| paper's landmark | located of that type within 0.15 (period, eps) | nearest, difference |",
             "|---|---|---|"]
    for eps, what, kind in PAPER_LANDMARKS:
        near = [r for r in rows if r["kind"] == kind and abs(r["eps"] - eps) <= 0.15]
        listed = "; ".join(f"{KIND_LABELS[kind]} (period {r['period']}) {r['eps']:.6f}" for r in near) or "none"
        best = min(near, key=lambda r: abs(r["eps"] - eps)) if near else None
        nearest = f"{best['eps']:.6f}, {best['eps'] - eps:+.3f}" if best else "none"
        lines.append(f"| {eps} {what}: {kind} | {listed} | {nearest} |")
    lines += ["", "| type | period | eps | critical multiplier | brute force below / above |", "|---|---|---|---|---|"]
    for r in rows:
        c = r["critical"]
        regime = ""
        if diagram is not None:
            grid = diagram.eps.values
            step = float(np.min(np.diff(grid))) if grid.size > 1 else 0.0
            label = [str(diagram.periodicity.values[int(np.argmin(np.abs(grid - r["eps"] + s * step))), 0])
                     for s in (1, -1)]
            regime = f"{label[0]} / {label[1]}"
        lines.append(f"| {r['kind']} | {r['period']} | {r['eps']:.6f} | {c.real:+.6f} {c.imag:+.6f}i | {regime} |")
    if ds.attrs.get("failures"):
        lines += ["", f"Not started: {ds.attrs['failures']}."]
    return "\n".join(lines)
