"""The files of the kernel cache: each written framed (a format line, the SHA-256 of the content, then the
pickle) and read back checked, the trust checks of who may have written them, and their removal (renamed
aside when they cannot be removed)."""

from __future__ import annotations

import hashlib
import os
import pickle
import shutil
import stat
import uuid
from pathlib import Path

CACHE_TRUST_ENV = "STOCHGEAR_CACHE_TRUST"


TRUST_MODES = ("owner", "shared")


#: the start of every index and object-code file: the format, then the SHA-256 of the rest
MAGIC = b"stochgear-kernel-cache-1\n"


DIGEST_BYTES = 32


ASIDE_MARK = ".damaged-"  # a damaged file that could not be removed is renamed NAME.damaged-<id>


HITS_SUFFIX = ".hits"  # one byte appended per load: the entry's hit count, safe under concurrent appends


SECONDS_SUFFIX = ".seconds"  # how long the entry took to compile (from the miss to the save), as text


WHAT_SUFFIX = ".what"  # what the entry is ("fixed-step rk4 kernel for 'helical gear'"), as text


LOCK_SUFFIX = ".lock"  # held by the process compiling the entry


class DamagedEntry(Exception):
    """A cache file that cannot be used: what is wrong with it, in words."""


class UntrustedEntry(Exception):
    """A cache file that another user can write to: why, in words."""


def trust_mode() -> str:
    """Who may write to the cache folder and its entries, from ``STOCHGEAR_CACHE_TRUST``.

    Returns
    -------
    str
        ``"owner"`` (default: only this user) or ``"shared"`` (also the folder's group, and entries
        owned by other users).

    Raises
    ------
    ValueError
        When the variable holds another value.
    """
    mode = os.environ.get(CACHE_TRUST_ENV, "owner").strip().lower() or "owner"
    if mode not in TRUST_MODES:
        raise ValueError(f"{CACHE_TRUST_ENV} must be one of {', '.join(TRUST_MODES)}; got {mode!r}")
    return mode


def untrusted_reason(st: os.stat_result, mode: str | None = None) -> str | None:
    """Why a cache folder or file with status ``st`` must not be trusted, or ``None`` when it may be.

    Parameters
    ----------
    st : os.stat_result
        Of the folder or the file.
    mode : str or None
        :func:`trust_mode` (default: from the environment).

    Returns
    -------
    str or None
    """
    mode = trust_mode() if mode is None else mode
    sticky_dir = stat.S_ISDIR(st.st_mode) and st.st_mode & stat.S_ISVTX
    if st.st_mode & stat.S_IWOTH and not sticky_dir:
        return "every user can write to it"
    if mode == "shared":
        return None
    if st.st_uid != os.geteuid():
        return f"it is owned by another user (uid {st.st_uid})"
    if st.st_mode & stat.S_IWGRP and not sticky_dir:
        return "its group can write to it"
    return None


def frame(payload: bytes) -> bytes:
    """``payload`` as stored: :data:`MAGIC`, its SHA-256, then the payload.

    Parameters
    ----------
    payload : bytes

    Returns
    -------
    bytes
    """
    return MAGIC + hashlib.sha256(payload).digest() + payload


def unframe(raw: bytes) -> bytes:
    """The payload of a stored file, checked against its digest.

    Parameters
    ----------
    raw : bytes
        The file's content.

    Returns
    -------
    bytes

    Raises
    ------
    DamagedEntry
        When the file is empty, of another format or cut short, or its digest does not match.
    """
    if not raw:
        raise DamagedEntry("the file is empty")
    if not raw.startswith(MAGIC):
        raise DamagedEntry("the file is not in this cache's format (another stochgear version, or overwritten)")
    digest, payload = raw[len(MAGIC) : len(MAGIC) + DIGEST_BYTES], raw[len(MAGIC) + DIGEST_BYTES :]
    if hashlib.sha256(payload).digest() != digest:
        raise DamagedEntry("its digest does not match its content (cut short or changed)")
    return payload


def read_stored(path: str | Path) -> bytes:
    """The checked payload of one index or object-code file, opened only when no one else can write to it.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    bytes

    Raises
    ------
    FileNotFoundError
        When there is no such file.
    UntrustedEntry
        When another user can write to the file (:func:`untrusted_reason`).
    DamagedEntry
        When the file cannot be read, or is damaged (:func:`unframe`).
    """
    try:
        with open(path, "rb") as f:
            why = untrusted_reason(os.fstat(f.fileno()))  # of the file opened, not of a name swapped meanwhile
            if why is not None:
                raise UntrustedEntry(f"{Path(path).name}: {why}")
            raw = f.read()
    except (FileNotFoundError, UntrustedEntry):
        raise
    except IsADirectoryError:
        raise DamagedEntry("a folder stands where the file should be") from None
    except OSError as err:
        raise DamagedEntry(f"it cannot be read ({err.strerror or err})") from None
    return unframe(raw)


def unpickle(payload: bytes, what: str):
    """The object a checked payload holds.

    Parameters
    ----------
    payload : bytes
        An unframed payload.
    what : str
        What it is, for the error (``"index"``, ``"object code"``).

    Returns
    -------
    object

    Raises
    ------
    DamagedEntry
        When it does not unpickle.
    """
    try:
        return pickle.loads(payload)
    except Exception as err:  # whatever a damaged pickle raises
        raise DamagedEntry(f"its {what} does not unpickle ({type(err).__name__}: {err})") from None


def read_index(path: str | Path) -> tuple:
    """The checked content of one index file: ``(stamp, overloads)``, written by this numba.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    stamp : str
        The fingerprint the index was written for.
    overloads : dict
        numba's index key to object-code file name.

    Raises
    ------
    FileNotFoundError, UntrustedEntry, DamagedEntry
        As :func:`read_stored`; also ``DamagedEntry`` for a pickle that is not an index of this cache, or one
        written by another numba version.
    """
    record = unpickle(read_stored(path), "index")
    if not (isinstance(record, tuple) and len(record) == 3 and isinstance(record[2], dict)):
        raise DamagedEntry("its index is not an index of this cache")
    version, stamp, overloads = record
    if version != numba_version():
        raise DamagedEntry(f"it was written by numba {version}, not this numba {numba_version()}")
    return stamp, overloads


def remove_files(paths) -> list[Path]:
    """Remove files (or folders standing where a file should be); rename aside what cannot be removed.

    Parameters
    ----------
    paths : iterable of str or Path

    Returns
    -------
    list of Path
        The paths that could be neither removed nor renamed.
    """
    stuck = []
    for path in map(Path, paths):
        try:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            else:
                path.unlink(missing_ok=True)
        except OSError:
            try:
                path.rename(path.with_name(f"{path.name}{ASIDE_MARK}{uuid.uuid4().hex[:8]}"))
            except OSError:
                stuck.append(path)
    return stuck


def numba_version() -> str:
    """The numba version this process runs (entries written by another one are not loaded).

    Returns
    -------
    str
    """
    import numba

    return numba.__version__
