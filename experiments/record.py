"""A benchmark's results as a dated record file, which the documentation's performance page is built from.

    record = write_record(path, title=..., command=..., tables=[{"caption": ..., "columns": [...], "rows": [...]}])

The file is JSON: the title, the command that made it, the date and time (UTC), the commit, the machine (its
processor, cores, memory, operating system and Python) and the tables, each a caption, column names and rows.
``docs/benchmarks/*.json`` holds the committed ones; ``make docs`` renders each as a section of the
performance page.
"""

import contextlib
import datetime
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def machine() -> dict:
    """The machine a benchmark ran on: processor, logical cores, memory, operating system, Python."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    memory = None
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
        memory = f"{pages * size / 2**30:.0f} GiB"
    except (ValueError, OSError, AttributeError):
        pass
    return {
        "processor": cpu,
        "cores": os.cpu_count(),
        "memory": memory,
        "system": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
        # set in some CI images: every process then byte-compiles what it imports (a warm first call pays for it)
        "PYTHONDONTWRITEBYTECODE": os.environ.get("PYTHONDONTWRITEBYTECODE", ""),
    }


def commit() -> str:
    """The checkout's commit (``+`` when the tree has uncommitted changes)."""

    def git(*args):
        return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True).stdout.strip()

    return git("rev-parse", "--short", "HEAD") + ("+" if git("status", "--porcelain", "--untracked-files=no") else "")


def write_record(path, *, title: str, command: str, tables: list[dict], output: str | None = None) -> Path:
    """Write a record file (module docstring), with the script's printed ``output`` when given; return its
    path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    data = {"title": title, "command": command, "date": now, "commit": commit(), "machine": machine(), "tables": tables}
    if output is not None:
        data["output"] = output
    path.write_text(json.dumps(data, indent=1) + "\n")
    return path


class Tee:
    """Standard output written through to the terminal and kept, for a record's ``output``."""

    def __init__(self, stream):
        self.stream, self.parts = stream, []

    def write(self, text):
        self.parts.append(text)
        return self.stream.write(text)

    def flush(self):
        self.stream.flush()

    @property
    def text(self) -> str:
        return "".join(self.parts)


@contextlib.contextmanager
def recording(path, *, title: str, command: str):
    """Keep what the block prints, and the tables it appends to the list this yields; at the end write them
    as a record file at ``path`` (module docstring). With ``path`` None, nothing is kept or written."""
    tables: list[dict] = []
    if path is None:
        yield tables
        return
    tee = sys.stdout = Tee(sys.stdout)
    try:
        yield tables
    finally:
        sys.stdout = tee.stream
        write_record(path, title=title, command=command, tables=tables, output=tee.text)
        print(f"record written to {path}")
