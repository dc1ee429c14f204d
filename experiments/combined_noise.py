"""Several noises at once on the helical gear: the random stiffness amplitude alone, a fluctuating input torque
alone, and both together, at matched intensity.

    python experiments/combined_noise.py [--out results/combined] [--quick] [--sigma 0.03] [--tau 1] [--seed 0]

The three perturbations:

* **stiffness**: the paper's reading, one random amplitude per run, ``eps -> eps + sigma xi``
  (``ConstantSample(sigma, target="eps")``);
* **torque**: the input torque ``FT`` as an Ornstein-Uhlenbeck process of standard deviation ``sigma_T``
  and correlation time ``tau`` mesh periods (``Coloured(sigma_T, tau, target="FT")``);
* **both**: the two together, each on its own stream
  (``noise=[ConstantSample(sigma, target="eps"), Coloured(..., target="FT")]``), so that each
  realisation's stiffness draw is the one of the stiffness-alone run.

Matched intensity: at the static equilibrium the mesh force is ``k55 f(x9) = FT``, so a change ``d eps`` of
the amplitude moves the force by ``d eps cos(w t) FT``, of RMS ``sigma FT / sqrt(2)`` over a mesh period;
the torque noise is given that RMS: ``sigma_T = sigma FT / sqrt(2)``.

For each perturbation (and the deterministic gear, for reference) and eps: the share of realisations whose
response is complex (LLE > 0 by two standard errors, and the 0-1 test's K > 0.5), the onset of complex
response (the median over the realisations of the first such eps, with a bootstrap interval), the fraction of
time with the teeth apart, and the dynamic load factor (max over mean mesh force). Writes ``combined.nc``,
``combined.png`` and ``combined.md`` (table and findings) into ``--out``.
"""

import numpy as np
import xarray as xr

import stochgear as sg
from stochgear.noise.readings import Coloured, ConstantSample
from stochgear.paper.readings import IndicatorStudy, indicator_table

NAME = "combined"
TITLE = "stiffness, torque and both: indicators over eps"
STRENGTH = ("--sigma", 0.03, "sd of the stiffness amplitude's draw")  # the command-line option, its default and help
FULL = dict(eps=np.round(np.linspace(0.30, 0.70, 21), 4), realisations=12, transient=300, periods=300)
QUICK = dict(eps=np.array([0.3, 0.5, 0.6]), realisations=2, transient=30, periods=40)


def perturbations(params: sg.GearParams, sigma: float, tau_periods: float) -> dict:
    """The three perturbations of the study (module docstring), by name.

    Parameters
    ----------
    params : GearParams
        The gear (its mean torque ``FT`` and mesh period).
    sigma : float
        Standard deviation of the stiffness amplitude's draw.
    tau_periods : float
        Correlation time of the torque fluctuation, in mesh periods.

    Returns
    -------
    dict of str to noise
        ``deterministic`` (``None``, the reference), ``stiffness``, ``torque``, ``both``.
    """
    sigma_torque = sigma * params.FT / np.sqrt(2.0)
    stiffness = ConstantSample(sigma, target="eps")
    torque = Coloured(sigma_torque, tau_periods * params.period, target="FT")
    return {"deterministic": None, "stiffness": stiffness, "torque": torque, "both": [stiffness, torque]}


def study_attrs(params: sg.GearParams, sigma: float, tau_periods: float) -> dict:
    """The study's attributes (a dict): ``sigma``, the matched torque ``sigma_torque`` and ``tau_periods``."""
    return dict(sigma=sigma, sigma_torque=sigma * params.FT / np.sqrt(2.0), tau_periods=tau_periods)


def report(study: xr.Dataset) -> str:
    """The table and the findings of a study, as Markdown.

    Parameters
    ----------
    study : xarray.Dataset
        From :meth:`stochgear.paper.readings.IndicatorStudy.run`.

    Returns
    -------
    str
    """
    eps = study.eps.values
    lines = [
        f"# Several noises at once: sigma = {study.sigma:g} (torque sigma_T = {study.sigma_torque:.4g}), "
        f"tau = {study.tau_periods:g} mesh periods",
        "",
        *indicator_table(study),
    ]
    onsets = {name: float(study.sel(perturbation=name).onset) for name in study.perturbation.values}
    lines += ["", "Findings:", ""]
    alone = [onsets["stiffness"], onsets["torque"]]
    if np.isfinite(onsets["deterministic"]):
        lines.append(f"- The deterministic gear's response turns complex at eps = {onsets['deterministic']:.3f}.")
    if np.isfinite(onsets["both"]) and all(np.isfinite(alone)):
        earliest = min(alone)
        shift = onsets["both"] - earliest
        where = (
            "at the grid point of"
            if abs(shift) < 0.5 * np.min(np.diff(eps))
            else f"{abs(shift):.3f} {'before' if shift < 0 else 'after'}"
        )
        lines.append(
            f"- Together the two noises set the complex response in at eps = {onsets['both']:.3f}, {where} "
            f"the earlier of the two alone ({'stiffness' if onsets['stiffness'] <= onsets['torque'] else 'torque'}, "
            f"{earliest:.3f}; grid step {np.min(np.diff(eps)):.3f})."
        )
    dlf = {n: float(np.nanmean(study.sel(perturbation=n).dynamic_load_factor.values)) for n in onsets}
    lines.append(
        "- Mean dynamic load factor over the grid: "
        + ", ".join(f"{n} {v:.3f}" for n, v in dlf.items())
        + f"; together {'above' if dlf['both'] > max(dlf['stiffness'], dlf['torque']) else 'not above'} "
        "either alone."
    )
    return "\n".join(lines) + "\n"


# the command line: main(argv=None) runs the study and returns its Dataset
main = IndicatorStudy.from_script(globals()).main


if __name__ == "__main__":
    main()
