"""The sweep store on disk: ``index.json``, one NetCDF file per chunk and ``sweep.nc``; chunks checked on
resume, a damaged index rebuilt, per-chunk claims so that several runs can share a store."""

from __future__ import annotations

import contextlib
import json
import shutil
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import xarray as xr

from stochgear.core.manifest import digest
from stochgear.core.outputs import OutputFolder, partial_owner_is_gone

if TYPE_CHECKING:  # the sweep module imports this one
    from stochgear.runs.sweep import Chunk, SweepConfig


STORE_FORMAT = "stochgear-sweep/1"


STORE_FILES = {"index.json", "chunks", "sweep.nc"}  # what a store holds, besides hidden temporary and lock files


STORE_LOCK = ".store.lock"  # held while a run opens the store (checks or writes its index)


class StoreMismatch(ValueError):
    """The store holds chunks of a different sweep configuration."""


class StoreRepairWarning(UserWarning):
    """A damaged part of a sweep store was set aside: a chunk that is computed again, an index rebuilt."""


def chunk_fault(path: Path, config: SweepConfig) -> str | None:
    """What is wrong with one stored chunk file, or ``None`` when it is whole and of this sweep.

    The file is read completely: it must open, belong to ``config`` (its ``sweep_hash``), and its arrays must
    match the digest in its manifest (:func:`stochgear.core.manifest.digest`).

    Parameters
    ----------
    path : Path
        A chunk file.
    config : SweepConfig

    Returns
    -------
    str or None
    """
    try:
        with xr.open_dataset(path) as ds:
            ds.load()
            if ds.attrs.get("sweep_hash") != config.hash:
                return "it belongs to another sweep"
            stored = json.loads(ds.attrs["manifest"]).get("digest")
            if digest(ds) != stored:
                return "its arrays do not match the digest in its manifest"
    except Exception as err:  # whatever a damaged file raises (HDF errors, truncation, missing attributes)
        return f"it cannot be read ({type(err).__name__}: {err})"
    return None


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


