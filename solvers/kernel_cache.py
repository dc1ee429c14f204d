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

**A damaged entry is a miss.** Each index and object-code file is framed as
``MAGIC + SHA-256(payload) + payload``, and the data file is written before the
index that names it. An entry that cannot be read, is truncated, fails its
digest, does not unpickle, names a missing or foreign payload, or was written
by another numba or cache format, gives one :class:`KernelCacheWarning` naming
the entry and the fault; its files are removed (moved aside when they cannot
be), and the kernel compiles and is stored again. A fault in a side file
(hit count, compile time, description, lock) never costs the kernel. A save
that fails (a full disk) leaves no entry, warns, and the run goes on.

**Trust.** Loading an entry runs code, as importing a ``.pyc`` does. Entries
are therefore loaded only from a folder that no other user can write to (not
group- or world-writable unless sticky, owned by this user) and only when
the entry's own files are owned by this user and writable by no one else.
Otherwise the run warns once, with the fix, and compiles in memory.
``STOCHGEAR_CACHE_TRUST=shared`` accepts a folder and entries that the
group can write to and other users own (a team sharing one folder); a
world-writable file is refused in every mode.
"""

from __future__ import annotations

import contextlib
import glob
import os
import tempfile
import threading
import time
import uuid
import warnings
import weakref
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import filelock
from numba.core.caching import CompileResultCacheImpl, FunctionCache, IndexDataCacheFile, _CacheLocator
from numba.core.serialize import dumps

from .cache_files import (
    ASIDE_MARK,
    CACHE_TRUST_ENV,
    HITS_SUFFIX,
    LOCK_SUFFIX,
    SECONDS_SUFFIX,
    WHAT_SUFFIX,
    DamagedEntry,
    UntrustedEntry,
    frame,
    read_index,
    read_stored,
    remove_files,
    unpickle,
    untrusted_reason,
)
from .fingerprint import distinguish, fingerprint

CACHE_DIR_ENV = "STOCHGEAR_CACHE_DIR"


CACHE_MAX_ENV = "STOCHGEAR_CACHE_MAX_MB"


DEFAULT_MAX_MB = 2048


#: how long a process waits for another one compiling the same entry before it compiles the entry itself
LOCK_WAIT_SECONDS = 900.0


#: this process: kernels loaded from disk, compiled and stored, and compiled without the cache, and the seconds
#: spent loading (``load_seconds``) and compiling the stored ones (``compile_seconds``; a kernel's time includes
#: that of the functions compiled for it)
STATS: Counter = Counter(hits=0, misses=0, uncacheable=0, load_seconds=0.0, compile_seconds=0.0, wait_seconds=0.0)


class KernelCacheWarning(UserWarning):
    """The kernel cache cannot be used as it is: a folder that cannot be written or is not trusted, a
    damaged entry (removed and compiled again), or a save that failed. The run goes on."""


_warned: set = set()  # the trust warnings said in this process (said once each)


def _warn_once(key, message: str) -> None:
    if key not in _warned:
        _warned.add(key)
        warnings.warn(message, KernelCacheWarning, stacklevel=4)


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
            directory.mkdir(parents=True, exist_ok=True, mode=0o755)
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
        else:
            why = untrusted_reason(directory.stat())
            if why is not None:
                _checked[directory] = False
                warnings.warn(
                    f"the kernel cache directory {str(directory)!r} is not trusted ({why}; loading an entry runs "
                    f"its code); kernels compile in memory. Fix: chmod go-w {str(directory)!r} and own it, set "
                    f"{CACHE_DIR_ENV} to a folder of your own, or {CACHE_TRUST_ENV}=shared if everyone who can "
                    "write there is trusted",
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


class _CheckedCacheFile(IndexDataCacheFile):
    """numba's index and object-code files, each framed by :func:`frame` and read by :func:`read_stored`; the
    object code is written before the index that names it, and written files are readable by all and
    writable by this user only."""

    def _load_index(self):
        try:
            stamp, overloads = read_index(self._index_path)
        except FileNotFoundError:
            return {}
        return overloads if stamp == self._source_stamp else {}

    def _save_index(self, overloads):
        with self._open_for_write(self._index_path) as f:
            f.write(frame(dumps((self._version, self._source_stamp, overloads))))

    def load(self, key):
        """The object code stored for ``key``, or ``None`` when there is none.

        Parameters
        ----------
        key : tuple
            numba's index key.

        Returns
        -------
        object or None
        """
        name = self._load_index().get(key)
        if name is None:
            return None
        if not isinstance(name, str) or os.sep in name or not name.endswith(".nbc"):
            raise DamagedEntry(f"its index names {name!r}, not an object-code file of this entry")
        try:
            payload = read_stored(self._data_path(name))
        except FileNotFoundError:
            raise DamagedEntry(f"its index names {name}, which is missing") from None
        return unpickle(payload, "object code")

    def save(self, key, data):
        """Store ``data`` for ``key``: the object code first, then the index that names it.

        Parameters
        ----------
        key : tuple
            numba's index key.
        data : object
            The reduced compile result.
        """
        overloads = self._load_index()
        name = overloads.get(key)
        if name is None:
            taken = set(overloads.values())
            name = next(n for n in (self._data_name(i) for i in range(1, len(taken) + 2)) if n not in taken)
        with self._open_for_write(self._data_path(name)) as f:
            f.write(frame(self._dump(data)))
        self._save_index({**overloads, key: name})

    @contextlib.contextmanager
    def _open_for_write(self, filepath):
        tmp = f"{filepath}.tmp.{uuid.uuid4().hex[:16]}"
        try:
            with open(tmp, "wb") as f:
                yield f
                f.flush()
                os.fsync(f.fileno())  # on disk before the rename: a crash cannot leave the name on a short file
            os.chmod(tmp, 0o644)  # whatever the umask: an entry that its group can write would not be trusted
            os.replace(tmp, filepath)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise


class _FingerprintCache(FunctionCache):
    """numba's function cache with the fingerprint as index key; counts hits, prunes after a write; a damaged
    entry is removed and counts as a miss, an untrusted one is left alone and the kernel compiles in memory."""

    _impl_class = _Impl

    def __init__(self, py_func, key: str, description: str | None = None):
        self._key = key
        self._description = description
        self._in_memory = False  # set when the entry must not be loaded or written (untrusted, or stuck)
        super().__init__(py_func)
        self._cache_file = _CheckedCacheFile(self._cache_path, self._impl.filename_base, key)

    def _index_key(self, sig, codegen):
        return (sig, codegen.magic_tuple(), self._key)

    @property
    def index_path(self) -> Path:
        """The entry's index file."""
        return Path(self._cache_path) / f"{self._impl.filename_base}.nbi"

    def side_file(self, suffix: str) -> Path:
        """The entry's file with ``suffix`` (:data:`HITS_SUFFIX`, :data:`SECONDS_SUFFIX`, ...)."""
        return Path(str(self.index_path)[:-4] + suffix)

    def entry_files(self) -> list[Path]:
        """Every file of the entry but its lock."""
        base = self._impl.filename_base
        return [
            p
            for p in Path(self._cache_path).glob(glob.escape(base) + ".*")
            if _entry_name(p.name) == base and ".tmp." not in p.name
        ]

    def load_overload(self, sig, target_context):
        """Load the entry for ``sig`` (counted as a hit), or note the start of a compile (a miss, also when
        the entry is damaged: it is removed, with a warning)."""
        t0 = time.perf_counter()
        self._compile_started = t0  # numba compiles if nothing loads, then calls save_overload
        if self._in_memory:
            return None
        try:
            result = super().load_overload(sig, target_context)
        except UntrustedEntry as why:
            self._in_memory = True
            _warn_once(
                ("entry", self._cache_path),
                f"kernel cache entries in {self._cache_path!r} are not loaded when another user can write to "
                f"them ({why}); this kernel compiles in memory. Fix: remove the entry (stochgear cache verify "
                f"--fix), or set {CACHE_TRUST_ENV}=shared if everyone who can write there is trusted",
            )
            return None
        except Exception as err:  # DamagedEntry, or a payload that numba cannot rebuild
            self.discard(str(err) if isinstance(err, DamagedEntry) else f"{type(err).__name__}: {err}")
            return None
        if result is not None:
            STATS["load_seconds"] += time.perf_counter() - t0
            STATS["hits"] += 1
            self._count_hit()
        return result

    def _count_hit(self) -> None:
        """One more hit, and the last use for the pruning; a damaged side file is reset (the hit count to one)
        or removed (compile time, description), never a reason to recompile."""
        for suffix in (SECONDS_SUFFIX, WHAT_SUFFIX):
            path = self.side_file(suffix)
            if path.exists() and side_file_fault(suffix, path) is not None:
                remove_files([path])
        hits = self.side_file(HITS_SUFFIX)
        try:
            if hits.exists() and side_file_fault(HITS_SUFFIX, hits) is not None:
                remove_files([hits])
            with open(hits, "ab") as f:
                f.write(b".")
            os.utime(self.index_path)  # last use, for the oldest-first pruning
        except OSError:
            pass

    def discard(self, why: str) -> None:
        """Remove the entry's files after a fault, with one warning naming the entry and the fault.

        Parameters
        ----------
        why : str
        """
        stuck = remove_files(self.entry_files())
        if stuck:
            self._in_memory = True
        warnings.warn(
            f"kernel cache entry {self._impl.filename_base} in {self._cache_path!r} is damaged ({why}); "
            + (
                "it is removed and the kernel compiled again"
                if not stuck
                else f"it could not be removed ({', '.join(p.name for p in stuck)}): the kernel compiles in memory"
            ),
            KernelCacheWarning,
            stacklevel=2,
        )

    def save_overload(self, sig, data):
        """Store a freshly compiled entry (counted as a miss, with its compile time), then prune to the cap.

        A save that fails (a full disk, a damaged index that cannot be removed) warns and leaves no entry.
        """
        STATS["misses"] += 1
        if self._in_memory:
            return
        try:
            try:
                super().save_overload(sig, data)
            except DamagedEntry as why:  # an index damaged since the load: start the entry afresh
                self.discard(str(why))
                if self._in_memory:
                    return
                super().save_overload(sig, data)
        except (OSError, DamagedEntry, UntrustedEntry) as err:
            remove_files(self.entry_files())  # no half entry: an index without its object code is no entry
            reason = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
            _warn_once(
                ("save", self._cache_path, reason),
                f"the kernel could not be stored in {self._cache_path!r} ({reason}); it was compiled and the run "
                "goes on, and the next process compiles it again",
            )
            return
        started = getattr(self, "_compile_started", None)
        if started is not None:
            STATS["compile_seconds"] += time.perf_counter() - started
        try:
            if started is not None:
                self.side_file(SECONDS_SUFFIX).write_text(f"{time.perf_counter() - started:.3f}")
            if self._description:
                self.side_file(WHAT_SUFFIX).write_text(self._description)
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
    if not distinguish(dispatcher):
        STATS["uncacheable"] += 1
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
            lock = _acquire(lock_path)
            STATS["wait_seconds"] += time.perf_counter() - t0
            try:
                return compile_here(sig)
            finally:
                if lock is not None:
                    lock.release()
        finally:
            _compiling.depth = depth

    dispatcher.compile = compile


