"""The study's engineering section: run-up and coast-down through the resonance, reliability against contact
loss, and the fatigue damage of the mesh force under each reading.

* **Run-up.** The steady frequency response by continuation in ``w`` (the frequency form,
  :func:`stochgear.models.gear.frequency.frequency_model`), with run-up and coast-down traces over it at three
  rates and with noise, and the jump's lag behind the fold against the rate: the exponent of ``lag ~ r^a`` over
  two decades. It is shown on the spur pair of the same dimensionless mesh with its mean force raised to
  ``FT = 0.1`` (a small oscillation then keeps contact, so the resonance is a clean pair of folds). The paper's
  helical pair at ``FT = 0.01`` loses contact at a period-doubling, and its jump is measured beside it.
* **Reliability.** Where Rice's rate of contact loss (``x9`` down through ``b``) departs from the first-passage
  hazard by more than 20 %, over eps and the intensity of white noise on eps.
* **Fatigue.** The damage rate of the dynamic mesh force by rainflow and by the spectral methods at eps = 0.2
  and 0.5, and how each reading of the paper's random stiffness changes the life at eps = 0.2.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from stochgear.analysis.damage import SNCurve, fatigue
from stochgear.analysis.orbits import bifurcation_points, continuation
from stochgear.analysis.ramps import lag_exponent, run_up
from stochgear.analysis.reliability import crossing_rate
from stochgear.analysis.response import simulate
from stochgear.core.model import Model
from stochgear.core.profile import Profile
from stochgear.core.run import Averaging, Run
from stochgear.models.gear.frequency import frequency_model
from stochgear.models.gear.pair import Gear
from stochgear.models.gear.params import GearParams
from stochgear.noise.catalogue import READING_LABELS, READINGS, reading
from stochgear.noise.readings import WhiteNoise
from stochgear.plotting.engineering import plot_crossing_rates, plot_fatigue, plot_run_up

#: a departure of Rice's rate from the first-passage hazard beyond this share is reported
DEPARTURE = 0.2


@dataclass(frozen=True)
class EngineeringConfig:
    """Sizes of the engineering section.

    Attributes
    ----------
    run_up_eps : float
        The stiffness amplitude of the run-up's spur pair.
    run_up_ft : float
        Its mean force.
    span : (float, float)
        The mesh frequencies swept and continued.
    figure_rates : tuple of float
        The three rates drawn.
    fit_rates : tuple of float
        The rates of the lag's fit (two decades).
    noisy_intensity, noisy_rate : float
        White noise on eps of the noisy sweeps, and their rate.
    noisy_realisations : int
    helical_span : (float, float)
        The paper's helical pair's sweep.
    reliability_eps, reliability_intensities : tuple of float
        The grid of the contact-loss rates (white noise on eps).
    reliability_realisations : int
    reliability_averaging : (int, int)
        Transient and watched periods.
    fatigue_eps : tuple of float
        The cases of the spectral methods' check (the readings are compared at the first).
    fatigue_sigma : float
        The readings' sigma.
    fatigue_realisations : int
    fatigue_periods : (int, int)
        Transient and recorded periods.
    """

    run_up_eps: float = 0.2
    run_up_ft: float = 0.1
    span: tuple = (0.6, 1.0)
    figure_rates: tuple = (1e-5, 1e-4, 1e-3)
    fit_rates: tuple = tuple(np.logspace(-5, -3, 7))
    noisy_intensity: float = 0.01
    noisy_rate: float = 1e-4
    noisy_realisations: int = 8
    helical_span: tuple = (0.30, 0.55)
    reliability_eps: tuple = (0.1, 0.2, 0.3, 0.35, 0.4)
    reliability_intensities: tuple = (0.03, 0.06, 0.1, 0.15)
    reliability_realisations: int = 64
    reliability_averaging: tuple = (100, 400)
    fatigue_eps: tuple = (0.2, 0.5)
    fatigue_sigma: float = 0.03
    fatigue_realisations: int = 8
    fatigue_periods: tuple = (100, 400)


FULL = EngineeringConfig()


@dataclass
class EngineeringResult:
    """What :func:`engineering_section` computed.

    Attributes
    ----------
    sweeps : dict
        ``{"up", "down", "noisy_up", "noisy_down", "helical_up", "helical_down"}``: the run-up Datasets.
    folds : list of float
        The spur pair's folds in ``w``.
    fits : dict
        ``{"up", "down"}``: :func:`stochgear.analysis.ramps.lag_exponent` of the swing jumps.
    rates : dict of str to xarray.Dataset
        The crossing rates per noise intensity.
    fatigue : dict of str to xarray.Dataset
        The fatigue results by reading (eps = ``fatigue_eps[0]``) and the spectral check's (``"cases"``).
    report : str
        The Markdown section.
    """

    sweeps: dict
    folds: list
    fits: dict
    rates: dict
    fatigue: dict
    report: str = field(default="")


def _branch(params: GearParams, cont, model: str = "spur") -> dict:
    """The continued period-1 orbits' half peak-to-peak amplitude of the mesh displacement, by one simulated
    period from each fixed point (dopri5, the continuation's kernel)."""
    one = cont.period.values == 1
    w, x0 = cont.w.values[one], cont.fixed_point.values[one]
    form = frequency_model(params, model)
    base = Model(form.system, params=form.params[0], constants=form.constants, period=form.period, x0=x0)
    orbits = simulate(base, w, Run(method="dopri5"), parameter="w", periods=1)
    x = orbits.x.isel(realisation=0).sel(state=form.system.state_names[form.response]).values  # (point, time)
    return {"value": w, "amplitude": (x.max(axis=1) - x.min(axis=1)) / 2.0, "stable": cont.stable.values[one]}


def run_up_part(cfg: EngineeringConfig, params: GearParams, folder, seed: int) -> tuple:
    """The spur pair's frequency response and sweeps, the lag's fits, and the helical pair's sweeps.

    Parameters
    ----------
    cfg : EngineeringConfig
    params : GearParams
        The study's; the spur pair takes ``run_up_eps`` and ``run_up_ft``.
    folder : stochgear.core.outputs.OutputFolder
    seed : int

    Returns
    -------
    (dict, list, dict)
        The sweeps, the folds and the fits (:class:`EngineeringResult`).
    """
    spur = params.replace(eps=cfg.run_up_eps, FT=cfg.run_up_ft, w=cfg.span[0])
    cont = continuation(frequency_model(spur, "spur"), cfg.span, parameter="w", max_period=1)
    folder.dataset("run_up_continuation.nc", cont)
    folds = sorted(bifurcation_points(cont, "fold"))
    lo, hi = cfg.span
    rates = sorted(set(cfg.fit_rates) | set(cfg.figure_rates))
    gear = Gear(spur, "spur-phase")
    sweeps = {
        "up": run_up(gear, [cfg.run_up_eps], profiles=[Profile.ramp(lo, hi, rate=r) for r in rates]),
        "down": run_up(gear, [cfg.run_up_eps], profiles=[Profile.ramp(hi, lo, rate=r) for r in rates]),
    }
    noisy = Run(noise=WhiteNoise(cfg.noisy_intensity, target="eps"), realisations=cfg.noisy_realisations, seed=seed)
    for name, (a, b) in (("noisy_up", (lo, hi)), ("noisy_down", (hi, lo))):
        sweeps[name] = run_up(gear, [cfg.run_up_eps], noisy, profiles=[Profile.ramp(a, b, rate=cfg.noisy_rate)])
    helical = Gear(params, "helical-phase")
    h_lo, h_hi = cfg.helical_span
    sweeps["helical_up"] = run_up(helical, [params.eps], profiles=[Profile.ramp(h_lo, h_hi, rate=r) for r in rates])
    sweeps["helical_down"] = run_up(helical, [params.eps], profiles=[Profile.ramp(h_hi, h_lo, rate=r) for r in rates])
    for name, ds in sweeps.items():
        folder.dataset(f"run_up_{name}.nc", ds)
    fits = {}
    for name, fold in (("up", max(folds)), ("down", min(folds))):
        jumps = sweeps[name].swing_jump_value.values[:, 0, 0]
        fit_rows = [rates.index(r) for r in cfg.fit_rates]
        fits[name] = lag_exponent(np.asarray(rates)[fit_rows], jumps[fit_rows] - fold) | {"fold": fold}
    drawn = {
        f"{'run-up' if name == 'up' else 'coast-down'}, r = {r:g}": (sweeps[name], rates.index(r))
        for name in ("up", "down")
        for r in cfg.figure_rates
    }
    noisy_drawn = {
        f"{'run-up' if 'up' in name else 'coast-down'} with noise, r = {cfg.noisy_rate:g}": (sweeps[name], 0)
        for name in ("noisy_up", "noisy_down")
    }
    folder.figure("run_up.png", plot_run_up(_branch(spur, cont), drawn, noisy_drawn))
    return sweeps, folds, fits


def reliability_part(cfg: EngineeringConfig, params: GearParams, folder, seed: int) -> dict:
    """The contact-loss rates over eps for each white-noise intensity on eps.

    Parameters
    ----------
    cfg : EngineeringConfig
    params : GearParams
    folder : stochgear.core.outputs.OutputFolder
    seed : int

    Returns
    -------
    dict of str to xarray.Dataset
    """
    transient, periods = cfg.reliability_averaging
    rates = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a level the quiet orbits never reach: counted as zero
        for s in cfg.reliability_intensities:
            run = Run(noise=WhiteNoise(s, target="eps"), realisations=cfg.reliability_realisations, seed=seed)
            ds = crossing_rate(
                params, list(cfg.reliability_eps), run, direction="down", averaging=Averaging(transient, periods)
            )
            rates[f"white noise on eps, s = {s:g}"] = ds
            folder.dataset(f"crossing_rate_s{s:g}.nc", ds)
    folder.figure("crossing_rates.png", plot_crossing_rates(rates))
    return rates


def fatigue_part(cfg: EngineeringConfig, params: GearParams, folder, seed: int) -> dict:
    """The fatigue damage of the mesh force under each reading at eps = ``fatigue_eps[0]``, and the spectral
    methods beside rainflow at every ``fatigue_eps`` (deterministic).

    The runs carry the tangent vector (``lyapunov=True``), as the study's others do, so that they run on the
    kernels the study has compiled already.

    Parameters
    ----------
    cfg : EngineeringConfig
    params : GearParams
    folder : stochgear.core.outputs.OutputFolder
    seed : int

    Returns
    -------
    dict of str to xarray.Dataset
        By reading label, and ``"cases"``: the deterministic gear at every ``fatigue_eps``.
    """
    transient, periods = cfg.fatigue_periods
    common = dict(averaging=Averaging(transient, periods), lyapunov=True, sn=SNCurve())
    results = {"cases": fatigue(params, list(cfg.fatigue_eps), Run(), **common)}
    for name in READINGS:
        noise = reading(name, cfg.fatigue_sigma, params.period, target="eps")
        run = Run(noise=noise, realisations=1 if name == "deterministic" else cfg.fatigue_realisations, seed=seed)
        results[READING_LABELS[name]] = fatigue(params, [cfg.fatigue_eps[0]], run, **common)
    for name, ds in results.items():
        folder.dataset(f"fatigue_{name.split()[0].split(',')[0]}.nc", ds)
    by_reading = {k: v for k, v in results.items() if k != "cases"}
    folder.figure("fatigue.png", plot_fatigue(by_reading, READING_LABELS["deterministic"]))
    return results


def engineering_section(
    params: GearParams, folder, stage, *, config: EngineeringConfig = FULL, seed: int = 0
) -> EngineeringResult:
    """The three parts, each in its stage, and the report section.

    Parameters
    ----------
    params : GearParams
    folder : stochgear.core.outputs.OutputFolder
    stage : callable
        The study's ``stage(name)`` context, which logs and times the work.
    config : EngineeringConfig
    seed : int

    Returns
    -------
    EngineeringResult
    """
    with stage("run-up and coast-down"):
        sweeps, folds, fits = run_up_part(config, params, folder, seed)
    with stage("reliability against contact loss"):
        rates = reliability_part(config, params, folder, seed)
    with stage("fatigue of the mesh force"):
        damage = fatigue_part(config, params, folder, seed)
    result = EngineeringResult(sweeps, folds, fits, rates, damage)
    result.report = engineering_report(result, config, params)
    return result


def engineering_report(result: EngineeringResult, cfg: EngineeringConfig, params: GearParams) -> str:
    """The Markdown section of :func:`engineering_section`.

    Parameters
    ----------
    result : EngineeringResult
    cfg : EngineeringConfig
    params : GearParams

    Returns
    -------
    str
    """
    return "\n".join(
        [
            "## What a gear engineer reports: run-up, reliability, fatigue",
            "",
            *_run_up_lines(result, cfg, params),
            "",
            *_reliability_lines(result),
            "",
            *_fatigue_lines(result, cfg),
        ]
    )


def _run_up_lines(result: EngineeringResult, cfg: EngineeringConfig, params: GearParams) -> list:
    up, down = result.fits["up"], result.fits["down"]
    rates = result.sweeps["up"].rate.values
    lines = [
        "### Run-up and coast-down through the resonance",
        "",
        f"The spur pair at eps = {cfg.run_up_eps:g} with its mean force raised to FT = {cfg.run_up_ft:g}, swept "
        f"linearly in w over {cfg.span[0]:g}-{cfg.span[1]:g} (`run_up.png`). Continuation in w (the frequency form) "
        f"finds the folds of the period-1 response at w = {', '.join(f'{f:.4f}' for f in result.folds)}. The jump is "
        "where the half swing of x changes most from one two-period window to the next.",
        "",
        "| rate | run-up jump | its lag past the upper fold | coast-down jump | its lag past the lower fold |",
        "|---|---|---|---|---|",
    ]
    for i, r in enumerate(rates):
        j_up = float(result.sweeps["up"].swing_jump_value.values[i, 0, 0])
        j_down = float(result.sweeps["down"].swing_jump_value.values[i, 0, 0])
        lines.append(
            f"| {r:.3g} | {j_up:.4f} | {j_up - up['fold']:+.4f} | {j_down:.4f} | {j_down - down['fold']:+.4f} |"
        )
    lines += [
        "",
        f"- Fitted over {up['decades']:.1f} decades of rate, lag ~ r^a: **run-up a = {up['exponent']:.3f}** "
        f"({up['exponent_low']:.3f}-{up['exponent_high']:.3f}), **coast-down a = {down['exponent']:.3f}** "
        f"({down['exponent_low']:.3f}-{down['exponent_high']:.3f}); the saddle-node's normal form gives 2/3.",
        f"- At the slowest rate, {rates.min():g}, the jumps lie {_lag(result, 'up', up):+.4f} and "
        f"{_lag(result, 'down', down):+.4f} from their folds.",
        f"- With white noise on eps (intensity {cfg.noisy_intensity:g}, rate {cfg.noisy_rate:g}) the swing jumps of "
        f"the {cfg.noisy_realisations} realisations spread over "
        + ", ".join(_spread(result.sweeps[name]) for name in ("noisy_up", "noisy_down"))
        + " (run-up, coast-down).",
        "",
        f"The paper's helical pair (FT = {params.FT:g}, eps = {params.eps:g}) swept over "
        f"{cfg.helical_span[0]:g}-{cfg.helical_span[1]:g}: contact loss (x9 below b) first appears, in a run-up, at "
        + ", ".join(
            f"w = {v:.4f} (r = {r:.0e})"
            for v, r in zip(result.sweeps["helical_up"].jump_value.values[:, 0, 0], rates)
            if r in cfg.figure_rates
        )
        + ", and ends, in a coast-down, at "
        + ", ".join(
            f"w = {v:.4f} (r = {r:.0e})"
            for v, r in zip(result.sweeps["helical_down"].release_value.values[:, 0, 0], rates)
            if r in cfg.figure_rates
        )
        + f". Between the two slowest rates the onset moves by {_moved(result.sweeps['helical_up'], 'jump_value'):.4f}"
        f" and the end by {_moved(result.sweeps['helical_down'], 'release_value'):.4f}.",
    ]
    return lines


def _lag(result: EngineeringResult, name: str, fit: dict) -> float:
    ds = result.sweeps[name]
    slowest = int(np.argmin(ds.rate.values))
    return float(ds.swing_jump_value.values[slowest, 0, 0]) - fit["fold"]


def _moved(ds, variable: str) -> float:
    """How far ``variable`` moves between the two slowest rates of a sweep."""
    order = np.argsort(ds.rate.values)
    values = ds[variable].values[:, 0, 0]
    return float(abs(values[order[1]] - values[order[0]]))


def _spread(ds) -> str:
    values = ds.swing_jump_value.values[0, 0]
    return f"w = {np.nanmin(values):.4f}-{np.nanmax(values):.4f}"


def _ratio(rate: float, hazard: float) -> float:
    """A predicted rate over the measured hazard: NaN where both are 0 (no contact loss, none predicted)."""
    if hazard > 0:
        return rate / hazard
    return np.nan if rate == 0 else np.inf


def _departs(ratio: float) -> bool:
    return not np.isnan(ratio) and abs(ratio - 1.0) > DEPARTURE


def _shown(ratio: float) -> str:
    return "both 0" if np.isnan(ratio) else ("no passage" if np.isinf(ratio) else f"{ratio:.2f}")


def _reliability_lines(result: EngineeringResult) -> list:
    lines = [
        "### Reliability against contact loss",
        "",
        "The rate of contact loss (x9 down through b) counted in the engine, Rice's prediction from the measured "
        "moments of x9 and x10 (Gaussian) and from their streamed joint density, and the constant hazard fitted to "
        "the first passages (`crossing_rates.png`). The reliability exp(-nu t) holds where Rice's rate is the "
        f"first-passage hazard; a departure of more than {DEPARTURE:.0%} is marked.",
        "",
        "| noise | eps | counted | Rice, Gaussian | Rice, joint | first-passage hazard | Gaussian / hazard "
        "| joint / hazard |",
        "|---|---|---|---|---|---|---|---|",
    ]
    departs = []
    for label, ds in result.rates.items():
        for c, e in enumerate(ds.eps.values):
            hazard = float(ds.passage_rate.values[c, 0])
            g, j = float(ds.rice_gaussian.values[c, 0]), float(ds.rice_joint.values[c, 0])
            ratios = [_ratio(v, hazard) for v in (g, j)]
            marks = ["**" if _departs(r) else "" for r in ratios]
            if _departs(ratios[1]):
                departs.append(f"{label.split(', ')[-1]}, eps = {e:g}")
            lines.append(
                f"| {label.split(', ')[-1]} | {e:g} | {float(ds.rate_mean.values[c, 0]):.3g} | {g:.3g} | {j:.3g} | "
                f"{hazard:.3g} | {marks[0]}{_shown(ratios[0])}{marks[0]} | {marks[1]}{_shown(ratios[1])}{marks[1]} |"
            )
    lines += [
        "",
        "- Rice's joint-density rate departs from the first-passage hazard by more than "
        f"{DEPARTURE:.0%} at: {'; '.join(departs) if departs else 'none of these'}.",
        "- At small noise the response is a periodic orbit with a little scatter, far from Gaussian: the Gaussian "
        "formula, fitted to its variance, puts probability below b where the orbit never goes.",
        "- The joint-density formula overestimates where contact loss is rare: the level lies in the tail of the "
        "streamed density, resolved to one histogram bin.",
        "- Where the deterministic orbit itself loses contact every period, the crossings come one or two per "
        "mesh period, not as a Poisson stream, and the first passage comes within the first period.",
    ]
    return lines


def _fatigue_lines(result: EngineeringResult, cfg: EngineeringConfig) -> list:
    cases = result.fatigue["cases"]
    methods = [m for m in cases.estimate.values if m != "rainflow"]
    lines = [
        "### Fatigue of the dynamic mesh force",
        "",
        "Basquin's S-N curve at ISO 6336-3's slope for tooth-root bending (k = 8.738), Miner's rule on fatpack's "
        "rainflow cycles, and FLife's spectral methods from the PSD of the same history (`fatigue.png`). The "
        "damage is per unit dimensionless time; only ratios are meaningful without physical scales.",
        "",
        "| eps | " + " | ".join(f"{m} / rainflow" for m in methods) + " | irregularity alpha2 |",
        "|---|" + "---|" * (len(methods) + 1),
    ]
    for c, e in enumerate(cases.eps.values):
        dev = [float(cases.deviation.sel(estimate=m).values[c]) + 1.0 for m in methods]
        lines.append(
            f"| {e:g} | " + " | ".join(f"{d:.3g}" for d in dev) + f" | {float(cases.bandwidth.values[c, 0]):.3f} |"
        )
    base = float(result.fatigue[READING_LABELS["deterministic"]].damage_rate_mean.sel(estimate="rainflow").values[0])
    lines += [
        "",
        f"At eps = {cfg.fatigue_eps[0]:g}, each reading at sigma = {cfg.fatigue_sigma:g} "
        f"({cfg.fatigue_realisations} realisations) against the deterministic gear, by rainflow:",
        "",
        "| reading | damage rate / deterministic | life / deterministic | 95 % interval of the ratio |",
        "|---|---|---|---|",
    ]
    for label, ds in result.fatigue.items():
        if label == "cases":
            continue
        sel = {"estimate": "rainflow"}
        mean, low, high = (
            float(ds[v].sel(**sel).values[0]) / base
            for v in ("damage_rate_mean", "damage_rate_low", "damage_rate_high")
        )
        interval = "-" if np.isnan(low) else f"{low:.3g}-{high:.3g}"
        lines.append(f"| {label} | {mean:.3g} | {1.0 / mean:.3g} | {interval} |")
    lines += [
        "",
        "- The spectral methods read the mesh force as a Gaussian process. Its deterministic part is a periodic "
        "signal whose peaks are bounded, while a Gaussian's are not; at this slope the tail dominates, so the "
        "spectral estimates lie far above rainflow.",
    ]
    return lines
