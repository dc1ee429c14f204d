"""What to record inside the kernel, described as small data objects.

Recording happens inside the compiled time loop, so memory grows with the
number of *records*, never with the number of steps.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Samples:
    """The full state at the uniform times ``t_k = start + k * interval``, ``k = 0..count-1``.

    A stroboscopic (Poincare) section is ``Samples(start, period, count)`` with
    ``start`` on the wanted forcing phase; a strided trajectory is
    ``Samples(start, stride * h, count)``. Between grid points the state is
    the cubic Hermite interpolant built from the states and drifts at both
    ends of the step (local error O(h^4)); on a grid point it is the state itself.
    """

    start: float
    interval: float
    count: int

    def __post_init__(self):
        if not np.isfinite(self.start):
            raise ValueError(f"Samples.start must be finite; got {self.start}")
        if not (np.isfinite(self.interval) and self.interval > 0):
            raise ValueError(f"Samples.interval must be > 0; got {self.interval}")
        if int(self.count) != self.count or self.count < 1:
            raise ValueError(f"Samples.count must be an integer >= 1; got {self.count}")

    @property
    def times(self) -> np.ndarray:
        return self.start + self.interval * np.arange(self.count)


@dataclass(frozen=True)
class Maxima:
    """Local maxima of one state coordinate for ``t >= start``.

    A maximum is detected where the coordinate's derivative (the drift) goes
    from positive to non-positive across a step; its time and value are the
    extremum of the cubic Hermite interpolant on that step. At most
    ``max_count`` are stored per path; the count of all maxima found is
    returned as well.
    """

    coordinate: int
    start: float
    max_count: int

    def __post_init__(self):
        if int(self.coordinate) != self.coordinate or self.coordinate < 0:
            raise ValueError(f"Maxima.coordinate must be a state index >= 0; got {self.coordinate}")
        if not np.isfinite(self.start):
            raise ValueError(f"Maxima.start must be finite; got {self.start}")
        if int(self.max_count) != self.max_count or self.max_count < 1:
            raise ValueError(f"Maxima.max_count must be an integer >= 1; got {self.max_count}")
