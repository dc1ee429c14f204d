r"""Counter-based random numbers: Philox4x64-10, as ``numpy.random.Philox`` computes it.

Every number is a pure function of ``(seed, realisation, stream, draw number)``:
the block counter is ``(draw, realisation, stream, attempt)`` and the key
``(seed, SALT)``. So a realisation's noise does not depend on how many paths
run, how they are chunked, or on the thread count.

``philox_block(c0, c1, c2, c3, k0, k1)`` returns the four 64-bit words that
``numpy.random.Philox(counter=c - 1, key=k).random_raw(4)`` returns (numpy
increments its counter before each block); ``philox_lanes`` computes the same
for a batch of counters with the lanes innermost, so that the compiler
vectorises it.

Normals come from a 256-layer ziggurat (Marsaglia & Tsang) laid out on the
64-bit word as numpy's ``Generator.standard_normal`` lays it out: layer from
the low 8 bits, sign from bit 8, a 52-bit magnitude from bits 9-60. One word
gives one normal in about 98.8 % of cases; the rest take the wedge or tail test,
with their extra words from an auxiliary counter range (see ``_ziggurat_slow``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import float64, int64, njit, uint64

# the Philox4x64 round multipliers and Weyl key increments
M0, M1 = np.uint64(0xD2E7470EE14C6C93), np.uint64(0xCA5A826395121157)
W0, W1 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBB67AE8584CAA73B)
SALT = np.uint64(0x53544F4348474541)  # the second key word
# word arithmetic: 32-bit halves, bytes, the 52-bit mantissa, the shifts the draws use
MASK32, SHIFT32, ONE, BYTE = np.uint64(0xFFFFFFFF), np.uint64(32), np.uint64(1), np.uint64(0xFF)
MASK52, SHIFT8, SHIFT9, SHIFT11 = np.uint64(0x000FFFFFFFFFFFFF), np.uint64(8), np.uint64(9), np.uint64(11)
AUX_SHIFT = np.uint64(40)
TWO_POW_M53 = 1.0 / 9007199254740992.0

# stream ids (counter word 2), one per use of randomness
STREAM_CONSTANT, STREAM_CYCLE, STREAM_WIENER, STREAM_OU = 1, 2, 3, 4
#: the bits below this of a stream id name the use; the bits above, the noise's target (parameter row)
STREAM_TARGET_SHIFT = 8
#: the largest target key a stream id can carry
MAX_STREAM_TARGET = 2**40


def target_stream(stream: int, target: int) -> int:
    """The stream id of one use of randomness for one noise target: ``stream + (target << 8)``.

    Each noise of a run draws from the stream of its kind and its target (the
    perturbed parameter row), so that two noises never share draws and the
    draws of one do not change when another is added to the run. Target 0
    keeps the kind's own id (``target_stream(s, 0) == s``).

    Parameters
    ----------
    stream : int
        One of ``STREAM_CONSTANT``, ``STREAM_CYCLE``, ``STREAM_WIENER``, ``STREAM_OU`` (< 256).
    target : int
        The target's key, ``0 <= target < MAX_STREAM_TARGET``.

    Returns
    -------
    int
    """
    if not 0 < stream < 2**STREAM_TARGET_SHIFT:
        raise ValueError(f"stream must be in (0, {2**STREAM_TARGET_SHIFT}); got {stream}")
    if not 0 <= target < MAX_STREAM_TARGET:
        raise ValueError(f"target must be in [0, {MAX_STREAM_TARGET}); got {target}")
    return int(stream) + (int(target) << STREAM_TARGET_SHIFT)


@njit(inline="always")
def _mulhilo(a, b):
    """High and low 64-bit words of the 128-bit product ``a * b``."""
    a_lo = a & MASK32
    a_hi = a >> SHIFT32
    b_lo = b & MASK32
    b_hi = b >> SHIFT32
    p0 = a_lo * b_lo
    p1 = a_lo * b_hi
    p2 = a_hi * b_lo
    p3 = a_hi * b_hi
    mid = (p0 >> SHIFT32) + (p1 & MASK32) + (p2 & MASK32)
    hi = p3 + (p1 >> SHIFT32) + (p2 >> SHIFT32) + (mid >> SHIFT32)
    return hi, a * b


@njit(inline="always")
def philox_block(c0, c1, c2, c3, k0, k1):
    """Philox4x64 with 10 rounds: four uint64 words for counter ``(c0..c3)`` and key ``(k0, k1)``.

    Parameters
    ----------
    c0, c1, c2, c3 : int
        The counter words (read as uint64).
    k0, k1 : int
        The key words (read as uint64).

    Returns
    -------
    tuple of 4 uint64
    """
    c0 = uint64(c0)
    c1 = uint64(c1)
    c2 = uint64(c2)
    c3 = uint64(c3)
    k0 = uint64(k0)
    k1 = uint64(k1)
    for r in range(10):
        if r > 0:
            k0 = k0 + W0
            k1 = k1 + W1
        hi0, lo0 = _mulhilo(M0, c0)
        hi1, lo1 = _mulhilo(M1, c2)
        c0, c1, c2, c3 = hi1 ^ c1 ^ k0, lo1, hi0 ^ c3 ^ k1, lo0
    return c0, c1, c2, c3


@njit(inline="always")
def philox_lanes(C0, C1, C2, C3, m, k0, k1):
    """:func:`philox_block` in place on the counters ``(C0[j], C1[j], C2[j], C3[j])``, ``j < m``.

    Parameters
    ----------
    C0, C1, C2, C3 : ndarray of uint64 (>= m,)
        The counters of each lane; overwritten by the four output words.
    m : int
        Lanes in use.
    k0, k1 : int
        The key words, the same for every lane.
    """
    k0 = uint64(k0)
    k1 = uint64(k1)
    for _round in range(10):
        for j in range(m):
            c0 = C0[j]
            c1 = C1[j]
            c2 = C2[j]
            c3 = C3[j]
            hi0, lo0 = _mulhilo(M0, c0)
            hi1, lo1 = _mulhilo(M1, c2)
            C0[j] = hi1 ^ c1 ^ k0
            C1[j] = lo1
            C2[j] = hi0 ^ c3 ^ k1
            C3[j] = lo0
        k0 = k0 + W0
        k1 = k1 + W1


@njit(inline="always")
def uniform_open(word):
    """A uint64 word to a double in (0, 1]: ``((word >> 11) + 1) 2^-53``.

    Parameters
    ----------
    word : uint64

    Returns
    -------
    float
    """
    return ((word >> SHIFT11) + ONE) * TWO_POW_M53


def _ziggurat_tables(layers: int = 256, r: float = 3.6541528853610087963519472518, area: float = 0.0049286732339746519):
    """Layer edges of the normal ziggurat: ``x_0 = 0 < x_1 < ... < x_255 = r``, each layer of area ``area``.

    ``x_{i-1} = f^{-1}(f(x_i) + area / x_i)`` downwards from ``r`` (``f(x) = exp(-x^2/2)``); layer 0 is
    the base strip with the tail beyond ``r``, of width ``area / f(r)``. Returns
    ``ki`` (accept the magnitude ``m`` of layer ``i`` at once when ``m < ki[i]``: ``2^52 x_{i-1} / x_i``),
    ``wi`` (``x_i 2^-52``: the normal is ``m wi[i]``) and ``fi`` (``f(x_i)``).
    """
    x = np.zeros(layers)
    x[-1] = r
    for i in range(layers - 1, 1, -1):
        x[i - 1] = math.sqrt(-2.0 * math.log(math.exp(-0.5 * x[i] ** 2) + area / x[i]))
    f = np.exp(-0.5 * x * x)
    scale = 2.0**52
    ki = np.zeros(layers, np.uint64)
    ki[1:] = np.round(x[:-1] / x[1:] * scale).astype(np.uint64)
    ki[0] = np.uint64(round(r * f[-1] / area * scale))
    wi = x / scale
    wi[0] = area / f[-1] / scale
    return ki, wi, f


ZIG_R = 3.6541528853610087963519472518
ZIG_INV_R = 1.0 / ZIG_R
ZIG_KI, ZIG_WI, ZIG_FI = _ziggurat_tables(r=ZIG_R)


@njit(inline="always")
def _ziggurat_fast(w):
    """``(x, accepted)``: the ziggurat candidate of word ``w``, accepted when inside its layer's core."""
    idx = w & BYTE
    rabs = (w >> SHIFT9) & MASK52
    x = rabs * ZIG_WI[idx]
    if (w >> SHIFT8) & ONE:
        x = -x
    return x, rabs < ZIG_KI[idx]


