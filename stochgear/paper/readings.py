"""The readings of the random perturbation side by side, at matched intensity (see the documentation's
readings section).

Building blocks used by ``stochgear compare``, ``stochgear reproduce`` (its own
findings) and the experiment scripts:

* :func:`onset_by_reading`: critical eps against sigma for each reading
  (:func:`stochgear.onset_curve`: first eps with LLE - 2 s.e. > 0 and 0-1 K > 0.5,
  median over realisations, percentile-bootstrap interval);
* :func:`stats_by_reading`: :func:`stochgear.stationary_statistics` with the LLE at
  a few eps, per reading (moments, densities, gear indicators, LLE distributions);
* :func:`tau_sweep`: the OU correlation time swept from the white-noise limit
  (white noise of the matched intensity ``sigma sqrt(2 tau)``) to the
  constant-sample limit (``tau -> inf``);
* :func:`indicators_by_perturbation` and :func:`indicator_table`: the onset of
  complex response, the contact loss and the dynamic load factor over eps for
  any set of perturbations (several noises at once, a random mesh frequency, ...);
* :class:`IndicatorStudy`: an experiment script's study of those, its command line, report and files;
* :func:`~stochgear.paper.comparison.reading_findings`: the comparison as rows claim | paper | measured | agrees;
* :func:`~stochgear.paper.comparison.compare_readings`: all of it, written into a folder.

Matching rule: coloured noise has variance ``sigma^2`` and correlation time ``tau``
(default one mesh period T); the white noise is matched to it by the spectral
intensity, ``s = sigma sqrt(2 tau)``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from stochgear import plotting as figures
from stochgear.analysis.exponents import lyapunov
from stochgear.analysis.indicators import stationary_statistics
from stochgear.analysis.readouts import complex_flags, critical_eps
from stochgear.core.run import Averaging, Run, as_averaging, as_run
from stochgear.models.gear.params import GearParams
from stochgear.noise.catalogue import READINGS, reading

RANDOM_READINGS = READINGS[1:]  # constant, per-cycle, coloured, white


#: The readings' default run: 8 realisations per eps of seed 0 (each reading sets the noise).
READING_RUN = Run(realisations=8)
#: The readings' default averaging: 200 forcing periods discarded, then 200 averaged over.
READING_AVERAGING = Averaging(transient=200, periods=200)


def reading_run(run: Run | None, noise) -> Run:
    """``run`` with ``noise``; a deterministic one (``noise`` None) with one realisation.

    Parameters
    ----------
    run : Run or None
    noise : noise model, sequence of them, or None

    Returns
    -------
    Run
    """
    run = as_run(run)
    return run.replace(noise=noise, realisations=run.realisations if noise is not None else 1)


def onset_curve(
    params: GearParams | None,
    eps,
    noise_for_sigma,
    sigmas,
    *,
    realisations: int = 16,
    seed: int = 0,
    criterion: str = "both",
    quantile: float = 0.5,
    progress: bool = False,
    averaging: Averaging = Averaging(),
) -> xr.Dataset:
    """Critical eps against sigma for one noise reading; each sigma is one :func:`stochgear.lyapunov` run.

    Parameters
    ----------
    params : GearParams or None
        The gear (default ``GearParams()``).
    eps : array_like (n_eps,)
        The eps grid searched.
    noise_for_sigma : callable
        ``noise_for_sigma(sigma)``: the noise model (``None`` or a Deterministic model for sigma = 0).
    sigmas : array_like (n_sigma,)
        Noise intensities >= 0.
    realisations : int
    seed : int
    criterion : str
        The complexity criterion of :func:`stochgear.analysis.readouts.complex_flags`.
    quantile : float
        The ensemble quantile of the realisations' critical eps.
    progress : bool
    averaging : Averaging
        The averaging window of each :func:`stochgear.lyapunov` run.

    Returns
    -------
    xarray.Dataset
        ``critical`` (sigma, realisation), ``critical_eps``, ``ci_low``, ``ci_high``, ``found_fraction`` (sigma).
    """
    sigmas = np.atleast_1d(np.asarray(sigmas, dtype=float))
    if sigmas.ndim != 1 or not np.all(np.isfinite(sigmas)) or np.any(sigmas < 0):
        raise ValueError(f"sigmas must be a 1-D array of values >= 0; got {sigmas!r}")
    parts = []
    for s in sigmas:
        ds = lyapunov(
            params,
            eps,
            run=Run(noise=noise_for_sigma(float(s)), realisations=realisations, seed=seed, progress=progress),
            averaging=averaging,
        )
        parts.append(critical_eps(ds, criterion=criterion, quantile=quantile, seed=seed))
    out = xr.concat(parts, dim="sigma")
    out = out.assign_coords(sigma=("sigma", sigmas, {"long_name": "noise intensity sigma", "units": "1"}))
    out.attrs.update(parts[0].attrs)
    return out


def check_readings(readings) -> tuple[str, ...]:
    """The reading names, each a random reading of :mod:`stochgear.noise`, none twice.

    Parameters
    ----------
    readings : iterable of str

    Returns
    -------
    tuple of str

    Raises
    ------
    ValueError
        Naming the readings allowed.
    """
    readings = tuple(readings)
    bad = [r for r in readings if r not in RANDOM_READINGS]
    if bad or not readings:
        raise ValueError(f"readings must be a non-empty selection of {RANDOM_READINGS}; got {list(readings)}")
    return readings


def onset_by_reading(
    params: GearParams,
    eps,
    sigmas,
    readings=RANDOM_READINGS,
    *,
    tau: float | None = None,
    run: Run = READING_RUN,
    averaging: Averaging = READING_AVERAGING,
) -> dict[str, xr.Dataset]:
    """The critical eps against sigma for each reading at matched intensity.

    Each reading runs :func:`onset_curve` over ``sigmas``: at each sigma, the Lyapunov exponent and the 0-1
    test of every realisation over ``eps``, and the first eps of complex response with its interval.

    Parameters
    ----------
    params : GearParams
    eps : array_like (n_eps,)
    sigmas : array_like (n_sigma,)
    readings : sequence of str
    tau : float or None
        Correlation time of the coloured reading (default the mesh period ``T``).
    run : Run
        The realisations per eps, seed and progress bars (:data:`READING_RUN`); each reading's noise
        replaces its ``noise``, and the deterministic reference runs one realisation.
    averaging : Averaging
        The forcing periods discarded, then averaged over (:data:`READING_AVERAGING`).

    Returns
    -------
    dict of str to xarray.Dataset
        ``{reading: onset_curve Dataset}``.
    """
    readings = check_readings(readings)
    tau = params.period if tau is None else tau
    run, averaging = as_run(run), as_averaging(averaging)
    out = {}
    for name in readings:
        out[name] = onset_curve(
            params,
            eps,
            lambda s, name=name: reading(name, s, tau, target="eps"),
            sigmas,
            realisations=run.realisations,
            seed=run.seed,
            progress=run.progress,
            averaging=averaging,
        )
    return out


def stats_by_reading(
    params: GearParams,
    eps,
    sigma: float,
    readings=RANDOM_READINGS,
    *,
    tau: float | None = None,
    run: Run = READING_RUN,
    averaging: Averaging = READING_AVERAGING,
) -> dict[str, xr.Dataset]:
    """The stationary statistics with the LLE, deterministic and for each reading, at ``eps``.

    Parameters
    ----------
    params, eps
        As :func:`onset_by_reading`.
    sigma : float
        The intensity of each reading.
    readings, tau, run, averaging
        As :func:`onset_by_reading`.

    Returns
    -------
    dict of str to xarray.Dataset
        ``{"deterministic" and each reading: stationary_statistics Dataset}``.
    """
    readings = check_readings(readings)
    tau = params.period if tau is None else tau
    run, averaging = as_run(run), as_averaging(averaging)
    out = {}
    for name in ("deterministic",) + readings:
        out[name] = stationary_statistics(
            params,
            eps,
            lyapunov=True,
            run=reading_run(run, reading(name, sigma, tau, target="eps")),
            averaging=averaging,
        )
    return out


def tau_sweep(
    params: GearParams,
    eps,
    sigma: float,
    taus_in_periods,
    *,
    run: Run = READING_RUN,
    averaging: Averaging = READING_AVERAGING,
) -> xr.Dataset:
    """Critical eps of ``Coloured(sigma, tau)`` and of ``WhiteNoise.matched(sigma, tau)`` (on eps) for each tau,
    beside the constant sample and the deterministic gear.

    Parameters
    ----------
    params : GearParams
    eps : array_like (n_eps,)
    sigma : float
    taus_in_periods : array_like (n_tau,)
        Correlation times in mesh periods, > 0.
    run, averaging
        As :func:`onset_by_reading`.

    Returns
    -------
    xarray.Dataset
        ``coloured_*`` and ``white_*`` (tau_periods) and ``constant_*``, ``deterministic_*``
        (scalars), each ``critical_eps``, ``ci_low``, ``ci_high``.
    """
    taus = np.asarray(taus_in_periods, dtype=float)
    if taus.ndim != 1 or taus.size == 0 or not np.all(np.isfinite(taus) & (taus > 0)):
        raise ValueError(f"taus_in_periods must be a non-empty 1-D array of values > 0; got {taus_in_periods!r}")
    run, averaging = as_run(run), as_averaging(averaging)

    def onset(noise):  # numpydoc ignore=GL08
        ds = lyapunov(params, eps, reading_run(run, noise), averaging=averaging)
        c = critical_eps(ds, seed=run.seed)
        return float(c.critical_eps), float(c.ci_low), float(c.ci_high)

    data = {}
    for var, make in (
        ("coloured", lambda tau: reading("coloured", sigma, tau, target="eps")),
        ("white", lambda tau: reading("white", sigma, tau, target="eps")),
    ):
        rows = np.array([onset(make(t * params.period)) for t in taus])
        for k, name in enumerate(("critical_eps", "ci_low", "ci_high")):
            data[f"{var}_{name}"] = (("tau_periods",), rows[:, k])
    for var, noise in (("constant", reading("constant", sigma, params.period, target="eps")), ("deterministic", None)):
        for name, v in zip(("critical_eps", "ci_low", "ci_high"), onset(noise)):
            data[f"{var}_{name}"] = ((), v)
    return xr.Dataset(
        data,
        coords={"tau_periods": ("tau_periods", taus, {"long_name": "tau / T"})},
        attrs={
            "sigma": sigma,
            "eps_first": float(np.min(eps)),
            "eps_last": float(np.max(eps)),
            "realisations": run.realisations,
            "criterion": "LLE - 2 s.e. > 0 and K > 0.5; median",
        },
    )


def indicators_by_perturbation(
    params: GearParams | None,
    perturbations: dict,
    eps,
    *,
    run: Run = READING_RUN,
    averaging: Averaging = READING_AVERAGING,
) -> xr.Dataset:
    """The onset of complex response and the gear indicators over eps, for each perturbation.

    Each perturbation runs :func:`stochgear.stationary_statistics` with the LLE (a ``None`` perturbation, the
    deterministic reference, with one realisation). A realisation is complex when its LLE is above zero by two
    standard errors and the 0-1 test's K exceeds 0.5 (:func:`stochgear.analysis.readouts.complex_flags`); the onset is
    the median over the realisations of the first complex eps, with a bootstrap interval
    (:func:`stochgear.critical_eps`).

    Parameters
    ----------
    params : GearParams or None
    perturbations : dict of str to noise
        The perturbations by name: a noise model, a list of them, or ``None``.
    eps : array_like (n_eps,)
    run : Run
        The realisations per eps, seed and progress bars; each perturbation replaces its ``noise``, and a
        ``None`` perturbation runs one realisation.
    averaging : Averaging
        The mesh periods discarded, then averaged over.

    Returns
    -------
    xarray.Dataset
        Over (perturbation, eps): ``complex_share``, ``contact_loss`` (fraction of time with the teeth apart)
        and ``dynamic_load_factor`` (max over mean mesh force), realisation means; over perturbation:
        ``onset``, ``onset_low``, ``onset_high``, ``onset_found``.
    """
    params = GearParams() if params is None else params
    run, averaging = as_run(run), as_averaging(averaging)
    rows = {}
    for name, noise in perturbations.items():
        ds = stationary_statistics(
            params,
            eps,
            lyapunov=True,
            run=reading_run(run, noise),
            averaging=averaging,
        )
        onset = critical_eps(ds, seed=run.seed)
        share = complex_flags(ds).mean("realisation").assign_attrs(long_name="share of realisations complex")
        loss = ds.contact_loss_fraction.mean("realisation").assign_attrs(long_name="time with the teeth apart")
        dlf = ds.dynamic_load_factor.mean("realisation").assign_attrs(long_name="dynamic load factor")
        rows[name] = xr.Dataset(
            {
                "complex_share": share,
                "contact_loss": loss,
                "dynamic_load_factor": dlf,
                "onset": onset.critical_eps,
                "onset_low": onset.ci_low,
                "onset_high": onset.ci_high,
                "onset_found": onset.found_fraction,
            }
        )
    return xr.concat(list(rows.values()), dim=xr.DataArray(list(rows), dims="perturbation", name="perturbation"))


def indicator_table(study: xr.Dataset, contact_loss_level: float = 0.01) -> list[str]:
    """The Markdown table of :func:`indicators_by_perturbation`: onset (95 % interval), the first eps with
    contact loss above ``contact_loss_level``, and the mean dynamic load factor over eps.

    Parameters
    ----------
    study : xarray.Dataset
        From :func:`indicators_by_perturbation`.
    contact_loss_level : float
        The fraction of time apart that counts as contact loss.

    Returns
    -------
    list of str
        The table's lines.
    """
    eps = study.eps.values
    lines = [
        "| perturbation | onset of complex response (95 % interval) | "
        f"first eps with contact loss > {100 * contact_loss_level:g} % | dynamic load factor, mean over eps |",
        "|---|---|---|---|",
    ]
    for name in study.perturbation.values:
        s = study.sel(perturbation=name)
        onset = "not on the grid"
        if np.isfinite(float(s.onset)):
            onset = f"{float(s.onset):.3f} [{float(s.onset_low):.3f}, {float(s.onset_high):.3f}]"
        above = np.flatnonzero(s.contact_loss.values > contact_loss_level)
        loss = f"{eps[above[0]]:.3f}" if above.size else "none"
        lines.append(f"| {name} | {onset} | {loss} | {float(np.nanmean(s.dynamic_load_factor.values)):.3f} |")
    return lines


def write_indicator_study(study: xr.Dataset, out, name: str, title: str, text: str) -> Path:
    """Write a study of :func:`indicators_by_perturbation` into ``out``: ``<name>.nc``, ``<name>.png`` (the
    indicator curves) and ``<name>.md`` (``text``).

    Parameters
    ----------
    study : xarray.Dataset
    out : str or Path
        The folder (created).
    name : str
        The files' stem.
    title : str
        The figure's title.
    text : str
        The Markdown report.

    Returns
    -------
    Path
        The folder.
    """
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    study.to_netcdf(folder / f"{name}.nc")
    figures.plot_indicator_curves(study, title=title).savefig(folder / f"{name}.png", dpi=120)
    (folder / f"{name}.md").write_text(text)
    return folder


@dataclass(frozen=True)
class IndicatorStudy:
    """An experiment script's study: :func:`indicators_by_perturbation` over eps for a set of perturbations
    made from one strength and a correlation time, its report and its files.

    Attributes
    ----------
    name : str
        The files' stem (``<name>.nc``, ``.png``, ``.md``) and the default folder ``results/<name>``.
    title : str
        The figure's title.
    strength : tuple of (str, float, str)
        The strength's command-line option, default and help (``("--sigma", 0.03, "...")``).
    perturbations : callable
        ``perturbations(params, strength, tau_periods) -> dict`` of named noises.
    attrs : callable
        ``attrs(params, strength, tau_periods) -> dict``, stored in the result's attributes.
    report : callable
        ``report(study) -> str``, the Markdown report.
    full, quick : dict
        The keywords of :func:`indicators_by_perturbation` (``eps``, ``realisations``, ``transient``,
        ``periods``) of a full and a ``--quick`` run.
    description : str or None
        The command line's ``--help`` text (a script's docstring).
    """

    name: str
    title: str
    strength: tuple
    perturbations: Callable
    attrs: Callable
    report: Callable
    full: dict
    quick: dict
    description: str | None = None

    @classmethod
    def from_script(cls, namespace: dict) -> IndicatorStudy:
        """The study an experiment script defines at its top level.

        The script names it by ``NAME``, ``TITLE``, ``STRENGTH``, ``FULL`` and ``QUICK`` (the attributes of the
        same names, lower case) and the functions ``perturbations``, ``study_attrs`` and ``report``; its
        docstring is the ``description``.

        Parameters
        ----------
        namespace : dict
            The script's ``globals()``.

        Returns
        -------
        IndicatorStudy

        Raises
        ------
        KeyError
            Naming the first of those names the script lacks.
        """
        fields = dict(name="NAME", title="TITLE", strength="STRENGTH", full="FULL", quick="QUICK")
        fields |= dict(perturbations="perturbations", attrs="study_attrs", report="report")
        missing = [name for name in fields.values() if name not in namespace]
        if missing:
            raise KeyError(f"an indicator-study script defines {sorted(fields.values())}; this one lacks {missing}")
        return cls(**{field: namespace[name] for field, name in fields.items()}, description=namespace.get("__doc__"))

    def run(self, params: GearParams, strength: float, tau_periods: float, *, quick=False, seed=0, progress=False):
        """The study's Dataset at one strength.

        Parameters
        ----------
        params : GearParams
        strength, tau_periods : float
            As ``perturbations`` takes them.
        quick : bool
            The ``quick`` schedule instead of ``full``.
        seed : int
        progress : bool

        Returns
        -------
        xarray.Dataset
            :func:`indicators_by_perturbation`'s, ``attrs`` added.
        """
        schedule = self.quick if quick else self.full
        noises = self.perturbations(params, strength, tau_periods)
        run = Run(realisations=schedule["realisations"], seed=seed, progress=progress)
        averaging = Averaging(transient=schedule["transient"], periods=schedule["periods"])
        out = indicators_by_perturbation(params, noises, schedule["eps"], run=run, averaging=averaging)
        out.attrs.update(self.attrs(params, strength, tau_periods))
        return out

    def main(self, argv=None, description: str | None = None) -> xr.Dataset:
        """The script's command line: run, write the files into ``--out``, print the report.

        Parameters
        ----------
        argv : list of str or None
            The arguments (``None``: ``sys.argv[1:]``).
        description : str or None
            The ``--help`` text (default: ``description``).

        Returns
        -------
        xarray.Dataset
        """
        description = self.description if description is None else description
        parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
        option, default, help_text = self.strength
        parser.add_argument("--out", default=f"results/{self.name}")
        parser.add_argument("--quick", action="store_true", help="a few eps, two realisations, short runs")
        parser.add_argument(option, dest="strength", type=float, default=default, help=help_text)
        parser.add_argument("--tau", type=float, default=1.0, help="the correlation time in mesh periods")
        parser.add_argument("--seed", type=int, default=0)
        parser.add_argument("--no-progress", action="store_true")
        args = parser.parse_args(argv)
        t0 = time.perf_counter()
        study = self.run(
            GearParams(), args.strength, args.tau, quick=args.quick, seed=args.seed, progress=not args.no_progress
        )
        text = self.report(study)
        out = write_indicator_study(study, args.out, self.name, self.title, text)
        print(text)
        print(f"{self.name} study finished in {time.perf_counter() - t0:.1f} s; results in {out}/")
        return study