class SweepStore:
    """The folder of one sweep: ``index.json``, ``chunks/<key>.nc``, ``sweep.nc``.

    Opening a folder that holds another configuration's index raises
    :class:`StoreMismatch`; a non-empty folder without an index is refused too. A damaged ``index.json``
    (not JSON, not an index, unreadable) is rebuilt from the configuration, with a
    :class:`StoreRepairWarning`, when every chunk that reads belongs to this sweep; when one belongs to
    another, :class:`StoreMismatch` names the file and what to do.

    Parameters
    ----------
    path : str or Path
        The folder (created when missing).
    config : SweepConfig
    """

    def __init__(self, path: str | Path, config: SweepConfig):
        import filelock

        self.path = Path(path)
        self.config = config
        self.folder = OutputFolder(self.path, "store")  # made and checked writable before the lock is taken in it
        self._claims: dict[str, object] = {}
        with filelock.FileLock(self.path / STORE_LOCK, thread_local=False):  # one run at a time opens the store
            self._open_index()
        for leftover in (self.path / "chunks").glob(".*.partial"):  # from a run of this host that was killed
            if partial_owner_is_gone(leftover):
                with contextlib.suppress(OSError):
                    leftover.unlink()

    def _open_index(self) -> None:
        config = self.config
        index_file = self.path / "index.json"
        visible = {p.name for p in self.path.iterdir() if not p.name.startswith(".")}
        fresh = not index_file.exists()
        if not fresh:
            index, why = _read_index(index_file)
            if index is None:
                self._rebuild_index(index_file, why)
                fresh = True
            elif index.get("hash") != config.hash:
                raise StoreMismatch(_mismatch_message(self.path, index, config))
        elif "chunks" in visible and visible <= STORE_FILES:
            self._rebuild_index(index_file, "it is missing")  # a store that lost its index, nothing else
        elif visible:
            raise ValueError(
                f"store must be a new or empty folder, or a sweep store (with index.json); "
                f"{str(self.path)!r} is neither"
            )
        self.chunk_folder = OutputFolder(self.path / "chunks", "store")
        if fresh:
            self.folder.text(
                "index.json",
                json.dumps(
                    {
                        "format": STORE_FORMAT,
                        "hash": config.hash,
                        "config": config.to_dict(),
                        "chunks": [c.key for c in config.chunks()],
                    },
                    indent=1,
                    sort_keys=True,
                ),
            )

    def _rebuild_index(self, index_file: Path, why: str) -> None:
        """Check that the store's readable chunks are this sweep's, then drop the damaged index."""
        foreign = []
        for path in sorted((self.path / "chunks").glob("*.nc")):
            try:
                with xr.open_dataset(path) as ds:
                    if ds.attrs.get("sweep_hash") != self.config.hash:
                        foreign.append(path.name)
            except Exception:  # a damaged chunk: computed again later, no evidence either way
                continue
        if foreign:
            raise StoreMismatch(
                f"{str(index_file)!r} is damaged ({why}) and cannot be rebuilt: the store's chunks "
                f"({', '.join(foreign[:3])}{', ...' if len(foreign) > 3 else ''}) belong to another sweep; use "
                f"another store folder, or delete {str(self.path)!r} to start again"
            )
        _remove(index_file)
        warnings.warn(
            f"{str(index_file)!r} is damaged ({why}); rebuilt from this sweep's configuration (its chunks "
            "that read are kept)",
            StoreRepairWarning,
            stacklevel=3,
        )

    def done(self) -> set[str]:
        """Keys of the chunks whose file is complete, of this sweep and matches its digest.

        A chunk file that fails :func:`chunk_fault` is removed, with one :class:`StoreRepairWarning` naming
        it, so that it is computed again.

        Returns
        -------
        set of str
        """
        return {path.stem for path in sorted((self.path / "chunks").glob("*.nc")) if self._whole(path)}

    def is_done(self, chunk: Chunk) -> bool:
        """Whether the chunk's file is there and whole (a damaged one is removed, as by :meth:`done`).

        Parameters
        ----------
        chunk : Chunk

        Returns
        -------
        bool
        """
        path = self.path / "chunks" / f"{chunk.key}.nc"
        return path.exists() and self._whole(path)

    def _whole(self, path: Path) -> bool:
        why = chunk_fault(path, self.config)
        if why is None:
            return True
        _remove(path)
        warnings.warn(
            f"chunk {str(path)!r} of the sweep store is damaged ({why}); it is computed again",
            StoreRepairWarning,
            stacklevel=3,
        )
        return False

    def claim(self, chunk: Chunk, wait: bool) -> bool:
        """Take the chunk's lock (``chunks/.KEY.lock``), so that no other run computes it meanwhile.

        Parameters
        ----------
        chunk : Chunk
        wait : bool
            Wait for a run that holds it (else return at once).

        Returns
        -------
        bool
            Whether this run now holds the chunk (released by :meth:`release`).
        """
        import filelock

        lock = filelock.FileLock(self.path / "chunks" / f".{chunk.key}.lock", thread_local=False)
        try:
            lock.acquire(timeout=-1 if wait else 0)
        except filelock.Timeout:
            return False
        self._claims[chunk.key] = lock
        return True

    def release(self, chunk: Chunk | None = None) -> None:
        """Release the lock of ``chunk`` (default: of every chunk this run holds).

        Parameters
        ----------
        chunk : Chunk or None
        """
        keys = list(self._claims) if chunk is None else [chunk.key]
        for key in keys:
            lock = self._claims.pop(key, None)
            if lock is not None:
                lock.release()

    def write_chunk(self, chunk: Chunk, ds: xr.Dataset) -> None:
        """Store the Dataset of ``chunk`` and mark it done (written whole or not at all).

        Parameters
        ----------
        chunk : Chunk
        ds : xarray.Dataset
        """
        self.chunk_folder.dataset(f"{chunk.key}.nc", ds)

    def read_chunk(self, chunk: Chunk) -> xr.Dataset:
        """The chunk's Dataset, opened lazily (dask arrays; read when used).

        Parameters
        ----------
        chunk : Chunk

        Returns
        -------
        xarray.Dataset

        Raises
        ------
        StoreMismatch
            When the file belongs to another sweep.
        """
        ds = xr.open_dataset(self.path / "chunks" / f"{chunk.key}.nc", chunks={})
        if ds.attrs.get("sweep_hash") != self.config.hash:
            raise StoreMismatch(f"{self.path}/chunks/{chunk.key}.nc belongs to another sweep")
        return ds


def _read_index(index_file: Path) -> tuple[dict | None, str]:
    """The store's index, or ``None`` and what is wrong with it."""
    try:
        index = json.loads(index_file.read_text())
    except IsADirectoryError:
        return None, "a folder stands where the file should be"
    except OSError as err:
        return None, f"it cannot be read ({err.strerror or err})"
    except ValueError as err:  # not JSON, not UTF-8
        return None, f"it is not JSON ({err})"
    if not isinstance(index, dict) or not isinstance(index.get("hash"), str):
        return None, "it is not a sweep index (no hash)"
    return index, ""


def _mismatch_message(path: Path, index: dict, config: SweepConfig) -> str:
    old, new = index.get("config", {}), config.to_dict()
    diff = [f"{k}: {old.get(k)!r} in the store, {new[k]!r} now" for k in sorted(new) if old.get(k) != new[k]]
    why = "; ".join(diff) if diff else "the stochgear version differs"
    return (
        f"store {str(path)!r} holds a different sweep ({why}); use another store folder, or delete "
        f"this one to start again"
    )
