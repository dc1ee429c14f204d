"""The fault table of ``docs/faults.md``, row by row: each fault injected, then the run the user makes.

Kernel-cache rows run a small kernel through :func:`solvers.kernel_cache.attach` in subprocesses: a clean
cold run stores the entry (the template), each row copies the template, damages it as the row says, and
runs again. Every row must compute the clean run's bits, say what the table says, and leave the cache
whole: a third run loads the entry without a warning (or, where the entry was not trusted, leaves it as it
was). One row does the same with an engine kernel (the user system of ``test_kernel_cache``). Sweep-store
rows damage a small stored sweep and run the same command again in this process.
"""

import errno
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from solvers import cache_files, cache_verify, kernel_cache

ROOT = Path(__file__).resolve().parents[1]
TABLE = ROOT / "docs" / "faults.md"

KERNEL_MODULE = textwrap.dedent("""
    import numpy as np
    from numba import njit

    @njit
    def kernel(x):
        out = np.empty_like(x)
        for i in range(x.size):
            out[i] = np.sin(x[i]) * 2.5 + x[i] ** 2
        return out
""")

RUN = textwrap.dedent("""
    import json, os, sys
    sys.path.insert(0, sys.argv[1])
    exec(sys.argv[2])  # the row's fault, injected in this process (may be empty)
    import numpy as np
    from solvers import kernel_cache
    import probe_kernel
    f = kernel_cache.attach(probe_kernel.kernel, "fault-table probe", description="fault-table probe kernel")
    out = f(np.linspace(0.0, 1.0, 7))
    listed = kernel_cache.entries()  # what `stochgear cache info` lists
    print(json.dumps({"hits": kernel_cache.STATS["hits"], "misses": kernel_cache.STATS["misses"],
                      "bits": out.tobytes().hex(), "entries": len(listed)}))
""")

# ---- the faults, by the table's first column ----------------------------------------------------------------


def _one(cache, suffix):
    (path,) = [p for p in cache.iterdir() if p.name.endswith(suffix) and ".tmp." not in p.name]
    return path


