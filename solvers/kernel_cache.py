"""Compiled kernels cached on disk, once per machine, keyed by the fingerprint of their composition.

The engine builds its kernels as numba closures over the functions of one
composition. numba's own ``cache=True`` cannot serve them: its index key
pickles the closure cells (a dispatcher pickles with a per-process id, so
every process misses), and it watches only the stamp of the file that defines
the function (a changed helper elsewhere goes unnoticed). This module gives
such a dispatcher a numba cache of its own:

* the **locator** puts the entry in :func:`cache_directory`, named after the
  function and its fingerprint (:mod:`solvers.fingerprint`);
* the **index key** is ``(signature, numba's target description,
  fingerprint)`` and the index is stamped with the fingerprint, so an entry is
  loaded only for the composition that made it;
* the object code and the index are written by numba to temporary files and
  renamed into place, so a reader sees either the whole entry or none;
* a process about to compile an entry takes the entry's lock file first
  (:func:`compile_one_at_a_time`): processes that need the same kernel at once
  (test workers, the workers of a local Dask cluster) compile it once, and
  the others wait and load it, instead of each compiling it.

A dispatcher whose fingerprint cannot be computed (:func:`solvers.fingerprint.fingerprint`
returns ``None``) keeps numba's per-process compilation. The directory is
``$STOCHGEAR_CACHE_DIR`` (``off`` disables the cache), else
``$XDG_CACHE_HOME/stochgear/kernels`` (default ``~/.cache``); one that cannot
be written gives one :class:`KernelCacheWarning` and per-process compilation.
The total size is capped at ``$STOCHGEAR_CACHE_MAX_MB`` (default 2048):
after each write, the entries used longest ago are removed first.
"""

from __future__ import annotations

import os
import tempfile
import threading
import time
import warnings
import weakref
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import filelock
from numba.core.caching import CompileResultCacheImpl, FunctionCache, _CacheLocator

from .fingerprint import fingerprint

CACHE_DIR_ENV = "STOCHGEAR_CACHE_DIR"
CACHE_MAX_ENV = "STOCHGEAR_CACHE_MAX_MB"
DEFAULT_MAX_MB = 2048
HITS_SUFFIX = ".hits"  # one byte appended per load: the entry's hit count, safe under concurrent appends
SECONDS_SUFFIX = ".seconds"  # how long the entry took to compile (from the miss to the save), as text
WHAT_SUFFIX = ".what"  # what the entry is ("fixed-step rk4 kernel for 'helical gear'"), as text
LOCK_SUFFIX = ".lock"  # held by the process compiling the entry
#: how long a process waits for another one compiling the same entry before it compiles the entry itself
LOCK_WAIT_SECONDS = 900.0

#: this process: kernels loaded from disk, compiled and stored, and compiled without the cache, and the seconds
#: spent loading (``load_seconds``) and compiling the stored ones (``compile_seconds``; a kernel's time includes
#: that of the functions compiled for it)
STATS: Counter = Counter(hits=0, misses=0, uncacheable=0, load_seconds=0.0, compile_seconds=0.0, wait_seconds=0.0)


class KernelCacheWarning(UserWarning):
    """The kernel cache cannot be used (the directory is not writable); kernels compile per process."""


def cache_directory() -> Path | None:
    """The cache directory from the environment.

    Returns
    -------
    Path or None
        ``STOCHGEAR_CACHE_DIR``, else ``$XDG_CACHE_HOME/stochgear/kernels`` (``~/.cache`` without it);
        ``None`` when ``STOCHGEAR_CACHE_DIR=off``.
    """
    given = os.environ.get(CACHE_DIR_ENV)
    if given is not None:
        return None if given.strip().lower() == "off" else Path(given).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "stochgear" / "kernels"