def _acquire(lock_path: str):
    """The entry's lock, held; ``None`` when it is held too long elsewhere or cannot be taken (then the compile
    goes on without it). A folder or other non-file standing at the lock's path is removed first."""
    for attempt in range(2):
        lock = filelock.FileLock(lock_path, timeout=LOCK_WAIT_SECONDS)
        try:
            lock.acquire()
            return lock
        except filelock.Timeout:
            return None
        except OSError as err:
            path = Path(lock_path)
            if attempt == 0 and path.exists() and not path.is_file() and not remove_files([path]):
                warnings.warn(
                    f"kernel cache lock {path.name} was not a file; it is removed",
                    KernelCacheWarning,
                    stacklevel=4,
                )
                continue
            _warn_once(
                ("lock", lock_path),
                f"kernel cache lock {path.name} cannot be taken ({err.strerror or err}); the kernel compiles "
                "without it",
            )
            return None
    return None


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
    try:
        return bool(cache._cache_file._load_index())
    except (DamagedEntry, UntrustedEntry):  # found, and handled, when the kernel is first called
        return False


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
        if name is not None and ".tmp." not in path.name and ASIDE_MARK not in path.name:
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
                return f.read_text(errors="replace")
            except OSError:
                return None
    return None


def typical_compile_seconds(function: str, directory: Path | None = None) -> float | None:
    """Median compile time of the stored entries of one function: what the first use of a new
    composition of it will take here.

    Parameters
    ----------
    function : str
        The function's part of the entry name, e.g. ``"kernels._fixed_step_kernel.locals.run_chunk"``.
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

    Parameters as :func:`is_stored`.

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
        remove_files(oldest.files)
        total -= oldest.size
        removed.append(oldest)
    return removed


def clear(directory: Path | None = None) -> int:
    """Remove every entry (and stale temporary and lock files).

    Parameters as :func:`entries`.

    Returns
    -------
    int
        The number of entries removed.
    """
    directory = cache_directory() if directory is None else Path(directory)
    found = entries(directory)
    for e in found:
        remove_files(e.files)
    if directory is not None and directory.is_dir():
        remove_files(directory.glob(f"*{ASIDE_MARK}*"))
        remove_files(directory.glob("system-check-*.ok"))  # systems checked (solvers.system_check): check again
        for path in [*directory.glob("*.tmp.*"), *directory.glob("*" + LOCK_SUFFIX)]:
            with contextlib.suppress(OSError):  # an abandoned write or lock, not one in progress
                if time.time() - path.stat().st_mtime > 3600:
                    remove_files([path])
    return len(found)


def side_file_fault(suffix: str, path: Path) -> str | None:
    """What is wrong with one side file of an entry (hits, compile seconds, description), or ``None``.

    Parameters
    ----------
    suffix : str
        The side file's suffix (:data:`HITS_SUFFIX`, ...).
    path : Path

    Returns
    -------
    str or None
    """
    if suffix not in (HITS_SUFFIX, SECONDS_SUFFIX, WHAT_SUFFIX):
        return None
    if not path.is_file():
        return "a folder stands where the file should be"
    try:
        raw = path.read_bytes()
    except OSError as err:
        return f"it cannot be read ({err.strerror or err})"
    if suffix == HITS_SUFFIX and raw.strip(b".") != b"":
        return "the hit count is not a count"
    if suffix == SECONDS_SUFFIX:
        try:
            float(raw.decode())
        except ValueError:
            return "the compile time is not a number"
    if suffix == WHAT_SUFFIX:
        try:
            raw.decode()
        except UnicodeDecodeError:
            return "the description is not text"
    return None
