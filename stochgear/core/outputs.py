"""An output folder whose files appear only when complete.

Each write goes to a hidden temporary file in the same folder, named after
this host and process (``.NAME.HOST-PID-ID.partial``, so runs sharing a folder
never touch each other's), is flushed to disk, and is renamed into place
(``os.replace``, atomic on one file system). So an interrupted run (Ctrl-C,
SIGTERM, a kill, a crash) leaves every finished output intact and no
half-written one.

Ctrl-C and SIGTERM that arrive during a write are held until the write is
over, then delivered: the file is complete and the run stops, without
re-entering the NetCDF library from a signal handler (which can deadlock on
its lock). A folder is checked writable, with a probe file, when it is opened,
before any work. A write that fails (a full disk, a read-only file system)
raises :class:`OutputWriteError` naming the file and the folder, and leaves no
partial file.
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import socket
import sys
import threading
import time
import uuid
from pathlib import Path

PARTIAL_SUFFIX = ".partial"


class OutputWriteError(OSError):
    """An output could not be written (no space left, a read-only file system, no permission); the outputs
    written before it are kept."""


def _why(err: OSError, folder: Path) -> str:
    if err.errno in (errno.ENOSPC, errno.EDQUOT):
        return f"no space left on {folder}"
    if err.errno == errno.EROFS:
        return f"{folder} is on a read-only file system"
    if err.errno in (errno.EACCES, errno.EPERM):
        return f"no permission to write in {folder}"
    return f"{err.strerror or err} ({folder})"


def _full(folder: Path) -> bool:
    """Whether the file system of ``folder`` has no room left (under two blocks, or 64 KiB)."""
    try:
        st = os.statvfs(folder)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < max(65536, 2 * st.f_frsize)


def writable_folder(path: str | Path, name: str = "out", create: bool = True) -> Path:
    """Check that files can be written in the folder ``path`` (a probe file, removed at once), creating it
    when ``create``; else probing the nearest folder above it that exists, where it will be made.

    Parameters
    ----------
    path : str or Path
    name : str
        The argument's name, for the error (``"out"``, ``"--out"``).
    create : bool
        Make the folder now (else nothing is left behind).

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        Naming ``name`` and what is wrong: a file where the folder should be, a parent that is a file, no
        permission, a read-only file system, no space.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{name} must be a folder; {str(path)!r} is a file")
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise ValueError(f"{name} {str(path)!r} cannot be made: a part of its path is a file") from None
    if create:
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise ValueError(f"{name} {str(path)!r} cannot be made: {_why(err, path)}") from None
        existing = path
    probe = existing / f".probe{_unique()}"
    try:
        with open(probe, "wb") as f:
            f.write(b"probe")
            f.flush()
            os.fsync(f.fileno())
    except OSError as err:
        raise ValueError(f"{name} {str(path)!r} cannot be written: {_why(err, existing)}") from None
    finally:
        with contextlib.suppress(OSError):
            probe.unlink()
    return path


def _host() -> str:
    return socket.gethostname().replace(".", "_")


def _unique() -> str:
    return f".{_host()}-{os.getpid()}-{uuid.uuid4().hex[:8]}"


def partial_owner_is_gone(path: Path) -> bool:
    """Whether a ``.partial`` file was left by a process of this host that no longer runs.

    Parameters
    ----------
    path : Path

    Returns
    -------
    bool
        ``False`` for another host's file, or a name that does not say (it may be in progress).
    """
    parts = path.name[: -len(PARTIAL_SUFFIX)].rsplit(".", 1)[-1].rsplit("-", 2)
    if len(parts) != 3 or parts[0] != _host() or not parts[1].isdigit():
        return False
    try:
        os.kill(int(parts[1]), 0)
    except ProcessLookupError:
        return True
    except OSError:
        return False
    return False