def max_bytes() -> int:
    """The size cap of the cache.

    Returns
    -------
    int
        Bytes (``STOCHGEAR_CACHE_MAX_MB`` megabytes, default 2048).

    Raises
    ------
    ValueError
        When ``STOCHGEAR_CACHE_MAX_MB`` is not a number > 0.
    """
    text = os.environ.get(CACHE_MAX_ENV, str(DEFAULT_MAX_MB))
    try:
        mb = float(text)
    except ValueError:
        raise ValueError(f"{CACHE_MAX_ENV} must be a number of megabytes > 0; got {text!r}") from None
    if not mb > 0:
        raise ValueError(f"{CACHE_MAX_ENV} must be a number of megabytes > 0; got {text!r}")
    return int(mb * 2**20)


_checked: dict[Path, bool] = {}


def usable_directory() -> Path | None:
    """The cache directory if it can be written (checked once per process and path).

    Returns
    -------
    Path or None
    """
    directory = cache_directory()
    if directory is None:
        return None
    if directory not in _checked:
        try:
            directory.mkdir(parents=True, exist_ok=True)
            with tempfile.NamedTemporaryFile(dir=directory, prefix=".probe-"):
                pass
            _checked[directory] = True
        except OSError as err:
            _checked[directory] = False
            warnings.warn(
                f"the kernel cache directory {str(directory)!r} cannot be written ({err.strerror or err}); "
                f"kernels compile in every process (set {CACHE_DIR_ENV} to a writable folder)",
                KernelCacheWarning,
                stacklevel=3,
            )
    return directory if _checked[directory] else None


class _Locator(_CacheLocator):
    """Entries of one fingerprint in the cache directory; the index is stamped with the fingerprint."""

    def __init__(self, directory: Path, key: str):
        self._directory = str(directory)
        self._key = key

    def ensure_cache_path(self):
        """Create the cache folder (numba's locator interface)."""
        os.makedirs(self._directory, exist_ok=True)

    def get_cache_path(self):
        """The cache folder."""
        return self._directory

    def get_source_stamp(self):
        """The fingerprint: an entry is valid exactly when the composition's fingerprint is the same."""
        return self._key

    def get_disambiguator(self):
        """The fingerprint's first characters, which name the entry's files."""
        return self._key[:32]

    @classmethod
    def from_function(cls, py_func, py_file):
        """The locator registered for ``py_func`` by :func:`attach` (numba's locator interface)."""
        return _LOCATORS.get(py_func)


_LOCATORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class _Impl(CompileResultCacheImpl):
    _locator_classes = [_Locator]


class _FingerprintCache(FunctionCache):
    """numba's function cache with the fingerprint as index key; counts hits, prunes after a write."""

    _impl_class = _Impl

    def __init__(self, py_func, key: str, description: str | None = None):
        self._key = key
        self._description = description
        super().__init__(py_func)

    def _index_key(self, sig, codegen):
        return (sig, codegen.magic_tuple(), self._key)

    @property
    def index_path(self) -> Path:
        """The entry's index file."""
        return Path(self._cache_path) / f"{self._impl.filename_base}.nbi"

    def load_overload(self, sig, target_context):
        """Load the entry for ``sig`` (counted as a hit), or note the start of a compile."""
        t0 = time.perf_counter()
        result = super().load_overload(sig, target_context)
        if result is None:
            self._compile_started = time.perf_counter()  # numba compiles now, then calls save_overload
        else:
            STATS["load_seconds"] += time.perf_counter() - t0
            STATS["hits"] += 1
            try:
                with open(str(self.index_path)[:-4] + HITS_SUFFIX, "ab") as f:
                    f.write(b".")
                os.utime(self.index_path)  # last use, for the oldest-first pruning
            except OSError:
                pass
        return result

    def save_overload(self, sig, data):
        """Store a freshly compiled entry (counted as a miss, with its compile time), then prune to the cap."""
        STATS["misses"] += 1
        super().save_overload(sig, data)
        try:
            started = getattr(self, "_compile_started", None)
            if started is not None:
                seconds = time.perf_counter() - started
                STATS["compile_seconds"] += seconds
                Path(str(self.index_path)[:-4] + SECONDS_SUFFIX).write_text(f"{seconds:.3f}")
            if self._description:
                Path(str(self.index_path)[:-4] + WHAT_SUFFIX).write_text(self._description)
            prune(Path(self._cache_path), max_bytes())
        except OSError:
            pass
        except ValueError as err:  # a bad STOCHGEAR_CACHE_MAX_MB: the entry is kept, the cap is not applied
            warnings.warn(f"{err}; the cache is not pruned", KernelCacheWarning, stacklevel=2)


