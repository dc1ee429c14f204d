"""The readings of a random perturbation of one parameter, behind one interface.

* :mod:`~stochgear.noise.base`: :class:`NoiseModel` (the interface) and :class:`Deterministic`;
* :mod:`~stochgear.noise.readings`: a constant sample per run, per-cycle resampling, white noise and
  coloured (Ornstein-Uhlenbeck) noise;
* :mod:`~stochgear.noise.combined`: several readings at once, each on its own parameter;
* :mod:`~stochgear.noise.catalogue`: the readings by name, and noise models from a text spec.
"""

from stochgear._lazy import by_module, lazy_exports

_EXPORTS = by_module(
    "stochgear.noise",
    {
        "base": ("NoiseModel", "check_sigma", "Deterministic"),
        "readings": ("ConstantSample", "PerCycle", "WhiteNoise", "Coloured", "NOISE_MODELS"),
        "combined": ("Combined", "check_noise", "targets"),
        "catalogue": ("READINGS", "READING_LABELS", "reading", "from_spec"),
    },
)
# the names of the flat layout kept here for one release
_MOVED = by_module(
    "stochgear",
    {
        "models.gear.checks": ("NegativeStiffnessWarning", "warn_if_stiffness_can_turn_negative"),
    },
)
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, _MOVED)
