r"""Rules read from the analyses' Datasets: P- and D-bifurcation points, complex responses and critical
eps, the spread and clusters of a diagram's section cloud, and the power spectral density.

These functions run nothing: they read the Datasets of :func:`stochgear.stationary_statistics`,
:func:`stochgear.lyapunov`, :func:`stochgear.bifurcation` and :func:`stochgear.simulate`, so that the
figures and the studies can use them without importing an analysis. The estimators are those of
:mod:`stochgear.analysis.statistics`.

Critical eps (:func:`critical_eps`): a realisation is *complex* at ``eps``
when, by the chosen criterion, ``lle - z lle_stderr > 0`` (``"lle"``), the
0-1 test gives ``K > k_min`` (``"zero_one"``), or both (``"both"``, the
default); its critical eps is the first eps of the grid where it is complex.
The ensemble value is a quantile (the median by default) of the
realisations' critical eps, with a percentile-bootstrap interval.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy import signal

from solvers.checks import check_int
from stochgear.analysis import statistics as st
from stochgear.core.results import case_dimension, forcing_period

CRITERIA = ("both", "lle", "zero_one")


def p_bifurcations(ds: xr.Dataset) -> list[tuple]:
    """P-bifurcation points of a :func:`~stochgear.analysis.indicators.stationary_statistics` Dataset: where ``modes``
    changes along
    its first dimension, ``(midpoint, left, right, modes_left, modes_right)``.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`~stochgear.analysis.indicators.stationary_statistics` result.

    Returns
    -------
    list of tuple
        ``(midpoint, left, right, modes_left, modes_right)`` where ``modes`` changes.
    """
    dim = ds.modes.dims[0]
    order = np.argsort(ds[dim].values)
    return st.change_points(ds.modes.values[order], ds[dim].values[order])


def d_bifurcations(ds: xr.Dataset) -> list[dict]:
    """D-bifurcation points (sign changes of ``lle_mean`` with its interval) along the first dimension.

    Parameters as :func:`p_bifurcations`.

    Returns
    -------
    list of dict
        As :func:`stochgear.analysis.statistics.d_bifurcations`.
    """
    if "lle_mean" not in ds:
        raise ValueError("the Dataset has no 'lle_mean': use lyapunov=True or stochgear.lyapunov()")
    dim = ds.lle_mean.dims[0]
    order = np.argsort(ds[dim].values)
    return st.d_bifurcations(
        ds.lle_mean.values[order], ds.lle_ci_low.values[order], ds.lle_ci_high.values[order], ds[dim].values[order]
    )


def complex_flags(ds: xr.Dataset, *, criterion: str = "both", z: float = 2.0, k_min: float = 0.5) -> xr.DataArray:
    """Per (eps, realisation): complex response by ``criterion`` (module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stochgear.lyapunov` result (``lle``, ``lle_stderr``, ``zero_one_K``).
    criterion : {"both", "lle", "zero_one"}
        Which test marks a path complex (module docstring).
    z : float
        Standard errors by which the exponent must exceed 0.
    k_min : float
        The 0-1 test's K above which the response counts as chaotic.

    Returns
    -------
    xarray.DataArray of bool (eps, realisation)
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}; got {criterion!r}")
    need = {"both": ("lle", "zero_one_K"), "lle": ("lle",), "zero_one": ("zero_one_K",)}[criterion]
    for var in need:
        if var not in ds:
            raise ValueError(f"criterion {criterion!r} needs {var!r} in the Dataset (stochgear.lyapunov output)")
    chaotic_lle = (ds.lle - z * ds.lle_stderr) > 0 if "lle" in need else True
    chaotic_k = ds.zero_one_K > k_min if "zero_one_K" in need else True
    return xr.DataArray(np.asarray(chaotic_lle & chaotic_k), dims=ds.lle.dims if "lle" in ds else ds.zero_one_K.dims)


def critical_eps(
    ds: xr.Dataset,
    *,
    criterion: str = "both",
    z: float = 2.0,
    k_min: float = 0.5,
    quantile: float = 0.5,
    confidence: float = 0.95,
    n_resamples: int = 2000,
    seed: int = 0,
) -> xr.Dataset:
    """First eps of complex response per realisation, and its ensemble quantile with a bootstrap interval.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`stochgear.lyapunov` result over eps (``lle``, ``lle_stderr``, ``zero_one_K``).
    criterion, z, k_min
        As :func:`complex_flags` takes them.
    quantile : float
        The ensemble quantile of the realisations' critical eps.
    confidence : float
        Level of the bootstrap interval.
    n_resamples : int
        Bootstrap resamples.
    seed : int
        Seed of the bootstrap.

    Returns
    -------
    xarray.Dataset
        ``critical`` (realisation; ``inf``: not complex anywhere on the grid), and scalars
        ``critical_eps``, ``ci_low``, ``ci_high``, ``found_fraction``.
    """
    case = case_dimension(ds)
    if not 0 < quantile < 1:
        raise ValueError(f"quantile must be in (0, 1); got {quantile}")
    flags = complex_flags(ds, criterion=criterion, z=z, k_min=k_min)
    order = np.argsort(ds[case].values)
    crit = st.first_crossing(flags.values[order], ds[case].values[order])  # (realisation,)
    est, low, high = st.bootstrap_quantile(crit, quantile, confidence=confidence, n_resamples=n_resamples, seed=seed)
    return xr.Dataset(
        {
            "critical": (("realisation",), crit, {"long_name": f"first {case} of complex response (inf: none)"}),
            "critical_eps": ((), est, {"long_name": f"quantile {quantile} of the realisations' critical {case}"}),
            "ci_low": ((), low, {"long_name": f"{confidence:.0%} percentile-bootstrap interval"}),
            "ci_high": ((), high, {"long_name": f"{confidence:.0%} percentile-bootstrap interval"}),
            "found_fraction": ((), float(np.isfinite(crit).mean()), {"long_name": "realisations complex somewhere"}),
        },
        coords={"realisation": ds.realisation.values},
        attrs={
            "criterion": criterion,
            "z": z,
            "k_min": k_min,
            "quantile": quantile,
            "confidence": confidence,
            "case_dimension": case,
        },
    )


def diagram_indicators(diagram: xr.Dataset, reference: xr.Dataset | None = None, *, tol: float = 0.01) -> xr.Dataset:
    """Spread and cluster count of the Poincare cloud per eps of a :func:`stochgear.bifurcation` Dataset.

    Parameters
    ----------
    diagram : xarray.Dataset
        A :func:`stochgear.bifurcation` result.
    reference : xarray.Dataset or None
        The deterministic diagram on the same eps grid.
    tol : float
        Cluster distance, as a fraction of each coordinate's range over the whole diagram.

    Returns
    -------
    xarray.Dataset
        ``spread`` (eps): RMS distance of the response samples (all realisations) to the nearest sample
        of the ``reference`` diagram at the same eps; ``clusters`` (eps, realisation): single-linkage
        clusters of the section points (response, velocity), each coordinate divided by its range, at
        distance ``tol``; and ``clusters_median`` (eps).
    """
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be > 0; got {tol}")
    case = case_dimension(diagram)
    pc = diagram.poincare.values  # (case, R, sample)
    names = [str(v) for v in diagram.state.values]
    i = names.index(diagram.attrs.get("response", names[0]))
    pts = diagram.section.values[..., i : i + 2]  # (eps, R, sample, 2)
    scale = np.nanmax(pts, axis=(0, 1, 2)) - np.nanmin(pts, axis=(0, 1, 2))
    pts = pts / np.where(scale > 0, scale, 1.0)
    clusters = np.array([[st.cluster_count(pts[e, r], tol) for r in range(pc.shape[1])] for e in range(pc.shape[0])])
    data = {
        "clusters": (
            (case, "realisation"),
            clusters,
            {"long_name": f"clusters of the section at distance {tol} of its range"},
        ),
        "clusters_median": ((case,), np.median(clusters, axis=1), {"long_name": "median cluster count"}),
    }
    if reference is not None:
        if case not in reference.dims or reference[case].size != diagram[case].size:
            raise ValueError(f"reference must be a diagram on the same {case} grid")
        if not np.allclose(reference[case].values, diagram[case].values):
            raise ValueError(f"reference must be a diagram on the same {case} grid")
        ref = reference.poincare.values
        data["spread"] = (
            (case,),
            np.array([st.cloud_spread(pc[e], ref[e]) for e in range(pc.shape[0])]),
            {"long_name": "RMS distance of the cloud to the reference diagram", "units": "1"},
        )
    return xr.Dataset(
        data,
        coords={case: diagram[case].values, "realisation": diagram.realisation.values},
        attrs={"tol": tol, "case_dimension": case},
    )


def psd(sim: xr.Dataset, *, coordinate: str | None = None, nperseg: int | None = None) -> xr.DataArray:
    """Welch power spectral density of a coordinate of :func:`stochgear.simulate` output, averaged over realisations.

    Parameters
    ----------
    sim : xarray.Dataset
        A :func:`stochgear.simulate` result.
    coordinate : str or None
        The state coordinate (default the response).
    nperseg : int or None
        Welch segment length (default: the record, at most 4096).

    Returns
    -------
    xarray.DataArray (case, frequency)
        Frequency in cycles per unit time, over the result's cases (the gear's ``eps``); the attribute
        ``forcing_frequency`` is ``1 / T`` (the gear's mesh frequency ``w / (2 pi)``; the harmonics are its
        multiples).
    """
    coordinate = sim.attrs.get("response", str(sim.state.values[0])) if coordinate is None else coordinate
    case = case_dimension(sim)
    x = sim.x.sel(state=coordinate).values  # (case, R, time)
    t = sim.time.values
    if t.size < 16:
        raise ValueError(f"psd needs at least 16 time points; got {t.size}")
    fs = 1.0 / (t[1] - t[0])
    nperseg = min(t.size, 4096) if nperseg is None else check_int(nperseg, "nperseg", 8)
    ok = np.all(np.isfinite(x), axis=-1)
    f, p = signal.welch(np.where(ok[..., None], x, 0.0), fs=fs, nperseg=nperseg, axis=-1)
    with np.errstate(invalid="ignore"):
        p = np.nansum(np.where(ok[..., None], p, np.nan), axis=1) / ok.sum(axis=1)[:, None]
    forcing = 1.0 / forcing_period(sim)
    return xr.DataArray(
        p,
        dims=(case, "frequency"),
        coords={case: sim[case].values, "frequency": ("frequency", f, {"long_name": "frequency", "units": "1 / time"})},
        attrs={
            "long_name": f"power spectral density of {coordinate} (Welch)",
            "forcing_frequency": forcing,
            "coordinate": coordinate,
            "case_dimension": case,
            **{key: sim.attrs[key] for key in ("period_name", "state_units") if key in sim.attrs},
        },
    )
