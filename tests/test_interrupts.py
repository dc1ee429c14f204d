"""The rows of ``docs/faults.md``'s "Interrupts, full disks and concurrent runs", each in a subprocess.

A fault is injected at a fixed point of the write by a hook the subprocess installs before it runs the
command line (``os.kill`` of itself from inside the netCDF library's close, an ``ENOSPC`` from its
writes), never by a timer, so each row gives the same outcome every time.
"""

import os
import re
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import xarray as xr

ROOT = Path(__file__).resolve().parents[1]
TABLE = ROOT / "docs" / "faults.md"

BIFURCATION = ["bifurcation", "--eps", "0.5", "0.7", "3", "--transient", "5", "--record", "4"]
BIFURCATION += ["--noise", "constant", "--sigma", "0.03", "--realisations", "2", "--no-progress"]
SWEEP = ["sweep", "--eps", "0.5", "0.7", "6", "--sigmas", "0.02", "--readings", "constant", "per-cycle"]
SWEEP += ["--realisations", "2", "--transient", "20", "--record", "10", "--eps-chunk", "1", "--no-progress"]

MAIN = textwrap.dedent("""
    import sys
    exec(sys.argv[1])
    from stochgear.cli import main
    sys.exit(main(sys.argv[2:]))
""")

SIGNAL_IN_CLOSE = """
import os, signal
from xarray.backends import netCDF4_
_close = netCDF4_.NetCDF4DataStore.close
def close(self, **kwargs):
    os.kill(os.getpid(), signal.{name})
    return _close(self, **kwargs)
netCDF4_.NetCDF4DataStore.close = close
"""

SIGINT_IN_FIGURE = """
import os, signal
import matplotlib.figure
_save = matplotlib.figure.Figure.savefig
def savefig(self, *a, **k):
    os.kill(os.getpid(), signal.SIGINT)
    return _save(self, *a, **k)
matplotlib.figure.Figure.savefig = savefig
"""

INTERRUPT_IN_WRITE = """
import xarray
_to_netcdf = xarray.Dataset.to_netcdf
def to_netcdf(self, path, *a, **k):
    open(path, "wb").write(b"half a file")
    raise KeyboardInterrupt
xarray.Dataset.to_netcdf = to_netcdf
"""

DISK_FULL = """
import errno, os
from xarray.backends import netCDF4_
def full(self, *a, **k):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
netCDF4_.NetCDF4DataStore.prepare_variable = full
"""


def _rows() -> dict[str, str]:
    body = TABLE.read_text().split("## Interrupts, full disks and concurrent runs", 1)[1]
    rows = {}
    for line in body.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0].startswith("`"):
            rows[cells[0].strip("`")] = re.findall(r"`([^`]+)`", cells[3])[0]
    return rows


ROWS = _rows()


def _cli(args, prelude="", cwd=None):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run(
        [sys.executable, "-c", MAIN, prelude, *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=600,
    )


def _partials(folder: Path) -> list:
    return [p.name for p in folder.rglob("*.partial")]


def _whole(path: Path) -> bool:
    with xr.open_dataset(path) as ds:
        ds.load()
    return True


#: the rows run by test_signal_in_netcdf_write: (row, signal, exit code)
SIGNAL_ROWS = (("sigint-in-netcdf-write", "SIGINT", 130), ("sigterm-in-netcdf-write", "SIGTERM", 143))


def test_every_row_of_the_table_has_a_test():
    names = {n[len("test_") :] for n in globals() if n.startswith("test_")}
    names |= {row.replace("-", "_") for row, _, _ in SIGNAL_ROWS}
    assert {r.replace("-", "_") for r in ROWS} <= names


@pytest.mark.slow  # a fresh process per row
@pytest.mark.parametrize(("row", "name", "code"), SIGNAL_ROWS, ids=[r for r, _, _ in SIGNAL_ROWS])
def test_signal_in_netcdf_write(row, name, code, tmp_path):
    out = _cli([*BIFURCATION, "--out", str(tmp_path / "D")], SIGNAL_IN_CLOSE.format(name=name))
    assert out.returncode == code, out.stderr[-2000:]
    assert ROWS[row] in out.stderr
    assert _whole(tmp_path / "D" / "bifurcation.nc") and not _partials(tmp_path / "D")


@pytest.mark.slow  # a fresh process per row
def test_sigint_in_figure_write(tmp_path):
    out = _cli([*BIFURCATION, "--out", str(tmp_path / "D")], SIGINT_IN_FIGURE)
    assert out.returncode == 130, out.stderr[-2000:]
    assert ROWS["sigint-in-figure-write"] in out.stderr and "bifurcation.png" in out.stderr
    assert _whole(tmp_path / "D" / "bifurcation.nc") and (tmp_path / "D" / "bifurcation.png").stat().st_size > 0
    assert not _partials(tmp_path / "D")


@pytest.mark.slow  # a fresh process per row
def test_keyboard_interrupt_in_write(tmp_path):
    out = _cli([*BIFURCATION, "--out", str(tmp_path / "D")], INTERRUPT_IN_WRITE)
    assert out.returncode == 130, out.stderr[-2000:]
    assert ROWS["keyboard-interrupt-in-write"] in out.stderr
    assert not (tmp_path / "D" / "bifurcation.nc").exists() and not _partials(tmp_path / "D")


@pytest.mark.slow  # a fresh process per row
def test_disk_full(tmp_path):
    out = _cli([*BIFURCATION, "--out", str(tmp_path / "D")], DISK_FULL)
    assert out.returncode == 1, out.stderr[-2000:]
    assert ROWS["disk-full"] in out.stderr and "Traceback" not in out.stderr
    assert not _partials(tmp_path / "D")


def _mount_tmpfs(where: Path, options: str) -> bool:
    where.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)], capture_output=True)
    return done.returncode == 0


