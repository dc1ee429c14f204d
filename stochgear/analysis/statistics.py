r"""Moments, stationary densities and stochastic bifurcation indicators (system-independent).

**Moments.** From the engine's streamed power sums (:class:`solvers.Moments`)
of the shifted value ``d = y - c`` over ``N`` points, ``m_p = S_p / N``:

    mean = c + m_1,   mu_2 = m_2 - m_1^2,   mu_3 = m_3 - 3 m_1 m_2 + 2 m_1^3,
    mu_4 = m_4 - 4 m_1 m_3 + 6 m_1^2 m_2 - 3 m_1^4,
    variance = mu_2,  skewness = mu_3 / mu_2^{3/2},  kurtosis = mu_4 / mu_2^2  (3 for a normal law).

Time averages (one path) get **batch-means** intervals: the statistic of each
of the ``B`` batches, ``estimate +- t_{B-1} sd_batches / sqrt(B)``. Ensemble
averages (across realisations at one time) get **jackknife** intervals:
the bias-corrected delete-one estimate ``n theta - (n-1) mean(theta_(i))``
and ``+- t_{n-1} se_jack`` (for the variance this is the unbiased ``1/(n-1)`` form).

**Densities.** A :class:`solvers.Histogram`'s counts divided by the total count
and the bin width (the under- and overflow cells are reported, not
dropped); the kernel density is the binned Gaussian estimate (the
histogram convolved with a Gaussian of standard deviation ``bandwidth``).

**P-bifurcation** (a change in the number of modes). A mode is a local
maximum ``x_p`` of the kernel density ``f``; its *prominence* is the drop from
``f(x_p)`` to the highest col ``x_c`` that separates it from any higher
maximum (``scipy.signal.peak_prominences``). Rule: the mode counts when

    f(x_p) - f(x_c) > max(z sqrt(se(x_p)^2 + se(x_c)^2), floor * max f),

``se`` the standard error of ``f`` across realisations (``z = 3``,
``floor = 0.01`` by default; with one realisation only the floor applies).
The P-bifurcation points are the midpoints between consecutive parameter
values whose mode counts differ.

**D-bifurcation** (a sign change of the top Lyapunov exponent). Each
parameter value is *negative* when the interval of the mean exponent lies
below 0, *positive* when above, *undecided* otherwise; a D-bifurcation lies
between consecutive decided values of opposite sign, located where the
linear interpolation of the mean crosses 0.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy import ndimage, signal, stats

STATISTICS = ("mean", "variance", "skewness", "kurtosis")


def _central(m1, m2, m3, m4, shift):
    """``(mean, variance, skewness, kurtosis)`` from the raw moments ``m_p`` of ``y - shift``."""
    mu2 = m2 - m1 * m1
    mu3 = m3 - 3.0 * m1 * m2 + 2.0 * m1**3
    mu4 = m4 - 4.0 * m1 * m3 + 6.0 * m1 * m1 * m2 - 3.0 * m1**4
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.stack([shift + m1, mu2, mu3 / mu2**1.5, mu4 / (mu2 * mu2)])


def _t_half(confidence: float, dof: int) -> float:
    return float(stats.t.ppf(0.5 + confidence / 2.0, dof))


def moments_from_sums(sums: np.ndarray, counts: np.ndarray, shift: np.ndarray, confidence: float = 0.95) -> dict:
    """Time statistics of each path from the engine's batch power sums.

    Pooled over the batches; the intervals from the batch statistics (NaN for ``B < 2``).

    Parameters
    ----------
    sums : ndarray (B, nq, 6, n)
        As ``Solution.moments``: the shifted power sums 1-4, the minimum and the maximum per batch.
    counts : ndarray (B,)
        Points per batch.
    shift : ndarray (nq, n)
        The shift of each quantity and path.
    confidence : float
        Level of the intervals.

    Returns
    -------
    dict
        ``estimate``, ``stderr``, ``low``, ``high`` (4, nq, n) for :data:`STATISTICS`, and
        ``minimum``, ``maximum`` (nq, n).
    """
    sums = np.asarray(sums, dtype=float)
    counts = np.asarray(counts, dtype=float)
    B = sums.shape[0]
    total = sums[:, :, :4].sum(axis=0).transpose(1, 0, 2) / counts.sum()  # (4, nq, n)
    estimate = _central(*total, shift)
    batch = np.stack([_central(*(sums[b, :, :4] / counts[b]).transpose(1, 0, 2), shift) for b in range(B)])
    if B >= 2:
        stderr = batch.std(axis=0, ddof=1) / np.sqrt(B)
        half = _t_half(confidence, B - 1) * stderr
    else:
        stderr = half = np.full(estimate.shape, np.nan)
    return dict(
        estimate=estimate,
        stderr=stderr,
        low=estimate - half,
        high=estimate + half,
        minimum=sums[:, :, 4].min(axis=0),
        maximum=sums[:, :, 5].max(axis=0),
    )


def ensemble_moments(values: np.ndarray, axis: int = -1, confidence: float = 0.95) -> dict:
    """Statistics across realisations with jackknife intervals.

    Parameters
    ----------
    values : ndarray (..., n, ...)
        The realisations along ``axis`` (n >= 3).
    axis : int
    confidence : float
        Level of the intervals.

    Returns
    -------
    dict
        ``estimate`` (bias-corrected), ``stderr``, ``low``, ``high``, each (4, ...) for :data:`STATISTICS`.
    """
    v = np.moveaxis(np.asarray(values, dtype=float), axis, -1)
    n = v.shape[-1]
    if n < 3:
        raise ValueError(f"ensemble moments need at least 3 realisations; got {n}")
    c = v.mean(axis=-1, keepdims=True)
    d = v - c
    powers = np.stack([d, d * d, d**3, d**4])  # (4, ..., n)
    total = powers.sum(axis=-1)
    full = _central(*(total / n), c[..., 0])
    loo = _central(*((total[..., None] - powers) / (n - 1)), c)  # delete-one, (4, ..., n)
    loo_mean = loo.mean(axis=-1)
    estimate = n * full - (n - 1) * loo_mean
    stderr = np.sqrt((n - 1) / n * ((loo - loo_mean[..., None]) ** 2).sum(axis=-1))
    half = _t_half(confidence, n - 1) * stderr
    return dict(estimate=estimate, stderr=stderr, low=estimate - half, high=estimate + half)


def density_from_counts(counts: np.ndarray, edges: np.ndarray | tuple) -> tuple[np.ndarray, np.ndarray]:
    """Density on the bins and the fraction of points outside the range.

    Parameters
    ----------
    counts : ndarray (cells, ...) or (cells1, cells2, ...)
        With the under- and overflow cells of :class:`solvers.Histogram`.
    edges : ndarray or tuple of ndarray
        The bin edges, one array per axis.

    Returns
    -------
    density : ndarray (bins, ...) or (bins1, bins2, ...)
        Integrating to the inside fraction.
    outside : ndarray (...)
    """
    edges = [np.asarray(edges)] if np.ndim(edges[0]) == 0 else [np.asarray(e) for e in edges]
    counts = np.asarray(counts, dtype=float)
    nd = len(edges)
    total = counts.sum(axis=tuple(range(nd)))
    inner = counts[(slice(1, -1),) * nd]
    with np.errstate(divide="ignore", invalid="ignore"):
        area = np.prod([np.diff(e)[0] for e in edges])
        density = inner / (total * area)
        outside = 1.0 - inner.sum(axis=tuple(range(nd))) / total
    return density, outside


def silverman_bandwidth(density: np.ndarray, edges: np.ndarray, n_points, dimensions: int = 1) -> np.ndarray:
    """Silverman's rule ``0.9 min(sd, IQR / 1.34) n^(-1/(4 + d))`` from a binned 1-D density, at least one bin.

    For a joint density of ``d = dimensions`` axes, apply it to each marginal.

    Parameters
    ----------
    density : ndarray (bins, ...)
    edges : ndarray (bins + 1,)
    n_points : int or ndarray (...)
        Points the density was counted from.
    dimensions : int
        ``d``.

    Returns
    -------
    ndarray (...)
        The bandwidth, in data units.
    """
    edges = np.asarray(edges)
    width = edges[1] - edges[0]
    centres = 0.5 * (edges[1:] + edges[:-1])
    mass = density * width
    norm = mass.sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        mean = (mass * centres[:, None]).sum(axis=0) / norm if mass.ndim > 1 else (mass * centres).sum() / norm
        c = centres[:, None] if mass.ndim > 1 else centres
        sd = np.sqrt((mass * (c - mean) ** 2).sum(axis=0) / norm)
        cdf = np.cumsum(mass, axis=0) / norm
    q1 = edges[1:][np.argmax(cdf >= 0.25, axis=0)]
    q3 = edges[1:][np.argmax(cdf >= 0.75, axis=0)]
    spread = np.minimum(sd, (q3 - q1) / 1.34)
    spread = np.where(spread > 0, spread, sd)
    return np.maximum(0.9 * spread * np.asarray(n_points, dtype=float) ** (-1.0 / (4 + dimensions)), width)


def kernel_density(density: np.ndarray, widths, bandwidth) -> np.ndarray:
    """Binned Gaussian kernel density: ``density`` convolved with a Gaussian of standard deviation ``bandwidth``.

    Parameters
    ----------
    density : ndarray (bins, ...) or (bins1, bins2, ...)
    widths : float or sequence of float
        Bin width per axis.
    bandwidth : float or sequence of float
        One per axis, in data units.

    Returns
    -------
    ndarray, the shape of ``density``
    """
    widths = np.atleast_1d(np.asarray(widths, dtype=float))
    bw = np.atleast_1d(np.asarray(bandwidth, dtype=float))
    sigma = list(bw / widths) + [0.0] * (density.ndim - widths.size)
    return ndimage.gaussian_filter(
        np.nan_to_num(np.asarray(density, dtype=float)), sigma=sigma, mode="constant", truncate=4.0
    )


def count_modes(
    density: np.ndarray, stderr: np.ndarray | None = None, *, z: float = 3.0, floor: float = 0.01
) -> tuple[int, np.ndarray]:
    """Number of significant modes of a 1-D density and their bin indices (module rule).

    Parameters
    ----------
    density : ndarray (bins,)
    stderr : ndarray (bins,) or None
        Standard error of each bin across realisations (``None``: only the floor applies).
    z : float
        A mode's prominence must exceed ``z`` standard errors of the peak and its col together.
    floor : float
        ... and ``floor`` times the density's maximum.

    Returns
    -------
    count : int
    peaks : ndarray of int (count,)
    """
    f = np.asarray(density, dtype=float)
    if f.ndim != 1:
        raise ValueError(f"count_modes takes a 1-D density; got shape {f.shape}")
    if not np.any(f > 0):
        return 0, np.zeros(0, dtype=int)
    se = np.zeros_like(f) if stderr is None else np.nan_to_num(np.asarray(stderr, dtype=float))
    padded = np.concatenate([[0.0], f, [0.0]])  # a mode at the edge of the range still has two flanks
    peaks, _ = signal.find_peaks(padded, plateau_size=1)
    if peaks.size == 0:
        return 0, peaks
    prominence, left, right = signal.peak_prominences(padded, peaks)
    col = np.where(padded[left] >= padded[right], left, right)
    at_edge = (col == 0) | (col == f.size + 1)  # the col is the zero padding
    peaks, col = peaks - 1, np.clip(col - 1, 0, f.size - 1)
    se_col = np.where(at_edge, 0.0, se[col])
    threshold = np.maximum(z * np.sqrt(se[peaks] ** 2 + se_col**2), floor * f.max())
    keep = prominence > threshold
    return int(keep.sum()), peaks[keep]


def change_points(values: np.ndarray, param: np.ndarray) -> list[tuple[float, float, float, int, int]]:
    """Where an integer-valued indicator changes along a sorted parameter.

    Parameters
    ----------
    values : ndarray (m,)
    param : ndarray (m,)
        Sorted.

    Returns
    -------
    list of tuple
        ``(midpoint, left, right, value_left, value_right)`` for each consecutive pair that differs.
    """
    out = []
    for i in range(len(param) - 1):
        if values[i] != values[i + 1]:
            out.append(
                (
                    0.5 * (param[i] + param[i + 1]),
                    float(param[i]),
                    float(param[i + 1]),
                    int(values[i]),
                    int(values[i + 1]),
                )
            )
    return out


def lle_sign(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """-1 where the interval of the mean exponent lies below 0, +1 above, 0 undecided.

    Parameters
    ----------
    low, high : ndarray
        The interval's ends.

    Returns
    -------
    ndarray of int, their shape
    """
    low, high = np.asarray(low), np.asarray(high)
    return np.where(high < 0, -1, np.where(low > 0, 1, 0))


def d_bifurcations(mean: np.ndarray, low: np.ndarray, high: np.ndarray, param: np.ndarray) -> list[dict]:
    """Sign changes of the mean top exponent along a sorted parameter (module rule).

    Parameters
    ----------
    mean, low, high : ndarray (m,)
        The mean exponent and its interval.
    param : ndarray (m,)
        Sorted.

    Returns
    -------
    list of dict
        ``location`` (zero of the linear interpolation between the two decided values), ``left``,
        ``right`` (those values, the bracket), ``direction`` (+1: negative to positive).
    """
    sign = lle_sign(low, high)
    decided = np.flatnonzero(sign != 0)
    out = []
    for i, k in zip(decided[:-1], decided[1:]):
        if sign[i] != sign[k]:
            m0, m1 = mean[i], mean[k]
            loc = param[i] + (param[k] - param[i]) * m0 / (m0 - m1)
            out.append(dict(location=float(loc), left=float(param[i]), right=float(param[k]), direction=int(sign[k])))
    return out


def first_crossing(flags: np.ndarray, param: np.ndarray) -> np.ndarray:
    """First parameter value where ``flags`` is true; ``inf`` where never.

    Parameters
    ----------
    flags : ndarray of bool (m, ...)
    param : ndarray (m,)
        Sorted.

    Returns
    -------
    ndarray (...)
    """
    flags = np.asarray(flags, dtype=bool)
    idx = np.argmax(flags, axis=0)
    return np.where(flags.any(axis=0), np.asarray(param)[idx], np.inf)


def bootstrap_quantile(
    values: np.ndarray, quantile: float = 0.5, *, confidence: float = 0.95, n_resamples: int = 2000, seed: int = 0
) -> tuple[float, float, float]:
    """Sample quantile of ``values`` and its percentile-bootstrap interval over resampled realisations
    (``scipy.stats.bootstrap``).

    Parameters
    ----------
    values : ndarray (n,)
        ``inf`` allowed (not found).
    quantile : float
    confidence : float
    n_resamples : int
    seed : int

    Returns
    -------
    tuple of 3 float
        ``(quantile, low, high)``.
    """
    v = np.asarray(values, dtype=float)
    if v.size < 2 or np.all(v == v[0]):
        q = float(np.quantile(v, quantile, method="inverted_cdf"))
        return q, q, q

    def stat(a, axis):  # numpydoc ignore=GL08
        return np.quantile(a, quantile, axis=axis, method="inverted_cdf")

    res = stats.bootstrap(
        (v,),
        stat,
        method="percentile",
        n_resamples=n_resamples,
        confidence_level=confidence,
        random_state=np.random.default_rng(seed),
    )
    return float(stat(v, 0)), float(res.confidence_interval.low), float(res.confidence_interval.high)


def cluster_count(points: np.ndarray, tol: float) -> int:
    """Clusters of section points by single linkage at distance ``tol`` (in 1-D: the gaps wider than
    ``tol`` plus one). NaN points are ignored.

    Parameters
    ----------
    points : ndarray (N,) or (N, d)
    tol : float

    Returns
    -------
    int
    """
    from scipy.cluster.hierarchy import fclusterdata

    p = np.asarray(points, dtype=float)
    p = p[:, None] if p.ndim == 1 else p
    p = p[np.all(np.isfinite(p), axis=1)]
    if p.shape[0] == 0:
        return 0
    if p.shape[0] == 1:
        return 1
    return int(fclusterdata(p, t=tol, criterion="distance", method="single").max())


def cloud_spread(points: np.ndarray, reference: np.ndarray) -> float:
    """RMS distance from each point to the nearest reference point: how far a cloud lies from the
    deterministic set. NaN points are ignored.

    Parameters
    ----------
    points : ndarray (N,)
    reference : ndarray (M,)

    Returns
    -------
    float
    """
    p = np.asarray(points, dtype=float).ravel()
    r = np.sort(np.asarray(reference, dtype=float).ravel())
    p, r = p[np.isfinite(p)], r[np.isfinite(r)]
    if p.size == 0 or r.size == 0:
        return float("nan")
    i = np.clip(np.searchsorted(r, p), 1, r.size - 1) if r.size > 1 else np.zeros(p.size, dtype=int)
    d = np.abs(p - r[i]) if r.size == 1 else np.minimum(np.abs(p - r[i - 1]), np.abs(p - r[i]))
    return float(np.sqrt(np.mean(d * d)))


def binomial_interval(successes, trials, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Wilson score intervals of binomial proportions.

    Parameters
    ----------
    successes, trials : array_like of int (...)
        ``trials`` may be 0 (then NaN).
    confidence : float

    Returns
    -------
    low, high : ndarray (...)
    """
    k = np.asarray(successes, dtype=np.int64)
    n = np.asarray(trials, dtype=np.int64)
    low, high = np.full(k.shape, np.nan), np.full(k.shape, np.nan)
    for i in np.ndindex(k.shape):
        if n[i] > 0:
            ci = stats.binomtest(int(k[i]), int(n[i])).proportion_ci(confidence, method="wilson")
            low[i], high[i] = ci.low, ci.high
    return low, high


