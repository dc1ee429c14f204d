r"""Lyapunov exponents from the engine's tangent logs, and their intervals.

The engine's tangent recorder (:class:`solvers.Tangent`) re-orthonormalises
``k`` tangent vectors every interval ``T`` (``V = QR``) and logs
``log R_ii``. Over ``n`` logged intervals the exponents are

    lambda_i = (1 / (n T)) sum_{m=1..n} log R_ii(m)

(units: 1 / dimensionless time). Standard errors come from batch means over
the logged intervals (per path); across realisations the mean has a
t-interval.
"""

from __future__ import annotations

import numpy as np
from scipy.special import stdtrit  # the t quantile (scipy.stats costs a second to import)

TANGENT_WARMUP = 100  # periods of tangent integration before the averaging starts
BATCHES = 10  # batch means for the per-path standard error
UNIT = "1 / dimensionless time"


def exponents_from_logs(logs: np.ndarray, interval: float, batches: int = BATCHES) -> dict:
    """Exponents, running estimates and batch-means standard errors from the recorded ``log R_ii``.

    Parameters
    ----------
    logs : ndarray (count, k, n)
        ``log R_ii`` per interval, vector and path.
    interval : float
        The renormalisation interval ``T``.
    batches : int
        Batch means for the standard error.

    Returns
    -------
    dict
        ``exponents`` (k, n); ``running`` (count, k, n): the estimate after each
        interval; ``stderr`` (k, n): the standard deviation of ``batches`` batch
        means over sqrt(batches) (NaN with fewer than 2 batches).
    """
    count = logs.shape[0]
    totals = np.cumsum(logs, axis=0)
    exponents = totals[-1] / (count * interval)
    running = totals / (interval * np.arange(1, count + 1))[:, None, None]
    B = min(int(batches), count)
    if B < 2:
        return dict(exponents=exponents, running=running, stderr=np.full(exponents.shape, np.nan))
    size = count // B
    means = _sum_in_order(logs[: B * size].reshape(B, size, *logs.shape[1:]), axis=1) / (size * interval)
    centred = means - _sum_in_order(means, axis=0) / B
    return dict(
        exponents=exponents, running=running, stderr=np.sqrt(_sum_in_order(centred**2, axis=0) / (B - 1)) / np.sqrt(B)
    )


def _sum_in_order(a: np.ndarray, axis: int) -> np.ndarray:
    """Sum along ``axis`` term after term: the same rounding whatever the other axes' sizes (numpy's
    ``sum`` adds pairwise along a contiguous axis, so one path alone would round differently)."""
    return np.take(np.cumsum(a, axis=axis), -1, axis=axis)


def confidence_interval(values: np.ndarray, axis: int, confidence: float = 0.95):
    """Mean and t-interval of ``values`` along ``axis``.

    Parameters
    ----------
    values : ndarray
        Values with the realisations along ``axis``.
    axis : int
        The realisation axis.
    confidence : float
        Level of the interval.

    Returns
    -------
    mean, low, high : ndarray
        ``values`` reduced over ``axis``; ``low``/``high`` are
        ``mean -/+ t_{(1+c)/2, R-1} s / sqrt(R)`` (NaN with one value).
    """
    v = np.moveaxis(np.asarray(values, dtype=float), axis, -1)
    R = v.shape[-1]
    mean = v.mean(axis=-1)
    if R < 2:
        nan = np.full(mean.shape, np.nan)
        return mean, nan, nan
    half = stdtrit(R - 1, 0.5 + confidence / 2) * v.std(axis=-1, ddof=1) / np.sqrt(R)
    return mean, mean - half, mean + half


def lle_variables(lle: np.ndarray, stderr: np.ndarray, dim: str, batches: int, confidence: float = 0.95) -> dict:
    """Dataset variables of the largest exponent.

    Parameters
    ----------
    lle, stderr : ndarray (n_cases, R)
        Per-path exponent and its batch-means standard error.
    dim : str
        Name of the case dimension.
    batches : int
        Batches of the batch-means standard error.
    confidence : float
        Level of the interval.

    Returns
    -------
    dict
        ``lle``, ``lle_stderr`` (dim, realisation) and ``lle_mean``, ``lle_ci_low``,
        ``lle_ci_high`` (dim): a t-interval across realisations, or with one
        realisation the batch-means interval of that path.
    """
    if lle.shape[1] >= 2:
        mean, low, high = confidence_interval(lle, axis=1, confidence=confidence)
    else:
        half = stdtrit(batches - 1, 0.5 + confidence / 2) * stderr[:, 0]
        mean, low, high = lle[:, 0], lle[:, 0] - half, lle[:, 0] + half
    return {
        "lle": ((dim, "realisation"), lle, {"long_name": "largest Lyapunov exponent", "units": UNIT}),
        "lle_stderr": (
            (dim, "realisation"),
            stderr,
            {"long_name": f"standard error of lle ({batches} batch means)", "units": UNIT},
        ),
        "lle_mean": ((dim,), mean, {"long_name": "lle mean over realisations", "units": UNIT}),
        "lle_ci_low": ((dim,), low, {"long_name": f"lower end of the {confidence:.0%} interval", "units": UNIT}),
        "lle_ci_high": ((dim,), high, {"long_name": f"upper end of the {confidence:.0%} interval", "units": UNIT}),
    }
