r"""Noise-induced switching between coexisting attractors: occupation, residence times and switching rates.

For the gear or any system. The attractors come from a deterministic identification
(:func:`stochgear.analysis.basin.basins` or :func:`stochgear.analysis.basin.basin_fractions` at one value); every
realisation starts on one of them and runs under a noise reading. Once per forcing period the
section state is labelled with the attractor whose core it is in, keeping its last label between
cores (:func:`stochgear.analysis.attractors.occupation`); the labelled paths are cut into stays
(:func:`stochgear.analysis.attractors.residence_intervals`), the last of each path censored by the end of
the run. Per noise model and attractor:

* the occupation ``p_a(t)``, the fraction of realisations on ``a`` at ``t = kT``;
* the survival of a stay ``S_a(t) = P(stay > t)``, by Kaplan-Meier (censored stays count while
  observed);
* the switching rate ``lambda_a = d_a / E_a`` (complete stays over the time spent on ``a``, censored
  time included) with its exact chi-square interval, and the mean residence time ``1 / lambda_a``;
* the fraction of realisations that end on each attractor (for the constant sample, which never
  switches in time, the only answer: which attractor a realisation's draw leads to).

Small-noise theory (Freidlin-Wentzell; Kramers for a gradient system) gives the Arrhenius law
``log tau = log C + Delta / s^2`` for white noise of intensity ``s``: :func:`arrhenius_fit` fits it.
"""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

from solvers.checks import check_int, check_real
from stochgear.analysis.attractors import attractors_from_dataset, occupation, residence_intervals
from stochgear.analysis.statistics import binomial_interval, exponential_rate, survival_curve
from stochgear.core.execution import ProgressBar, map_chunks, section_points_to_stop
from stochgear.core.manifest import stamp
from stochgear.core.model import as_model
from stochgear.core.problem import Problem, build_problem
from stochgear.core.registry import analysis
from stochgear.core.run import Run, as_run
from stochgear.core.status import DivergedBeforeEventWarning
from stochgear.noise.base import NoiseModel
from stochgear.noise.catalogue import from_description


def _noise_label(model: NoiseModel) -> tuple[str, float]:
    """The reading's name and its standard deviation (or intensity), for the ``noise`` coordinates."""
    name = type(model).__name__
    for field in ("sigma", "intensity"):
        if hasattr(model, field):
            return name, float(getattr(model, field))
    return name, 0.0


ATTRACTOR_VARIABLES = (
    "kind",
    "period",
    "attractor_points",
    "attractor_low",
    "attractor_high",
    "attractor_mean",
    "attractor_paths",
)


def attractor_record(attractors: xr.Dataset) -> dict:
    """What switching reads of the attractors, as plain data for its manifest (:func:`switching` reruns from it).

    Parameters
    ----------
    attractors : xarray.Dataset
        One case of a basins result.

    Returns
    -------
    dict
        ``xarray.Dataset.to_dict`` of the attractor variables, the ``state`` and ``scale`` coordinates.
    """
    keep = attractors[list(ATTRACTOR_VARIABLES)].reset_coords(drop=True).assign_coords(scale=attractors["scale"])
    for name in keep.variables:
        keep[name].attrs = {}
    keep.attrs = {}
    return keep.to_dict(data="list")


def _replay(inputs: dict) -> dict:
    """A manifest's inputs as :func:`switching` takes them: the attractors and the noise models rebuilt, the
    start state left to ``start``."""
    changed = dict(inputs)
    changed["attractors"] = xr.Dataset.from_dict(inputs["attractors"])
    changed["noises"] = [from_description(d) for d in inputs["noises"]]
    changed["noise"] = None
    return changed


