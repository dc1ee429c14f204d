"""``stochgear cache verify``: every entry of the kernel cache read as a load reads it (owner, format, digest,
index, numba version; the object code digested, not unpickled), its side files checked, orphans and files
moved aside reported; ``fix`` removes what is found."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .cache_files import (
    ASIDE_MARK,
    LOCK_SUFFIX,
    DamagedEntry,
    UntrustedEntry,
    read_index,
    read_stored,
    remove_files,
)
from .kernel_cache import cache_directory, entries, side_file_fault


@dataclass(frozen=True)
class Fault:
    """One damaged or untrusted file of the cache: its entry, the file's name, and what is wrong."""

    entry: str
    file: str
    what: str


def verify(directory: Path | None = None, fix: bool = False) -> list[Fault]:
    """Read every entry of the cache and report the files that a run would not use.

    Each index is read as a load reads it: its owner and permissions (:func:`~solvers.cache_files.untrusted_reason`),
    its format
    and digest (:func:`~solvers.cache_files.unframe`), its pickle and numba version; so are the owner, format and
    digest of each
    object-code file it names (not unpickled: no code runs). Side files are checked too: a hit count that is
    not a count, a compile time that is not a number, a description that is not text, a lock that is not a
    file; so are object-code files no index names (left by a failed save) and files moved aside earlier.

    Parameters
    ----------
    directory : Path or None
        Default: :func:`cache_directory`.
    fix : bool
        Remove what is reported: a damaged entry whole, a damaged side file alone.

    Returns
    -------
    list of Fault
    """
    directory = cache_directory() if directory is None else Path(directory)
    if directory is None or not directory.is_dir():
        return []
    faults: list[Fault] = []
    remove: list[Path] = []
    for e in entries(directory):
        by_suffix = {p.name[len(e.name) :]: p for p in e.files}
        whole = _verify_code(e.name, by_suffix, faults)
        if whole:
            remove.extend(e.files)
            continue
        for suffix, path in by_suffix.items():
            why = side_file_fault(suffix, path)
            if why is not None:
                faults.append(Fault(e.name, path.name, why))
                remove.append(path)
    for path in directory.glob(f"*{ASIDE_MARK}*"):
        faults.append(Fault(path.name.split(ASIDE_MARK)[0], path.name, "moved aside after an earlier fault"))
        remove.append(path)
    for path in directory.glob("*" + LOCK_SUFFIX):
        if not path.is_file():
            faults.append(Fault(path.name[: -len(LOCK_SUFFIX)], path.name, "the lock is not a file"))
            remove.append(path)
    if fix:
        remove_files(remove)
    return faults


def _verify_code(name: str, by_suffix: dict, faults: list) -> bool:
    """Check the index and object code of one entry; ``True`` when the entry is damaged as a whole."""
    index = by_suffix.get(".nbi")
    named: set = set()
    if index is None:
        if any(s.endswith(".nbc") for s in by_suffix):
            faults.append(Fault(name, name + ".nbi", "object code without an index (a save that did not finish)"))
            return True
        return False
    try:
        named = set(read_index(index)[1].values())
        for data in sorted(named):
            if not isinstance(data, str) or data[len(name) :] not in by_suffix:
                raise DamagedEntry(f"its index names {data!r}, which is missing")
            read_stored(by_suffix[data[len(name) :]])  # owner, format and digest; not unpickled: no code is run
    except (DamagedEntry, UntrustedEntry) as why:
        faults.append(Fault(name, index.name, str(why)))
        return True
    except FileNotFoundError:
        return False  # removed meanwhile by another process
    orphans = [s for s in by_suffix if s.endswith(".nbc") and name + s not in named]
    if orphans:
        faults.append(Fault(name, name + orphans[0], "object code no index names (a save that did not finish)"))
        return True
    return False
