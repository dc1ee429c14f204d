"""Which unknown of the paper moves which landmark of its diagram, and by how much.

The reproduction differs from the paper on three landmarks of the deterministic
diagram (the jump of the period-1 response, the first period doubling after the
periodic window, the window in the chaotic zone). The paper leaves several
choices unstated; each is varied here over its plausible range, one at a time,
and each landmark of :data:`stochgear.paper.landmarks.PAPER_VALUES` is measured on
every diagram:

* **integrator**: our fixed-step rk4, ``dopri5`` at tight tolerances, and
  ``dopri5`` at MATLAB ``ode45``'s defaults (relative 1e-3, absolute 1e-6),
  the section sampled from its interpolant, as ``ode45`` outputs at the times
  it is given;
* **reading**: the stroboscopic section, or the local maxima of the response
  (the paper plots maxima of x9): the branch count per peak in a period gives the
  period, a cloud keeps the section's type (the paper told quasi-periodic
  from chaotic motion by its Poincaré maps);
* **coupling** ``m_c/m_i``: inferred as 0.24 from the damping table, 0.25 for
  identical discs; over 0.10-0.40, pinion and gear together, then each apart,
  with the period-1 branch's folds, Neimark-Sacker and period-doubling points
  located by continuation at each ratio;
* **initial state and transient**: the static equilibrium (default), rest,
  the state carried over from the previous eps (sweep up, sweep down), and
  300 to 1000 transient periods;
* **phase**: of the section within the period, and of the transmission error
  (``phi_h``).

Then the coupling ratios (pinion, gear) that fit the paper's five landmarks
best, by least squares with the paper's reading precision (0.01 in eps) as the
error, with their profile intervals (``chi2 <= min + 1``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np
import xarray as xr

from stochgear.analysis.orbits import bifurcation_table, continuation
from stochgear.analysis.response import bifurcation
from stochgear.core.run import Run
from stochgear.models.gear.pair import Gear
from stochgear.models.gear.params import GearParams
from stochgear.paper.landmarks import PAPER_VALUES, LandmarkValues, diagram_landmarks, landmark_values

#: the landmarks, in the order of the tables
LANDMARKS = tuple(PAPER_VALUES)


LANDMARK_LABELS = {
    "jump": "jump of the period-1 response",
    "qp_end": "end of the quasi-periodic band",
    "doubling": "first period doubling after the window",
    "window": "periodic window nearest 0.74",
    "chaos": "onset of persistent chaos (last periodic eps)",
}


#: the paper's reading precision in eps (the error of the least-squares fit)
READING_PRECISION = 0.01


#: a landmark not found on a diagram counts as this far from the paper's value in the fit
MISSING_DISTANCE = 0.5


@dataclass(frozen=True)
class SensitivityConfig:
    """Sizes of the sensitivity study.

    Attributes
    ----------
    n_eps : int
        eps grid over [0, 1] of every diagram.
    transient, record : int
        Mesh periods discarded and recorded by each diagram (the default case).
    ratios : tuple of float
        The coupling ratios of the one-at-a-time curves (together, pinion apart, gear apart).
    joint_ratios : tuple of float
        The grid of each ratio in the joint (pinion, gear) fit.
    continuation_ratios : tuple of float
        The ratios at which the period-1 branch is continued.
    transients : tuple of int
        The transient lengths compared.
    section_phases, te_phases : tuple of float
        Section phases in [0, 1), and phases ``phi_h`` of the transmission error (rad).
    """

    n_eps: int = 201
    transient: int = 300
    record: int = 64
    ratios: tuple = tuple(round(0.10 + 0.025 * i, 3) for i in range(13))
    joint_ratios: tuple = (0.10, 0.15, 0.20, 0.24, 0.28, 0.32, 0.36, 0.40)
    continuation_ratios: tuple = (0.10, 0.15, 0.20, 0.24, 0.25, 0.30, 0.35, 0.40)
    transients: tuple = (300, 600, 1000)
    section_phases: tuple = (0.0, 0.25, 0.5, 0.75)
    te_phases: tuple = (0.0, math.pi / 2, math.pi, 3 * math.pi / 2)


FULL = SensitivityConfig()


QUICK = SensitivityConfig(
    n_eps=41,
    transient=60,
    record=24,
    ratios=(0.16, 0.24, 0.32),
    joint_ratios=(0.16, 0.24, 0.32),
    continuation_ratios=(0.24,),
    transients=(60, 120),
    section_phases=(0.0, 0.5),
    te_phases=(0.0, math.pi),
)


@dataclass(frozen=True)
class Case:
    """One diagram of the study: the unknown varied, its value, and how the diagram is run.

    Attributes
    ----------
    unknown : str
        ``integrator``, ``initial state``, ``transient``, ``section phase``, ``TE phase`` or
        ``coupling (together|pinion|gear)``.
    value : str or float
        The unknown's value (a label or a number).
    params : GearParams
    method : str
        ``rk4`` or ``dopri5``.
    rtol, atol : float
        Tolerances of ``dopri5``.
    initial : str
        ``fixed``, ``continue-up`` or ``continue-down`` (:func:`stochgear.bifurcation`).
    start : str
        ``equilibrium`` (the static equilibrium) or ``rest`` (every coordinate 0).
    transient : int
    phase : float
        Section phase in [0, 1).
    """

    unknown: str
    value: object
    params: GearParams
    method: str = "rk4"
    rtol: float = 1e-9
    atol: float = 1e-11
    initial: str = "fixed"
    start: str = "equilibrium"
    transient: int = 300
    phase: float = 0.0


def maxima_labels(bif: xr.Dataset, *, tol: float = 1e-6) -> np.ndarray:
    """Periodicity as a reader of the maxima diagram reads it, per eps (realisation 0).

    The distinct maxima values are counted (values closer than ``tol (1 + |median|)`` are
    one branch); with ``p`` peaks per forcing period on
    average, ``n`` branches read as ``period-(n / p)`` when that is a whole number and
    ``n <= 16``. Otherwise (a cloud, or peaks that do not repeat every period) the section's
    label stands: the paper told quasi-periodic from chaotic motion by its Poincaré maps.

    Parameters
    ----------
    bif : xarray.Dataset
        A deterministic diagram with ``maxima``, ``maxima_count`` and ``periodicity``.
    tol : float
        Branch separation, relative to the size of the maxima.

    Returns
    -------
    ndarray of str (n_eps,)
    """
    one = bif.isel(realisation=0)
    values = one.maxima.values
    section = one.periodicity.values
    record = int(bif.attrs.get("record_periods", 0)) or one.poincare.sizes["sample"]
    labels = []
    for i in range(values.shape[0]):
        m = np.sort(values[i][np.isfinite(values[i])])
        if m.size == 0:
            labels.append(str(section[i]))
            continue
        branches = 1 + int(np.sum(np.diff(m) > tol * (1.0 + abs(float(np.median(m))))))
        per_period = m.size / record
        ratio = branches / per_period if per_period > 0 else np.inf
        k = round(ratio)
        if branches <= 16 and k >= 1 and abs(ratio - k) < 0.15:
            labels.append(f"period-{k}")
        else:
            labels.append(str(section[i]))
    return np.array(labels)


def maxima_landmarks(bif: xr.Dataset) -> LandmarkValues:
    """The landmarks read off the maxima diagram (:func:`maxima_labels`; the jump from the mean maximum).

    Parameters
    ----------
    bif : xarray.Dataset
        A deterministic diagram.

    Returns
    -------
    LandmarkValues
    """
    level = bif.maxima.isel(realisation=0).mean("peak").values
    return landmark_values(bif.eps.values, maxima_labels(bif), level)


def both_readings(bif: xr.Dataset) -> np.ndarray:
    """The landmarks of one diagram read from its section and from its maxima.

    Parameters as :func:`maxima_landmarks`.

    Returns
    -------
    ndarray (2, n_landmarks)
        Rows ``section`` and ``maxima``, landmarks in the order of :data:`LANDMARKS` (NaN: not found).
    """
    return np.array(
        [[found.value(name) for name in LANDMARKS] for found in (diagram_landmarks(bif), maxima_landmarks(bif))]
    )


def run_case(case: Case, eps: np.ndarray, record: int) -> xr.Dataset:
    """The deterministic diagram of one :class:`Case` over ``eps``.

    Parameters
    ----------
    case : Case
    eps : ndarray (n_eps,)
    record : int
        Recorded periods.

    Returns
    -------
    xarray.Dataset
        The :func:`stochgear.bifurcation` result.
    """
    x0 = None if case.start == "equilibrium" else np.zeros(10)
    return bifurcation(
        Gear(case.params, x0=x0),
        eps,
        transient=case.transient,
        record=record,
        initial=case.initial,
        phase=case.phase,
        run=Run(method=case.method, rtol=case.rtol, atol=case.atol),
    )


def one_at_a_time_cases(cfg: SensitivityConfig, params: GearParams) -> list[Case]:
    """The cases of the one-at-a-time study: the default first, then each unknown over its range.

    Parameters
    ----------
    cfg : SensitivityConfig
    params : GearParams
        The default gear (its coupling is the default ratio).

    Returns
    -------
    list of Case
    """
    base = Case("default", "rk4, section", params, transient=cfg.transient)
    cases = [base]
    tight = dataclasses.replace(base, unknown="integrator", value="dopri5 tight", method="dopri5")
    loose = dataclasses.replace(tight, value="dopri5 ode45 defaults", rtol=1e-3, atol=1e-6)
    cases += [tight, loose]
    for value, initial, start in (
        ("rest", "fixed", "rest"),
        ("sweep up", "continue-up", "equilibrium"),
        ("sweep down", "continue-down", "equilibrium"),
    ):
        cases.append(dataclasses.replace(base, unknown="initial state", value=value, initial=initial, start=start))
    cases += [
        dataclasses.replace(base, unknown="transient", value=n, transient=n)
        for n in cfg.transients
        if n != base.transient
    ]
    cases += [dataclasses.replace(base, unknown="section phase", value=p, phase=p) for p in cfg.section_phases if p]
    cases += [
        dataclasses.replace(
            base, unknown="TE phase", value=f"{p / math.pi:g} pi", params=dataclasses.replace(params, phi_h=p)
        )
        for p in cfg.te_phases
        if p
    ]
    for which in ("together", "pinion", "gear"):
        for r in cfg.ratios:
            pinion = r if which in ("together", "pinion") else params.coupling_pinion
            gear = r if which in ("together", "gear") else params.coupling_gear
            if (pinion, gear) == (params.coupling_pinion, params.coupling_gear):
                continue  # the default case
            coupled = dataclasses.replace(params, coupling_pinion=pinion, coupling_gear=gear)
            cases.append(dataclasses.replace(base, unknown=f"coupling ({which})", value=r, params=coupled))
    return cases


def measured_table(cases: list[Case], eps: np.ndarray, record: int, log=None) -> xr.Dataset:
    """Run every case and measure every landmark in both readings.

    Parameters
    ----------
    cases : list of Case
    eps : ndarray (n_eps,)
    record : int
    log : callable or None
        Gets one line per case.

    Returns
    -------
    xarray.Dataset
        ``location`` (case, reading, landmark): eps of each landmark (NaN: not found), with
        per case ``unknown``, ``value`` (as text) and ``seconds``; ``reading`` is
        ``section`` or ``maxima``.
    """
    values = np.full((len(cases), 2, len(LANDMARKS)), np.nan)
    seconds = np.zeros(len(cases))
    for i, case in enumerate(cases):
        t0 = time.perf_counter()
        values[i] = both_readings(run_case(case, eps, record))
        seconds[i] = time.perf_counter() - t0
        if log is not None:
            log(f"  {case.unknown:<20} {str(case.value):<24} {seconds[i]:6.2f} s")
    return xr.Dataset(
        {
            "location": (("case", "reading", "landmark"), values, {"units": "1", "long_name": "eps of the landmark"}),
            "unknown": ("case", np.array([c.unknown for c in cases])),
            "value": ("case", np.array([_text(c.value) for c in cases])),
            "seconds": ("case", seconds, {"units": "s"}),
        },
        coords={"reading": ["section", "maxima"], "landmark": list(LANDMARKS)},
    )


def _text(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def continued_points(params: GearParams, ratios, *, transient: int = 300) -> xr.Dataset:
    """The period-1 branch's located points at each coupling ratio (pinion and gear together).

    Parameters
    ----------
    params : GearParams
    ratios : sequence of float
    transient : int
        Periods of the simulation that gives the first orbit.

    Returns
    -------
    xarray.Dataset
        Per ``ratio``: ``fold_low`` and ``fold_high`` (the lowest and highest fold in [0.2, 0.5]),
        ``neimark_sacker`` (the highest in [0.3, 0.6]: where the band ends), ``period_doubling`` (the
        first after it), NaN where none, ``stop`` (why the branch ended, :class:`solvers.periodic.Branch`)
        and ``seconds``.
    """
    names = ("fold_low", "fold_high", "neimark_sacker", "period_doubling")
    out = np.full((len(ratios), len(names)), np.nan)
    seconds = np.zeros(len(ratios))
    stops = []
    for i, r in enumerate(ratios):
        t0 = time.perf_counter()
        p = dataclasses.replace(params, coupling_pinion=r, coupling_gear=r)
        branch = continuation(p, (0.0, 1.0), max_period=1, transient=transient)
        stops.append(str(branch.branch_stop.values[0]))
        rows = bifurcation_table(branch)
        folds = sorted(x["eps"] for x in rows if x["kind"] == "fold" and 0.2 <= x["eps"] <= 0.5)
        ns = [x["eps"] for x in rows if x["kind"] == "neimark-sacker" and 0.3 <= x["eps"] <= 0.6]
        end = max(ns) if ns else 0.5
        pd = sorted(x["eps"] for x in rows if x["kind"] == "period-doubling" and x["eps"] > end)
        first = lambda found: found[0] if found else np.nan  # noqa: E731
        out[i] = [first(folds), folds[-1] if folds else np.nan, max(ns) if ns else np.nan, first(pd)]
        seconds[i] = time.perf_counter() - t0
    ds = xr.Dataset(
        {n: ("ratio", out[:, k], {"units": "1"}) for k, n in enumerate(names)}, coords={"ratio": list(ratios)}
    )
    ds["seconds"] = ("ratio", seconds, {"units": "s"})
    ds["stop"] = ("ratio", np.array(stops))
    return ds


def _first(values) -> float:
    return float(values[0]) if len(values) else float("nan")


def chi2(values: np.ndarray) -> np.ndarray:
    """Least-squares misfit to the paper's landmarks: ``sum_i ((L_i - paper_i) / 0.01)^2``.

    A landmark not found counts as :data:`MISSING_DISTANCE` away.

    Parameters
    ----------
    values : ndarray (..., n_landmarks)
        Landmarks in the order of :data:`LANDMARKS`.

    Returns
    -------
    ndarray (...)
    """
    paper = np.array([PAPER_VALUES[name] for name in LANDMARKS])
    d = np.where(np.isfinite(values), values - paper, MISSING_DISTANCE)
    return np.sum((d / READING_PRECISION) ** 2, axis=-1)


def profile_interval(grid: np.ndarray, profile: np.ndarray, at: int | None = None) -> tuple[float, float, float]:
    """The best value and the ``chi2 <= min + 1`` interval of a profile, by linear interpolation on the grid.

    Parameters
    ----------
    grid : ndarray (n,)
        Ascending parameter values.
    profile : ndarray (n,)
        The profiled misfit at each.
    at : int or None
        The index of the minimum the interval is taken around (default: the first least value;
        a profile with several minima of equal depth has an interval around each).

    Returns
    -------
    (best, low, high) : float
        ``low``/``high`` stop at the grid's ends when the interval reaches them.
    """
    i = int(np.argmin(profile)) if at is None else int(at)
    level = profile[i] + 1.0
    lo = hi = float(grid[i])
    j = i
    while j > 0 and profile[j - 1] <= level:
        j -= 1
    lo = float(grid[j]) if j == 0 else float(np.interp(level, [profile[j], profile[j - 1]], [grid[j], grid[j - 1]]))
    j = i
    while j < len(grid) - 1 and profile[j + 1] <= level:
        j += 1
    hi = (
        float(grid[j])
        if j == len(grid) - 1
        else float(np.interp(level, [profile[j], profile[j + 1]], [grid[j], grid[j + 1]]))
    )
    return float(grid[i]), lo, hi


def joint_fit(params: GearParams, cfg: SensitivityConfig, eps: np.ndarray, log=None) -> xr.Dataset:
    """The misfit to the paper's five landmarks over a grid of (pinion, gear) coupling ratios, in both readings.

    Parameters
    ----------
    params : GearParams
    cfg : SensitivityConfig
    eps : ndarray (n_eps,)
    log : callable or None

    Returns
    -------
    xarray.Dataset
        ``location`` (pinion, gear, reading, landmark) and ``chi2`` (pinion, gear, reading).
    """
    grid = np.asarray(cfg.joint_ratios, dtype=float)
    values = np.full((grid.size, grid.size, 2, len(LANDMARKS)), np.nan)
    base = Case("joint", "", params, transient=cfg.transient)
    for i, rp in enumerate(grid):
        for j, rg in enumerate(grid):
            coupled = dataclasses.replace(params, coupling_pinion=float(rp), coupling_gear=float(rg))
            values[i, j] = both_readings(run_case(dataclasses.replace(base, params=coupled), eps, cfg.record))
        if log is not None:
            log(f"  joint fit: pinion ratio {rp:.3f} done")
    coords = {"pinion": grid, "gear": grid, "reading": ["section", "maxima"], "landmark": list(LANDMARKS)}
    ds = xr.Dataset({"location": (("pinion", "gear", "reading", "landmark"), values)}, coords=coords)
    ds["chi2"] = (("pinion", "gear", "reading"), chi2(values))
    return ds


@dataclass(frozen=True)
class Fit:
    """The best coupling ratios of one reading, their profile intervals and the misfit there.

    Attributes
    ----------
    reading : str
    pinion, gear : (float, float, float)
        The ratios at the grid's least misfit, and the ``chi2 <= min + 1`` interval of each from its
        profile (the least misfit over the other ratio): ``(best, low, high)``.
    together : (float, float, float)
        The same for one ratio of pinion and gear together (the one-at-a-time curve).
    chi2 : float
        The least misfit on the joint grid.
    landmarks : dict
        The landmarks at the best grid point.
    worst : float
        The largest ``|landmark - paper|`` there.
    """

    reading: str
    pinion: tuple
    gear: tuple
    together: tuple
    chi2: float
    landmarks: dict
    worst: float


def best_fits(joint: xr.Dataset, table: xr.Dataset, default: GearParams) -> list[Fit]:
    """The fit of each reading: the joint grid's least misfit, the profiles of each ratio, and the together curve.

    Parameters
    ----------
    joint : xarray.Dataset
        :func:`joint_fit`.
    table : xarray.Dataset
        :func:`measured_table` (its ``coupling (together)`` cases and the default give the together curve).
    default : GearParams
        The default coupling (the together curve's default point).

    Returns
    -------
    list of Fit
        One per reading.
    """
    fits = []
    together = unknown_curve(table, "coupling (together)", default.coupling_pinion)
    for reading in joint.reading.values:
        c = joint.chi2.sel(reading=reading)
        i, j = np.unravel_index(int(np.argmin(c.values)), c.shape)
        best = joint.location.sel(reading=reading).isel(pinion=i, gear=j)
        values = {name: float(best.sel(landmark=name)) for name in LANDMARKS}
        worst = max(abs(v - PAPER_VALUES[k]) if np.isfinite(v) else np.inf for k, v in values.items())
        ratios, landmarks = together
        # the best grid point, with the interval of each ratio from its profile (a misfit with two minima of
        # equal depth has profiles whose own minima need not be one grid point)
        _, p_lo, p_hi = profile_interval(joint.pinion.values, c.min("gear").values, at=i)
        _, g_lo, g_hi = profile_interval(joint.gear.values, c.min("pinion").values, at=j)
        fits.append(
            Fit(
                str(reading),
                (float(joint.pinion.values[i]), p_lo, p_hi),
                (float(joint.gear.values[j]), g_lo, g_hi),
                profile_interval(ratios, chi2(landmarks[:, list(table.reading.values).index(reading)])),
                float(c.values[i, j]),
                values,
                float(worst),
            )
        )
    return fits


def closest_choice(table: xr.Dataset, joint: xr.Dataset) -> tuple[str, float, dict]:
    """Of every diagram measured (each one consistent set of choices) in either reading, the one whose largest
    miss of the paper's five landmarks is least.

    Parameters
    ----------
    table : xarray.Dataset
        :func:`measured_table`.
    joint : xarray.Dataset
        :func:`joint_fit`.

    Returns
    -------
    (str, float, dict)
        What the choice is, its largest ``|landmark - paper|`` (inf when a landmark is not found),
        and its landmarks.
    """
    paper = np.array([PAPER_VALUES[name] for name in LANDMARKS])
    candidates = []
    for i in range(table.sizes["case"]):
        for k, reading in enumerate(table.reading.values):
            what = f"{table.unknown.values[i]} = {table.value.values[i]}, {reading} reading"
            candidates.append((what, table.location.values[i, k]))
    for i, rp in enumerate(joint.pinion.values):
        for j, rg in enumerate(joint.gear.values):
            for k, reading in enumerate(joint.reading.values):
                what = f"coupling pinion {rp:g}, gear {rg:g}, {reading} reading"
                candidates.append((what, joint.location.values[i, j, k]))
    worst = [float(np.max(np.where(np.isfinite(v), np.abs(v - paper), np.inf))) for _, v in candidates]
    best = int(np.argmin(worst))
    what, values = candidates[best]
    return what, worst[best], {name: float(v) for name, v in zip(LANDMARKS, values)}


def unknown_curve(table: xr.Dataset, unknown: str, default_value: float) -> tuple[np.ndarray, np.ndarray]:
    """The landmarks against one numeric unknown, the default case included, sorted by the unknown's value.

    Parameters
    ----------
    table : xarray.Dataset
        :func:`measured_table`.
    unknown : str
    default_value : float
        The unknown's value in the default case.

    Returns
    -------
    values : ndarray (n,)
    landmarks : ndarray (n, reading, landmark)
    """
    mask = table.unknown.values == unknown
    values = [float(v) for v in table.value.values[mask]]
    landmarks = list(table.location.values[mask])
    default = table.unknown.values == "default"
    if default.any():
        values.append(default_value)
        landmarks.append(table.location.values[default][0])
    order = np.argsort(values)
    return np.asarray(values)[order], np.asarray(landmarks)[order]


def effects(table: xr.Dataset) -> dict:
    """The shift each unknown can produce on each landmark: its landmarks' range over the unknown's cases.

    Parameters
    ----------
    table : xarray.Dataset
        :func:`measured_table`.

    Returns
    -------
    dict
        ``{unknown: {landmark: (low, high)}}`` (eps; the section reading, except for the unknown
        ``reading``, which compares the two readings of the default case); the default case is
        included in every unknown's range.
    """
    default = table.location.values[table.unknown.values == "default"][0]  # (reading, landmark)
    out = {}
    for unknown in dict.fromkeys(table.unknown.values):
        if unknown == "default":
            continue
        rows = np.concatenate([default[None, 0], table.location.values[table.unknown.values == unknown][:, 0]])
        out[str(unknown)] = {name: _range(rows[:, k]) for k, name in enumerate(LANDMARKS)}
    out["reading"] = {name: _range(default[:, k]) for k, name in enumerate(LANDMARKS)}
    return out


def _range(values: np.ndarray) -> tuple:
    finite = values[np.isfinite(values)]
    return (float(finite.min()), float(finite.max())) if finite.size else (float("nan"), float("nan"))


def verdicts(table: xr.Dataset, *, within: float = 0.02) -> dict:
    """For each landmark, the unknowns with a case that puts it within ``within`` of the paper's value.

    Parameters
    ----------
    table : xarray.Dataset
        :func:`measured_table`.
    within : float
        How near the paper's value counts as reproduced.

    Returns
    -------
    dict
        ``{landmark: (default value, [(unknown, case value, landmark there), ...])}``, the case
        nearest the paper's value for each unknown that reaches it (``reading``: the maxima reading
        of the default case); an empty list: no single unknown explains the difference.
    """
    unknowns = table.unknown.values
    default = table.location.values[unknowns == "default"][0]  # (reading, landmark)
    out = {}
    for k, name in enumerate(LANDMARKS):
        paper = PAPER_VALUES[name]
        explaining = []
        candidates = [("reading", "maxima", float(default[1, k]))]
        candidates += [
            (str(u), str(v), float(x)) for u, v, x in zip(unknowns, table.value.values, table.location.values[:, 0, k])
        ]
        for unknown in dict.fromkeys(u for u, _, _ in candidates if u != "default"):
            own = [(v, x) for u, v, x in candidates if u == unknown and np.isfinite(x)]
            if own:
                value, found = min(own, key=lambda c: abs(c[1] - paper))
                if abs(found - paper) <= within:
                    explaining.append((unknown, value, found))
        out[name] = (float(default[0, k]), explaining)
    return out
