r"""The gear's coexisting attractors: basins, basin fractions across the hysteresis band, switching under noise.

Between the folds of the period-1 branch (about 0.268 and 0.420) a non-impacting and an impacting
response coexist; the impacting period-1 orbit turns into a quasi-periodic one at its
Neimark-Sacker point (about 0.356). Which one a gear runs on decides whether it rattles. This study
answers, for the default gear:

* **from which states** it ends up rattling: the basins on the plane of the mesh coordinates
  ``(x9, x10)`` (the other coordinates at the static equilibrium) at a few eps of the band;
* **what fraction of start-ups** do: the basin fractions of random starts across eps, beside the
  folds located by continuation (the fractions must fall to 0 and rise from 0 there);
* **how long noise leaves it quiet**: started on the non-impacting orbit at one eps of the band,
  the mean residence time before a switch against sigma for each reading of the perturbation of
  eps (per cycle, coloured, white; for the constant sample the fraction of realisations that end
  impacting, against the fraction of draws that carry eps past the fold).

The attractors are identified generically (:mod:`stochgear.analysis.attractors`) and named here by contact:
an attractor whose ``x9`` stays above the half-backlash ``b`` over a stretch is *non-impacting*,
one that falls below it *impacting* (contact loss), one that also falls below ``-b``
*double-sided* (back-side impacts).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

import solvers
from stochgear import plotting as figures
from stochgear.analysis.attractors import attractors_from_dataset, match_orbits
from stochgear.analysis.basin import Settle, basin_fractions, basins
from stochgear.analysis.orbits import bifurcation_points, continuation
from stochgear.analysis.transitions import arrhenius_fit, switching
from stochgear.core.problem import build_problem
from stochgear.core.run import Run
from stochgear.models.gear.params import GearParams
from stochgear.noise.catalogue import reading
from stochgear.plotting.style import panels


@dataclass(frozen=True)
class CoexistenceConfig:
    """The sizes of the study.

    Attributes
    ----------
    basin_eps : tuple of float
        Where the basins are drawn near the orbits.
    grid : int
        Starts per axis of a basin picture.
    near_x9, near_x10 : (float, float)
        The window around the two orbits (where the basins spiral).
    x9, x10 : (float, float)
        The wide ranges of the initial mesh displacement and velocity: the random starts, and one basin
        picture at ``switching_eps`` (where the basins intermingle).
    fraction_eps : tuple of float
        The values the fractions are continued over.
    samples : int
        Random starts per value.
    transient, record : int
        Forcing periods before the final stretch, and its section points.
    switching_eps : float
        Where the switching runs start (on the non-impacting orbit).
    sigmas : dict
        ``{reading: sigmas}`` for the switching runs (each reading's own range: at matched sigma white
        noise switches far more often, :func:`stochgear.noise.catalogue.reading`).
    constant_sigmas : tuple of float
        The constant sample's sigmas.
    periods, realisations : int
        Each switching run's length and size.
    continuation_range : (float, float)
        Where the period-1 branch is continued (its folds).
    seed : int
    """

    basin_eps: tuple = (0.30, 0.35, 0.40)
    grid: int = 100
    near_x9: tuple = (0.9, 1.12)
    near_x10: tuple = (-0.08, 0.08)
    x9: tuple = (-1.0, 3.0)
    x10: tuple = (-1.5, 1.5)
    fraction_eps: tuple = tuple(np.round(np.arange(0.22, 0.465, 0.01), 2))
    samples: int = 256
    transient: int = 1000
    record: int = 32
    switching_eps: float = 0.35
    sigmas: dict = field(
        default_factory=lambda: {
            "per-cycle": (0.04, 0.05, 0.06, 0.07, 0.08),
            "coloured": (0.04, 0.05, 0.06, 0.07, 0.08),
            "white": (0.012, 0.014, 0.016, 0.019, 0.023),
        }
    )
    constant_sigmas: tuple = (0.02, 0.04, 0.06, 0.08, 0.10)
    periods: int = 4000
    realisations: int = 64
    continuation_range: tuple = (0.2, 0.5)
    seed: int = 0


FULL = CoexistenceConfig()


QUICK = CoexistenceConfig(
    basin_eps=(0.35,),
    grid=16,
    fraction_eps=(0.24, 0.30, 0.36, 0.44),
    samples=32,
    transient=600,
    sigmas={"per-cycle": (0.06, 0.08)},
    constant_sigmas=(0.06,),
    periods=600,
    realisations=8,
)


def continued_orbits_at(cont: xr.Dataset, eps: float) -> list[tuple[np.ndarray, bool]]:
    """The period-1 orbits the continuation passes at ``eps``: their section points, and whether stable.

    Between two neighbouring points of a branch that bracket ``eps`` the fixed point is interpolated
    linearly in eps (the branch's steps are small against its curvature); its stability is that of the
    end on its side of a bifurcation located inside the step (the nearer end when none is).

    Parameters
    ----------
    cont : xarray.Dataset
        A :func:`stochgear.continuation` result.
    eps : float

    Returns
    -------
    list of (ndarray (1, dim), bool)
    """
    e, branch = cont.eps.values, cont.on_branch.values
    x, stable = cont.fixed_point.values, cont.stable.values.astype(bool)
    out = []
    for i in range(e.size - 1):
        if (
            branch[i] != branch[i + 1]
            or cont.period.values[i] != 1
            or not min(e[i], e[i + 1]) <= eps <= max(e[i], e[i + 1])
        ):
            continue
        w = 0.0 if e[i + 1] == e[i] else (eps - e[i]) / (e[i + 1] - e[i])
        side = i if w < 0.5 else i + 1
        if stable[i] != stable[i + 1]:
            inside = [b for b in cont.bifurcation_eps.values if min(e[i], e[i + 1]) <= b <= max(e[i], e[i + 1])]
            if inside:
                side = i if (eps - inside[0]) * (e[i] - inside[0]) > 0 else i + 1
        out.append((((1 - w) * x[i] + w * x[i + 1])[None, :], bool(stable[side])))
    return out


def match_continued(attractors: xr.Dataset, cont: xr.Dataset, eps: float, tol: float = 0.05) -> list[str]:
    """For each attractor of a basins Dataset, the continuation orbit it is (``"stable orbit"``, ...) or ``"-"``.

    Parameters
    ----------
    attractors : xarray.Dataset
        One case of a basins or fractions Dataset.
    cont : xarray.Dataset
    eps : float
    tol : float
        Largest scaled Hausdorff distance (:func:`stochgear.analysis.attractors.match_orbits`).

    Returns
    -------
    list of str
        One per ``attractor`` of the Dataset (``"absent"`` where a fractions case lacks it).
    """
    found, ids, scale = attractors_from_dataset(attractors)
    orbits = continued_orbits_at(cont, eps)
    which = dict(zip(ids.tolist(), match_orbits(found, [o for o, _ in orbits], scale, tol)))
    out = []
    for a in attractors["attractor"].values.tolist():
        w = which.get(a)
        if w is None:
            out.append("absent")
        else:
            out.append("-" if w < 0 else f"{'stable' if orbits[w][1] else 'unstable'} period-1 of the continuation")
    return out


def lowest_x9(params: GearParams, eps: float, attractors: xr.Dataset, periods: int = 32) -> np.ndarray:
    """The lowest mesh displacement ``x9`` on each attractor: its first section point run ``periods`` periods.

    Parameters
    ----------
    params : GearParams
    eps : float
    attractors : xarray.Dataset
        One case of a basins or fractions Dataset (``attractor_points`` (attractor, point, state)).
    periods : int
        Periods watched, 64 samples a period.

    Returns
    -------
    ndarray (n_attractors,)
        NaN for an attractor absent from the case.
    """
    points = attractors["attractor_points"].isel(point=0).values  # (attractor, state)
    present = np.all(np.isfinite(points), axis=1)
    lowest = np.full(points.shape[0], np.nan)
    if present.any():
        problem = build_problem(params, [eps], run=Run(realisations=int(present.sum())))
        T = problem.period
        dense = solvers.Samples(0.0, T / 64, 64 * periods)
        sol = problem.run(periods * T, samples=[dense], x0=points[present].T.copy())
        lowest[present] = sol.samples[0][:, problem.response].min(axis=0)
    return lowest


def contact_names(
    params: GearParams, eps: float, attractors: xr.Dataset, periods: int = 32, lowest: np.ndarray | None = None
) -> list[str]:
    """Name each attractor by contact: non-impacting, impacting or double-sided, with its kind.

    The lowest ``x9`` over a stretch (:func:`lowest_x9`) above the half-backlash ``b``: non-impacting
    (drive-side contact kept); between ``-b`` and ``b``: impacting (contact lost); below ``-b``:
    double-sided (back-side impacts too). Near the upper fold the quiet orbit grazes the backlash and
    reads impacting too; where two attractors would read the same, each gets its lowest ``x9``.

    Parameters
    ----------
    params : GearParams
    eps : float
    attractors : xarray.Dataset
        One case of a basins or fractions Dataset.
    periods : int
        Periods watched.
    lowest : ndarray (n_attractors,) or None
        :func:`lowest_x9`, when already at hand.

    Returns
    -------
    list of str
        One per attractor (``"absent"`` where a fractions case lacks it): ``"non-impacting period-1"``,
        ``"impacting quasi-periodic"``, ``"impacting period-1, x9 >= 0.982"``, ...
    """
    lowest = lowest_x9(params, eps, attractors, periods) if lowest is None else lowest
    names = []
    for low, kind in zip(lowest, attractors["kind"].values):
        if not np.isfinite(low):
            names.append("absent")
            continue
        contact = "non-impacting" if low > params.b else "impacting" if low > -params.b else "double-sided"
        names.append(f"{contact} {kind}")
    return [f"{n}, x9 >= {low:.3f}" if names.count(n) > 1 else n for n, low in zip(names, lowest)]


#: how near the backlash ``b`` (relative) the lowest x9 of an orbit counts as grazing it
GRAZING = 1e-2


def identity_names(params: GearParams, lowest) -> list[str]:
    """The attractors of one case named by identity, the same in every panel: by decreasing lowest ``x9``, the
    ``"quiet orbit"``, the ``"rattling orbit"``, then ``"attractor 3"``, ...; each qualified by its contact
    state: ``"quiet orbit, grazing"`` (the kind is in the basins Dataset and the report's table).

    The contact state reads the lowest ``x9`` against the backlash: above ``b`` no impacts, within
    :data:`GRAZING` of ``b`` grazing, between ``-b`` and ``b`` impacting, below ``-b`` double-sided impacts.

    Parameters
    ----------
    params : GearParams
    lowest : array_like (n_attractors,)
        Each attractor's lowest ``x9`` (:func:`lowest_x9`; NaN where absent).

    Returns
    -------
    list of str
        One per attractor, ``"absent"`` where its lowest ``x9`` is NaN.
    """
    lowest = np.asarray(lowest, dtype=float)
    order = np.argsort(-np.where(np.isfinite(lowest), lowest, -np.inf), kind="stable")
    identity = {
        int(a): ("quiet orbit", "rattling orbit")[r] if r < 2 else f"attractor {r + 1}" for r, a in enumerate(order)
    }
    b = params.b
    names = []
    for a, low in enumerate(lowest):
        if not np.isfinite(low):
            names.append("absent")
            continue
        if abs(low - b) <= GRAZING * b:
            contact = "grazing"
        else:
            contact = "no impacts" if low > b else "impacting" if low > -b else "double-sided impacts"
        names.append(f"{identity[a]}, {contact}")
    return names


@dataclass
class CoexistenceResult:
    """What :func:`coexistence_study` measured and wrote.

    Attributes
    ----------
    basins : dict
        ``{(eps, "near" or "wide"): Dataset}`` of :func:`stochgear.analysis.basin.basins`.
    fractions : xarray.Dataset
        :func:`stochgear.analysis.basin.basin_fractions` across ``fraction_eps``.
    names : list of str
        The fractions' attractors, named by contact.
    folds : list of float
        The period-1 branch's folds, by continuation.
    neimark_sacker : list of float
    switching : dict
        ``{reading: Dataset}`` of :func:`stochgear.analysis.transitions.switching` (``constant`` included).
    quiet : int
        The non-impacting attractor the switching runs start on.
    fits : dict
        ``{reading: arrhenius_fit(...)}`` of the mean residence on the quiet orbit.
    report : str
        The report's section (Markdown).
    seconds : dict
        Wall time of each part.
    """

    basins: dict
    fractions: xr.Dataset
    names: list
    folds: list
    neimark_sacker: list
    switching: dict
    quiet: int
    fits: dict
    report: str
    seconds: dict


def coexistence_study(folder, cfg: CoexistenceConfig = FULL, params: GearParams | None = None, log=print):
    """Basins, fractions across eps beside the folds, and switching under each reading; files and report.

    Writes ``coexistence_basins_<eps>_<near|wide>.nc``, ``coexistence_basins.png``,
    ``coexistence_fractions.nc``/``.png``, ``coexistence_switching_<reading>.nc``,
    ``coexistence_residence.png`` and ``coexistence.md``.

    Parameters
    ----------
    folder : stochgear.core.outputs.OutputFolder
    cfg : CoexistenceConfig
    params : GearParams or None
    log : callable

    Returns
    -------
    CoexistenceResult
    """
    params = GearParams() if params is None else params
    seconds = {}
    settle = Settle(transient=cfg.transient, record=cfg.record)
    seeded = Run(seed=cfg.seed)
    t0 = time.perf_counter()
    cont = continuation(params, cfg.continuation_range, max_period=1)
    folds, ns = bifurcation_points(cont, "fold"), bifurcation_points(cont, "neimark-sacker")
    seconds["continuation"] = time.perf_counter() - t0
    log(f"coexistence: folds {[round(f, 4) for f in folds]}, Neimark-Sacker {[round(f, 4) for f in ns]}")
    if len(folds) < 2 or not folds[0] < cfg.switching_eps < folds[-1]:
        raise ValueError(
            f"switching_eps={cfg.switching_eps} must lie between the folds {folds}, where two orbits coexist"
        )

    found = {}
    windows = [(eps, "near", cfg.near_x9, cfg.near_x10) for eps in cfg.basin_eps]
    windows.append((cfg.switching_eps, "wide", cfg.x9, cfg.x10))
    for eps, where, x9, x10 in windows:
        t0 = time.perf_counter()
        grid = dict(x=("x9", np.linspace(*x9, cfg.grid)), y=("x10", np.linspace(*x10, cfg.grid)))
        ds = basins(params, eps, seeded, settle=settle, **grid)
        seconds[f"basins {eps:g} {where}"] = time.perf_counter() - t0
        lowest = lowest_x9(params, eps, ds)
        names = contact_names(params, eps, ds, lowest=lowest)
        ds = ds.assign_coords(
            name=("attractor", names),
            lowest_x9=("attractor", lowest),
            continued=("attractor", match_continued(ds, cont, eps)),
        )
        found[(eps, where)] = ds
        folder.dataset(f"coexistence_basins_{eps:g}_{where}.nc", ds)
        log(f"coexistence: basins at eps = {eps:g} ({where}): {dict(zip(names, np.round(ds.fraction.values, 3)))}")
    title = "basins of attraction on (x9, x10), the other coordinates at the static equilibrium"
    with panels(1, len(windows), title=title, figsize=(4.6 * len(windows), 4.8)) as (fig, axes):
        for ax, ((eps, where), ds) in zip(axes[0], found.items()):
            # one colour per branch in every panel: the quiet (highest lowest x9) first, as in the fractions figure
            rank = np.argsort(np.argsort(-ds.lowest_x9.values))
            palette = figures.attractor_colours(ds.sizes["attractor"])
            colours = [palette[r] for r in rank]
            names = identity_names(params, ds.lowest_x9.values)
            figures.plot_basins(ds, names=names, colours=colours, ax=ax, title=f"eps = {eps:g}, {where}")
    folder.figure("coexistence_basins.png", fig)

    t0 = time.perf_counter()
    box = {"x9": cfg.x9, "x10": cfg.x10}
    fr = basin_fractions(params, np.asarray(cfg.fraction_eps), seeded, starts=box, samples=cfg.samples, settle=settle)
    seconds["fractions"] = time.perf_counter() - t0
    names = _fraction_names(params, fr)
    fr = fr.assign_coords(name=("attractor", names))
    folder.dataset("coexistence_fractions.nc", fr)
    folder.figure("coexistence_fractions.png", figures.plot_basin_fractions(fr, names=names, folds=folds))

    t0 = time.perf_counter()
    start_set, start_names, quiet = quiet_start(params, cfg)
    sw = {name: residence_runs(params, cfg, start_set, quiet, name, sigmas) for name, sigmas in cfg.sigmas.items()}
    sw["constant"] = residence_runs(params, cfg, start_set, quiet, "constant", cfg.constant_sigmas)
    seconds["switching"] = time.perf_counter() - t0
    for name, ds in sw.items():
        folder.dataset(f"coexistence_switching_{name}.nc", ds.assign_coords(name=("attractor", start_names)))
    curves = {
        name: residence_curve(params, cfg.sigmas[name], ds, quiet) for name, ds in sw.items() if name != "constant"
    }
    fits = {name: arrhenius_fit(*curve) for name, curve in curves.items()}
    folder.figure(
        "coexistence_residence.png",
        figures.plot_residence(
            curves,
            fits=fits,
            title=f"mean residence on the non-impacting orbit at eps = {cfg.switching_eps:g} before a switch",
            xlabel=r"$\sigma$ of the perturbation of $\varepsilon$ (white: matched)",
        ),
    )
    text = report_section(found, fr, names, folds, ns, sw, quiet, fits, cfg, params, seconds)
    folder.text("coexistence.md", text)
    return CoexistenceResult(found, fr, names, folds, ns, sw, quiet, fits, text, seconds)


def quiet_start(params: GearParams, cfg: CoexistenceConfig):
    """The attractors at ``cfg.switching_eps`` on a 6 x 6 grid of the (x9, x10) window, and the quiet one.

    Parameters
    ----------
    params : GearParams
    cfg : CoexistenceConfig

    Returns
    -------
    start_set : xarray.Dataset
        :func:`~stochgear.analysis.basin.basins` at ``cfg.switching_eps``.
    names : list of str
        Its attractors, named by contact.
    quiet : int
        The non-impacting one.

    Raises
    ------
    ValueError
        Where no non-impacting orbit is found.
    """
    settle = Settle(transient=cfg.transient, record=cfg.record)
    grid = dict(x=("x9", np.linspace(*cfg.x9, 6)), y=("x10", np.linspace(*cfg.x10, 6)))
    start_set = basins(params, cfg.switching_eps, Run(seed=cfg.seed), settle=settle, **grid)
    names = contact_names(params, cfg.switching_eps, start_set)
    quiet = next((i for i, n in enumerate(names) if n.startswith("non-impacting")), None)
    if quiet is None:
        raise ValueError(
            f"switching_eps={cfg.switching_eps} must lie where a non-impacting orbit exists; found {names}"
        )
    return start_set, names, quiet


def residence_runs(
    params: GearParams,
    cfg: CoexistenceConfig,
    start_set: xr.Dataset,
    quiet: int,
    name: str,
    sigmas,
    periods: int | None = None,
) -> xr.Dataset:
    """:func:`~stochgear.analysis.transitions.switching` from the quiet orbit under one reading at ``sigmas``.

    Parameters
    ----------
    params : GearParams
    cfg : CoexistenceConfig
        Its ``switching_eps``, ``realisations`` and ``seed`` (and ``periods`` unless given).
    start_set : xarray.Dataset
    quiet : int
        From :func:`quiet_start`.
    name : str
        The reading (:func:`stochgear.noise.catalogue.reading`; white at matched sigma, the coloured
        reading's correlation time one mesh period).
    sigmas : sequence of float
    periods : int or None
        Mesh periods each realisation runs (default ``cfg.periods``).

    Returns
    -------
    xarray.Dataset
    """
    noises = [reading(name, s, params.period, target="eps") for s in sigmas]
    return switching(
        params,
        cfg.switching_eps,
        Run(realisations=cfg.realisations, seed=cfg.seed),
        noises=noises,
        attractors=start_set,
        start=quiet,
        periods=cfg.periods if periods is None else periods,
        coordinates=("x9", "x10"),
    )


def residence_curve(params: GearParams, sigmas, ds: xr.Dataset, quiet: int) -> tuple:
    """The mean residence on the quiet orbit, in mesh periods, against sigma: :func:`arrhenius_fit`'s input.

    Parameters
    ----------
    params : GearParams
    sigmas : sequence of float
        The reading's sigmas of ``ds``'s noises.
    ds : xarray.Dataset
        From :func:`residence_runs`.
    quiet : int

    Returns
    -------
    tuple of ndarray
        ``(sigma, mean, low, high)``.
    """
    at = ds.sel(attractor=quiet)
    return (np.asarray(sigmas, dtype=float),) + tuple(
        at[v].values / params.period for v in ("mean_residence", "mean_residence_ci_low", "mean_residence_ci_high")
    )


def _fraction_names(params: GearParams, fr: xr.Dataset) -> list[str]:
    """Each attractor of a fraction continuation named by contact where it is first present."""
    case = fr.attrs["case_name"]
    names = []
    for a in range(fr.sizes["attractor"]):
        present = np.flatnonzero(np.isfinite(fr.fraction.values[:, a]))
        one = fr.isel({case: int(present[0])})
        names.append(contact_names(params, float(one[case]), one.isel(attractor=[a]))[0])
    return names


def constant_sample_check(sw: xr.Dataset, eps: float, fold: float, quiet: int) -> dict:
    """For the constant sample: the realisations that end off the quiet orbit against those whose draw
    carries eps past the upper fold (where the quiet orbit no longer exists).

    Parameters
    ----------
    sw : xarray.Dataset
        The constant sample's switching Dataset (its ``draw`` per realisation).
    eps : float
    fold : float
        The upper fold.
    quiet : int

    Returns
    -------
    dict
        ``{sigma: (ended off the quiet orbit, drawn past the fold, realisations where the two disagree)}``.
    """
    out = {}
    for i, sigma in enumerate(sw.sigma.values):
        past = eps + sw.draw.values[i] > fold
        off = sw.final_attractor.values[i] != quiet
        out[float(sigma)] = (float(np.mean(off)), float(np.mean(past)), int(np.count_nonzero(off != past)))
    return out


def report_section(found, fr, names, folds, ns, sw, quiet, fits, cfg, params, seconds) -> str:
    """The report's section on the coexisting attractors (Markdown).

    Parameters
    ----------
    found : dict
        ``{eps: basins Dataset}`` (with the ``name`` coordinate).
    fr : xarray.Dataset
        The fraction continuation.
    names : list of str
    folds, ns : list of float
        The continuation's folds and Neimark-Sacker points.
    sw : dict
        ``{reading: switching Dataset}``.
    quiet : int
    fits : dict
    cfg : CoexistenceConfig
    params : GearParams
    seconds : dict

    Returns
    -------
    str
    """
    eps = fr.eps.values
    lines = [
        "## Coexisting attractors: basins, fractions across eps, switching under noise",
        "",
        f"Continuation of the period-1 branch over {cfg.continuation_range}: folds at "
        + ", ".join(f"{f:.4f}" for f in folds)
        + "; Neimark-Sacker points at "
        + ", ".join(f"{f:.4f}" for f in ns)
        + ".",
        "",
        f"Basins on the (x9, x10) plane, {cfg.grid} x {cfg.grid} starts, the other coordinates at the static "
        f"equilibrium, {cfg.transient} transient periods; near the orbits (x9 in {cfg.near_x9}, x10 in "
        f"{cfg.near_x10}) and wide (x9 in {cfg.x9}, x10 in {cfg.x10}):",
        "",
        "| eps | window | attractor | lowest x9 | fraction of the grid | 95% interval | matched to |",
        "|---|---|---|---|---|---|---|",
    ]
    for (e, where), ds in found.items():
        for i in range(ds.sizes["attractor"]):
            lines.append(
                f"| {e:g} | {where} | {ds.name.values[i]} | {float(ds.lowest_x9[i]):.4f} | "
                f"{float(ds.fraction[i]):.3f} | "
                f"[{float(ds.fraction_ci_low[i]):.3f}, {float(ds.fraction_ci_high[i]):.3f}] | "
                f"{ds.continued.values[i]} |"
            )
    lines += [
        "",
        f"Basin fractions of {cfg.samples} uniform starts in x9 in {cfg.x9}, x10 in {cfg.x10}, at "
        f"{eps.size} eps from {eps[0]:g} to {eps[-1]:g}, the attractors matched from one eps to the next:",
        "",
        "| attractor | present from | to | born at | died at |",
        "|---|---|---|---|---|",
    ]
    for a, name in enumerate(names):
        present = np.flatnonzero(np.isfinite(fr.fraction.values[:, a]))
        lines.append(
            f"| {name} | {eps[present[0]]:g} | {eps[present[-1]]:g} | {_or_dash(fr.born.values[a])} | "
            f"{_or_dash(fr.died.values[a])} |"
        )
    lines += ["", "Where the fractions start and stop, against the points located by continuation:", ""]
    lines += [f"- {line}" for line in fold_agreement(fr, names, {"fold": folds, "Neimark-Sacker": ns})]
    lines += [
        "",
        f"Switching: {cfg.realisations} realisations of {cfg.periods} periods, started on the non-impacting "
        f"orbit at eps = {cfg.switching_eps:g}, cores in (x9, x10); mean residence on it in mesh periods "
        "(95% chi-square interval; a run with no switch gives only a lower bound):",
        "",
        "| reading | sigma | switches | mean residence | interval | Arrhenius barrier (R^2) |",
        "|---|---|---|---|---|---|",
    ]
    T = params.period
    for name, ds in sw.items():
        if name == "constant":
            continue
        on = ds.sel(attractor=quiet)
        fit = fits[name]
        for i, s in enumerate(cfg.sigmas[name]):
            barrier = f"{fit['barrier']:.2e} +- {fit['barrier_stderr']:.1e} ({fit['r2']:.3f})" if i == 0 else ""
            lines.append(
                f"| {name} | {s:g} | {int(on.switches[i])} | {float(on.mean_residence[i]) / T:.0f} | "
                f"[{float(on.mean_residence_ci_low[i]) / T:.0f}, {float(on.mean_residence_ci_high[i]) / T:.0f}] | "
                f"{barrier} |"
            )
    upper = max(folds) if folds else np.nan
    check = constant_sample_check(sw["constant"], cfg.switching_eps, upper, quiet)
    lines += [
        "",
        "The Arrhenius barrier is the slope of log(mean residence) against 1/sigma^2 (small-noise theory: "
        "a straight line), fitted by weighted least squares. The white reading is at matched sigma: "
        "intensity sigma sqrt(2 tau), tau one mesh period.",
        "",
        f"Constant sample: a realisation's eps stays eps + draw for the whole run, so it leaves the quiet orbit only "
        f"if its draw carries eps past the upper fold {upper:.4f}:",
        "",
        "| sigma | ended off the quiet orbit | drawn past the fold | realisations where the two differ |",
        "|---|---|---|---|",
    ]
    lines += [f"| {s:g} | {a:.3f} | {b:.3f} | {n} |" for s, (a, b, n) in check.items()]
    lines += ["", "Wall times (s): " + ", ".join(f"{k} {v:.0f}" for k, v in seconds.items()) + "."]
    return "\n".join(lines)


def fold_agreement(fr: xr.Dataset, names: list, located: dict) -> list[str]:
    """Where each attractor's fractions start and stop, against the nearest located bifurcation (one line each).

    Parameters
    ----------
    fr : xarray.Dataset
        The fraction continuation.
    names : list of str
    located : dict
        ``{"fold": [eps, ...], "Neimark-Sacker": [...]}`` from continuation.

    Returns
    -------
    list of str
        "<name> appears between e0 and e1; nearest: fold 0.2679 (inside)".
    """
    eps = fr.eps.values
    points = [(e, kind) for kind, values in located.items() for e in values]
    out = []
    for a, name in enumerate(names):
        present = np.flatnonzero(np.isfinite(fr.fraction.values[:, a]))
        edges = []
        if present[0] > 0:
            edges.append(("appears", eps[present[0] - 1], eps[present[0]]))
        if present[-1] < eps.size - 1:
            edges.append(("disappears", eps[present[-1]], eps[present[-1] + 1]))
        for label, lo, hi in edges:
            text = f"{name} {label} between {lo:g} and {hi:g}"
            if points:
                e, kind = min(points, key=lambda p: abs(p[0] - 0.5 * (lo + hi)))
                text += (
                    f"; nearest located point: {kind} {e:.4f} ({'inside' if lo <= e <= hi else 'outside'} that step)"
                )
            out.append(text)
    return out


def _or_dash(value: float) -> str:
    """``value`` as ``0.27``, or a dash for NaN."""
    return "-" if not np.isfinite(value) else f"{value:g}"
