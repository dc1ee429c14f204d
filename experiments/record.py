"""A benchmark's results as a dated record file, which the documentation's performance page is built from.

    record = write_record(path, title=..., command=..., tables=[{"caption": ..., "columns": [...], "rows": [...]}])

The file is JSON: the title, the command that made it, the date and time (UTC), the commit, the machine (its
processor, cores, memory, operating system and Python) and the tables, each a caption, column names and rows.
``docs/benchmarks/*.json`` holds the committed ones; ``make docs`` renders each as a section of the
performance page.
"""

import datetime
import json
import os
import platform
import subprocess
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
    }


def commit() -> str:
    """The checkout's commit (``+`` when the tree has uncommitted changes)."""

    def git(*args):
        return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True).stdout.strip()

    return git("rev-parse", "--short", "HEAD") + ("+" if git("status", "--porcelain", "--untracked-files=no") else "")


def write_record(path, *, title: str, command: str, tables: list[dict]) -> Path:
    """Write a record file (module docstring) and return its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    data = {"title": title, "command": command, "date": now, "commit": commit(), "machine": machine(), "tables": tables}
    path.write_text(json.dumps(data, indent=1) + "\n")
    return path
