"""Synthetic Datasets shaped as the analyses' results, in the regimes that stress a figure.

No kernel runs: the values are closed forms (a period-1 orbit as a sum of harmonics, the logistic
map's cascade as a bifurcation diagram, clouds from a seeded generator), so the figure tests take
seconds. Regimes: ``"period-1"`` (a section that is one point to 1e-16), ``"chaotic"`` (a cloud),
``"diverged"`` (every value NaN); ``realisations`` one or many; eps ranges single, narrow or wide.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

T = 17.95  # the gear's mesh period (dimensionless time)
STATES = ["x7", "x8", "x9", "x10"]
RESPONSE = "x9"


def _orbit(t: np.ndarray, regime: str, shift: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(x9, x10) on ``t``: a period-1 orbit near the gear's at eps = 0.2 (amplitude shifted by ``shift``),
    or an irregular one (its slow phase set by ``seed``)."""
    w = 2 * np.pi / T
    if regime == "chaotic":
        phase = w * t + 2.0 * np.sin(0.3819 * w * t + seed) + 1.3 * np.sin(0.1459 * w * t)
        x9 = 1.0 + 0.05 * np.sin(phase) + 0.02 * np.cos(2.3 * phase)
    else:
        x9 = 1.0112 + (0.0087 + shift) * np.cos(w * t) + 0.002 * np.cos(2 * w * t + 0.4)
    x10 = np.gradient(x9, t, edge_order=2)
    return x9, x10


