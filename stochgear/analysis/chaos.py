r"""The Gottwald-Melbourne 0-1 test for chaos: an indicator that needs no Jacobian.

For a scalar series ``phi(j)``, ``j = 1..N`` (here: Poincare samples of the
response), and a frequency ``c`` in ``(pi/5, 4 pi/5)``, the translation variables

    p_c(n) = sum_{j<=n} phi(j) cos(j c),    q_c(n) = sum_{j<=n} phi(j) sin(j c)

stay bounded for regular motion and behave like a Brownian motion for chaotic
motion. With the mean square displacement ``M_c(n)`` over ``n = 1..N/10`` and
its oscillatory part removed,

    D_c(n) = M_c(n) - (mean phi)^2 (1 - cos(n c)) / (1 - cos c),

``K_c = corr(n, D_c(n))`` and ``K = median over c of K_c``: K is near 0 for
periodic and quasi-periodic motion and near 1 for chaotic motion
(Gottwald & Melbourne, SIAM J. Appl. Dyn. Syst. 8, 2009, the correlation method).

The series is centred first (so the oscillatory term is zero); a series that does not vary (a period-1 orbit
sampled once per period) has ``K = 0``.
"""

from __future__ import annotations

import numpy as np

MIN_SAMPLES = 20  # the shortest series the test takes


def zero_one_test(series, *, n_c: int = 100, seed: int = 0, rtol: float = 1e-9) -> np.ndarray:
    """``K`` of the 0-1 test for each series.

    Parameters
    ----------
    series : array (..., N)
        Scalar series along the last axis, N >= 20 (a few hundred or more for a
        clear answer). Series with a NaN give NaN.
    n_c : int
        Random frequencies ``c`` in ``(pi/5, 4 pi/5)`` (fixed by ``seed``).
    seed : int
        Seed of the random frequencies.
    rtol : float
        A series whose spread is below ``rtol (1 + |mean|)`` is constant: ``K = 0``.

    Returns
    -------
    ndarray (...)
        ``K``, the median of ``K_c`` over the frequencies.
    """
    phi = np.asarray(series, dtype=float)
    if phi.ndim < 1 or phi.shape[-1] < MIN_SAMPLES:
        raise ValueError(f"series must have at least {MIN_SAMPLES} samples along its last axis; got shape {phi.shape}")
    if int(n_c) != n_c or n_c < 1:
        raise ValueError(f"n_c must be an integer >= 1; got {n_c!r}")
    lead = phi.shape[:-1]
    phi = phi.reshape(-1, phi.shape[-1])
    N = phi.shape[1]
    n_cut = max(2, N // 10)
    c = np.random.default_rng(seed).uniform(np.pi / 5, 4 * np.pi / 5, int(n_c))
    out = np.full(phi.shape[0], np.nan)
    j = np.arange(1, N + 1)
    n = np.arange(1, n_cut + 1)
    cos_jc = np.cos(np.outer(c, j))  # (n_c, N)
    sin_jc = np.sin(np.outer(c, j))
    for i, x in enumerate(phi):
        if not np.all(np.isfinite(x)):
            continue
        mean = x.mean()
        x = x - mean
        if np.ptp(x) <= rtol * (1 + abs(mean)):
            out[i] = 0.0
            continue
        p = np.cumsum(x * cos_jc, axis=1)
        q = np.cumsum(x * sin_jc, axis=1)
        M = np.empty((c.size, n_cut))
        m = N - n_cut  # the same number of terms for every n
        for k in n:
            M[:, k - 1] = np.mean((p[:, k : k + m] - p[:, :m]) ** 2 + (q[:, k : k + m] - q[:, :m]) ** 2, axis=1)
        # the centred series has mean 0, so D_c = M_c: the oscillatory term vanishes
        Kc = np.array([_corr(n, d) for d in M])
        out[i] = np.median(Kc)
    return out.reshape(lead)


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    sa, sb = a.std(), b.std()
    if sb == 0 or sa == 0:
        return 0.0
    return float(np.mean((a - a.mean()) * (b - b.mean())) / (sa * sb))
