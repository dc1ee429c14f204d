"""The manifest attribute stored with every result: inputs, method, versions."""

from __future__ import annotations

import json
import platform
from importlib import metadata

import numpy as np

_PACKAGES = ("stochgear", "numpy", "scipy", "numba", "xarray")


def package_versions() -> dict:
    """The Python version and the versions of stochgear and the libraries its results depend on.

    Returns
    -------
    dict of str to str
    """
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def make_manifest(kind: str, **inputs) -> str:
    """JSON text with the analysis ``kind``, every input given, and the package versions.

    Parameters
    ----------
    kind : str
        The analysis.
    **inputs
        Its inputs (arrays, numbers, strings, dataclasses, noise models).

    Returns
    -------
    str
    """
    return json.dumps({"analysis": kind, "inputs": _plain(inputs), "versions": package_versions()}, sort_keys=True)


def read_manifest(ds) -> dict:
    """The manifest of a result Dataset as a dict.

    Parameters
    ----------
    ds : xarray.Dataset

    Returns
    -------
    dict
    """
    return json.loads(ds.attrs["manifest"])
