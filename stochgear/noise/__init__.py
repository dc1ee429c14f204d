"""The readings of a random perturbation of one parameter, behind one interface.

* :mod:`~stochgear.noise.base`: :class:`NoiseModel` (the interface) and :class:`Deterministic`;
* :mod:`~stochgear.noise.readings`: a constant sample per run, per-cycle resampling, white noise and
  coloured (Ornstein-Uhlenbeck) noise;
* :mod:`~stochgear.noise.combined`: several readings at once, each on its own parameter;
* :mod:`~stochgear.noise.catalogue`: the readings by name, and noise models from a text spec.
"""

from stochgear._lazy import lazy_exports

_EXPORTS = {
    "NoiseModel": "stochgear.noise.base",
    "check_sigma": "stochgear.noise.base",
    "Deterministic": "stochgear.noise.base",
    "ConstantSample": "stochgear.noise.readings",
    "PerCycle": "stochgear.noise.readings",
    "WhiteNoise": "stochgear.noise.readings",
    "Coloured": "stochgear.noise.readings",
    "NOISE_MODELS": "stochgear.noise.readings",
    "Combined": "stochgear.noise.combined",
    "check_noise": "stochgear.noise.combined",
    "targets": "stochgear.noise.combined",
    "READINGS": "stochgear.noise.catalogue",
    "READING_LABELS": "stochgear.noise.catalogue",
    "reading": "stochgear.noise.catalogue",
    "from_spec": "stochgear.noise.catalogue",
}
# the names of the flat layout kept here for one release
_MOVED = {
    "NegativeStiffnessWarning": "stochgear.models.gear.checks",
    "warn_if_stiffness_can_turn_negative": "stochgear.models.gear.checks",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, _MOVED)
