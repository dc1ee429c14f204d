"""An output folder whose files appear only when complete.

Each write goes to a hidden temporary file in the same folder, is flushed to
disk, and is renamed into place (``os.replace``, atomic on one file system),
so an interrupted run (Ctrl-C, a kill, a crash) leaves every finished output
intact and no half-written one.
"""

from __future__ import annotations

import os
from pathlib import Path


class OutputFolder:
    """Write NetCDF files, PNG figures and text into ``path``; ``written`` lists what is complete.

    Parameters
    ----------
    path : str or Path
        The folder (created when missing).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise ValueError(f"out must be a folder; {str(self.path)!r} is a file")
        self.path.mkdir(parents=True, exist_ok=True)
        self.written: list[Path] = []

    def _atomic(self, name: str, write) -> Path:
        final = self.path / name
        tmp = self.path / f".{name}.partial"
        try:
            write(tmp)
            _fsync(tmp)  # on disk before the rename, so a crash cannot leave the name on an empty file
            os.replace(tmp, final)
        finally:
            if tmp.exists():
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


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
