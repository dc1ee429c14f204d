"""The documentation site builds with no warning (nitpicky cross-references included), every public name has
an entry in its API reference, and every gallery example ran and drew its figure."""

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("stochgear", "solvers")


def public_names() -> set[str]:
    """``module.name`` of every public function and class a public module defines."""
    names = set()
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if any(p.startswith("_") for p in parts):
                continue
            module = ".".join(parts)
            for node in ast.parse(path.read_text()).body:
                if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not node.name.startswith("_"):
                    names.add(f"{module}.{node.name}")
    return names


def exported_names() -> set[str]:
    """The short names the packages export (``stochgear.Run``, ``solvers.solve``, ...), each with the
    ``module.qualname`` it is documented under."""
    found = set()
    for package in ("stochgear", "stochgear.analysis", "stochgear.core", "stochgear.noise", "solvers"):
        mod = importlib.import_module(package)
        for name in mod.__all__:
            obj = getattr(mod, name)
            if callable(obj) and getattr(obj, "__module__", "").startswith(PACKAGES):
                found.add(f"{obj.__module__}.{obj.__qualname__}")
    return found


@pytest.mark.slow
def test_the_site_builds_without_warnings_and_documents_every_public_name(tmp_path):
    out = tmp_path / "html"
    build = subprocess.run(
        [sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-n", "-q", "docs", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert build.returncode == 0, build.stderr[-4000:]

    from sphinx.util.inventory import InventoryFile

    with open(out / "objects.inv", "rb") as f:
        inventory = InventoryFile.load(f, "", lambda base, uri: uri)
    documented = {name for kind, entries in inventory.items() if kind.startswith("py:") for name in entries}
    missing = sorted((public_names() | exported_names()) - documented)
    assert missing == [], f"{len(missing)} public names without an API entry: {missing[:20]}"

    examples = sorted((ROOT / "docs" / "examples").glob("plot_*.py"))
    assert len(examples) >= 5
    for example in examples:
        page = (out / "gallery" / f"{example.stem}.html").read_text()
        assert "unexpectedly failed" not in page and "Traceback" not in page, example.name
        assert f"sphx_glr_{example.stem}_001.png" in page, f"{example.name} drew no figure"


def test_every_file_the_pages_name_exists():
    import re

    pages = [ROOT / "README.md", *(p for p in (ROOT / "docs").rglob("*.md") if "_build" not in p.parts)]
    named = {
        (page.relative_to(ROOT), path)
        for page in pages
        for path in re.findall(
            r"`((?:tests|experiments|solvers|stochgear|docs)/[\w/.-]+\.(?:py|md|png|nc))`", page.read_text()
        )
    }
    missing = sorted(f"{page}: {path}" for page, path in named if not (ROOT / path).exists())
    assert missing == []
