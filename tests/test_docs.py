"""The documentation site builds with no warning (nitpicky cross-references included), every public name has
an entry in its API reference, every gallery example ran and drew its figure, and the rendered pages have no
broken figure, empty API entry or table left as text."""

import ast
import html.parser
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


class PageParts(html.parser.HTMLParser):
    """What a rendered page shows that can be broken: its images, its API entries' descriptions, and paragraphs
    that are a Markdown table left as text."""

    def __init__(self):
        super().__init__()
        self.images, self.entries, self.text_tables = [], [], []
        self._stack, self._entry, self._paragraph = [], None, None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img":
            self.images.append(attrs.get("src", ""))
        if tag == "dt" and attrs.get("id", "").startswith(PACKAGES):
            self._entry = [attrs["id"], ""]
        if tag == "dd" and self._entry is not None:
            self._stack.append(self._entry)
            self._entry = None
        elif tag == "dd":
            self._stack.append(None)
        if tag == "p":
            self._paragraph = ""

    def handle_endtag(self, tag):
        if tag == "dd" and self._stack:
            entry = self._stack.pop()
            if entry is not None:
                self.entries.append((entry[0], entry[1].strip()))
        if tag == "p" and self._paragraph is not None:
            if self._paragraph.lstrip().startswith("|") and self._paragraph.count("|") >= 4:
                self.text_tables.append(self._paragraph[:80])
            self._paragraph = None

    def handle_data(self, data):
        for entry in self._stack:
            if entry is not None:
                entry[1] += data
        if self._paragraph is not None:
            self._paragraph += data


def rendered_problems(out: Path) -> list[str]:
    """Broken images (a missing or empty file, not an image), API entries with no description and tables
    left as text, over every page under ``out``."""
    problems = []
    for page in sorted(out.rglob("*.html")):
        parts = PageParts()
        parts.feed(page.read_text())
        name = page.relative_to(out)
        for src in parts.images:
            if src.startswith(("http:", "https:", "data:")):
                continue
            image = (page.parent / src.split("#")[0]).resolve()
            head = image.read_bytes()[:8] if image.is_file() else b""
            if not head.startswith((b"\x89PNG", b"<svg", b"<?xml", b"GIF8", b"\xff\xd8")):
                problems.append(f"{name}: image {src} is missing, empty or not an image")
        problems += [f"{name}: API entry {entry} has no description" for entry, text in parts.entries if not text]
        problems += [f"{name}: a table left as text: {text!r}" for text in parts.text_tables]
    return problems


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

    problems = rendered_problems(out)
    assert problems == [], f"{len(problems)} rendering problems: {problems[:20]}"


def test_the_rendered_page_check_finds_each_kind_of_problem(tmp_path):
    """The check above, on a page with one of each problem and one of each sound part."""
    (tmp_path / "fig.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(16))
    (tmp_path / "empty.png").write_bytes(b"")
    (tmp_path / "page.html").write_text(
        '<p><img src="fig.png"><img src="empty.png"><img src="gone.png"></p>'
        '<dl><dt id="stochgear.a">a</dt><dd><p>Described.</p></dd></dl>'
        '<dl><dt id="stochgear.b">b</dt><dd></dd></dl>'
        "<p>| eps | onset | | --- | --- | | 0.3 | 0.6 |</p><p>A | B is not a table.</p>"
    )
    problems = rendered_problems(tmp_path)
    assert len(problems) == 4, problems
    assert sum("empty.png" in p for p in problems) == 1 and sum("gone.png" in p for p in problems) == 1
    assert sum("stochgear.b has no description" in p for p in problems) == 1
    assert sum("table left as text" in p for p in problems) == 1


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


def test_no_table_row_of_a_page_has_a_pipe_inside_code():
    """A ``|`` inside backticks still splits a Markdown table's cell: the row renders shifted."""
    import re

    pages = [ROOT / "README.md", *(p for p in (ROOT / "docs").rglob("*.md") if "_build" not in p.parts)]
    bad = [
        f"{page.relative_to(ROOT)}:{n}"
        for page in pages
        for n, line in enumerate(page.read_text().splitlines(), 1)
        if line.startswith("|") and any("|" in span for span in re.findall(r"`([^`]*)`", line))
    ]
    assert bad == []
