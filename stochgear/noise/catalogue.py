"""The readings by name (``"constant"``, ``"per-cycle"``, ``"white"``, ``"coloured"``), at a matched
intensity, and noise models from a text spec (the command line's and the sweep's)."""

from __future__ import annotations

import numpy as np

from stochgear.noise.base import Deterministic, NoiseModel, check_sigma
from stochgear.noise.combined import Combined
from stochgear.noise.readings import NOISE_MODELS, Coloured, ConstantSample, PerCycle, WhiteNoise

READINGS = ("deterministic", "constant", "per-cycle", "coloured", "white")


READING_LABELS = {
    "deterministic": "deterministic",
    "constant": "constant sample (the paper)",
    "per-cycle": "per-cycle resampling",
    "coloured": "coloured (OU)",
    "white": "white, matched to the OU",
}


def reading(name: str, sigma: float, tau: float, *, target) -> NoiseModel:
    """The noise model of one reading at matched intensity (the documentation, "The readings of random perturbation").

    ``constant``: ConstantSample(sigma); ``per-cycle``: PerCycle(sigma); ``coloured``: Coloured(sigma, tau);
    ``white``: WhiteNoise.matched(sigma, tau), intensity ``sigma sqrt(2 tau)``, each on ``target``;
    ``deterministic``, or ``sigma = 0``: Deterministic().

    Parameters
    ----------
    name : str
        One of :data:`READINGS`.
    sigma : float
        Standard deviation of the perturbation.
    tau : float
        Correlation time of the coloured reading (and the white reading's match).
    target : str
        The perturbed parameter.

    Returns
    -------
    NoiseModel
    """
    if name not in READINGS:
        raise ValueError(f"reading must be one of {READINGS}; got {name!r}")
    check_sigma(sigma, 3.0)
    if not (np.isfinite(tau) and tau > 0):
        raise ValueError(f"tau must be > 0; got {tau}")
    if name == "deterministic" or sigma == 0:
        return Deterministic(target=target)
    if name == "constant":
        return ConstantSample(sigma, target=target)
    if name == "per-cycle":
        return PerCycle(sigma, target=target)
    if name == "coloured":
        return Coloured(sigma, tau, target=target)
    return WhiteNoise.matched(sigma, tau, target=target)


def from_spec(spec: str, sigma: float, tau: float, *, target):
    """The noise of a reading spec: ``READING[@TARGET][=SIGMA]``, several joined by ``+``.

    ``"constant"`` is :func:`reading` ``("constant", sigma, tau)`` on ``target``;
    ``"constant+white@FT"`` is the constant sample on ``target`` together with
    white noise on ``FT``, both at ``sigma``; ``"constant+white@FT=0.01"`` gives
    the torque noise its own intensity. Deterministic members (or ``sigma = 0``)
    drop out of a combination.

    Parameters
    ----------
    spec : str
        One member, or several joined by ``+``.
    sigma : float
        The intensity of the members that do not give their own.
    tau : float
        Correlation time of the coloured members (and the white members' match).
    target : str
        The target of the members that do not name their own.

    Returns
    -------
    NoiseModel or Combined
        The one model; a :class:`Combined` of the random members when there are several.

    Raises
    ------
    ValueError
        Naming the member and what is allowed: an unknown reading, a ``=SIGMA`` that is not a number, two
        members on one target.
    """
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"a reading spec must be a non-empty string READING[@TARGET][=SIGMA][+...]; got {spec!r}")
    models = []
    for member in spec.split("+"):
        name, _, value = member.partition("=")
        name, _, aim = name.partition("@")
        if name not in READINGS:
            raise ValueError(f"reading must be one of {', '.join(READINGS)}; got {name!r} in {spec!r}")
        try:
            level = sigma if not value else float(value)
        except ValueError:
            raise ValueError(f"=SIGMA must be a number; got {value!r} in {spec!r}") from None
        models.append(reading(name, level, tau, target=aim or target))
    random = [m for m in models if m.is_random]
    if len(models) == 1 or not random:
        return models[0]
    return Combined(tuple(random)) if len(random) > 1 else random[0]


def from_description(description):
    """A noise model from its ``describe()`` dict (a manifest's ``noise``), or ``None``.

    Parameters
    ----------
    description : dict or None

    Returns
    -------
    NoiseModel, Combined or None

    Raises
    ------
    ValueError
        For a model that is not one of stochgear's.
    """
    if description is None:
        return None
    name = description.get("model")
    if name == "Combined":
        return Combined(tuple(from_description(d) for d in description["models"]))
    if name not in NOISE_MODELS:
        raise ValueError(f"the noise model {name!r} is not one of stochgear's ({', '.join(NOISE_MODELS)})")
    return NOISE_MODELS[name](**{k: v for k, v in description.items() if k != "model"})
