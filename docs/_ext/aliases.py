"""Sphinx extension: cross-references by the names users write resolve to where the object is documented.

The docstrings say :class:`stochgear.Run`, :func:`stochgear.bifurcation` or, inside a module, a name that the
module imports (``Problem``); the API pages document each object once, under the module that defines it
(``stochgear.core.run.Run``). A reference that finds no target is looked up by importing the name (the
package's lazy exports answer for the short names) and sent to the object's own module and name; an object
that has no entry of its own (an undocumented constant) links to its module's page.
"""

import importlib

from sphinx.util import logging

LOGGER = logging.getLogger(__name__)
ROOTS = ("stochgear", "solvers")


def _lookup(target: str, module: str | None):
    """The object named ``target`` (absolute, or relative to ``module``), with the module it was found in."""
    candidates = [target] + ([f"{module}.{target}"] if module else [])
    for name in candidates:
        if not name.startswith(ROOTS):
            continue
        parts = name.split(".")
        for cut in range(len(parts) - 1, 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:cut]))
            except ImportError:
                continue
            try:
                for attr in parts[cut:]:
                    obj = getattr(obj, attr)
            except AttributeError:
                break
            return obj, ".".join(parts[:cut])
    return None, None


def resolve(app, env, node, contnode):
    """A ``missing-reference`` handler for the Python domain (module docstring)."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.")
    obj, found_in = _lookup(target, node.get("py:module"))
    if obj is None and found_in is None:
        return None
    domain = env.get_domain("py")
    names = []
    module = getattr(obj, "__module__", None)
    qualname = getattr(obj, "__qualname__", None) or getattr(obj, "__name__", None)
    if isinstance(obj, type(importlib)):
        names.append(obj.__name__)
    elif module and qualname:
        names.append(f"{module}.{qualname}")
    names.append(f"{found_in}.{target.rsplit('.', 1)[-1]}")
    builder = app.builder
    fromdoc = node["refdoc"]
    for name in names:
        for role in (node["reftype"], "obj"):
            ref = domain.resolve_xref(env, fromdoc, builder, role, name, node, contnode)
            if ref is not None:
                return ref
    # documented nowhere by its own name: the page of the module it lives in
    return domain.resolve_xref(env, fromdoc, builder, "mod", module or found_in, node, contnode)


def setup(app):
    """Register :func:`resolve`."""
    app.connect("missing-reference", resolve)
    return {"parallel_read_safe": True, "version": "1"}