@analysis("switching", replay=_replay)
def switching(
    system,
    value=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    attractors: xr.Dataset,
    start: int,
    noises,
    periods: int = 2000,
    radius: float = 0.25,
    coordinates=None,
    confidence: float = 0.95,
    chunk: int = 256,
) -> xr.Dataset:
    """Occupation, residence times and switching rates of the attractors under each noise model.

    Parameters
    ----------
    system : Model, Gear or GearParams
        What is run, as :func:`~stochgear.core.model.as_model` takes it (a ``GearParams``: the helical gear).
    value : float or None
        The swept parameter's value (the gear: eps; ``None``: ``GearParams.eps``).
    run : Run or None
        How the paths are integrated: realisations, seed, method, steps, tolerances, bound, progress and
        cluster (:class:`stochgear.Run`; its noise is left out: ``noises`` are compared; ``None``: 200
        realisations).
    parameter : str or None
        The swept parameter, one of the system's ``param_names`` (default: the model's, the gear's eps;
        a user system without one runs the rows of its ``params``).
    attractors : xarray.Dataset
        One case of :func:`stochgear.analysis.basin.basins` or :func:`~stochgear.analysis.basin.basin_fractions`
        (``ds.sel(eps=...)``): the attractors, their cores' points and the identification scale.
    start : int
        The ``attractor`` every realisation starts on (at its first section point).
    noises : NoiseModel or sequence of NoiseModel
        The readings and intensities to compare (one run each, same seed).
    periods : int
        Forcing periods each realisation runs.
    radius : float
        The cores' radius, in the identification's scaled units.
    coordinates : sequence of str or int, or None
        The state coordinates the cores are measured in (default all but a phase form's phase): the
        gear's mesh coordinates ``("x9", "x10")`` keep the bearings' noise-driven wobble out of the
        distance to a core.
    confidence : float
        Level of the intervals.
    chunk : int
        Realisations per engine call (memory: chunk x periods x dim doubles).

    Returns
    -------
    xarray.Dataset
        Along ``noise`` (coordinates ``reading``, ``sigma``, ``noise_description``) and ``attractor``:
        ``occupation`` (noise, elapsed, attractor); ``final_fraction`` with ``_ci_low``/``_ci_high``
        (noise, attractor); ``rate``, ``rate_ci_low``, ``rate_ci_high``, ``mean_residence``,
        ``mean_residence_ci_low``, ``mean_residence_ci_high``, ``switches``, ``exposure``
        (noise, attractor); ``survival`` (noise, attractor, elapsed); ``switched`` (noise): the fraction of
        realisations that left the start; ``status`` (noise, realisation); ``diverged`` (noise): the paths
        that diverged, whose stays count up to the divergence (the one it cut censored there, with a
        :class:`~stochgear.core.status.DivergedBeforeEventWarning`); ``draw`` (noise, realisation):
        a constant sample's offset of each realisation (NaN for the other readings); ``final_attractor``
        (noise, realisation).
    """
    periods = check_int(periods, "periods", 1)
    radius = check_real(radius, "radius", low=0.0, low_open=True)
    confidence = check_real(confidence, "confidence", low=0.0, high=1.0, low_open=True, high_open=True)
    chunk = check_int(chunk, "chunk", 1)
    run = Run(realisations=200) if run is None else as_run(run)
    if run.noise.is_random:
        raise ValueError("switching runs each of noises= in turn: leave the run's noise out")
    if not isinstance(attractors, xr.Dataset):
        raise ValueError(f"attractors must be the Dataset of stochgear.basins; got {type(attractors).__name__}")
    found, ids, scale = attractors_from_dataset(attractors)
    if start not in ids.tolist():
        raise ValueError(f"start must be one of the attractors {ids.tolist()}; got {start!r}")
    models = [noises] if isinstance(noises, NoiseModel) else list(noises)
    if not models or not all(isinstance(m, NoiseModel) for m in models):
        raise ValueError(f"noises must be a NoiseModel or a non-empty sequence of them; got {noises!r}")
    x0 = found[ids.tolist().index(start)].points[0]
    index = _core_coordinates(attractors, coordinates)
    cores = [a.restricted(index) for a in found]
    values = None if value is None else [check_real(value, "value")]
    model = as_model(system).replace(x0=x0)
    problems = [build_problem(model, values, run.replace(noise=m), parameter=parameter) for m in models]
    interval = problems[0].period
    elapsed = np.arange(periods + 1) * interval
    bar = ProgressBar.open(run.progress, sum(p.n_paths for p in problems), "switching", client=run.client)
    out = {k: [] for k in ("occ", "final", "rate", "surv", "status", "diverged", "switched", "draw", "last")}
    for problem in problems:
        points, status = _record(problem, periods, chunk, run.client, bar)
        labels = occupation(points[..., index], cores, scale[index], radius)
        _summarise(out, labels, status, len(found), interval, elapsed, confidence)
        out["draw"].append(_constant_draws(problem, periods))
    if bar is not None:
        bar.close()
    if sum(out["diverged"]):
        warnings.warn(
            f"switching: {sum(out['diverged'])} of {sum(p.n_paths for p in problems)} paths diverged (status not "
            "ok); their stays up to the divergence count, and the stay it cut is censored there ('diverged')",
            DivergedBeforeEventWarning,
            stacklevel=2,
        )
    names = [str(attractors["state"].values[i]) for i in index]
    record = attractor_record(attractors)
    return _dataset(out, models, ids, elapsed, problems[0], start, radius, names, confidence, periods, record)


def _constant_draws(problem: Problem, periods: int) -> np.ndarray:
    """Each realisation's constant draw (the constant sample), or NaN for a model that draws otherwise."""
    drawn = problem.noise_draws(periods).get("noise_draws")
    if drawn is None or drawn.dims != ("realisation",):
        return np.full(problem.realisations, np.nan)
    return np.asarray(drawn.values, dtype=float)


