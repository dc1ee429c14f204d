"""The manifest attribute stored with every result: the analysis, its inputs, the package versions, the
platform and a digest of the outputs (:func:`~stochgear.core.manifest.digest`), so that a result can be run again and
compared
(:mod:`stochgear.runs.regression`)."""

from __future__ import annotations

import hashlib
import json
import platform
import sys
from importlib import metadata

import numpy as np

_PACKAGES = ("stochgear", "numpy", "scipy", "numba", "llvmlite", "xarray")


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
    record = {"analysis": kind, "inputs": _plain(inputs), "versions": package_versions(), "platform": platform_info()}
    return json.dumps(record, sort_keys=True)


def import_path(obj) -> str | None:
    """``"module:name"`` of a module-level object (a user's :class:`solvers.System`), found among the modules
    imported, or ``None`` when none holds it under a name (it was built inside a function, or in a script
    run as ``__main__``, which another process cannot import).

    Parameters
    ----------
    obj : object

    Returns
    -------
    str or None
    """
    first = getattr(getattr(obj, "drift", None), "__module__", None)  # a system's functions' module, most likely
    modules = list(sys.modules.items())
    modules.sort(key=lambda item: item[0] != first)
    for module_name, module in modules:
        if module is None or module_name == "__main__":
            continue
        for name, value in list(getattr(module, "__dict__", {}).items()):
            if value is obj and not name.startswith("_"):
                return f"{module_name}:{name}"
    return None


def platform_info() -> dict:
    """The machine a result was computed on: the operating system, the CPU architecture and its name.

    Returns
    -------
    dict of str to str
    """
    return {"system": platform.platform(), "machine": platform.machine(), "processor": platform.processor()}


def _canonical(values: np.ndarray) -> tuple[str, bytes]:
    """A dtype tag and the bytes of ``values`` in a form that survives a NetCDF or Zarr round trip: booleans
    and integers as int64 (a file may keep a boolean as a small integer), floats as float64 with every NaN
    the same, strings as UTF-8, C order."""
    a = np.asarray(values)
    if a.dtype.kind in "biu":
        return "int", np.ascontiguousarray(a, dtype=np.int64).tobytes()
    if a.dtype.kind == "f":
        f = np.ascontiguousarray(a, dtype=np.float64)
        return "float", np.where(np.isnan(f), np.nan, f).tobytes()
    if a.dtype.kind in "USO":
        return "str", "\x00".join(str(v) for v in a.ravel()).encode()
    raise ValueError(f"cannot digest an array of dtype {a.dtype}")


def digest(ds) -> str:
    """SHA-256 of a result's stored arrays (data variables and coordinates), canonicalised.

    Each array enters with its name, dimensions, shape and canonical dtype (:func:`_canonical`: the
    representation a NetCDF or Zarr round trip keeps), in name order; attributes do not enter. Two runs
    with the same inputs give the same digest on the same platform and package versions (the runs are
    bitwise reproducible); across platforms, CPUs or numba and LLVM versions the last bits can differ
    (fused multiply-add, vector widths, library maths), and so can the digest.

    Parameters
    ----------
    ds : xarray.Dataset

    Returns
    -------
    str
        Hexadecimal.
    """
    h = hashlib.sha256()
    for name in sorted(map(str, list(ds.data_vars) + list(ds.coords))):
        var = ds[name]
        kind, data = _canonical(var.values)
        h.update(json.dumps([name, list(map(str, var.dims)), list(var.shape), kind]).encode())
        h.update(data)
    return h.hexdigest()


def stamp(ds):
    """``ds`` with the digest of its arrays added to its manifest (the last step of every analysis).

    Parameters
    ----------
    ds : xarray.Dataset
        With a ``manifest`` attribute.

    Returns
    -------
    xarray.Dataset
        The same object.
    """
    record = json.loads(ds.attrs["manifest"])
    record["digest"] = digest(ds)
    record["manifest_digest"] = manifest_digest(record)
    ds.attrs["manifest"] = json.dumps(record, sort_keys=True)
    return ds


def manifest_digest(record: dict) -> str:
    """SHA-256 of a manifest's own content: the analysis, its inputs, the versions, the platform and the
    digest of the arrays (every key but ``manifest_digest``), so that a changed input is caught as surely as a
    changed array.

    Parameters
    ----------
    record : dict
        A manifest.

    Returns
    -------
    str
        Hexadecimal.
    """
    body = {k: v for k, v in record.items() if k != "manifest_digest"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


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
