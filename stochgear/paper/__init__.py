"""The paper's study, reproduced: the study and ``report.md`` (:mod:`~stochgear.paper.reproduction`), the
sensitivity study, the landmarks, the coexisting attractors, the readings compared, and their figures.
"""

from stochgear._lazy import lazy_exports

_EXPORTS = {
    "StudyConfig": "stochgear.paper.reproduction",
    "FULL": "stochgear.paper.reproduction",
    "QUICK": "stochgear.paper.reproduction",
    "reproduce": "stochgear.paper.reproduction",
    "SWEEPS_ATOL": "stochgear.paper.reproduction",
    "sweeps_differ": "stochgear.paper.reproduction",
    "hysteresis_rows": "stochgear.paper.reproduction",
    "eps02_rows": "stochgear.paper.reproduction",
    "sigma_effects": "stochgear.paper.reproduction",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
