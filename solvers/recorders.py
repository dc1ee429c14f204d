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


@dataclass(frozen=True)
class Tangent:
    """Tangent vectors integrated with the state, for Lyapunov exponents.

    ``vectors`` tangent vectors ``v_i`` follow the linearised dynamics
    ``dv = J(t, x) v dt (+ s (dg/dx) v dW)`` with the same steps (and noise) as
    the state. Every ``interval`` (from ``t0``) they are re-orthonormalised by
    modified Gram-Schmidt (one vector: renormalised), which is the QR step
    ``V = Q R``; the logs ``log R_ii`` of the intervals after ``start`` are
    recorded, ``count`` of them: ``Solution.tangent_log`` (count, vectors, n_paths).
    The exponents are their sums over the recorded time, ``count * interval``.

    ``initial`` (dim, vectors) are the starting vectors, orthonormalised; by
    default a fixed generic orthonormal set. They start at ``begin`` (default
    ``t0``; at most ``start``): before it the state runs alone, which saves the
    tangent's cost over a long transient; ``start - begin`` is then the warm-up
    in which the vectors align with the leading directions.
    """

    vectors: int
    interval: float
    start: float
    count: int
    initial: np.ndarray | None = None
    begin: float | None = None

    def __post_init__(self):
        if int(self.vectors) != self.vectors or self.vectors < 1:
            raise ValueError(f"Tangent.vectors must be an integer >= 1; got {self.vectors}")
        if not (np.isfinite(self.interval) and self.interval > 0):
            raise ValueError(f"Tangent.interval must be > 0; got {self.interval}")
        if not np.isfinite(self.start):
            raise ValueError(f"Tangent.start must be finite; got {self.start}")
        if int(self.count) != self.count or self.count < 1:
            raise ValueError(f"Tangent.count must be an integer >= 1; got {self.count}")

    def initial_vectors(self, dim: int) -> np.ndarray:
        """Orthonormal starting vectors (dim, vectors)."""
        if self.vectors > dim:
            raise ValueError(f"Tangent.vectors must be <= dim={dim}; got {self.vectors}")
        if self.initial is None:
            v = np.random.default_rng(20261214).standard_normal((dim, self.vectors))
        else:
            v = np.asarray(self.initial, dtype=float)
            if v.shape != (dim, self.vectors) or not np.all(np.isfinite(v)):
                raise ValueError(f"Tangent.initial must be finite with shape ({dim}, {self.vectors}); got {v.shape}")
        q, r = np.linalg.qr(v)
        if np.min(np.abs(np.diag(r))) < 1e-12 * np.max(np.abs(np.diag(r))):
            raise ValueError("Tangent.initial must have linearly independent columns")
        return np.ascontiguousarray(q * np.sign(np.diag(r)))
