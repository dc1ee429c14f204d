"""Public names of a package imported on first use, so that ``import stochgear`` costs milliseconds.

A package's submodules are attributes too: ``stochgear.noise.readings`` imports that module when first read.
"""

from __future__ import annotations

import sys
import warnings
from importlib import import_module
from importlib.util import find_spec


def lazy_exports(package: str, names: dict[str, str], moved: dict[str, str] | None = None) -> tuple:
    """The ``__getattr__`` and ``__dir__`` of a package whose public names live in its modules.

    Parameters
    ----------
    package : str
        The package's dotted name.
    names : dict
        Public name -> the dotted module that defines it.
    moved : dict or None
        Names kept for one release at this path: name -> the module that defines it now. Reading one warns
        with a ``DeprecationWarning`` naming the new place.

    Returns
    -------
    getattr, dir : callable
        For the package's module-level ``__getattr__`` and ``__dir__``.
    """
    moved = moved or {}

    def __getattr__(name):
        module = names.get(name)
        if module is None and name in moved:
            module = moved[name]
            if module != f"{package}.{name}":  # an old module path warns as it is imported
                warnings.warn(
                    f"{package}.{name} has moved to {module}.{name}; the old name goes in the next release",
                    DeprecationWarning,
                    stacklevel=2,
                )
        if module is None and not name.startswith("_") and find_spec(f"{package}.{name}") is not None:
            module = f"{package}.{name}"  # a submodule not imported yet
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        target = import_module(module)
        if module == f"{package}.{name}":  # a submodule: the import system binds it
            return target
        value = getattr(target, name)
        if name in names:
            vars(sys.modules[package])[name] = value  # later look-ups skip this function
        return value

    def __dir__():
        return sorted(set(vars(sys.modules[package])) | set(names))

    return __getattr__, __dir__


def by_module(prefix: str, table: dict[str, tuple[str, ...]]) -> dict[str, str]:
    """A package's public names, listed by the module that defines them, as the name -> module table.

    Parameters
    ----------
    prefix : str
        The dotted package the modules lie in.
    table : dict
        Module, relative to ``prefix`` -> the names it defines.

    Returns
    -------
    dict
        Name -> the module's dotted name, in the table's order, for :func:`lazy_exports`.
    """
    return {name: f"{prefix}.{module}" for module, names in table.items() for name in names}
