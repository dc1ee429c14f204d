"""``Solution.take`` and ``Solution.concat`` keep every record: a solution cut into pieces of its paths and
joined again is the solution, field by field, and each piece holds exactly the slices of its paths (arrays of
the documented shapes, path axis last; no kernel needed)."""

import numpy as np
import pytest

import solvers

N, DIM = 7, 2


def _solution(rng) -> solvers.Solution:
    """A solution with every field filled, a step recorder's tuple result among its records."""
    return solvers.Solution(
        samples=[rng.normal(size=(5, DIM, N)), rng.normal(size=(3, DIM, N))],
        sample_times=[np.arange(5.0), np.arange(3.0)],
        maxima_values=rng.normal(size=(4, N)),
        maxima_times=rng.normal(size=(4, N)),
        maxima_count=rng.integers(0, 5, N),
        final_state=rng.normal(size=(DIM, N)),
        status=rng.integers(0, 3, N).astype(np.int8),
        steps=rng.integers(10, 20, N),
        tangent_log=rng.normal(size=(2, 1, N)),
        variational=rng.normal(size=(DIM, DIM + 1, N)),
        moments=rng.normal(size=(2, 1, 6, N)),
        moment_shift=rng.normal(size=(1, N)),
        moment_counts=np.array([10, 12]),
        histograms=[rng.integers(0, 9, (10, N))],
        recorded=[rng.normal(size=N), tuple(rng.normal(size=(2, N)) for _ in range(3))],
    )


def _fields_equal(a, b):
    if a is None or b is None:
        assert a is None and b is None
    elif isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b)
        for x, y in zip(a, b):
            _fields_equal(x, y)
    else:
        np.testing.assert_array_equal(a, b)


def test_cutting_into_pieces_and_joining_gives_back_every_field():
    sol = _solution(np.random.default_rng(1))
    pieces = [sol.take(slice(0, 3)), sol.take(slice(3, 4)), sol.take(slice(4, N))]
    joined = solvers.Solution.concat(pieces)
    for name in solvers.Solution.__dataclass_fields__:
        _fields_equal(getattr(joined, name), getattr(sol, name))


def test_a_piece_holds_the_slices_of_its_paths_and_the_shared_arrays():
    sol = _solution(np.random.default_rng(2))
    paths = np.array([5, 0, 2])
    piece = sol.take(paths)
    np.testing.assert_array_equal(piece.samples[1], sol.samples[1][:, :, paths])
    np.testing.assert_array_equal(piece.variational, sol.variational[:, :, paths])
    np.testing.assert_array_equal(piece.moments, sol.moments[..., paths])
    np.testing.assert_array_equal(piece.histograms[0], sol.histograms[0][:, paths])
    np.testing.assert_array_equal(piece.recorded[1][2], sol.recorded[1][2][:, paths])
    assert piece.sample_times is sol.sample_times and piece.moment_counts is sol.moment_counts
    assert piece.status.shape == (3,) and piece.tangent_log.shape == (2, 1, 3)


def test_an_empty_join_is_refused_by_name():
    with pytest.raises(ValueError, match="solutions must hold at least one Solution"):
        solvers.Solution.concat([])
