"""The gear's indicators of a stationary run, per path after the transient (``q = x9``, the relative mesh
displacement over the half-backlash ``b``):

* contact zones: the fraction of time with ``q > b`` (drive-side contact),
  ``|q| <= b`` (no contact: the contact-loss fraction) and ``q < -b``
  (back-side contact);
* impact regime: *no impact* when the teeth never separate; *single-sided
  impact* when they separate and touch again on one flank only;
  *double-sided impact* when both flanks are touched; *no contact* when they
  never touch;
* dynamic load factor: the maximum of the dynamic mesh force
  ``F = k55(t) f(q) + 2 z55 q'`` over its time mean (the mean equals ``FT``
  on a bounded path);
* RMS of the dynamic transmission error: the standard deviation of ``q``
  about its time mean.

:func:`stochgear.stationary_statistics` streams the mesh observables (:data:`OBSERVED`) and adds these
through the gear's hook (:meth:`stochgear.models.gear.pair.Gear.indicators`).
"""

from __future__ import annotations

import numpy as np

OBSERVED = ("mesh_force", "drive_contact", "back_contact")
ZONES = ("drive-side contact", "no contact", "back-side contact")
REGIMES = ("no impact", "single-sided impact", "double-sided impact", "no contact")


def contact_indicators(mean, variance, maximum, quantities, response, case) -> tuple[dict, dict]:
    """Contact zones, impact regime, dynamic load factor and RMS DTE from the streamed time means
    ``mean`` and maxima (case, realisation, quantity) (the contact indicators are 0/1, so their
    power sums, and the fractions, are exact).

    Parameters
    ----------
    mean, variance, maximum : ndarray (n_cases, realisations, n_quantities)
        The streamed time means, variances and maxima of ``quantities``.
    quantities : list of str
        With ``drive_contact``, ``back_contact``, ``mesh_force`` and ``response``.
    response : str
        The relative mesh displacement (``x9``).
    case : str
        The case dimension.

    Returns
    -------
    variables : dict
        ``contact_fraction`` (case, realisation, zone), ``contact_loss_fraction``, ``impact_regime``,
        ``dynamic_load_factor``, ``rms_dte`` (case, realisation).
    coords : dict
        ``zone``.
    """
    q = {name: i for i, name in enumerate(quantities)}
    drive, back = mean[..., q["drive_contact"]], mean[..., q["back_contact"]]
    frac = np.stack([drive, 1.0 - drive - back, back], axis=-1)
    touched_drive, touched_back = maximum[..., q["drive_contact"]] > 0, maximum[..., q["back_contact"]] > 0
    regime = np.where(
        ~touched_drive & ~touched_back, 3, np.where(frac[..., 1] == 0, 0, np.where(touched_drive & touched_back, 2, 1))
    )
    labels = np.asarray(REGIMES, dtype=object)[regime].astype(str)
    labels = np.where(np.isfinite(drive), labels, "diverged")
    iq, iF = q[response], q["mesh_force"]
    with np.errstate(divide="ignore", invalid="ignore"):
        dlf = maximum[..., iF] / mean[..., iF]
    variables = {
        "contact_fraction": ((case, "realisation", "zone"), frac, {"long_name": "fraction of time in each zone"}),
        "contact_loss_fraction": (
            (case, "realisation"),
            frac[..., 1],
            {"long_name": "fraction of time with the teeth apart (|q| <= b)"},
        ),
        "impact_regime": ((case, "realisation"), labels, {"long_name": "impact regime", "values": ", ".join(REGIMES)}),
        "dynamic_load_factor": ((case, "realisation"), dlf, {"long_name": "max over mean of the dynamic mesh force"}),
        "rms_dte": (
            (case, "realisation"),
            np.sqrt(variance[..., iq]),
            {"long_name": "RMS of the dynamic transmission error (sd of q)", "units": "1"},
        ),
    }
    return variables, {"zone": ("zone", list(ZONES))}
