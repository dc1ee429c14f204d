"""The code blocks of the README and of the documentation's pages (``docs/**/*.md``), for the tests that run
them."""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted(p for p in (ROOT / "docs").rglob("*.md") if "_build" not in p.parts)]


def blocks(language: str = "python", marker: str | None = None) -> list[tuple[str, str]]:
    """``(page:index, code)`` of every fenced ``language`` block, those containing ``marker`` when given."""
    found = []
    for page in PAGES:
        for i, code in enumerate(re.findall(rf"```{language}\n(.*?)```", page.read_text(), flags=re.S)):
            if marker is None or marker in code:
                found.append((f"{page.relative_to(ROOT)}:{i}", code))
    return found


EXPECTED = re.compile(r"#\s*->\s*(.*)$")


def run_block(code: str, name: str, namespace: dict | None = None) -> dict:
    """Run a block; each ``print(...)`` line that ends in ``# -> TEXT`` must print ``TEXT`` the first time it
    runs (whitespace runs compared as one space). Returns the namespace, with ``__printed__`` the printed
    text by line number."""
    printed: dict[int, list[str]] = {}

    def capture(*args, sep=" ", end="\n", **kwargs):
        line = sys._getframe(1).f_lineno
        printed.setdefault(line, []).append(sep.join(str(a) for a in args))

    namespace = {} if namespace is None else namespace
    namespace["print"] = capture
    exec(compile(code, name, "exec"), namespace)
    for number, line in enumerate(code.split("\n"), start=1):
        m = EXPECTED.search(line)
        if m and line.lstrip().startswith("print("):
            assert number in printed, f"{name}, line {number}: the print did not run"
            got, want = " ".join(printed[number][0].split()), " ".join(m.group(1).split())
            assert got == want, f"{name}, line {number}: printed {got!r}, the page says {want!r}"
    namespace["__printed__"] = printed
    return namespace
