"""How an analysis' result is laid out: the attributes every one carries (:meth:`stochgear.core.problem.Problem.attrs`),
read back without the gear's names."""

from __future__ import annotations


def case_dimension(ds) -> str:
    """The name of a result's cases' dimension: the swept parameter's (the gear's ``eps``), or ``case``.

    Parameters
    ----------
    ds : xarray.Dataset or xarray.DataArray
        An analysis' result (its ``case_dimension`` attribute; a result written before it existed: ``eps``
        where it has that dimension, else its first dimension that is not ``realisation``).

    Returns
    -------
    str
    """
    name = ds.attrs.get("case_dimension")
    if name is not None and name in ds.dims:
        return str(name)
    if "eps" in ds.dims:
        return "eps"
    var = ds["status"] if "status" in getattr(ds, "data_vars", {}) else ds
    cases = [str(d) for d in var.dims if d != "realisation"]
    if not cases:
        raise ValueError(f"the result has no case dimension (its dimensions are {tuple(ds.dims)})")
    return cases[0]


def period_name(ds) -> str:
    """What the figures call a result's forcing period: its ``period_name`` (the gear's "mesh period").

    Parameters
    ----------
    ds : xarray.Dataset or xarray.DataArray

    Returns
    -------
    str
    """
    return str(ds.attrs.get("period_name", "forcing period"))


def quantity_label(ds, name: str) -> str:
    """The axis label of a state quantity: ``"name (unit)"`` with the result's ``state_units`` (the gear's
    ``"x9 (dimensionless)"``), the name alone where the model gives none.

    Parameters
    ----------
    ds : xarray.Dataset or xarray.DataArray
    name : str

    Returns
    -------
    str
    """
    units = state_units(ds)
    return f"{name} ({units})" if units else str(name)


def time_label(ds) -> str:
    """The label of time: ``"t (dimensionless)"`` for a dimensionless model (the gear), else ``"t"``.

    Parameters
    ----------
    ds : xarray.Dataset or xarray.DataArray

    Returns
    -------
    str
    """
    return "t (dimensionless)" if state_units(ds) == "dimensionless" else "t"


def rate_unit(ds) -> str:
    """The unit of a rate (a Lyapunov exponent): ``"1 / dimensionless time"`` for a dimensionless model (the
    gear), else ``"1 / time"``.

    Parameters
    ----------
    ds : xarray.Dataset or xarray.DataArray

    Returns
    -------
    str
    """
    return "1 / dimensionless time" if state_units(ds) == "dimensionless" else "1 / time"


def state_units(ds) -> str:
    """The unit of a result's state: its ``state_units`` (a result written before it existed: the
    gear's ``"dimensionless"`` where ``eps`` is among its dimensions, else none, ``""``).

    Parameters
    ----------
    ds : xarray.Dataset or xarray.DataArray

    Returns
    -------
    str
    """
    if "state_units" in ds.attrs:
        return str(ds.attrs["state_units"])
    return "dimensionless" if "eps" in ds.dims else ""


def forcing_period(ds) -> float:
    """A result's forcing period ``T``: its ``forcing_period`` (a result written before it existed: its
    ``mesh_period`` or ``period``).

    Parameters
    ----------
    ds : xarray.Dataset or xarray.DataArray

    Returns
    -------
    float
    """
    for name in ("forcing_period", "mesh_period", "period"):
        if name in ds.attrs:
            return float(ds.attrs[name])
    raise ValueError("the result names no forcing period (attribute 'forcing_period'): is it a stochgear result?")