def exponential_rate(durations: np.ndarray, censored: np.ndarray, confidence: float = 0.95) -> dict:
    r"""The switching rate of exponentially distributed stays, from complete and censored ones.

    With ``d`` complete stays and exposure ``E`` (the summed durations, censored ones included), the
    maximum-likelihood rate is ``lambda = d / E`` and the mean stay ``1 / lambda``; the exact interval
    is ``chi2_{a/2}(2 d) / (2 E) <= lambda <= chi2_{1-a/2}(2 d + 2) / (2 E)`` (``a = 1 - confidence``).

    Parameters
    ----------
    durations : ndarray (n,)
    censored : ndarray of bool (n,)
    confidence : float

    Returns
    -------
    dict
        ``rate``, ``rate_low``, ``rate_high``, ``mean``, ``mean_low``, ``mean_high`` (floats; the mean's
        bounds are the rate's reversed, ``inf`` with no complete stay), ``events``, ``exposure``.
    """
    durations = np.asarray(durations, dtype=float)
    d = int(np.count_nonzero(~np.asarray(censored, dtype=bool)))
    exposure = float(durations.sum())
    alpha = 1.0 - confidence
    if exposure <= 0.0:
        nan = float("nan")
        return dict(
            rate=nan, rate_low=nan, rate_high=nan, mean=nan, mean_low=nan, mean_high=nan, events=d, exposure=0.0
        )
    rate = d / exposure
    low = stats.chi2.ppf(alpha / 2, 2 * d) / (2 * exposure) if d > 0 else 0.0
    high = stats.chi2.ppf(1 - alpha / 2, 2 * d + 2) / (2 * exposure)
    return dict(
        rate=rate,
        rate_low=float(low),
        rate_high=float(high),
        mean=1.0 / rate if rate > 0 else float("inf"),
        mean_low=float(1.0 / high),
        mean_high=float(1.0 / low) if low > 0 else float("inf"),
        events=d,
        exposure=exposure,
    )


