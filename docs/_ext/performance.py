"""Sphinx extension: the performance page, written from the benchmark record files ``docs/benchmarks/*.json``
(``experiments/record.py`` writes them) when the documentation is built."""

import json
from pathlib import Path

HEAD = """# Performance

The tables below are generated from the benchmark record files in `docs/benchmarks/` when the documentation is
built: each is one run of a benchmark script of `experiments/`, with its date, commit and machine. To add
one, run the script with `--record docs/benchmarks/NAME.json` and rebuild. The ratios are against a reference
measured in the same run (a timing on a shared machine varies by several per cent from run to run; the
scripts take the best of repeats, interleaved in fresh processes).
"""


def _cell(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def render(records: list[dict]) -> str:
    """The page's Markdown from the records, newest first."""
    parts = [HEAD]
    for rec in sorted(records, key=lambda r: r["date"], reverse=True):
        m = rec["machine"]
        parts += [
            f"## {rec['title']} ({rec['date'][:10]})",
            "",
            f"`{rec['command']}` at commit `{rec['commit']}`, {rec['date']}, on {m['processor']}, "
            f"{m['cores']} logical cores, {m['memory']}, {m['system']}, Python {m['python']}"
            + (f", PYTHONDONTWRITEBYTECODE={m['PYTHONDONTWRITEBYTECODE']}" if m.get("PYTHONDONTWRITEBYTECODE") else "")
            + ".",
            "",
        ]
        for table in rec["tables"]:
            parts += [table["caption"] + ":", "", "| " + " | ".join(table["columns"]) + " |"]
            parts.append("|" + "---|" * len(table["columns"]))
            parts += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in table["rows"]]
            parts.append("")
        if rec.get("output"):
            parts += ["What the script printed:", "", "```text", rec["output"].rstrip(), "```", ""]
    if not records:
        parts.append("No record file is committed yet.\n")
    return "\n".join(parts)


def write_page(app) -> None:
    """Write ``performance.md`` into the source folder before the sources are read."""
    src = Path(app.srcdir)
    records = [json.loads(p.read_text()) for p in sorted((src / "benchmarks").glob("*.json"))]
    page = src / "performance.md"
    text = render(records)
    if not page.exists() or page.read_text() != text:
        page.write_text(text)


def setup(app):
    """Register :func:`write_page` to run when the builder starts."""
    app.connect("builder-inited", write_page)
    return {"parallel_read_safe": True, "version": "1"}
