"""The code blocks of the README and of the documentation's pages (``docs/**/*.md``), for the tests that run
them."""

import re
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
