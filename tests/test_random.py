"""Counter-based streams: Philox against numpy, and the law of the draws."""
import numpy as np
import pytest
from scipy import stats

from solvers import random as rnd


@pytest.mark.parametrize("counter, key", [
    ((0, 0, 0, 0), (0, 0)),
    ((5, 7, 2, 1), (123456789, rnd.SALT)),
    ((2**64 - 1, 3, 2**63, 9), (2**64 - 1, 42)),  # the second block carries into word 1
])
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