def _core_coordinates(attractors: xr.Dataset, coordinates) -> np.ndarray:
    """The indices, among the attractors' ``state`` coordinates, of the cores' coordinates."""
    names = [str(n) for n in attractors["state"].values]
    if coordinates is None:
        return np.arange(len(names))
    if isinstance(coordinates, (str, int)) or not len(coordinates):
        raise ValueError(f"coordinates must be a non-empty sequence of state names or indices; got {coordinates!r}")
    index = []
    for c in coordinates:
        if isinstance(c, str) and c in names:
            index.append(names.index(c))
        elif isinstance(c, (int, np.integer)) and not isinstance(c, bool) and 0 <= c < len(names):
            index.append(int(c))
        else:
            raise ValueError(f"coordinates must name states of {names} (or their indices); got {c!r}")
    return np.array(index, dtype=np.int64)


def _record(problem: Problem, periods: int, chunk: int, client, bar) -> tuple[np.ndarray, np.ndarray]:
    """The problem's section states at ``t = kT``, ``k = 0 .. periods``, chunk by chunk (here or on the cluster)."""
    jobs = [(piece, 0, periods + 1, None) for piece in problem.realisation_chunks(chunk)]
    done = None if bar is None else (lambda job: bar.update(job[0].n_paths))
    results = map_chunks(section_points_to_stop, jobs, client, done)  # a stay cut by divergence: censored
    return np.concatenate([r[0] for r in results]), np.concatenate([r[1] for r in results])


def _summarise(out: dict, labels, status, n_att: int, interval: float, elapsed, confidence: float) -> None:
    """One noise model's occupation, stays and rates, appended to ``out``."""
    R = labels.shape[0]
    occ = np.stack([(labels == a).mean(axis=0) for a in range(n_att)], axis=-1)  # (elapsed, attractor)
    final = np.array([np.count_nonzero(labels[:, -1] == a) for a in range(n_att)])
    stays = residence_intervals(labels, interval)
    rates, surv = [], []
    for a in range(n_att):
        on = stays.attractor == a
        rates.append(exponential_rate(stays.duration[on], stays.censored[on], confidence))
        surv.append(survival_curve(stays.duration[on], stays.censored[on], elapsed))
    out["occ"].append(occ)
    out["final"].append((final, R))
    out["rate"].append(rates)
    out["surv"].append(np.stack(surv))
    out["status"].append(status)
    out["diverged"].append(int(np.count_nonzero(status != 0)))
    out["switched"].append(np.mean(np.any(labels != labels[:, :1], axis=1)))
    out["last"].append(labels[:, -1])


def _dataset(
    out, models, ids, elapsed, problem: Problem, start, radius, coordinates, confidence, periods, record
) -> xr.Dataset:
    """The switching Dataset from the per-model summaries."""
    finals = np.array([f for f, _ in out["final"]])
    trials = np.array([[n] * finals.shape[1] for _, n in out["final"]])
    low, high = binomial_interval(finals, trials, confidence)
    table = {k: np.array([[r[k] for r in row] for row in out["rate"]]) for k in out["rate"][0][0]}
    labels = [_noise_label(m) for m in models]
    level = f"{confidence:.0%}"
    na = ("noise", "attractor")
    return stamp(
        xr.Dataset(
            {
                "occupation": (
                    ("noise", "elapsed", "attractor"),
                    np.array(out["occ"]),
                    {"long_name": "fraction on the attractor"},
                ),
                "final_fraction": (na, finals / trials, {"long_name": "fraction of realisations ending on it"}),
                "final_fraction_ci_low": (na, low, {"long_name": f"{level} Wilson interval, low"}),
                "final_fraction_ci_high": (na, high, {"long_name": f"{level} Wilson interval, high"}),
                "rate": (na, table["rate"], {"long_name": "switching rate (complete stays per unit time on it)"}),
                "rate_ci_low": (na, table["rate_low"], {"long_name": f"{level} chi-square interval, low"}),
                "rate_ci_high": (na, table["rate_high"], {"long_name": f"{level} chi-square interval, high"}),
                "mean_residence": (na, table["mean"], {"long_name": "mean residence time, 1 / rate", "units": "1"}),
                "mean_residence_ci_low": (na, table["mean_low"], {"long_name": f"{level} interval, low"}),
                "mean_residence_ci_high": (na, table["mean_high"], {"long_name": f"{level} interval, high"}),
                "switches": (na, table["events"].astype(np.int64), {"long_name": "complete stays (switches away)"}),
                "exposure": (na, table["exposure"], {"long_name": "time spent on it, censored stays included"}),
                "survival": (
                    ("noise", "attractor", "elapsed"),
                    np.array(out["surv"]),
                    {"long_name": "Kaplan-Meier S(t) of a stay"},
                ),
                "switched": (
                    ("noise",),
                    np.array(out["switched"]),
                    {"long_name": "fraction of realisations that left the start"},
                ),
                "status": (("noise", "realisation"), np.array(out["status"]), {"long_name": "engine status code"}),
                "diverged": (
                    ("noise",),
                    np.array(out["diverged"]),
                    {"long_name": "paths that diverged (their stays up to it counted, the one it cut censored)"},
                ),
                "final_attractor": (
                    ("noise", "realisation"),
                    np.array(out["last"]),
                    {"long_name": "the attractor each realisation ends on (-1: none, or diverged)"},
                ),
                "draw": (
                    ("noise", "realisation"),
                    np.array(out["draw"]),
                    {"long_name": "the realisation's constant offset of the target (NaN: not a constant sample)"},
                ),
            },
            coords={
                "noise": ("noise", np.arange(len(models))),
                "reading": ("noise", [n for n, _ in labels]),
                "sigma": ("noise", [s for _, s in labels], {"long_name": "the reading's sigma (white: its intensity)"}),
                "noise_description": ("noise", [str(m.describe()) for m in models]),
                "attractor": ("attractor", ids),
                "elapsed": ("elapsed", elapsed, {"long_name": "time since the start", "units": "1"}),
                "realisation": ("realisation", problem.realisation_ids),
            },
            attrs={
                **problem.attrs(
                    "switching",
                    "noise-induced switching",
                    noises=[m.describe() for m in models],
                    start=int(start),
                    radius=radius,
                    coordinates=list(coordinates),
                    confidence=confidence,
                    periods=periods,
                    attractors=record,
                ),
                "case_name": problem.case_name,
                "case_value": float(problem.cases[0]),
                "start": int(start),
                "core_coordinates": " ".join(coordinates),
            },
        )
    )


