"""Sphinx configuration of the stochgear documentation (``make docs`` builds it into ``docs/_build/html``)."""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).parent / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import stochgear  # noqa: E402

project = "stochgear"
author = "the stochgear developers"
release = version = stochgear.__version__
copyright = "the stochgear developers"

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx_gallery.gen_gallery",
    "performance",
    "aliases",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "before", "examples/README.rst", "gallery/*.ipynb", "gallery/*.py", "gallery/*.zip"]
templates_path = ["_templates"]

# the API reference: one page per public module, generated from the docstrings
autosummary_generate = True
autosummary_imported_members = False
autodoc_typehints = "none"  # the numpydoc sections give the types, with the array shapes
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
}

html_theme = "furo"
html_title = f"stochgear {release}"
html_static_path = []

# a dataclass field's default (a dict of tuples) shown in a signature is not a type to link
nitpick_ignore_regex = [("py:class", r"\(.*")]


def skip_data_attributes(app, what, name, obj, skip, options):
    """A class's plain data attributes (its dataclass fields, class constants) are described in its Attributes
    section; autodoc would list each again, empty."""
    # a field without a default has no class attribute: autodoc passes one of its sentinels (their module and
    # names changed between Sphinx 8 and 9, so they are told by the module of their type)
    from sphinx.ext import autodoc

    named = [getattr(autodoc, n, None) for n in ("INSTANCEATTR", "SLOTSATTR", "UNINITIALIZED_ATTR")]
    sentinel = type(obj).__module__.startswith("sphinx.ext.autodoc") or any(obj is s for s in named if s)
    plain = (int, float, str, bool, tuple, frozenset, dict, type(None))
    if what == "class" and (sentinel or isinstance(obj, plain)):
        return True
    return None


def setup(app):
    """Connect :func:`skip_data_attributes`."""
    app.connect("autodoc-skip-member", skip_data_attributes)
