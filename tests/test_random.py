"""Counter-based streams: Philox against numpy, and the law of the draws."""

import numba
import numpy as np
import pytest
from scipy import stats

from solvers import random as rnd


@pytest.mark.parametrize(
    "counter, key",
    [
        ((0, 0, 0, 0), (0, 0)),
        ((5, 7, 2, 1), (123456789, rnd.SALT)),
        ((2**64 - 1, 3, 2**63, 9), (2**64 - 1, 42)),  # the second block carries into word 1
    ],
)
def test_philox_matches_numpy(counter, key):
    c = np.array(counter, dtype=np.uint64)
    ref = np.random.Philox(counter=c, key=np.array(key, dtype=np.uint64)).random_raw(8)
    value = sum(int(v) << (64 * i) for i, v in enumerate(c))  # the counter as one 256-bit number
    words = []
    for block in (1, 2):  # numpy increments its counter (with carry) before each block
        n = (value + block) % 2**256
        ctr = [np.uint64((n >> (64 * i)) & (2**64 - 1)) for i in range(4)]
        words += rnd.philox_block(*ctr, np.uint64(key[0]), np.uint64(key[1]))
    assert [int(v) for v in words] == [int(v) for v in ref]


def test_truncated_normal_law():
    z = rnd.truncated_normals(7, np.arange(40000), rnd.STREAM_CONSTANT, np.array([0]), 3.0)[0]
    assert np.abs(z).max() <= 3.0
    expected_sd = stats.truncnorm(-3, 3).std()  # 0.98658...
    assert expected_sd == pytest.approx(0.9866, abs=1e-4)
    assert z.std() == pytest.approx(expected_sd, abs=4 * expected_sd / np.sqrt(2 * z.size))
    assert stats.kstest(z, stats.truncnorm(-3, 3).cdf).pvalue > 1e-3
    z1 = rnd.truncated_normals(7, np.arange(40000), rnd.STREAM_CONSTANT, np.array([0]), 1.0)[0]
    assert np.abs(z1).max() <= 1.0 and stats.kstest(z1, stats.truncnorm(-1, 1).cdf).pvalue > 1e-3


def test_draws_are_independent_across_cycles_and_a_pure_function_of_their_indices():
    cycles = np.arange(200)
    z = rnd.truncated_normals(3, np.arange(300), rnd.STREAM_CYCLE, cycles, 3.0)  # (cycle, realisation)
    lag1 = np.mean(z[1:] * z[:-1]) / np.mean(z * z)
    assert abs(lag1) < 4 / np.sqrt(z[1:].size)
    assert abs(np.corrcoef(z[:, 0], z[:, 1])[0, 1]) < 4 / np.sqrt(200)
    # the same (seed, realisation, stream, draw) gives the same value, whatever else is asked for
    again = rnd.truncated_normals(3, np.array([299, 5]), rnd.STREAM_CYCLE, np.array([150, 17]), 3.0)
    assert again[0, 0] == z[150, 299] and again[1, 1] == z[17, 5]
    other_seed = rnd.truncated_normals(4, np.array([5]), rnd.STREAM_CYCLE, np.array([17]), 3.0)
    assert other_seed[0, 0] != z[17, 5]


def test_check_seed():
    assert rnd.check_seed(5) == 5
    for bad in (-1, 2**64, 1.5, True):
        with pytest.raises(ValueError, match="seed must be an integer"):
            rnd.check_seed(bad)


def _philox_counter_before(c):
    """numpy's Philox counter whose next block is ``c`` (numpy increments first)."""
    value = sum(int(v) << (64 * i) for i, v in enumerate(c)) - 1
    return np.array([(value >> (64 * i)) & (2**64 - 1) for i in range(4)], dtype=np.uint64)


def test_ziggurat_follows_numpys_standard_normal_on_the_same_word():
    # numpy's Generator.standard_normal reads a word as we do (layer, sign, 52-bit magnitude); where the
    # first word of a block is accepted at once, both give the same normal (our layer tables are
    # computed here, so they agree to rounding, not bit for bit)
    seed = np.uint64(11)
    key = np.array([seed, rnd.SALT], dtype=np.uint64)
    compared = 0
    for draw in range(1, 3000):
        counter = (draw, 6, rnd.STREAM_WIENER, 0)
        w0 = rnd.philox_block(*counter, seed, rnd.SALT)[0]
        x, accepted = rnd._ziggurat_fast(np.uint64(w0))
        if not accepted:
            continue
        ref = np.random.Generator(np.random.Philox(counter=_philox_counter_before(counter), key=key)).standard_normal()
        assert x == pytest.approx(ref, rel=1e-12, abs=1e-13)
        compared += 1
    assert compared > 2900


@numba.njit
def _lanes_and_scalars(seed, realisations, stream, draws):
    m = realisations.shape[0]
    Z = np.empty((4, m))
    C = np.empty((4, m), np.uint64)
    lanes = np.empty((draws, 4, m))
    scalars = np.empty((draws, 4, m))
    for d in range(draws):
        rnd.normal_quads(Z, C, seed, realisations, 0, m, stream, d)
        lanes[d] = Z
        for j in range(m):
            z = rnd.normal_quad(seed, realisations[j], stream, d, 0)
            for i in range(4):
                scalars[d, i, j] = z[i]
    return lanes, scalars


def test_vectorised_normals_equal_the_scalar_ones_and_have_the_normal_law():
    lanes, scalars = _lanes_and_scalars(np.uint64(5), np.arange(1000), rnd.STREAM_WIENER, 1000)
    assert np.array_equal(lanes, scalars)  # refused words (about 1.2 %) included
    z = lanes.ravel()  # 4 million normals
    n = z.size
    assert stats.kstest(z, "norm").pvalue > 1e-3
    assert abs(z.mean()) < 5 / np.sqrt(n)
    assert abs(z.var() - 1.0) < 5 * np.sqrt(2.0 / n)
    assert abs(stats.kurtosis(z)) < 5 * np.sqrt(24.0 / n)
    # the tail beyond the last layer, r = 3.654, and a band inside it, at the binomial rate
    for lo, hi in ((rnd.ZIG_R, np.inf), (2.5, rnd.ZIG_R)):
        p = 2 * (stats.norm.sf(lo) - stats.norm.sf(hi))
        frac = np.mean((np.abs(z) > lo) & (np.abs(z) <= hi))
        assert abs(frac - p) < 5 * np.sqrt(p * (1 - p) / n)
