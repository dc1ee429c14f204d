r"""Counter-based random numbers: Philox4x64-10, as ``numpy.random.Philox`` computes it.

Every number is a pure function of ``(seed, realisation, stream, draw number)``:
the block counter is ``(draw, realisation, stream, attempt)`` and the key
``(seed, SALT)``. So a realisation's noise does not depend on how many paths
run, how they are chunked, or on the thread count.

``philox_block(c0, c1, c2, c3, k0, k1)`` returns the four 64-bit words that
``numpy.random.Philox(counter=c - 1, key=k).random_raw(4)`` returns (numpy
increments its counter before each block).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64

M0 = np.uint64(0xD2E7470EE14C6C93)
M1 = np.uint64(0xCA5A826395121157)
W0 = np.uint64(0x9E3779B97F4A7C15)
W1 = np.uint64(0xBB67AE8584CAA73B)
MASK32 = np.uint64(0xFFFFFFFF)
SHIFT32 = np.uint64(32)
SHIFT11 = np.uint64(11)
ONE = np.uint64(1)
SALT = np.uint64(0x53544F4348474541)  # the second key word
TWO_POW_M53 = 1.0 / 9007199254740992.0

# stream ids (counter word 2), one per use of randomness
STREAM_CONSTANT, STREAM_CYCLE, STREAM_WIENER, STREAM_OU = 1, 2, 3, 4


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
    """Philox4x64 with 10 rounds: four uint64 words for counter ``(c0..c3)`` and key ``(k0, k1)``."""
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
def uniform_open(word):
    """A uint64 word to a double in (0, 1]: ``((word >> 11) + 1) 2^-53``."""
    return ((word >> SHIFT11) + ONE) * TWO_POW_M53


@njit(inline="always")
def box_muller(w0, w1):
    """Two independent standard normals from two uint64 words."""
    r = math.sqrt(-2.0 * math.log(uniform_open(w0)))
    phi = 2.0 * math.pi * uniform_open(w1)
    return r * math.cos(phi), r * math.sin(phi)


@njit(inline="always")
def normal_quad(seed, realisation, stream, draw, attempt):
    """Four standard normals from the block ``(draw, realisation, stream, attempt)``."""
    w0, w1, w2, w3 = philox_block(draw, realisation, stream, attempt, seed, SALT)
    z0, z1 = box_muller(w0, w1)
    z2, z3 = box_muller(w2, w3)
    return z0, z1, z2, z3


@njit
def truncated_normal(seed, realisation, stream, draw, truncate):
    """A standard normal conditioned on ``|z| <= truncate``, by resampling (not clipping).

    Candidates are the normals of the blocks ``attempt = 0, 1, ...`` in order;
    the first inside the band is returned. A pure function of its arguments.
    """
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


@njit
def truncated_normals(seed, realisations, stream, draws, truncate):
    """Array ``(len(draws), len(realisations))`` of :func:`truncated_normal` values."""
    out = np.empty((draws.shape[0], realisations.shape[0]))
    for a in range(draws.shape[0]):
        for b in range(realisations.shape[0]):
            out[a, b] = truncated_normal(seed, realisations[b], stream, draws[a], truncate)
    return out


def check_seed(seed) -> int:
    """The seed as an int in [0, 2^64), or a ValueError naming it."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2**64:
        raise ValueError(f"seed must be an integer in [0, 2**64); got {seed!r}")
    return int(seed)


@njit
def wiener_increments(seed, realisations, n_steps, dt):
    """The Wiener increments ``(n_steps, len(realisations))`` the fixed-step kernel draws.

    Step ``n`` of realisation ``r`` uses normal ``n % 4`` of the block
    ``(1 + n // 4, r, STREAM_WIENER, 0)``, times ``sqrt(dt)``.
    """
    out = np.empty((n_steps, realisations.shape[0]))
    sq = math.sqrt(dt)
    for b in range(realisations.shape[0]):
        for n0 in range(0, n_steps, 4):
            z = normal_quad(seed, realisations[b], STREAM_WIENER, 1 + n0 // 4, 0)
            for i in range(min(4, n_steps - n0)):
                out[n0 + i, b] = sq * z[i]
    return out


@njit
def ou_path(seed, realisations, n_steps, dt, sigma, tau):
    """The OU values ``(n_steps + 1, len(realisations))`` the fixed-step kernel uses at the step times.

    ``eta_0 = sigma z`` (stationary start, normal 0 of block ``(0, r, STREAM_OU, 0)``),
    ``eta_{n+1} = rho eta_n + sigma sqrt(1 - rho^2) z_n`` with ``rho = exp(-dt / tau)`` and
    ``z_n`` normal ``n % 4`` of block ``(1 + n // 4, r, STREAM_OU, 0)``.
    """
    out = np.empty((n_steps + 1, realisations.shape[0]))
    rho = math.exp(-dt / tau)
    kick = sigma * math.sqrt(1.0 - rho * rho)
    for b in range(realisations.shape[0]):
        out[0, b] = sigma * normal_quad(seed, realisations[b], STREAM_OU, 0, 0)[0]
        for n0 in range(0, n_steps, 4):
            z = normal_quad(seed, realisations[b], STREAM_OU, 1 + n0 // 4, 0)
            for i in range(min(4, n_steps - n0)):
                n = n0 + i
                out[n + 1, b] = rho * out[n, b] + kick * z[i]
    return out