def attach(dispatcher, *parts, description: str | None = None):
    """Give a numba ``dispatcher`` the disk cache under the fingerprint of its function and ``parts``.

    Without a usable directory, or when the composition cannot be fingerprinted, the
    dispatcher is left as it is (compiled per process).

    Parameters
    ----------
    dispatcher : numba dispatcher
        A function compiled with ``njit``, not yet called.
    *parts : object
        What else its machine code depends on (see :func:`solvers.fingerprint.fingerprint`).
    description : str or None
        What the kernel is, stored beside the entry for ``stochgear cache info``.

    Returns
    -------
    numba dispatcher
        The same dispatcher.
    """
    directory = usable_directory()
    if directory is None:
        return dispatcher
    key = fingerprint(dispatcher, *parts)
    if key is None:
        STATS["uncacheable"] += 1
        return dispatcher
    _LOCATORS[dispatcher.py_func] = _Locator(directory, key)
    dispatcher._cache = cache = _FingerprintCache(dispatcher.py_func, key, description)
    compile_one_at_a_time(dispatcher, str(cache.index_path)[:-4] + LOCK_SUFFIX)
    return dispatcher


_compiling = threading.local()  # how deep this thread is in the compiles of attached dispatchers


def compile_one_at_a_time(dispatcher, lock_path: str) -> None:
    """Make the dispatcher's compiles take the file lock ``lock_path``, so that one process compiles the entry.

    A process that finds the lock held waits (at most :data:`LOCK_WAIT_SECONDS`, then compiles anyway) and then
    compiles, which loads the entry the other process stored. Only a thread's outermost compile waits: a compile
    nested in another (a kernel calling a cached function) never waits while numba's compiler lock is held, so
    two threads cannot wait on each other.

    Parameters
    ----------
    dispatcher : numba dispatcher
        Its ``compile`` (called by numba for each new signature, not on later calls) is wrapped.
    lock_path : str
        The entry's lock file.
    """
    compile_here = dispatcher.compile

    def compile(sig):  # numpydoc ignore=GL08
        depth = getattr(_compiling, "depth", 0)
        _compiling.depth = depth + 1
        try:
            if depth:
                return compile_here(sig)
            t0 = time.perf_counter()
            lock = filelock.FileLock(lock_path, timeout=LOCK_WAIT_SECONDS)
            try:
                lock.acquire()
            except (filelock.Timeout, OSError):  # held too long, or no lock file here: compile without it
                lock = None
            STATS["wait_seconds"] += time.perf_counter() - t0
            try:
                return compile_here(sig)
            finally:
                if lock is not None:
                    lock.release()
        finally:
            _compiling.depth = depth

    dispatcher.compile = compile


def is_stored(dispatcher) -> bool:
    """Whether the dispatcher has a disk entry for its composition (so a first call loads, not compiles).

    Parameters
    ----------
    dispatcher : numba dispatcher

    Returns
    -------
    bool
    """
    cache = getattr(dispatcher, "_cache", None)
    if not isinstance(cache, _FingerprintCache):
        return False
    return bool(cache._cache_file._load_index()) if cache.index_path.exists() else False


# --- the cache as a whole: entries, size, pruning ------------------------------------------------------------


@dataclass(frozen=True)
class Entry:
    """One cached kernel: its files (index, object code, counters), total size, last use, hits, compile time,
    and what it is (``None`` for entries stored without a description)."""

    name: str
    files: tuple
    size: int
    last_used: float
    hits: int
    compile_seconds: float | None = None
    description: str | None = None


def _entry_name(filename: str) -> str | None:
    for suffix in (".nbi", HITS_SUFFIX, SECONDS_SUFFIX, WHAT_SUFFIX):
        if filename.endswith(suffix):
            return filename[: -len(suffix)]
    if filename.endswith(".nbc"):  # NAME.<number>.nbc
        return filename[:-4].rsplit(".", 1)[0]
    return None