def simulation(regime: str = "period-1", *, realisations: int = 1, eps: float = 0.2, periods: int = 30, steps=64):
    """A :func:`stochgear.simulate`-shaped result with ``lyapunov=True``.

    Parameters
    ----------
    regime : {"period-1", "chaotic", "diverged", "some-diverged"}
    realisations : int
    eps : float
    periods, steps : int
        Recorded mesh periods and samples per period.

    Returns
    -------
    xarray.Dataset
    """
    rng = np.random.default_rng(1)
    t = np.arange(periods * steps + 1) * T / steps
    x = np.zeros((1, realisations, t.size, len(STATES)))
    for r in range(realisations):
        shift = 0.0 if realisations == 1 else 0.0015 * (r - realisations / 2) / realisations
        x9, x10 = _orbit(t, "chaotic" if regime == "chaotic" else "period-1", shift, r)
        x[0, r, :, 2], x[0, r, :, 3] = x9, x10
        x[0, r, :, 0], x[0, r, :, 1] = 0.5 * x9, 0.5 * x10
    lle = np.full((1, realisations), 0.021 if regime == "chaotic" else -0.0100) + rng.normal(0, 1e-4, (1, realisations))
    if regime == "diverged":
        x[:] = np.nan
        lle[:] = np.nan
    elif regime == "some-diverged":
        x[0, 0, t.size // 2 :] = np.nan
        lle[0, 0] = np.nan
    section = x[:, :, ::steps]
    ds = xr.Dataset(
        {
            "x": (("eps", "realisation", "time", "state"), x),
            "section": (("eps", "realisation", "sample", "state"), section),
            "status": (("eps", "realisation"), np.where(np.isfinite(lle), 0, 2).astype(np.int8)),
            "lle": (("eps", "realisation"), lle),
            "lle_stderr": (("eps", "realisation"), np.full((1, realisations), 1e-4)),
            "lle_mean": (("eps",), np.nanmean(lle, axis=1) if np.isfinite(lle).any() else [np.nan]),
            "lle_ci_low": (("eps",), np.nanmin(lle, axis=1) if np.isfinite(lle).any() else [np.nan]),
            "lle_ci_high": (("eps",), np.nanmax(lle, axis=1) if np.isfinite(lle).any() else [np.nan]),
        },
        coords={"eps": [eps], "realisation": np.arange(realisations), "time": t, "state": STATES},
        attrs={"response": RESPONSE, "mesh_period": T},
    )
    return ds


def _logistic(r: np.ndarray, n: int) -> np.ndarray:
    """``n`` iterates of the logistic map after 500 of transient, for each ``r`` (r.shape + (n,))."""
    z = np.full(r.shape, 0.3)
    for _ in range(500):
        z = r * z * (1 - z)
    out = np.empty(r.shape + (n,))
    for k in range(n):
        z = r * z * (1 - z)
        out[..., k] = z
    return out


def diagram(eps, regime: str = "cascade", *, realisations: int = 1, samples: int = 60, lyapunov: bool = True):
    """A :func:`stochgear.bifurcation`-shaped result.

    Parameters
    ----------
    eps : array_like
        The cases (one, a narrow or a wide range).
    regime : {"cascade", "period-1", "diverged"}
        The logistic map's period doubling to chaos mapped onto the eps range, one period-1 point per
        eps, or NaN everywhere.
    realisations : int
    samples : int
    lyapunov : bool

    Returns
    -------
    xarray.Dataset
    """
    eps = np.atleast_1d(np.asarray(eps, dtype=float))
    rng = np.random.default_rng(2)
    span = np.ptp(eps) or 1.0
    base = 2.9 + 1.09 * (eps - eps.min()) / span
    r = base[:, None] + rng.normal(0, 0.004, (eps.size, realisations)) * (realisations > 1)
    if regime == "period-1":
        z = np.broadcast_to((0.6 + 0.01 * eps)[:, None, None], (eps.size, realisations, samples)).copy()
        z += rng.normal(0, 1e-16, z.shape)
    else:
        z = _logistic(np.clip(r, 0, 3.99), samples)
    x9 = 0.9 + 0.2 * z
    x10 = 0.01 * (z - 0.5)
    lle = np.mean(np.log(np.abs(r[..., None] * (1 - 2 * z)) + 1e-12), axis=-1)
    if regime == "diverged":
        x9[:], x10[:], lle[:] = np.nan, np.nan, np.nan
    section = np.zeros((eps.size, realisations, samples, len(STATES)))
    section[..., 2], section[..., 3] = x9, x10
    section[..., 0], section[..., 1] = 0.5 * x9, 0.5 * x10
    ds = xr.Dataset(
        {
            "poincare": (("eps", "realisation", "sample"), x9),
            "section": (("eps", "realisation", "sample", "state"), section),
            "maxima": (("eps", "realisation", "peak"), x9 + 0.01),
            "status": (("eps", "realisation"), np.where(np.isfinite(lle), 0, 2).astype(np.int8)),
        },
        coords={"eps": eps, "realisation": np.arange(realisations), "state": STATES},
        attrs={"response": RESPONSE, "mesh_period": T},
    )
    if lyapunov:
        finite = np.isfinite(lle).any(axis=1)
        mean = np.where(finite, np.nanmean(np.where(np.isfinite(lle), lle, 0), axis=1), np.nan)
        ds["lle"] = (("eps", "realisation"), lle)
        ds["lle_stderr"] = (("eps", "realisation"), np.full(lle.shape, 0.01))
        ds["lle_mean"] = (("eps",), mean)
        ds["lle_ci_low"] = (("eps",), mean - 0.05)
        ds["lle_ci_high"] = (("eps",), mean + 0.05)
    return ds


def statistics(eps, *, bimodal_from: float = 0.5, degenerate: bool = False):
    """A :func:`stochgear.stationary_statistics`-shaped result: densities one- then two-moded.

    Parameters
    ----------
    eps : array_like
    bimodal_from : float
        The eps from which the density has two modes.
    degenerate : bool
        Every density a spike of one bin (a response that does not move).

    Returns
    -------
    xarray.Dataset
    """
    eps = np.atleast_1d(np.asarray(eps, dtype=float))
    centre = np.linspace(0.95, 1.05, 120)
    density = np.empty((eps.size, centre.size))
    modes = np.empty(eps.size, dtype=int)
    for i, e in enumerate(eps):
        if degenerate:
            d = np.zeros(centre.size)
            d[60] = 1.0
            modes[i] = 1
        elif e >= bimodal_from:
            d = np.exp(-(((centre - 0.98) / 0.008) ** 2)) + np.exp(-(((centre - 1.02) / 0.008) ** 2))
            modes[i] = 2
        else:
            d = np.exp(-(((centre - 1.0) / 0.01) ** 2))
            modes[i] = 1
        density[i] = d / np.trapezoid(d, centre)
    jx, jy = np.linspace(0.95, 1.05, 30), np.linspace(-0.01, 0.01, 30)
    joint = np.exp(-(((jx[:, None] - 1.0) / 0.02) ** 2) - ((jy[None, :] / 0.004) ** 2))
    joint = np.broadcast_to(joint, (eps.size,) + joint.shape).copy()
    if degenerate:
        joint[:] = 0.0
        joint[:, 15, 15] = 1.0
    lle = np.where(eps >= bimodal_from + 0.1, 0.02, -0.02) * (1 + 0.1 * np.sin(7 * eps))
    return xr.Dataset(
        {
            "bin_centre": (("eps", "bin"), np.broadcast_to(centre, density.shape)),
            "density": (("eps", "bin"), density),
            "kde": (("eps", "bin"), density),
            "modes": (("eps",), modes),
            "joint_x": (("eps", "bin_x"), np.broadcast_to(jx, (eps.size, jx.size))),
            "joint_y": (("eps", "bin_y"), np.broadcast_to(jy, (eps.size, jy.size))),
            "joint_density": (("eps", "bin_x", "bin_y"), joint),
            "lle_mean": (("eps",), lle),
            "lle_ci_low": (("eps",), lle - 0.004),
            "lle_ci_high": (("eps",), lle + 0.004),
        },
        coords={"eps": eps},
        attrs={"density_quantity": RESPONSE, "response": RESPONSE},
    )


def spectrum(eps=(0.2,)):
    """A :func:`stochgear.analysis.readouts.psd`-shaped result: peaks at the mesh harmonics over a floor.

    Parameters
    ----------
    eps : sequence of float

    Returns
    -------
    xarray.DataArray
    """
    f = np.linspace(0, 1.0, 2049)
    fm = 1 / T
    p = 1e-12 + sum(10.0 ** (-2 - k) * np.exp(-(((f - k * fm) / 0.0008) ** 2)) for k in range(1, 8))
    return xr.DataArray(
        np.broadcast_to(p, (len(eps), f.size)).copy(),
        dims=("eps", "frequency"),
        coords={"eps": list(eps), "frequency": f},
        attrs={"mesh_frequency": fm, "coordinate": RESPONSE},
    )


def onset_curve(sigma, *, shift: float = 0.0, missing: bool = False):
    """A :func:`stochgear.paper.readings.onset_curve`-shaped result.

    Parameters
    ----------
    sigma : array_like
    shift : float
        Added to the critical eps (to tell readings apart).
    missing : bool
        No onset found at the largest sigma (NaN there).

    Returns
    -------
    xarray.Dataset
    """
    sigma = np.asarray(sigma, dtype=float)
    est = 0.6 - 1.5 * sigma + shift
    if missing:
        est[-1] = np.nan
    return xr.Dataset(
        {"critical_eps": ("sigma", est), "ci_low": ("sigma", est - 0.01), "ci_high": ("sigma", est + 0.015)},
        coords={"sigma": sigma},
    )


def tau_sweep(tau_periods=(0.1, 0.3, 1.0, 3.0, 10.0, 30.0)):
    """A :func:`stochgear.paper.readings.tau_sweep`-shaped result.

    Parameters
    ----------
    tau_periods : sequence of float

    Returns
    -------
    xarray.Dataset
    """
    tau = np.asarray(tau_periods, dtype=float)
    coloured = 0.6 - 0.02 * np.log10(tau + 1)
    white = 0.6 - 0.05 * np.log10(tau + 1)
    ds = xr.Dataset(coords={"tau_periods": tau}, attrs={"sigma": 0.04})
    for name, est in (("coloured", coloured), ("white", white)):
        ds[f"{name}_critical_eps"] = ("tau_periods", est)
        ds[f"{name}_ci_low"] = ("tau_periods", est - 0.01)
        ds[f"{name}_ci_high"] = ("tau_periods", est + 0.01)
    ds["constant_critical_eps"] = 0.58
    ds["deterministic_critical_eps"] = 0.6
    return ds


def continuation(eps_high: float = 1.0):
    """A :func:`stochgear.analysis.orbits.continuation`-shaped result: a period-1 branch that period-doubles at
    the middle of the range into a stable period-2 branch, with a fold near the start.

    Parameters
    ----------
    eps_high : float
        The end of the eps range.

    Returns
    -------
    xarray.Dataset
    """
    e1 = np.linspace(0.0, eps_high, 41)
    pd = 0.5 * eps_high
    y1 = 1.0 + 0.02 * e1
    e2 = np.linspace(pd, eps_high, 21)
    split = 0.05 * np.sqrt((e2 - pd) / eps_high)
    n = e1.size + e2.size
    section = np.full((n, 2, len(STATES)), np.nan)
    section[: e1.size, 0, 2] = y1
    section[e1.size :, 0, 2] = 1.0 + 0.02 * e2 + split
    section[e1.size :, 1, 2] = 1.0 + 0.02 * e2 - split
    kinds = ["fold", "period-doubling", "neimark-sacker"]
    where = [0.1 * eps_high, pd, 0.8 * eps_high]
    state = np.zeros((3, len(STATES)))
    state[:, 2] = 1.0 + 0.02 * np.asarray(where)
    return xr.Dataset(
        {
            "eps": ("point", np.r_[e1, e2]),
            "on_branch": ("point", np.r_[np.zeros(e1.size, int), np.ones(e2.size, int)]),
            "stable": ("point", np.r_[(e1 < pd).astype(np.int8), np.ones(e2.size, np.int8)]),
            "section": (("point", "sample", "state"), section),
            "branch_period": ("branch", [1, 2]),
            "bifurcation_kind": ("bifurcation", kinds),
            "bifurcation_eps": ("bifurcation", where),
            "bifurcation_state": (("bifurcation", "state"), state),
        },
        coords={"state": STATES},
        attrs={"response": RESPONSE, "parameter": "eps"},
    )


def basins(n: int = 40, *, attractors: int = 2, diverged_share: float = 0.1):
    """A :func:`stochgear.analysis.basin.basins`-shaped result: interleaved spiral basins with a diverged corner.

    Parameters
    ----------
    n : int
        Grid starts along each axis.
    attractors : int
    diverged_share : float
        The share of the grid (a corner) that diverged.

    Returns
    -------
    xarray.Dataset
    """
    x9 = np.linspace(0.98, 1.04, n)
    x10 = np.linspace(-0.006, 0.006, n)
    xx, yy = np.meshgrid((x9 - 1.01) / 0.03, x10 / 0.006)
    angle = np.arctan2(yy, xx) + 4 * np.hypot(xx, yy)
    basin = (np.floor(angle / (2 * np.pi) * attractors * 2) % attractors).astype(int)
    basin[: int(diverged_share * n), : int(diverged_share * n)] = -1
    fraction = np.array([(basin == a).mean() for a in range(attractors)])
    points = np.zeros((attractors, 1, len(STATES)))
    points[:, 0, 2] = 1.0 + 0.01 * np.arange(attractors)
    points[:, 0, 3] = 0.002 * np.arange(attractors)
    return xr.Dataset(
        {
            "basin": (("x10", "x9"), basin),
            "fraction": ("attractor", fraction),
            "fraction_ci_low": ("attractor", fraction - 0.02),
            "fraction_ci_high": ("attractor", fraction + 0.02),
            "diverged": float((basin == -1).mean()),
            "unsettled": 0.0,
            "kind": ("attractor", ["period-1"] * attractors),
            "attractor_points": (("attractor", "point", "state"), points),
        },
        coords={"x9": x9, "x10": x10, "attractor": np.arange(attractors), "state": STATES},
        attrs={"case_name": "eps", "case_value": 0.35, "x_coordinate": "x9", "y_coordinate": "x10"},
    )


def basin_fractions(eps):
    """A :func:`stochgear.analysis.basin.basin_fractions`-shaped result: a second attractor born, the first dying.

    Parameters
    ----------
    eps : array_like

    Returns
    -------
    xarray.Dataset
    """
    eps = np.atleast_1d(np.asarray(eps, dtype=float))
    lo, hi = np.quantile(eps, [0.25, 0.75]) if eps.size > 1 else (eps[0] - 1, eps[0] + 1)
    second = np.clip((eps - lo) / max(hi - lo, 1e-12), 0, 1)
    fraction = np.stack([1 - second, second], axis=1)
    return xr.Dataset(
        {
            "fraction": (("eps", "attractor"), fraction),
            "fraction_ci_low": (("eps", "attractor"), np.clip(fraction - 0.05, 0, 1)),
            "fraction_ci_high": (("eps", "attractor"), np.clip(fraction + 0.05, 0, 1)),
            "kind": ("attractor", ["period-1", "period-1"]),
        },
        coords={"eps": eps, "attractor": [0, 1]},
        attrs={"case_name": "eps", "samples": 64},
    )