def _umount(where: Path) -> None:
    subprocess.run(["umount", str(where)], capture_output=True)


@pytest.mark.slow  # a fresh process per row
def test_disk_full_tmpfs(tmp_path):
    disk = tmp_path / "small"
    if not _mount_tmpfs(disk, "size=24k"):
        pytest.skip("tmpfs cannot be mounted here")
    try:
        first = _cli([*BIFURCATION, "--out", str(disk)])
        assert first.returncode == 1 and ROWS["disk-full-tmpfs"] in first.stderr, first.stderr[-2000:]
        kept = sorted(p.name for p in disk.iterdir())
        second = _cli([*BIFURCATION, "--out", str(disk)])
        assert second.returncode in (1, 2) and ROWS["disk-full-tmpfs"] in second.stderr, second.stderr[-2000:]
        assert "Traceback" not in first.stderr + second.stderr
        assert not _partials(disk) and set(kept) <= {p.name for p in disk.iterdir()}
    finally:
        _umount(disk)


def test_out_under_a_file(tmp_path, capsys, monkeypatch):
    from stochgear.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    t0 = time.perf_counter()
    assert main([*BIFURCATION, "--out", "afile/sub"]) == 2
    assert time.perf_counter() - t0 < 5  # refused before any work
    assert ROWS["out-under-a-file"] in capsys.readouterr().err


def test_out_is_a_file(tmp_path, capsys, monkeypatch):
    from stochgear.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    assert main([*BIFURCATION, "--out", "afile"]) == 2
    assert ROWS["out-is-a-file"] in capsys.readouterr().err


def test_out_read_only(tmp_path, capsys):
    from stochgear.cli import main

    disk = tmp_path / "ro"
    if not _mount_tmpfs(disk, "ro,size=64k"):
        pytest.skip("tmpfs cannot be mounted here")
    try:
        assert main([*BIFURCATION, "--out", str(disk / "sub")]) == 2
        assert ROWS["out-read-only"] in capsys.readouterr().err
    finally:
        _umount(disk)


@pytest.mark.slow  # a fresh process per row
def test_two_sweeps_one_store(tmp_path):
    store = tmp_path / "S"
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "NUMBA_NUM_THREADS": "1"}
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", MAIN, "", *SWEEP, "--out", str(store)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=600) for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1][-2000:] for o in outs]
    counts = [tuple(map(int, re.search(r"chunks: (\d+) computed, (\d+) reused", o[0]).groups())) for o in outs]
    chunks = 6 * 2  # eps x readings
    assert sum(c for c, _ in counts) == chunks, counts  # each chunk computed once in all
    assert all(c + r == chunks for c, r in counts), counts
    assert any(ROWS["two-sweeps-one-store"] in o[0] for o in outs) or min(c for c, _ in counts) == 0
    assert not _partials(store)
    from stochgear.cli import main

    alone = tmp_path / "alone"
    assert main([*SWEEP, "--out", str(alone)]) == 0
    with xr.open_dataset(store / "sweep.nc") as a, xr.open_dataset(alone / "sweep.nc") as b:
        xr.testing.assert_identical(a.load(), b.load())