def arrhenius_fit(sigma, mean, low, high, *, power: bool = False) -> dict:
    r"""The Arrhenius law ``log tau = log C + Delta / sigma^2`` fitted to mean residence times.

    A weighted least-squares line of ``log tau`` against ``1 / sigma^2``, each point weighted by the
    inverse square of its interval's half-width in ``log tau``; points without a finite interval are
    left out. With ``power`` the prefactor may depend on sigma as a power, ``log tau = log C + a log sigma
    + Delta / sigma^2`` (small-noise theory fixes ``Delta`` but not the prefactor, which for a periodically
    forced or non-smooth system need not be constant): over a short range of sigma a prefactor's power
    moves the two-parameter slope by about ``a sigma^2 / 2``.

    Parameters
    ----------
    sigma, mean, low, high : array_like (n,)
        Intensities, mean residence times and their intervals.
    power : bool
        Fit the prefactor's power ``a`` too (needs three points).

    Returns
    -------
    dict
        ``barrier`` (``Delta``), ``barrier_stderr``, ``log_prefactor``, ``points`` (used), ``r2``, ``chi2``
        (the weighted squared residuals, ``points - 2`` or ``- 3`` degrees of freedom); with ``power`` also
        ``power`` and ``power_stderr``.
    """
    sigma, mean, low, high = (np.asarray(v, dtype=float) for v in (sigma, mean, low, high))
    ok = np.isfinite(mean) & np.isfinite(low) & np.isfinite(high) & (low > 0) & (mean > 0) & (sigma > 0)
    columns = 3 if power else 2
    if ok.sum() < columns:
        empty = dict(barrier=np.nan, barrier_stderr=np.nan, log_prefactor=np.nan, points=int(ok.sum()), r2=np.nan)
        return empty | dict(chi2=np.nan) | (dict(power=np.nan, power_stderr=np.nan) if power else {})
    x, y = 1.0 / sigma[ok] ** 2, np.log(mean[ok])
    half = 0.5 * (np.log(high[ok]) - np.log(low[ok]))
    w = 1.0 / np.maximum(half, 1e-12) ** 2
    A = np.stack([np.ones_like(x), x] + ([np.log(sigma[ok])] if power else []), axis=1)
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    coef = cov @ (A.T @ (w * y))
    fit = A @ coef
    ss = np.sum(w * (y - np.average(y, weights=w)) ** 2)
    chi2 = float(np.sum(w * (y - fit) ** 2))
    r2 = 1.0 - chi2 / ss if ss > 0 else np.nan
    out = dict(
        barrier=float(coef[1]),
        barrier_stderr=float(np.sqrt(cov[1, 1])),
        log_prefactor=float(coef[0]),
        points=int(ok.sum()),
        r2=float(r2),
        chi2=chi2,
    )
    if power:
        out |= dict(power=float(coef[2]), power_stderr=float(np.sqrt(cov[2, 2])))
    return out