@njit(inline="always")
def _aux_word(seed, realisation, stream, draw, base, n):
    """Word ``n`` of the auxiliary sequence: word ``n % 4`` of block ``(draw, realisation, stream, base + n // 4)``."""
    words = philox_block(draw, realisation, stream, base + uint64(n // 4), seed, SALT)
    return words[n % 4]


@njit
def _ziggurat_slow(w, seed, realisation, stream, draw, attempt, lane):
    """The normal of a word the fast test refused: the wedge or tail test, then fresh words.

    Uniforms and fresh words come in order from the auxiliary blocks
    ``(draw, realisation, stream, attempt + (lane + 1) 2^40 + k)``, ``k = 0, 1, ...``,
    so the result is still a pure function of the block and the lane.
    """
    base = uint64(attempt) + (uint64(lane + 1) << AUX_SHIFT)
    n = 0
    while True:
        idx = w & BYTE
        rabs = (w >> SHIFT9) & MASK52
        x = rabs * ZIG_WI[idx]
        if (w >> SHIFT8) & ONE:
            x = -x
        if rabs < ZIG_KI[idx]:
            return x
        if idx == 0:  # the tail beyond r, by Marsaglia's exponential method
            while True:
                xx = -ZIG_INV_R * math.log(uniform_open(_aux_word(seed, realisation, stream, draw, base, n)))
                yy = -math.log(uniform_open(_aux_word(seed, realisation, stream, draw, base, n + 1)))
                n += 2
                if yy + yy > xx * xx:
                    return -(ZIG_R + xx) if (rabs >> SHIFT8) & ONE else ZIG_R + xx
        u = 1.0 - uniform_open(_aux_word(seed, realisation, stream, draw, base, n))  # in [0, 1)
        n += 1
        if (ZIG_FI[idx - 1] - ZIG_FI[idx]) * u + ZIG_FI[idx] < math.exp(-0.5 * x * x):
            return x
        w = _aux_word(seed, realisation, stream, draw, base, n)
        n += 1


@njit(inline="always")
def _ziggurat_slow_of(w, seed, realisation, stream, draw, attempt, lane):
    """:func:`_ziggurat_slow` with its arguments in one type each (uint64 words, an int64 lane), so that it is
    compiled for one signature whatever integer types its callers hold."""
    return _ziggurat_slow(
        uint64(w), uint64(seed), uint64(realisation), uint64(stream), uint64(draw), uint64(attempt), int64(lane)
    )


@njit(inline="always")
def _ziggurat(w, seed, realisation, stream, draw, attempt, lane):
    x, ok = _ziggurat_fast(w)
    if ok:
        return x
    return _ziggurat_slow_of(w, seed, realisation, stream, draw, attempt, lane)


@njit(inline="always")
def normal_quad(seed, realisation, stream, draw, attempt):
    """Four standard normals from the block ``(draw, realisation, stream, attempt)``, one per word.

    Parameters
    ----------
    seed : int
        The run's seed (the first key word).
    realisation, stream, draw, attempt : int
        The counter: which realisation, which random factor, which draw of it, which
        resampling attempt (0 unless a caller redraws).

    Returns
    -------
    tuple of 4 float
        Ziggurat normals, each a pure function of the arguments and its word's index.
    """
    w0, w1, w2, w3 = philox_block(draw, realisation, stream, attempt, seed, SALT)
    return (
        _ziggurat(w0, seed, realisation, stream, draw, attempt, 0),
        _ziggurat(w1, seed, realisation, stream, draw, attempt, 1),
        _ziggurat(w2, seed, realisation, stream, draw, attempt, 2),
        _ziggurat(w3, seed, realisation, stream, draw, attempt, 3),
    )


@njit(inline="always")
def normal_quads(Z, C, seed, realisations, a, m, stream, draw):
    """``Z[0:4, j] = normal_quad(seed, realisations[a + j], stream, draw, 0)`` for ``j < m``, vectorised.

    The Philox rounds and the ziggurat's fast test run over all lanes; the rare refused
    words are redone one by one.

    Parameters
    ----------
    Z : ndarray (4, >= m)
        Output: the four normals of each lane.
    C : ndarray of uint64 (4, >= m)
        Scratch for the counters.
    seed : int
        The run's seed.
    realisations : ndarray of int64 (n,)
        Realisation numbers of the paths; lane ``j`` is path ``a + j``.
    a, m : int
        The first path and the number of lanes.
    stream, draw : int
        The random factor and the draw.
    """
    C0 = C[0]
    C1 = C[1]
    C2 = C[2]
    C3 = C[3]
    for j in range(m):
        C0[j] = uint64(draw)
        C1[j] = uint64(realisations[a + j])
        C2[j] = uint64(stream)
        C3[j] = uint64(0)
    philox_lanes(C0, C1, C2, C3, m, seed, SALT)
    refused = 0
    for i in range(4):
        Ci = C[i]
        Zi = Z[i]
        for j in range(m):
            w = Ci[j]
            idx = w & BYTE
            rabs = (w >> SHIFT9) & MASK52
            x = rabs * ZIG_WI[idx]
            Zi[j] = -x if (w >> SHIFT8) & ONE else x
            refused += rabs >= ZIG_KI[idx]
    if refused:
        for i in range(4):
            for j in range(m):
                w = C[i, j]
                if ((w >> SHIFT9) & MASK52) >= ZIG_KI[w & BYTE]:
                    Z[i, j] = _ziggurat_slow_of(w, seed, realisations[a + j], stream, draw, 0, i)


@njit(inline="always")
def truncated_normal(seed, realisation, stream, draw, truncate):
    """A standard normal conditioned on ``|z| <= truncate``, by resampling (not clipping).

    Candidates are the normals of the blocks ``attempt = 0, 1, ...`` in order;
    the first inside the band is returned. A pure function of its arguments
    (integers, read as uint64, and a float). The work is done by one compiled
    function of one signature, shared by every caller.

    Parameters
    ----------
    seed, realisation, stream, draw : int
        The block counter, as in :func:`normal_quad`.
    truncate : float
        The band's half-width in standard deviations (``inf``: no truncation).

    Returns
    -------
    float
    """
    return _truncated_normal(uint64(seed), uint64(realisation), uint64(stream), uint64(draw), float64(truncate))


@njit
def _truncated_normal(seed, realisation, stream, draw, truncate):
    attempt = 0
    while True:
        z0, z1, z2, z3 = normal_quad(seed, realisation, stream, draw, attempt)
        if abs(z0) <= truncate:
            return z0
        if abs(z1) <= truncate:
            return z1
        if abs(z2) <= truncate:
            return z2
        if abs(z3) <= truncate:
            return z3
        attempt += 1


def truncated_normals(seed, realisations, stream, draws, truncate) -> np.ndarray:
    """:func:`truncated_normal` for every draw and realisation.

    Parameters
    ----------
    seed, stream : int
        The run's seed and the random factor.
    realisations, draws : array_like of int (n,) and (k,)
        Any integer type (read as int64; all must be non-negative).
    truncate : float
        The band's half-width in standard deviations.

    Returns
    -------
    ndarray (k, n)
        ``out[i, r] = truncated_normal(seed, realisations[r], stream, draws[i], truncate)``.
    """
    return _truncated_normals(
        np.uint64(seed),
        np.asarray(realisations, np.int64),
        np.uint64(stream),
        np.asarray(draws, np.int64),
        float(truncate),
    )


@njit
def _truncated_normals(seed, realisations, stream, draws, truncate):
    out = np.empty((draws.shape[0], realisations.shape[0]))
    for a in range(draws.shape[0]):
        for b in range(realisations.shape[0]):
            out[a, b] = truncated_normal(seed, realisations[b], stream, draws[a], truncate)
    return out


def check_seed(seed) -> int:
    """The seed as an int in [0, 2^64).

    Parameters
    ----------
    seed : int

    Returns
    -------
    int
        The seed as a Python int.

    Raises
    ------
    ValueError
        For a bool, a non-integer or a value outside [0, 2^64), naming ``seed``.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2**64:
        raise ValueError(f"seed must be an integer in [0, 2**64); got {seed!r}")
    return int(seed)


@njit
def wiener_increments(seed, realisations, n_steps, dt, stream=STREAM_WIENER):
    """The Wiener increments the fixed-step kernel draws.

    Step ``n`` of realisation ``r`` uses normal ``n % 4`` of the block
    ``(1 + n // 4, r, stream, 0)``, times ``sqrt(dt)``.

    Parameters
    ----------
    seed : int
    realisations : ndarray of int64 (n_paths,)
    n_steps : int
    dt : float
        The step.
    stream : int
        ``target_stream(STREAM_WIENER, row)`` for white noise on parameter row ``row``.

    Returns
    -------
    ndarray (n_steps, n_paths)
    """
    out = np.empty((n_steps, realisations.shape[0]))
    sq = math.sqrt(dt)
    for b in range(realisations.shape[0]):
        for n0 in range(0, n_steps, 4):
            z = normal_quad(seed, realisations[b], stream, 1 + n0 // 4, 0)
            for i in range(min(4, n_steps - n0)):
                out[n0 + i, b] = sq * z[i]
    return out


@njit
def ou_path(seed, realisations, n_steps, dt, sigma, tau, stream=STREAM_OU):
    """The OU values the fixed-step kernel uses at the step times.

    ``eta_0 = sigma z`` (stationary start, normal 0 of block ``(0, r, stream, 0)``),
    ``eta_{n+1} = rho eta_n + sigma sqrt(1 - rho^2) z_n`` with ``rho = exp(-dt / tau)`` and
    ``z_n`` normal ``n % 4`` of block ``(1 + n // 4, r, stream, 0)``; ``stream`` is
    ``target_stream(STREAM_OU, row)`` for the OU parameter on row ``row``.

    Parameters
    ----------
    seed, realisations, n_steps, dt
        As :func:`wiener_increments` takes them.
    sigma, tau : float
        Stationary standard deviation and correlation time.
    stream : int
        ``target_stream(STREAM_OU, row)`` for the OU parameter on parameter row ``row``.

    Returns
    -------
    ndarray (n_steps + 1, n_paths)
    """
    out = np.empty((n_steps + 1, realisations.shape[0]))
    rho = math.exp(-dt / tau)
    kick = sigma * math.sqrt(1.0 - rho * rho)
    for b in range(realisations.shape[0]):
        out[0, b] = sigma * normal_quad(seed, realisations[b], stream, 0, 0)[0]
        for n0 in range(0, n_steps, 4):
            z = normal_quad(seed, realisations[b], stream, 1 + n0 // 4, 0)
            for i in range(min(4, n_steps - n0)):
                n = n0 + i
                out[n + 1, b] = rho * out[n, b] + kick * z[i]
    return out


def _cache_on_disk() -> None:
    """The functions called from Python (and the non-inlined ones the kernels call): compiled once per machine."""
    from . import kernel_cache

    for fn in (_ziggurat_slow, _truncated_normal, _truncated_normals, wiener_increments, ou_path):
        kernel_cache.attach(fn, description=f"random numbers: {fn.py_func.__name__}")


_cache_on_disk()
