"""The module paths of the flat layout, kept for one release: each imports with a ``DeprecationWarning``.

``import stochgear.dynamics`` (and ``from stochgear.dynamics import bifurcation``) still works: a finder on
``sys.meta_path`` answers the old names with a module whose attributes are read from the modules that hold
them now. The old paths that were named like a function (``stochgear.lyapunov``, ``stochgear.basins``,
``stochgear.switching``) answer with a module that can also be called as that function, so that
``stochgear.lyapunov(...)`` keeps working after ``import stochgear.lyapunov``.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
import types
import warnings
from importlib import import_module

# old module -> the modules that hold its names now (searched in order)
MOVED = {
    "stochgear.attractors": ("stochgear.analysis.attractors",),
    "stochgear.basins": ("stochgear.analysis.basin",),
    "stochgear.chaos": ("stochgear.analysis.chaos",),
    "stochgear.coexistence": ("stochgear.paper.coexistence",),
    "stochgear.comparison": ("stochgear.paper.readings", "stochgear.paper.comparison"),
    "stochgear.dynamics": ("stochgear.analysis.response",),
    "stochgear.ensemble": ("stochgear.core.problem", "stochgear.core.model", "stochgear.core.execution"),
    "stochgear.examples": ("stochgear.models.examples",),
    "stochgear.exponents": ("stochgear.analysis.exponents",),
    "stochgear.figures": (
        "stochgear.plotting.diagrams",
        "stochgear.plotting.responses",
        "stochgear.plotting.attractors",
        "stochgear.plotting.axes",
        "stochgear.paper.figures",
    ),
    "stochgear.indicators": ("stochgear.analysis.indicators",),
    "stochgear.landmarks": ("stochgear.paper.landmarks",),
    "stochgear.lyapunov": ("stochgear.analysis.exponents",),
    "stochgear.manifest": ("stochgear.core.manifest",),
    "stochgear.orbits": ("stochgear.analysis.orbits",),
    "stochgear.outputs": ("stochgear.core.outputs",),
    "stochgear.params": ("stochgear.models.gear.params",),
    "stochgear.passage": ("stochgear.analysis.passage",),
    "stochgear.periodicity": ("stochgear.analysis.periodicity",),
    "stochgear.pytest_plugin": ("stochgear.runs.pytest_plugin",),
    "stochgear.readouts": ("stochgear.analysis.readouts",),
    "stochgear.regression": ("stochgear.runs.regression",),
    "stochgear.sensitivity": ("stochgear.paper.sensitivity", "stochgear.paper.sensitivity_report"),
    "stochgear.statistics": ("stochgear.analysis.statistics",),
    "stochgear.status": ("stochgear.core.status",),
    "stochgear.style": ("stochgear.plotting.style",),
    "stochgear.sweep": ("stochgear.runs.sweep", "stochgear.runs.store"),
    "stochgear.switching": ("stochgear.analysis.transitions",),
    "stochgear.warmup": ("stochgear.runs.warmup",),
}
# private names of the flat layout that became public in the new one
RENAMED = {"_axes": "figure_axes", "_case": "case_of", "_select": "select_case", "_at": "at_label"}


def new_place(old: str, name: str) -> str | None:
    """The module that holds ``name`` of the old module ``old`` now, or ``None``.

    Parameters
    ----------
    old : str
        An old dotted module name (a key of :data:`MOVED`).
    name : str

    Returns
    -------
    str or None
    """
    for module in MOVED[old]:
        if hasattr(import_module(module), name):
            return module
    return None


class MovedModule(types.ModuleType):
    """An old module path: its attributes are read, once each, from the modules of :data:`MOVED`."""

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        place = new_place(self.__name__, RENAMED.get(name, name))
        if place is None:
            raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")
        value = getattr(import_module(place), RENAMED.get(name, name))
        setattr(self, name, value)
        return value

    def __dir__(self):
        return sorted({n for m in MOVED[self.__name__] for n in dir(import_module(m)) if not n.startswith("_")})


class MovedFunctionModule(MovedModule):
    """An old module path named like the function it held: calling it calls that function."""

    def __call__(self, *args, **kwargs):
        return getattr(self, self.__name__.rpartition(".")[2])(*args, **kwargs)


class MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Answers the old module paths of :data:`MOVED`."""

    def find_spec(self, fullname, path=None, target=None):  # noqa: D102 (the finder protocol)
        if fullname not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec):  # noqa: D102 (the loader protocol)
        short = spec.name.rpartition(".")[2]
        import stochgear

        kind = MovedFunctionModule if short in stochgear.__all__ else MovedModule
        return kind(spec.name, f"The old path of {', '.join(MOVED[spec.name])} (deprecated).")

    def exec_module(self, module):  # noqa: D102 (the loader protocol)
        warnings.warn(
            f"{module.__name__} has moved to {' and '.join(MOVED[module.__name__])}; "
            "the old path goes in the next release",
            DeprecationWarning,
            stacklevel=2,
        )


def install() -> None:
    """Put the finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, MovedFinder) for f in sys.meta_path):
        sys.meta_path.append(MovedFinder())
