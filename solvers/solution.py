"""The raw output of :func:`solvers.solve`: the records of every path, and the paths taken apart and joined."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Solution:
    """Raw engine output (numpy arrays; the gear layer turns them into xarray).

    Attributes
    ----------
    samples : list of ndarray, each (count, dim, n_paths)
        One entry per :class:`~solvers.recorders.Samples` recorder, in the order given.
    sample_times : list of ndarray, each (count,)
    maxima_values, maxima_times : ndarray (max_count, n_paths) or None
        NaN-padded local maxima and their times.
    maxima_count : ndarray (n_paths,) or None
        Number of maxima found (may exceed ``max_count``; extras are not stored).
    final_state : ndarray (dim, n_paths)
    status : ndarray (n_paths,) int8
        :data:`~solvers.kernels.STATUS_MEANINGS`: 0 ok; 1-4 the state diverged or the step control gave up (final state
        NaN); 5 a recorded output is not finite (final state kept). Flagged paths have NaN records.
    steps : ndarray (n_paths,) int64
        Accepted steps per path.
    tangent_log : ndarray (count, vectors, n_paths) or None
        With a :class:`~solvers.recorders.Tangent` recorder: ``log R_ii`` of each recorded interval.
    variational : ndarray (dim, columns, n_paths) or None
        With a :class:`~solvers.recorders.Variational` recorder: its columns at ``t1`` (the monodromy
        ``d x(t1) / d x(t0)`` and, with a parameter, ``d x(t1) / d P[k]`` last).
    moments : ndarray (batches, n_quantities, 6, n_paths) or None
        With a :class:`~solvers.recorders.Moments` recorder: per batch ``[S1, S2, S3, S4, min, max]``,
        ``S_p = sum (y - c)^p`` over the batch's points, ``c = moment_shift``.
    moment_shift : ndarray (n_quantities, n_paths) or None
    moment_counts : ndarray (batches,) or None
        Points per batch.
    histograms : list of ndarray
        One per :class:`~solvers.recorders.Histogram` recorder: counts (cells..., n_paths), int64.
    recorded : list
        One result per :class:`~solvers.recorders.StepRecorder` given, in order (its ``result``).
    """

    samples: list
    sample_times: list
    maxima_values: np.ndarray | None
    maxima_times: np.ndarray | None
    maxima_count: np.ndarray | None
    final_state: np.ndarray
    status: np.ndarray
    steps: np.ndarray
    tangent_log: np.ndarray | None = None
    variational: np.ndarray | None = None
    moments: np.ndarray | None = None
    moment_shift: np.ndarray | None = None
    moment_counts: np.ndarray | None = None
    histograms: list | None = None
    recorded: list | None = None

    def take(self, paths) -> Solution:
        """The solution of some of its paths, every record kept.

        Parameters
        ----------
        paths : slice or array of int (k,)
            The paths, along the path axis (the last axis of every per-path array).

        Returns
        -------
        Solution
            With ``k`` paths; the shared arrays (``sample_times``, ``moment_counts``) as they are.
        """
        return Solution(
            **{name: _along_paths(getattr(self, name), lambda a: a[..., paths]) for name in _PER_PATH},
            **{name: getattr(self, name) for name in _SHARED},
        )

    @classmethod
    def concat(cls, solutions) -> Solution:
        """Solutions of the same run's recorders joined along the path axis, every record kept.

        Parameters
        ----------
        solutions : sequence of Solution
            With the same recorders (the shared arrays are the first's).

        Returns
        -------
        Solution
        """
        solutions = list(solutions)
        if not solutions:
            raise ValueError("solutions must hold at least one Solution")
        first = solutions[0]
        return cls(
            **{
                name: _joined([getattr(s, name) for s in solutions], lambda arrays: np.concatenate(arrays, axis=-1))
                for name in _PER_PATH
            },
            **{name: getattr(first, name) for name in _SHARED},
        )


# the fields with the path axis last (in lists and tuples too), and those shared by every path
_PER_PATH = (
    "samples",
    "maxima_values",
    "maxima_times",
    "maxima_count",
    "final_state",
    "status",
    "steps",
    "tangent_log",
    "variational",
    "moments",
    "moment_shift",
    "histograms",
    "recorded",
)
_SHARED = ("sample_times", "moment_counts")


def _along_paths(value, cut):
    """``cut`` applied to each array of a field (``None`` kept, lists and tuples entry by entry)."""
    if value is None:
        return None
    if isinstance(value, (list, tuple)):
        return type(value)(_along_paths(v, cut) for v in value)
    return cut(value)


def _joined(values: list, join):
    """One field of several solutions joined by ``join`` (``None`` kept, lists and tuples entry by entry)."""
    if values[0] is None:
        return None
    if isinstance(values[0], (list, tuple)):
        return type(values[0])(_joined([v[i] for v in values], join) for i in range(len(values[0])))
    return join(values)
