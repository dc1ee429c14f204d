"""The study's small-noise section: the spread of the Poincaré cloud predicted by the linear response
(:mod:`stochgear.analysis.small_noise`) beside the spread the diagrams for each sigma measure, the
contact-loss sigma predicted at eps = 0.2, and how far ahead of the quiet branch's end each noisy diagram
departs from the prediction."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from stochgear.analysis.small_noise import early_warning, linear_response, linear_response_along
from stochgear.analysis.statistics import cloud_spread
from stochgear.core.run import Run
from stochgear.models.gear.params import GearParams
from stochgear.noise.readings import ConstantSample, WhiteNoise
from stochgear.plotting.predictions import plot_diagrams_over_band, plot_spread_against_prediction

#: the quiet branch the prediction follows (the report's "eps < 0.3" median is taken on it), every ``STRIDE``-th
#: eps of the diagram
BRANCH, STRIDE, QUIET = (0.005, 0.45), 4, 0.3

#: the relative departure of the measured spread from the prediction that :func:`early_warning` marks
THRESHOLD = 0.2


@dataclass
class SmallNoiseResult:
    """What :func:`small_noise_section` computed.

    Attributes
    ----------
    along : xarray.Dataset
        :func:`~stochgear.analysis.small_noise.linear_response_along` of the paper's reading on the branch.
    at_02 : dict of str to xarray.Dataset
        :func:`~stochgear.analysis.small_noise.linear_response` at eps = 0.2, the constant sample and white noise.
    rows : list of dict
        Per sigma: ``sigma``, ``measured`` and ``predicted`` (medians over eps < 0.3), ``departure``, ``end``,
        ``ahead``.
    measured : dict of float to ndarray
        Per sigma, the measured spread on ``along``'s eps.
    noisy : dict of float to xarray.Dataset
        The diagrams for each sigma the spreads were measured on.
    report : str
        The Markdown section.
    """

    along: xr.Dataset
    at_02: dict
    rows: list
    measured: dict
    noisy: dict
    report: str

    def figure(self):
        """The measured spreads per unit sigma over the prediction, the departures marked
        (:func:`~stochgear.plotting.predictions.plot_spread_against_prediction`).

        Returns
        -------
        matplotlib.figure.Figure
        """
        departures = {r["sigma"]: r["departure"] for r in self.rows}
        return plot_spread_against_prediction(self.along, self.measured, departures)

    def band_figure(self):
        """The diagrams for each sigma about the quiet orbit, over the predicted bands
        (:func:`~stochgear.plotting.predictions.plot_diagrams_over_band`).

        Returns
        -------
        matplotlib.figure.Figure
        """
        return plot_diagrams_over_band(self.along, self.noisy)


def small_noise_section(params: GearParams, diagram: xr.Dataset, noisy: dict) -> SmallNoiseResult:
    """The predicted spreads against the measured ones, the contact-loss sigma at 0.2 and the early warnings.

    The prediction is first order in sigma: the section's standard deviation of ``x9`` per unit sigma
    (the truncated draw's variance included) times sigma.

    Parameters
    ----------
    params : GearParams
    diagram : xarray.Dataset
        The deterministic diagram.
    noisy : dict of float to xarray.Dataset
        The diagrams for each sigma under the paper's reading (a constant sample), on the same eps.

    Returns
    -------
    SmallNoiseResult
    """
    eps = diagram.eps.values
    grid = eps[(eps >= BRANCH[0]) & (eps <= BRANCH[1])][::STRIDE]
    unit = ConstantSample(0.01, target="eps")
    along = linear_response_along(params, grid, Run(noise=unit), points=32)
    at_02 = {
        "constant sample": linear_response(params, 0.2, Run(noise=unit)),
        "white noise": linear_response(params, 0.2, Run(noise=WhiteNoise(0.01, target="eps"))),
    }
    per_sigma = along.spread_per_sigma.isel(reading=0)
    quiet = grid < QUIET
    rows, curves = [], {}
    for sigma, ds in noisy.items():
        at = xr.Dataset(
            {"poincare_spread": (("eps", "reading"), per_sigma.values[:, None] * sigma)},
            coords={"eps": grid, "reading": ["first order"]},
        )
        warning = early_warning(at, diagram, ds, threshold=THRESHOLD)
        clean = diagram.poincare.sel(eps=grid, method="nearest").values
        cloud = ds.poincare.sel(eps=grid, method="nearest").values
        measured = np.array([cloud_spread(cloud[i], clean[i]) for i in range(grid.size)])
        curves[float(sigma)] = measured
        rows.append(
            {
                "sigma": float(sigma),
                "measured": float(np.nanmedian(measured[quiet])),
                "predicted": float(np.nanmedian(per_sigma.values[quiet] * sigma)),
                **{k: warning[k] for k in ("departure", "end", "ahead")},
            }
        )
    return SmallNoiseResult(along, at_02, rows, curves, dict(noisy), _report(along, at_02, rows))


def _report(along: xr.Dataset, at_02: dict, rows: list) -> str:
    lines = [
        "## The smearing predicted without Monte Carlo",
        "",
        "The linear response of the quiet period-1 orbit (`stochgear.linear_response`; the deviation's "
        "covariance from the orbit's monodromy and its derivative in eps) predicts the spread of the Poincare "
        "cloud under the paper's reading to first order in sigma, with no sampling error. Measured: the "
        "spread of the diagrams for each sigma above (median over eps < 0.3); predicted: the same median of "
        f"the prediction on every {STRIDE}th eps of the branch.",
        "",
        "| sigma | spread measured | spread predicted | measured / predicted | departs by > 20 % from eps "
        "| branch ends at eps | ahead |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['sigma']:g} | {r['measured']:.3e} | {r['predicted']:.3e} | {r['measured'] / r['predicted']:.3f} "
            f"| {_or_dash(r['departure'])} | {_or_dash(r['end'])} | {_or_dash(r['ahead'])} |"
        )
    contact = {name: float(ds.contact_sigma[0]) for name, ds in at_02.items()}
    largest = float(np.nanmax(along.largest_multiplier.values))
    lines += [
        "",
        "The departure is where the measured spread leaves the prediction for good on the way to the branch's "
        "end (its last stable orbit, followed from small eps; the deterministic diagram, started at the static "
        "equilibrium, jumps onto the rattling orbit before it): an early warning of the jump, read from the "
        "noisy diagram alone.",
        "",
        "Predicted contact loss at eps = 0.2 (the sigma at which the 3-sigma band of x9 first reaches the "
        "backlash b): " + ", ".join(f"{name} {value:.4f}" for name, value in contact.items()) + ". "
        f"Largest multiplier modulus on the branch: {largest:.4f}. `small_noise_spread.png` draws the measured "
        "spreads per unit sigma over the prediction along the branch; `small_noise_band.png` draws each "
        "diagram's section samples about the orbit over the predicted 1-, 2- and 3-sigma bands.",
    ]
    return "\n".join(lines) + "\n"


def _or_dash(value: float) -> str:
    return "-" if not np.isfinite(value) else f"{value:.4f}"