def survival_curve(durations: np.ndarray, censored: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The Kaplan-Meier estimate of ``S(t) = P(stay > t)`` from complete and censored stays.

    Parameters
    ----------
    durations : ndarray (n,)
    censored : ndarray of bool (n,)
    times : ndarray (m,)
        Where to evaluate it.

    Returns
    -------
    ndarray (m,)
        NaN without any stay.
    """
    durations = np.asarray(durations, dtype=float)
    censored = np.asarray(censored, dtype=bool)
    if durations.size == 0:
        return np.full(np.shape(times), np.nan)
    if not censored.any():
        data = durations
    else:
        data = stats.CensoredData(uncensored=durations[~censored], right=durations[censored])
    return stats.ecdf(data).sf.evaluate(np.asarray(times, dtype=float))


def rice_rate(mean, variance, velocity_variance, levels) -> np.ndarray:
    r"""Rice's crossing rate of a level by a stationary Gaussian process.

    .. math:: \nu^+(a) = \frac{1}{2\pi}\sqrt{\frac{m_2}{m_0}}\,\exp\!\left(-\frac{(a - \mu)^2}{2 m_0}\right)

    with ``m0`` the variance of the process, ``m2`` that of its derivative and ``mu`` its mean; the rate of
    downward crossings is the same.

    Parameters
    ----------
    mean, variance, velocity_variance : array_like (...)
        ``mu``, ``m0 > 0`` and ``m2`` of each process.
    levels : array_like (n_levels,)
        The levels ``a``.

    Returns
    -------
    ndarray (..., n_levels)
        Crossings per unit time (NaN where ``m0`` is not positive).
    """
    mu, m0, m2 = (np.asarray(v, dtype=float)[..., None] for v in (mean, variance, velocity_variance))
    a = np.asarray(levels, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.sqrt(m2 / m0) / (2.0 * np.pi) * np.exp(-((a - mu) ** 2) / (2.0 * m0))
    return np.where(m0 > 0, rate, np.nan)


def rice_rate_from_joint(counts: np.ndarray, x_edges: np.ndarray, v_edges: np.ndarray, levels, direction="up"):
    r"""Rice's crossing rate from the joint density of a process and its derivative, whatever its law.

    .. math:: \nu^+(a) = \int_0^\infty v\, p(a, v)\, dv, \qquad \nu^-(a) = \int_{-\infty}^0 |v|\, p(a, v)\, dv

    with ``p`` the histogram density (piecewise constant in ``v``, so each bin adds
    ``p (max(v_hi, 0)^2 - max(v_lo, 0)^2) / 2``), read at ``a`` by linear interpolation between the ``x`` bin
    centres (the nearest bin's value within half a bin of the range's edges, zero beyond them).

    Parameters
    ----------
    counts : ndarray (..., bins_x + 2, bins_v + 2)
        Occupation counts with an under- and overflow cell on each axis (:class:`solvers.Histogram`); every cell
        counts in the total.
    x_edges, v_edges : ndarray (bins_x + 1,), (bins_v + 1,)
        The bin edges.
    levels : array_like (n_levels,)
    direction : {"up", "down"}

    Returns
    -------
    ndarray (..., n_levels)
        Crossings per unit time.
    """
    counts = np.asarray(counts, dtype=float)
    total = counts.sum(axis=(-2, -1))
    dx, dv = np.diff(x_edges), np.diff(v_edges)
    with np.errstate(divide="ignore", invalid="ignore"):
        density = counts[..., 1:-1, 1:-1] / (total[..., None, None] * dx[:, None] * dv[None, :])
    lo, hi = (v_edges[:-1], v_edges[1:]) if direction == "up" else (-v_edges[1:], -v_edges[:-1])
    weight = (np.maximum(hi, 0.0) ** 2 - np.maximum(lo, 0.0) ** 2) / 2.0  # the integral of |v| over each bin's side
    flux = (density * weight).sum(axis=-1)  # (..., bins_x): the rate density along x
    centres = (x_edges[:-1] + x_edges[1:]) / 2.0
    a = np.asarray(levels, dtype=float)
    inside = (a >= x_edges[0]) & (a <= x_edges[-1])
    rate = np.stack([np.interp(a, centres, f) for f in flux.reshape(-1, flux.shape[-1])])
    return np.where(inside, rate, 0.0).reshape(flux.shape[:-1] + a.shape)


def joint_samples_at(counts: np.ndarray, x_edges: np.ndarray, levels) -> np.ndarray:
    """The samples behind :func:`rice_rate_from_joint`'s reading at each level: the fewer of the two ``x`` bins
    (all ``v``) between whose centres it interpolates (the nearest bin's within half a bin of the range's edges;
    0 beyond them).

    With ``n`` samples a bin's density has a relative sampling error of about ``1 / sqrt(n)`` (for independent
    samples; more for correlated ones), and where the density changes within a bin (the turning points of an
    orbit, just beyond its amplitude) the interpolation reads the bulk's flux at a level the process barely
    reaches: the fewer count of the two bins tells both apart from a resolved reading.

    Parameters
    ----------
    counts : ndarray (..., bins_x + 2, bins_v + 2)
        As :func:`rice_rate_from_joint` takes them.
    x_edges : ndarray (bins_x + 1,)
    levels : array_like (n_levels,)

    Returns
    -------
    ndarray (..., n_levels)
        Samples (exact integers, as floats).
    """
    per_bin = np.asarray(counts, dtype=float)[..., 1:-1, :].sum(axis=-1)  # (..., bins_x)
    centres = (x_edges[:-1] + x_edges[1:]) / 2.0
    a = np.asarray(levels, dtype=float)
    inside = (a >= x_edges[0]) & (a <= x_edges[-1])
    right = np.clip(np.searchsorted(centres, a), 0, centres.size - 1)
    left = np.clip(right - 1, 0, centres.size - 1)
    left = np.where(a <= centres[0], right, left)
    fewer = np.minimum(per_bin[..., left], per_bin[..., right])
    return np.where(inside, fewer, 0.0)


def mean_interval(values: np.ndarray, axis: int, confidence: float = 0.95) -> tuple:
    """The mean of the finite values along ``axis`` and its t-interval ``mean -/+ t_{(1+c)/2, n-1} s / sqrt(n)``.

    Parameters
    ----------
    values : ndarray
        With the independent samples (realisations) along ``axis``; NaN entries (flagged paths) are left out.
    axis : int
    confidence : float

    Returns
    -------
    mean, low, high : ndarray
        ``values`` reduced over ``axis``; the interval NaN where fewer than two values are finite.
    """
    v = np.moveaxis(np.asarray(values, dtype=float), axis, -1)
    n = np.isfinite(v).sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN slices give NaN
        mean = np.nanmean(v, axis=-1)
        sd = np.nanstd(v, axis=-1, ddof=1)
        half = np.where(n >= 2, stats.t.ppf(0.5 + confidence / 2.0, np.maximum(n - 1, 1)) * sd / np.sqrt(n), np.nan)
    return mean, mean - half, mean + half


def padded_range(low: np.ndarray, high: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A histogram range around observed extremes: ``[low - pad, high + pad]``, ``pad`` the span plus a relative
    ``1e-6``; ``[-1, 1]`` sides where an extreme is not finite (a diverged pilot).

    Parameters
    ----------
    low, high : ndarray
        The extremes observed.

    Returns
    -------
    low, high : ndarray
        Of the same shape.
    """
    span = np.where(np.isfinite(high - low), high - low, 1.0)
    pad = span + 1e-6 * (1.0 + np.abs(np.nan_to_num(high + low)))
    return np.where(np.isfinite(low), low - pad, -1.0), np.where(np.isfinite(high), high + pad, 1.0)