def _cut(suffix):
    def inject(cache):
        path = _one(cache, suffix)
        raw = path.read_bytes()
        path.write_bytes(raw[: len(raw) // 2])

    return inject


def _write(suffix, content: bytes):
    def inject(cache):
        _one(cache, suffix).write_bytes(content)

    return inject


def _folder(suffix):
    def inject(cache):
        path = _one(cache, suffix)
        path.unlink()
        path.mkdir()
        (path / "inside").write_text("x")

    return inject


def _remove(suffix):
    def inject(cache):
        _one(cache, suffix).unlink()

    return inject


def _chmod(suffix, bits):
    def inject(cache):
        path = cache if suffix is None else _one(cache, suffix)
        path.chmod(path.stat().st_mode | bits)

    return inject


def _chown(suffix):
    def inject(cache):
        path = cache if suffix is None else _one(cache, suffix)
        os.chown(path, 54321, 54321)

    return inject


def _flip_byte(suffix):
    def inject(cache):
        path = _one(cache, suffix)
        raw = bytearray(path.read_bytes())
        raw[len(raw) * 3 // 4] ^= 0x40
        path.write_bytes(bytes(raw))

    return inject


def _old_numba(cache):
    path = _one(cache, ".nbi")
    stamp, overloads = cache_files.read_index(path)
    path.write_bytes(cache_files.frame(__import__("pickle").dumps(("0.1.0", stamp, overloads))))


def _numba_format(cache):  # an index as numba itself writes it (an earlier stochgear)
    path = _one(cache, ".nbi")
    stamp, overloads = cache_files.read_index(path)
    pickle = __import__("pickle")
    path.write_bytes(pickle.dumps(cache_files.numba_version()) + pickle.dumps((stamp, overloads)))


def _foreign_payload(cache):  # a whole, well-framed file that holds something else
    _one(cache, ".nbc").write_bytes(cache_files.frame(__import__("pickle").dumps({"not": "object code"})))


UNREADABLE = """
import builtins
_open = builtins.open
def _refusing(file, mode="r", *a, **k):
    if str(file).endswith(".nbc") and "r" in mode:
        raise PermissionError(13, "Permission denied", str(file))
    return _open(file, mode, *a, **k)
builtins.open = _refusing
"""

FULL_DISK = """
import builtins, errno, os
_open = builtins.open
class _Full:
    def __init__(self, f): self._f = f
    def write(self, data): raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    def __getattr__(self, name): return getattr(self._f, name)
    def __enter__(self): return self
    def __exit__(self, *exc): self._f.close()
def _filling(file, mode="r", *a, **k):
    f = _open(file, mode, *a, **k)
    if os.environ["STOCHGEAR_CACHE_DIR"] in str(file) and ("w" in mode or "a" in mode):
        return _Full(f)
    return f
builtins.open = _filling
"""

KILL_WHILE_SAVING = """
import contextlib, os, signal
from solvers import cache_files, cache_verify, kernel_cache
_open = kernel_cache._CheckedCacheFile._open_for_write
class _Dying:  # writes half of what it is given, then the process is killed
    def __init__(self, f): self._f = f
    def write(self, data):
        self._f.write(data[: len(data) // 2]); self._f.flush()
        os.kill(os.getpid(), signal.SIGKILL)
@contextlib.contextmanager
def _dying(self, filepath):
    with _open(self, filepath) as f:
        yield _Dying(f)
kernel_cache._CheckedCacheFile._open_for_write = _dying
"""

KILL_WHILE_COMPILING = """
import os, signal
import numba.core.compiler as compiler
def _dying(*a, **k):
    os.kill(os.getpid(), signal.SIGKILL)
compiler.compile_extra = _dying
"""

# id -> (inject(cache) or None, prelude code, extra environment, runs before the checked run)
FAULTS = {
    "code-truncated": (_cut(".nbc"), "", {}),
    "code-empty": (_write(".nbc", b""), "", {}),
    "code-garbage": (_write(".nbc", b"garbage\n"), "", {}),
    "code-bit-flip": (_flip_byte(".nbc"), "", {}),
    "code-foreign": (_foreign_payload, "", {}),
    "code-folder": (_folder(".nbc"), "", {}),
    "code-missing": (_remove(".nbc"), "", {}),
    "code-unreadable": (None, UNREADABLE, {}),
    "index-truncated": (_cut(".nbi"), "", {}),
    "index-empty": (_write(".nbi", b""), "", {}),
    "index-garbage": (_write(".nbi", b"garbage\n"), "", {}),
    "index-folder": (_folder(".nbi"), "", {}),
    "index-other-numba": (_old_numba, "", {}),
    "index-numba-format": (_numba_format, "", {}),
    "hits-garbage": (_write(".hits", b"\x00garbage"), "", {}),
    "hits-folder": (_folder(".hits"), "", {}),
    "seconds-garbage": (_write(".seconds", b"garbage"), "", {}),
    "seconds-folder": (_folder(".seconds"), "", {}),
    "what-garbage": (_write(".what", b"\xff\xfe garbage"), "", {}),
    "what-folder": (_folder(".what"), "", {}),
    "lock-garbage": (_write(".lock", b"garbage"), "", {}),
    "lock-folder": (_folder(".lock"), "", {}),
    "save-disk-full": ("empty", FULL_DISK, {}),
    "save-killed": ("empty", KILL_WHILE_SAVING, {}),
    "compile-killed": ("empty", KILL_WHILE_COMPILING, {}),
    "folder-group-writable": (_chmod(None, 0o020), "", {}),
    "folder-world-writable": (_chmod(None, 0o002), "", {}),
    "folder-world-writable-sticky": (_chmod(None, 0o1002), "", {}),
    "folder-other-owner": (_chown(None), "", {}),
    "entry-group-writable": (_chmod(".nbc", 0o020), "", {}),
    "entry-other-owner": (_chown(".nbi"), "", {}),
    "shared-group-writable": (_chmod(None, 0o020), "", {"STOCHGEAR_CACHE_TRUST": "shared"}),
    "shared-world-writable-entry": (_chmod(".nbi", 0o002), "", {"STOCHGEAR_CACHE_TRUST": "shared"}),
}


def _rows(section: str) -> list[tuple[str, str, str]]:
    """(id, outcome, phrase the user sees) of one section of the table."""
    text = TABLE.read_text()
    body = text.split(f"## {section}", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in body.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0].startswith("`") and cells[0] != "id":
            sees = re.findall(r"`([^`]+)`", cells[3])
            rows.append((cells[0].strip("`"), cells[2], sees[0] if sees else ""))
    return rows


def _run(folder, cache, prelude="", env=None):
    outer = {k: v for k, v in os.environ.items() if k != "STOCHGEAR_CACHE_TRUST"}  # only a row sets the trust
    return subprocess.run(
        [sys.executable, "-W", "always", "-c", RUN, str(folder), prelude],
        env=dict(outer, STOCHGEAR_CACHE_DIR=str(cache), NUMBA_NUM_THREADS="1", **(env or {})),
        capture_output=True,
        text=True,
        timeout=600,
    )


def _result(out):
    return json.loads(out.stdout.strip().splitlines()[-1])


def _warnings(out) -> list[str]:
    return re.findall(r"KernelCacheWarning: (.*)", out.stderr)


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    """A user folder with the probe kernel, and a cache holding its entry, from a clean cold run."""
    base = tmp_path_factory.mktemp("faults")
    folder = base / "user"
    folder.mkdir()
    (folder / "probe_kernel.py").write_text(KERNEL_MODULE)
    cache = base / "cache"
    cold = _run(folder, cache)
    assert cold.returncode == 0, cold.stderr
    assert _result(cold)["misses"] == 1 and not _warnings(cold)
    warm = _run(folder, cache)  # a hit: the entry has every side file
    assert _result(warm)["hits"] == 1 and _result(warm)["bits"] == _result(cold)["bits"], warm.stderr
    return folder, cache, _result(cold)["bits"]


def _try_cache_row(row, template, workdir) -> str | None:
    """Run one kernel-cache row; ``None`` when the fault was survived as the table says, else what went wrong."""
    fault, outcome, sees = row
    folder, clean, bits = template
    inject, prelude, env = FAULTS[fault]
    cache = workdir / fault
    if inject == "empty":
        cache.mkdir()
        cache.chmod(0o755)
    else:
        shutil.copytree(clean, cache)
        cache.chmod(0o755)
        if inject is not None:
            inject(cache)
    out = _run(folder, cache, prelude, env)
    said = _warnings(out)
    if outcome == "killed":
        if out.returncode != -9:
            return f"expected the process to be killed, got exit {out.returncode}"
        out = _run(folder, cache, "", env)  # the next run
        said = _warnings(out)
    if out.returncode != 0:
        return f"exit {out.returncode}: {out.stderr[-800:]}"
    got = _result(out)
    if got["bits"] != bits:
        return "the result differs from the clean cache's"
    if sees and not any(sees in w for w in said):
        return f"expected a warning with {sees!r}; got {said}"
    if outcome in ("recompiled", "killed", "not stored") and got["misses"] != 1:
        return f"expected a compile, got {got}"
    if outcome == "loaded" and (got["hits"] != 1 or got["misses"] != 0):
        return f"expected a load without a compile, got {got}"
    if outcome == "in memory" and got["hits"] != 0:  # (a folder not trusted is not even counted as a miss)
        return f"expected a compile in memory, got {got}"
    if outcome in ("recompiled", "loaded", "killed") and len(said) > 1:
        return f"expected at most one warning, got {said}"
    after = _run(folder, cache, "", env)  # what the fault left behind
    if after.returncode != 0 or _result(after)["bits"] != bits:
        return f"the run after the fault failed or differs: {after.stderr[-800:]}"
    if outcome == "not stored":  # the save failed: no entry, so the next run compiles and stores it
        if _result(after)["misses"] != 1:
            return f"expected the next run to compile, got {_result(after)}"
        after = _run(folder, cache, "", env)
    if outcome != "in memory":
        left = _result(after)
        if left["hits"] != 1 or left["misses"] != 0 or _warnings(after):
            return f"the cache is not whole after the fault: {left}, {_warnings(after)}"
        faults = cache_verify.verify(cache)
        if faults:
            return f"stochgear cache verify still finds {faults}"
    return None


def _guarded(row, template, workdir) -> str | None:
    try:
        return _try_cache_row(row, template, workdir)
    except Exception as err:  # a row that cannot even be set up is a failure of that row, reported with the rest
        return f"{type(err).__name__}: {err}"


@pytest.mark.slow  # a subprocess per row, each compiling the small kernel
def test_every_cache_fault_of_the_table_is_survived(template, tmp_path):
    rows = _rows("Kernel cache")
    assert {r[0] for r in rows} == set(FAULTS), "the table and the injected faults differ"
    with ThreadPoolExecutor(max_workers=2) as pool:
        failures = dict(zip((r[0] for r in rows), pool.map(lambda r: _guarded(r, template, tmp_path), rows)))
    survived = sum(v is None for v in failures.values())
    print(f"kernel cache: {survived} of {len(rows)} faults survived")
    assert survived == len(rows), {k: v for k, v in failures.items() if v is not None}


@pytest.mark.slow
def test_cache_verify_reports_damaged_entries_and_fix_removes_them(template, tmp_path):
    folder, clean, bits = template
    cache = tmp_path / "cache"
    shutil.copytree(clean, cache)
    assert cache_verify.verify(cache) == []
    _cut(".nbc")(cache)
    _write(".hits", b"xx")(cache)
    from stochgear.cli import main

    os.environ["STOCHGEAR_CACHE_DIR"], before = str(cache), os.environ.get("STOCHGEAR_CACHE_DIR")
    try:
        assert main(["cache", "verify"]) == 1
        assert len(cache_verify.verify(cache)) == 1  # the damaged entry, reported once (its hit count with it)
        assert main(["cache", "verify", "--fix"]) == 1
        assert main(["cache", "verify"]) == 0
    finally:
        os.environ.pop("STOCHGEAR_CACHE_DIR") if before is None else os.environ.update(STOCHGEAR_CACHE_DIR=before)
    assert not list(cache.glob("*.nbi")) and not list(cache.glob("*.nbc"))
    again = _run(folder, cache)
    assert _result(again)["misses"] == 1 and _result(again)["bits"] == bits and not _warnings(again)


def test_a_failed_write_leaves_no_file_and_says_no_space(tmp_path, monkeypatch):
    # the same ENOSPC as the table's full disk, in this process, on the framed writer itself
    cache_file = kernel_cache._CheckedCacheFile(str(tmp_path), "probe-entry", "stamp")

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    with pytest.raises(OSError, match="No space left"):
        with cache_file._open_for_write(str(tmp_path / "probe-entry.1.nbc")) as f:
            full(f)
    assert list(tmp_path.iterdir()) == []


def test_framing_detects_every_cut_and_any_flipped_byte():
    payload = bytes(range(256)) * 4
    framed = cache_files.frame(payload)
    assert cache_files.unframe(framed) == payload
    for n in (0, 1, len(cache_files.MAGIC), len(framed) // 2, len(framed) - 1):
        with pytest.raises(cache_files.DamagedEntry):
            cache_files.unframe(framed[:n])
    rng = np.random.default_rng(1)
    for i in rng.integers(0, len(framed), 20):
        flipped = bytearray(framed)
        flipped[i] ^= 1 << int(rng.integers(8))
        with pytest.raises(cache_files.DamagedEntry):
            cache_files.unframe(bytes(flipped))


@pytest.mark.parametrize(
    ("mode", "bits", "owner", "trusted_as"),
    [
        (0o40755, 0, True, {"owner": True, "shared": True}),
        (0o40775, 0, True, {"owner": False, "shared": True}),
        (0o40777, 0, True, {"owner": False, "shared": False}),
        (0o41777, 0, True, {"owner": True, "shared": True}),  # sticky, like /tmp
        (0o40755, 0, False, {"owner": False, "shared": True}),
        (0o100664, 0, True, {"owner": False, "shared": True}),
        (0o100646, 0, True, {"owner": False, "shared": False}),
    ],
)
def test_trust_follows_the_owner_and_the_write_bits(mode, bits, owner, trusted_as):
    uid = os.geteuid() if owner else os.geteuid() + 1
    st = os.stat_result((mode | bits, 0, 0, 1, uid, 0, 0, 0, 0, 0))
    for trust, expected in trusted_as.items():
        assert (cache_files.untrusted_reason(st, trust) is None) == expected, (oct(mode), trust)


# ---- an engine kernel: the scenario of a user's damaged cache -----------------------------------------------


@pytest.mark.slow  # compiles an engine kernel twice
def test_a_truncated_engine_kernel_is_compiled_again_with_the_same_bits(tmp_path):
    import test_kernel_cache as tk

    folder = tmp_path / "user"
    folder.mkdir()
    tk.write_modules(folder)
    cache = tmp_path / "cache"
    clean = tk.result(tk.run(folder, cache))
    (code,) = cache.glob("kernels.*run_chunk*.nbc")
    code.write_bytes(code.read_bytes()[: code.stat().st_size // 2])
    out = tk.run(folder, cache)
    assert "KernelCacheWarning" in out.stderr and "is damaged" in out.stderr, out.stderr
    damaged = tk.result(out)
    assert damaged["bits"] == clean["bits"] and damaged["misses"] >= 1
    after = tk.run(folder, cache)
    assert "KernelCacheWarning" not in after.stderr
    assert tk.result(after)["misses"] == 0 and tk.result(after)["bits"] == clean["bits"]


# ---- the sweep store ----------------------------------------------------------------------------------------

SWEEP = ["sweep", "--eps", "0.5", "0.7", "5", "--sigmas", "0.01", "0.02", "--readings", "constant", "per-cycle"]
SWEEP += ["--realisations", "2", "--transient", "20", "--record", "10", "--eps-chunk", "3", "--no-progress"]


def _sweep(out, capsys):
    from stochgear.cli import main

    code = main([*SWEEP, "--out", str(out)])
    return code, capsys.readouterr()


def _chunk(store):
    return sorted((store / "chunks").glob("*.nc"))[1]


def _flip_chunk_value(store):
    path = _chunk(store)
    with xr.open_dataset(path) as ds:
        changed = ds.load()
    changed["poincare"][(0,) * changed["poincare"].ndim] += 1e-9
    path.unlink()
    changed.to_netcdf(path)


def _foreign_chunk(store):
    path = _chunk(store)
    with xr.open_dataset(path) as ds:
        other = ds.load()
    other.attrs["sweep_hash"] = "0" * 64
    path.unlink()
    other.to_netcdf(path)


STORE_FAULTS = {
    "chunk-truncated": lambda s: _chunk(s).write_bytes(_chunk(s).read_bytes()[: _chunk(s).stat().st_size // 2]),
    "chunk-empty": lambda s: _chunk(s).write_bytes(b""),
    "chunk-garbage": lambda s: _chunk(s).write_bytes(b"garbage\n"),
    "chunk-digest": _flip_chunk_value,
    "index-garbage": lambda s: (s / "index.json").write_text("garbage"),
    "index-not-an-index": lambda s: (s / "index.json").write_text("[1, 2, 3]"),
    "index-empty": lambda s: (s / "index.json").write_text(""),
    "index-missing": lambda s: (s / "index.json").unlink(),
    "index-folder": lambda s: ((s / "index.json").unlink(), (s / "index.json").mkdir()),
    "index-garbage-foreign-chunk": lambda s: (_foreign_chunk(s), (s / "index.json").write_text("garbage")),
}


@pytest.fixture(scope="module")
def clean_store(tmp_path_factory):
    from stochgear.cli import main

    store = tmp_path_factory.mktemp("store") / "clean"
    assert main([*SWEEP, "--out", str(store)]) == 0
    with xr.open_dataset(store / "sweep.nc") as ds:
        return store, ds.load()


def test_every_store_fault_of_the_table_is_survived(clean_store, tmp_path, capsys):
    store, expected = clean_store
    rows = _rows("Sweep store")
    assert {r[0] for r in rows} == set(STORE_FAULTS), "the table and the injected faults differ"
    capsys.readouterr()
    failures = {}
    for fault, outcome, sees in rows:
        copy = tmp_path / fault
        shutil.copytree(store, copy)
        STORE_FAULTS[fault](copy)
        with pytest.warns(Warning) if outcome != "refused" else _nothing() as caught:
            code, out = _sweep(copy, capsys)
        said = [str(w.message) for w in caught] if caught is not None else []
        if outcome == "refused":
            if code != 2 or sees not in out.err:
                failures[fault] = f"expected exit 2 with {sees!r}; got {code}, {out.err[-400:]}"
            continue
        if code != 0:
            failures[fault] = f"exit {code}: {out.err[-600:]}"
            continue
        if not any(sees in w for w in said):
            failures[fault] = f"expected a warning with {sees!r}; got {said}"
        computed, reused = map(int, re.search(r"chunks: (\d+) computed, (\d+) reused", out.out).groups())
        if outcome == "recomputed" and computed != 1:
            failures[fault] = f"expected one chunk computed again, got {computed} computed, {reused} reused"
        if outcome == "rebuilt" and computed != 0:
            failures[fault] = f"expected every chunk reused, got {computed} computed"
        with xr.open_dataset(copy / "sweep.nc") as ds:
            got = ds.load()
        try:
            xr.testing.assert_identical(got, expected)
        except AssertionError as err:
            failures[fault] = f"sweep.nc differs from the undamaged run's: {err}"
    print(f"sweep store: {len(rows) - len(failures)} of {len(rows)} faults survived")
    assert not failures, failures


class _nothing:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False
