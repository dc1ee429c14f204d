"""The helical (and spur) gear pair: parameters, compiled drift and Jacobian, and the gear's own checks.

* :mod:`~stochgear.models.gear.params`: :class:`GearParams`, the dimensionless parameters;
* :mod:`~stochgear.models.gear.kernels`: the time forms' compiled functions (backlash, mesh terms, drift,
  Jacobian, tangent, noise directions);
* :mod:`~stochgear.models.gear.phase_kernels`: the phase forms (the mesh phase as a state);
* :mod:`~stochgear.models.gear.forms`: the systems and :class:`GearModel` (``HELICAL``, ``SPUR`` and their
  phase forms);
* :mod:`~stochgear.models.gear.pair`: :class:`Gear`, the gear as a model: its cases (one per eps) and its
  rules as hooks (the step limit, the negative-stiffness warning, the contact level, the Jacobian trace, the
  contact indicators of :mod:`~stochgear.models.gear.indicators`);
* :mod:`~stochgear.models.gear.checks`: the warning when a perturbation can make the stiffness negative.
"""

from stochgear._lazy import by_module, lazy_exports

_EXPORTS = by_module(
    "stochgear.models.gear",
    {
        "params": ("GearParams",),
        "pair": ("Gear",),
        "forms": ("GearModel", "HELICAL", "SPUR", "HELICAL_PHASE", "SPUR_PHASE", "get_model"),
        "checks": ("NegativeStiffnessWarning",),
    },
)
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
