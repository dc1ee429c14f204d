"""A random mesh frequency on the helical gear: the readings of a speed fluctuation, side by side.

    python experiments/mesh_frequency.py [--out results/mesh_frequency] [--quick] [--relative 0.01] [--tau 1]

The paper names the excitation frequency among the random factors of a gear pair. A noise on the mesh
frequency ``w`` runs the gear's phase form: the mesh phase is a state, ``theta' = w + dw(t)``, the forcing
is ``cos(theta)`` and ``sin(theta + phi_h)``, and the Poincare section is taken where the phase reaches a
multiple of ``2 pi``. Each reading of "random perturbation" is then a model of speed fluctuation:

* **per-run frequency** (``constant``): one draw ``dw ~ N(0, sigma_w^2)`` per run, a slightly different
  steady speed on each;
* **per-cycle** (``per-cycle``): a fresh draw on every mesh period of time;
* **speed fluctuation** (``coloured``): ``dw`` an Ornstein-Uhlenbeck process of correlation time ``tau``;
* **phase modulation** (``white``): ``theta' = w + s xi``, the phase diffusing as ``s W(t)``, at the
  intensity ``s = sigma_w sqrt(2 tau)`` matched to the OU reading.

``sigma_w = relative * w``. For each reading (and the deterministic gear) and eps: the share of complex
realisations, the onset of complex response, the time with the teeth apart and the dynamic load factor
(:func:`stochgear.paper.readings.indicators_by_perturbation`). Writes ``mesh_frequency.nc``,
``mesh_frequency.png`` and ``mesh_frequency.md`` into ``--out``.
"""

import numpy as np
import xarray as xr

import stochgear as sg
from stochgear.noise.catalogue import reading
from stochgear.paper.readings import IndicatorStudy, indicator_table

NAME = "mesh_frequency"
TITLE = "a random mesh frequency: indicators over eps"
STRENGTH = ("--relative", 0.01, "sd of the frequency over w")  # the command-line option, its default and help
FULL = dict(eps=np.round(np.linspace(0.30, 0.70, 21), 4), realisations=12, transient=300, periods=300)
QUICK = dict(eps=np.array([0.3, 0.6]), realisations=2, transient=30, periods=40)
READINGS = {
    "per-run frequency": "constant",
    "per-cycle": "per-cycle",
    "speed fluctuation (OU)": "coloured",
    "phase modulation (white)": "white",
}


def perturbations(params: sg.GearParams, relative: float, tau_periods: float) -> dict:
    """The deterministic reference and the four readings on ``w`` (module docstring), by name.

    Parameters
    ----------
    params : GearParams
    relative : float
        ``sigma_w / w``.
    tau_periods : float
        Correlation time of the OU reading (and the white reading's match), in mesh periods.

    Returns
    -------
    dict of str to noise
    """
    sigma_w = relative * params.w
    tau = tau_periods * params.period
    return {"deterministic": None} | {name: reading(kind, sigma_w, tau, target="w") for name, kind in READINGS.items()}


def study_attrs(params: sg.GearParams, relative: float, tau_periods: float) -> dict:
    """The study's attributes (a dict): ``relative``, ``sigma_w = relative w`` and ``tau_periods``."""
    return dict(relative=relative, sigma_w=relative * params.w, tau_periods=tau_periods)


def report(study: xr.Dataset) -> str:
    """The table and the findings of a study (:meth:`stochgear.paper.readings.IndicatorStudy.run`), as Markdown."""
    lines = [
        f"# A random mesh frequency: sigma_w = {study.relative:g} w = {study.sigma_w:.4g}, "
        f"tau = {study.tau_periods:g} mesh periods",
        "",
        *indicator_table(study),
        "",
        "Findings:",
        "",
    ]
    eps = study.eps.values
    base = study.sel(perturbation="deterministic")
    for name in READINGS:
        s = study.sel(perturbation=name)
        onset, ref = float(s.onset), float(base.onset)
        moved = (
            "not on the grid"
            if not np.isfinite(onset)
            else ("as the deterministic gear's" if onset == ref else f"{onset - ref:+.3f} from the deterministic")
        )
        dlf = float(np.nanmean(s.dynamic_load_factor.values)) / float(np.nanmean(base.dynamic_load_factor.values))
        apart = float(np.nanmean(s.contact_loss.values - base.contact_loss.values))
        lines.append(
            f"- {name}: onset {moved}; dynamic load factor x {dlf:.3f} of the deterministic (mean over eps); "
            f"time apart {apart:+.4f} on average over eps {eps[0]:g}-{eps[-1]:g}."
        )
    return "\n".join(lines) + "\n"


# the command line: main(argv=None) runs the study and returns its Dataset
main = IndicatorStudy.from_script(globals()).main


if __name__ == "__main__":
    main()
