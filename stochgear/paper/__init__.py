"""The paper's study, reproduced.

* :mod:`~stochgear.paper.reproduction`: the whole study and ``report.md`` (its names are this package's);
* :mod:`~stochgear.paper.sensitivity` and :mod:`~stochgear.paper.sensitivity_report`: each landmark against
  each unknown of the paper, the fits, and the study end to end;
* :mod:`~stochgear.paper.landmarks`: the paper's landmarks, measured on a diagram;
* :mod:`~stochgear.paper.coexistence`: the coexisting attractors of the hysteresis band;
* :mod:`~stochgear.paper.readings` and :mod:`~stochgear.paper.comparison`: the readings measured side by side,
  and the comparison end to end (``stochgear compare``);
* :mod:`~stochgear.paper.figures`: the sensitivity study's figures.
"""

from stochgear._lazy import by_module, lazy_exports

_EXPORTS = by_module(
    "stochgear.paper",
    {
        "reproduction": (
            "StudyConfig",
            "FULL",
            "QUICK",
            "reproduce",
            "SWEEPS_ATOL",
            "sweeps_differ",
            "hysteresis_rows",
            "eps02_rows",
            "sigma_effects",
        ),
    },
)
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