@contextlib.contextmanager
def signals_held(what: str):
    """Hold SIGINT and SIGTERM while the block runs, then deliver the first one received.

    Outside the main thread (where Python runs no signal handlers) the block runs as it is.

    Parameters
    ----------
    what : str
        What is being written, for the one line said when a signal is held.

    Yields
    ------
    None
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []

    def hold(signum, frame):  # numpydoc ignore=GL08
        if not received:
            print(
                f"\nstochgear: {signal.Signals(signum).name} received; finishing the write of {what} first",
                file=sys.stderr,
            )
        received.append(signum)

    previous = {s: signal.signal(s, hold) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if received:
            os.kill(os.getpid(), received[0])  # to the handler that was there before (KeyboardInterrupt)


class OutputFolder:
    """Write NetCDF files, PNG figures and text into ``path``; ``written`` lists what is complete.

    Parameters
    ----------
    path : str or Path
        The folder (created when missing, and checked writable: :func:`writable_folder`).
    name : str
        What the folder is called in an error (the argument that gave it).
    """

    def __init__(self, path: str | Path, name: str = "out"):
        self.path = writable_folder(path, name)
        self.written: list[Path] = []

    def _atomic(self, name: str, write) -> Path:
        final = self.path / name
        tmp = self.path / f".{name}{_unique()}{PARTIAL_SUFFIX}"
        with signals_held(str(final)):
            try:
                try:
                    write(tmp)
                except RuntimeError as err:  # the netCDF library's "HDF error" when the disk fills as it closes
                    if not _full(self.path):
                        raise
                    raise OSError(errno.ENOSPC, f"{os.strerror(errno.ENOSPC)} ({err})") from err
                _fsync(tmp)  # on disk before the rename, so a crash cannot leave the name on an empty file
                os.replace(tmp, final)
            except OSError as err:
                kept = ", ".join(p.name for p in self.written)
                raise OutputWriteError(
                    err.errno,
                    f"{name} was not written: {_why(err, self.path)}"
                    + (f"; the outputs written before are kept ({kept})" if kept else ""),
                ) from err
            finally:
                with contextlib.suppress(OSError):
                    tmp.unlink()
        self.written.append(final)
        return final

    def dataset(self, name: str, ds) -> Path:
        """``ds.to_netcdf`` into ``name`` (``.nc``), written whole or not at all.

        Parameters
        ----------
        name : str
        ds : xarray.Dataset

        Returns
        -------
        Path
        """
        return self._atomic(name, lambda p: ds.to_netcdf(p, format="NETCDF4"))

    def figure(self, name: str, fig, dpi: int = 130) -> Path:
        """``fig.savefig`` into ``name`` (``.png``); the figure is closed afterwards.

        Parameters
        ----------
        name : str
        fig : matplotlib.figure.Figure
        dpi : int

        Returns
        -------
        Path
        """
        import matplotlib.pyplot as plt

        try:
            return self._atomic(name, lambda p: fig.savefig(p, dpi=dpi, format="png"))
        finally:
            plt.close(fig)

    def text(self, name: str, text: str) -> Path:
        """Write ``text`` to the file ``name`` atomically.

        Parameters
        ----------
        name : str
        text : str

        Returns
        -------
        Path
        """
        return self._atomic(name, lambda p: p.write_text(text))


def run_study(study, out: str | Path, config, log=print):
    """Run a study into the folder ``out`` as its experiment script does: print its report and the wall time.

    Parameters
    ----------
    study : callable
        ``study(folder, config)``, returning a result with a ``report`` (str): the studies of
        :mod:`stochgear.paper`.
    out : str or Path
        The output folder (an :class:`OutputFolder`, checked before the study starts).
    config : object
        The study's configuration.
    log : callable
        Receives the report and the wall-time line.

    Returns
    -------
    object
        The study's result.
    """
    t0 = time.perf_counter()
    result = study(OutputFolder(out), config)
    log(result.report)
    log(f"\nwall time {time.perf_counter() - t0:.1f} s")
    return result


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