def entries(directory: Path | None = None) -> list[Entry]:
    """The entries of the cache directory, the most recently used first.

    Parameters
    ----------
    directory : Path or None
        Default: :func:`cache_directory`.

    Returns
    -------
    list of Entry
    """
    directory = cache_directory() if directory is None else Path(directory)
    if directory is None or not directory.is_dir():
        return []
    groups: dict[str, list[Path]] = {}
    for path in directory.iterdir():
        name = _entry_name(path.name)
        if name is not None and ".tmp." not in path.name:
            groups.setdefault(name, []).append(path)
    found = []
    for name, files in groups.items():
        try:
            stats = {f: f.stat() for f in files}
        except FileNotFoundError:  # removed meanwhile by another process
            continue
        index = [f for f in files if f.suffix == ".nbi"]
        hits = [stats[f].st_size for f in files if f.name.endswith(HITS_SUFFIX)]
        last = max(stats[f].st_mtime for f in (index or files))
        found.append(
            Entry(
                name,
                tuple(sorted(files)),
                sum(s.st_size for s in stats.values()),
                last,
                hits[0] if hits else 0,
                _read_seconds(files),
                _read_description(files),
            )
        )
    return sorted(found, key=lambda e: e.last_used, reverse=True)


def _read_seconds(files) -> float | None:
    for f in files:
        if f.name.endswith(SECONDS_SUFFIX):
            try:
                return float(f.read_text())
            except (OSError, ValueError):
                return None
    return None


def _read_description(files) -> str | None:
    for f in files:
        if f.name.endswith(WHAT_SUFFIX):
            try:
                return f.read_text()
            except OSError:
                return None
    return None


def typical_compile_seconds(function: str, directory: Path | None = None) -> float | None:
    """Median compile time of the stored entries of one function: what the first use of a new
    composition of it will take here.

    Parameters
    ----------
    function : str
        The function's part of the entry name, e.g. ``"engine._fixed_step_kernel.locals.run_chunk"``.
    directory : Path or None
        Default: :func:`cache_directory`.

    Returns
    -------
    float or None
        Seconds, or ``None`` when no entry has a recorded time.
    """
    times = [
        e.compile_seconds
        for e in entries(directory)
        if e.name.startswith(function + "-") and e.compile_seconds is not None
    ]
    return float(sorted(times)[len(times) // 2]) if times else None


def function_name(dispatcher) -> str:
    """The part of an entry's name that names the function: ``module.qualname`` as numba writes it.

    Parameters
    ----------
    dispatcher : numba dispatcher

    Returns
    -------
    str
    """
    py_func = dispatcher.py_func
    module = Path(py_func.__code__.co_filename).stem
    return f"{module}.{py_func.__qualname__}".replace("<", "").replace(">", "")


def prune(directory: Path, limit: int) -> list[Entry]:
    """Remove the entries used longest ago until the directory holds at most ``limit`` bytes.

    Parameters
    ----------
    directory : Path
    limit : int
        Bytes.

    Returns
    -------
    list of Entry
        The entries removed.
    """
    kept = entries(directory)
    total = sum(e.size for e in kept)
    removed = []
    while kept and total > limit:
        oldest = kept.pop()
        for f in oldest.files:
            try:
                f.unlink()
            except FileNotFoundError:
                pass
        total -= oldest.size
        removed.append(oldest)
    return removed


def clear(directory: Path | None = None) -> int:
    """Remove every entry (and stale temporary and lock files).

    Parameters
    ----------
    directory : Path or None
        Default: :func:`cache_directory`.

    Returns
    -------
    int
        The number of entries removed.
    """
    directory = cache_directory() if directory is None else Path(directory)
    found = entries(directory)
    for e in found:
        for f in e.files:
            try:
                f.unlink()
            except FileNotFoundError:
                pass
    if directory is not None and directory.is_dir():
        for path in [*directory.glob("*.tmp.*"), *directory.glob("*" + LOCK_SUFFIX)]:
            if time.time() - path.stat().st_mtime > 3600:  # an abandoned write or lock, not one in progress
                path.unlink(missing_ok=True)
    return len(found)
