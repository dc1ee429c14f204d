"""What to record inside the kernel, described as small data objects.

Recording happens inside the compiled time loop, so memory grows with the
number of *records*, never with the number of steps.

Besides the built-in recorders (samples, maxima, tangents, moments,
histograms), any number of :class:`StepRecorder` s can be given to the
fixed-step kernel: each brings its own compiled ``record`` function, which the
kernel composes and calls at every step point, and its own arrays. A new
recorder of that kind is one class here (:class:`FirstPassage`, :class:`PhaseSection` and :class:`Crossings` are).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .checks import check_memory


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
        """The sample times ``start + k interval``, ``k < count``.

        Returns
        -------
        ndarray (count,)
        """
        return self.start + self.interval * np.arange(self.count)

    @property
    def last(self) -> float:
        """The last sample time, ``start + (count - 1) interval`` (without building ``times``).

        Returns
        -------
        float
        """
        return self.start + self.interval * (self.count - 1)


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


TANGENT_SEED = 20261214  # the seed of the default tangent vectors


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
        """Orthonormal starting vectors: ``initial`` or seeded normal vectors, orthonormalised.

        Parameters
        ----------
        dim : int
            The system's state dimension.

        Returns
        -------
        ndarray (dim, vectors)

        Raises
        ------
        ValueError
            When ``vectors > dim`` or ``initial`` is not finite with shape ``(dim, vectors)``.
        """
        if self.vectors > dim:
            raise ValueError(f"Tangent.vectors must be <= dim={dim}; got {self.vectors}")
        if self.initial is None:
            v = np.random.default_rng(TANGENT_SEED).standard_normal((dim, self.vectors))
        else:
            v = np.asarray(self.initial, dtype=float)
            if v.shape != (dim, self.vectors) or not np.all(np.isfinite(v)):
                raise ValueError(f"Tangent.initial must be finite with shape ({dim}, {self.vectors}); got {v.shape}")
        q, r = np.linalg.qr(v)
        if np.min(np.abs(np.diag(r))) < 1e-12 * np.max(np.abs(np.diag(r))):
            raise ValueError("Tangent.initial must have linearly independent columns")
        return np.ascontiguousarray(q * np.sign(np.diag(r)))


@dataclass(frozen=True)
class Variational:
    """The variational equations over the whole span, for shooting and Floquet multipliers.

    Integrated with the state by the linearisation of the same scheme (so the
    result is the exact derivative of the discrete flow map, not an
    approximation of it), never renormalised:

    * ``V' = J(t, x) V``, ``V(t0) = initial`` (dim, columns; default the
      identity), so that ``V(t1) = d x(t1) / d x(t0) initial``: the monodromy
      matrix when ``t1 - t0`` is the forcing period;
    * with ``parameter = k``, one more column ``w' = J w + d a / d P[k]``,
      ``w(t0) = 0``, so that ``w(t1) = d x(t1) / d P[k]`` (needs the system's
      ``noise_direction``, which is that derivative).

    ``Solution.variational`` (dim, columns [+ 1], n_paths) holds them at ``t1``.
    Runge-Kutta methods without white noise: fixed step, or ``dopri5``, whose
    error norm then includes the columns (its steps shrink where the Jacobian
    jumps, as at a backlash contact, and keep the columns accurate there).
    """

    parameter: int | None = None
    initial: np.ndarray | None = None

    def __post_init__(self):
        if self.parameter is not None and (
            isinstance(self.parameter, bool) or int(self.parameter) != self.parameter or self.parameter < 0
        ):
            raise ValueError(f"Variational.parameter must be a parameter row >= 0 or None; got {self.parameter!r}")

    def initial_columns(self, dim: int) -> np.ndarray:
        """The starting columns: ``initial`` (or the identity), then a zero column for the parameter.

        Parameters as :meth:`Tangent.initial_vectors`.

        Returns
        -------
        ndarray (dim, columns) or (dim, columns + 1)
            The extra zero column when ``parameter`` is set.
        """
        v = np.eye(dim) if self.initial is None else np.asarray(self.initial, dtype=float)
        if v.ndim != 2 or v.shape[0] != dim or not 1 <= v.shape[1] <= dim or not np.all(np.isfinite(v)):
            raise ValueError(f"Variational.initial must be finite with shape ({dim}, columns <= {dim}); got {v.shape}")
        if self.parameter is not None:
            v = np.concatenate([v, np.zeros((dim, 1))], axis=1)
        return np.ascontiguousarray(v)


def _check_quantities(quantities, name: str) -> tuple:
    q = tuple(quantities)
    if not q or any(isinstance(i, bool) or int(i) != i or i < 0 for i in q):
        raise ValueError(f"{name}.quantities must be a non-empty sequence of indices >= 0; got {quantities!r}")
    return tuple(int(i) for i in q)


@dataclass(frozen=True)
class Moments:
    """Streamed time statistics of chosen quantities over the step grid points ``t_k >= start``.

    A quantity index ``i < dim`` is the state coordinate ``x_i``; ``i >= dim`` is the
    system's observable ``i - dim`` (:attr:`solvers.system.System.observable_names`). The points are
    cut into ``batches`` consecutive batches of (nearly) equal length; for each
    batch the kernel keeps the power sums ``S_p = sum (y - c)^p``, ``p = 1..4``, of the
    shifted value (``c``: the path's first recorded value, against cancellation),
    and the batch minimum and maximum: O(1) memory per path, whatever the number
    of steps. Every ``stride``-th grid point from the first one counts (as in
    :class:`Histogram`). ``Solution.moments`` (batches, n_quantities, 6, n_paths) holds
    ``[S1, S2, S3, S4, min, max]``, ``Solution.moment_shift`` (n_quantities, n_paths)
    the shift and ``Solution.moment_counts`` (batches,) the points per batch.
    Fixed-step methods only.
    """

    quantities: tuple
    start: float
    batches: int = 10
    stride: int = 1

    def __post_init__(self):
        object.__setattr__(self, "quantities", _check_quantities(self.quantities, "Moments"))
        if isinstance(self.stride, bool) or int(self.stride) != self.stride or self.stride < 1:
            raise ValueError(f"Moments.stride must be an integer >= 1; got {self.stride}")
        if not np.isfinite(self.start):
            raise ValueError(f"Moments.start must be finite; got {self.start}")
        if isinstance(self.batches, bool) or int(self.batches) != self.batches or self.batches < 1:
            raise ValueError(f"Moments.batches must be an integer >= 1; got {self.batches}")


@dataclass(frozen=True)
class Histogram:
    """Occupation counts of one quantity, or a pair, over the step grid points ``t_k >= start``.

    ``quantities`` holds one or two indices (as in :class:`Moments`); ``low``,
    ``high`` and ``bins`` give one uniform axis per quantity (``low`` and ``high``
    entries may be arrays (n_paths,): a range per path). Each axis has
    ``bins + 2`` cells: cell 0 counts values below ``low``, cells ``1..bins`` the bins
    ``[low + (i-1) w, low + i w)`` with ``w = (high - low) / bins``, and cell
    ``bins + 1`` values ``>= high``, so no point is lost. Every ``stride``-th grid point
    from the first one counts (a time density needs no more than a few dozen points per
    forcing period, and the count is a scattered memory update). ``Solution.histograms``
    holds one array per recorder, (bins + 2, n_paths) or (bins1 + 2, bins2 + 2, n_paths).
    Fixed-step methods only.
    """

    quantities: tuple
    low: tuple
    high: tuple
    bins: tuple
    start: float
    stride: int = 1

    def __post_init__(self):
        q = _check_quantities(self.quantities, "Histogram")
        if len(q) not in (1, 2):
            raise ValueError(f"Histogram.quantities must hold one or two indices; got {self.quantities!r}")
        axes = []
        for name in ("low", "high", "bins"):
            v = getattr(self, name)
            v = tuple(v) if isinstance(v, (tuple, list)) else (v,)
            if len(v) != len(q):
                raise ValueError(
                    f"Histogram.{name} must have one entry per quantity ({len(q)}); got {getattr(self, name)!r}"
                )
            axes.append(tuple(float(e) if np.ndim(e) == 0 else np.asarray(e, dtype=float) for e in v))
        low, high, bins = axes
        for lo, hi, nb in zip(low, high, bins):
            if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(np.asarray(hi) > lo)):
                raise ValueError(f"Histogram needs finite low < high; got low={lo}, high={hi}")
            if int(nb) != nb or nb < 1:
                raise ValueError(f"Histogram.bins must be integers >= 1; got {nb}")
        if not np.isfinite(self.start):
            raise ValueError(f"Histogram.start must be finite; got {self.start}")
        if isinstance(self.stride, bool) or int(self.stride) != self.stride or self.stride < 1:
            raise ValueError(f"Histogram.stride must be an integer >= 1; got {self.stride}")
        object.__setattr__(self, "quantities", q)
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        object.__setattr__(self, "bins", tuple(int(b) for b in bins))

    @property
    def shape(self) -> tuple:
        """Cells per axis, the under- and overflow cells included.

        Returns
        -------
        tuple of int
            ``bins[i] + 2`` per axis.
        """
        return tuple(b + 2 for b in self.bins)

    def edges(self, axis: int = 0) -> np.ndarray:
        """The bin edges of an axis.

        Parameters
        ----------
        axis : int
            0, or 1 for the second quantity of a pair.

        Returns
        -------
        ndarray (bins + 1,) or (bins + 1, n_paths)
            The second form for a range per path.
        """
        return np.linspace(self.low[axis], self.high[axis], self.bins[axis] + 1)


class StepRecorder:
    """A recorder composed into the fixed-step kernel as a compiled function of its own.

    A subclass defines

    * ``record``: a numba function ``record(it, t, h, X, a, m, arrays)`` marked
      ``inline="always"``, called at every step point ``t = t0 + it h`` (``it = 0 .. n_steps``)
      after the step, with the states ``X`` (dim, lanes) of the paths ``a .. a + m - 1``
      (lane ``j`` is path ``a + j``) and the recorder's ``arrays`` (a tuple);
    * ``arrays(dim, n_paths, t0, dt)``: ``(shared, per_path)``, two tuples of arrays: the shared
      settings (passed as they are) and the per-path arrays (``n_paths`` on the last axis, written by
      ``record`` and cut into the kernel's batches of paths); ``record`` gets ``shared + per_path``;
    * ``result(per_path, flagged)``: what the recorder returns (``Solution.recorded``, in the
      order the recorders were given), with ``flagged`` (n_paths,) bool the paths whose status is
      not ok (their records are not to be trusted).

    ``record`` is part of the kernel's composition (one kernel per set of recorder kinds); what varies
    from run to run (levels, coordinates) belongs in the arrays, so that it does not compile a new kernel.
    Write the arrays element by element: numba's parallel pipeline, under which the kernel is compiled,
    drops a slice assignment (``out[:, a:e] = ...``) to an array taken from a tuple argument as dead code.
    """

    record = None

    def arrays(self, dim: int, n_paths: int, t0: float, dt: float) -> tuple[tuple, tuple]:
        """The recorder's arrays for a run.

        Parameters
        ----------
        dim : int
            State dimension.
        n_paths : int
            Paths of the run.
        t0, dt : float
            Start time and step.

        Returns
        -------
        shared : tuple of ndarray
            Settings passed as they are.
        per_path : tuple of ndarray
            Arrays with ``n_paths`` on the last axis, written by ``record``.
        """
        raise NotImplementedError

    def result(self, per_path: tuple, flagged: np.ndarray):
        """What the recorder returns, from its per-path arrays.

        Parameters
        ----------
        per_path : tuple of ndarray
            The per-path arrays of :meth:`arrays`, as ``record`` left them.
        flagged : ndarray of bool (n_paths,)
            Paths whose status is not ok.

        Returns
        -------
        object
            ``Solution.recorded``'s entry for this recorder.
        """
        raise NotImplementedError


@njit(inline="always")
def _first_passage_record(it, t, h, X, a, m, arrays):
    """``time[p]``: the first ``t`` at which ``sign (X[k] - level[p])`` goes from < 0 to >= 0, linearly
    interpolated inside the step; ``previous[p]`` holds that signed distance at the last point."""
    settings, level, time, previous = arrays
    k = int(settings[0])
    sign = settings[1]
    counting = t - h >= settings[2] - 1e-9 * h  # the step (t - h, t] starts at or after ``start``
    for j in range(m):
        p = a + j
        d = sign * (X[k, j] - level[p])
        if it > 0 and counting and math.isnan(time[p]) and previous[p] < 0.0 and d >= 0.0:
            # a path thrown to infinity within the step crossed in it: its end is the crossing's bound
            time[p] = t - h * d / (d - previous[p]) if d < math.inf else t
        previous[p] = d


@dataclass(frozen=True)
class FirstPassage(StepRecorder):
    """The first time a state coordinate crosses a level, per path.

    ``time[p] = inf { t > start : x_k(t) crosses level[p] }`` in the given ``direction``
    (``"up"``: from below to at-or-above; ``"down"``: from above to at-or-below), the crossing
    located by linear interpolation inside the step (error O(h^2) for a smooth path; for a
    diffusion the crossing between the step points is not seen, so the times are biased late by
    O(sqrt(h))). A path that starts beyond the level counts its first crossing after it has come
    back. ``NaN`` where no crossing happened by the end (the time is censored at ``t1``) or before the
    path was stopped: a path stopped by the engine (a blow-up past the bound, or to infinity) keeps a
    crossing it made on its way out, so that an escape into a potential that falls away is counted;
    its status tells the two apart (flagged with a time: crossed, then diverged; flagged without one:
    diverged before it crossed). For the gear, the first downward crossing of the backlash ``b`` by the mesh
    displacement ``x9`` is the time to the first contact loss. The result (``Solution.recorded``)
    is the array of times (n_paths,).

    Attributes
    ----------
    coordinate : int
        The state index ``k``.
    level : float or ndarray (n_paths,)
        The level, one for all paths or one per path.
    direction : {"up", "down"}
        The direction of the crossing.
    start : float
        Crossings in steps that begin before ``start`` are not counted (default: from ``t0``).
    """

    coordinate: int
    level: float | np.ndarray
    direction: str = "down"
    start: float = -math.inf

    record = staticmethod(_first_passage_record)

    def __post_init__(self):
        if isinstance(self.coordinate, bool) or int(self.coordinate) != self.coordinate or self.coordinate < 0:
            raise ValueError(f"FirstPassage.coordinate must be a state index >= 0; got {self.coordinate!r}")
        if self.direction not in ("up", "down"):
            raise ValueError(f"FirstPassage.direction must be 'up' or 'down'; got {self.direction!r}")
        if not np.all(np.isfinite(np.asarray(self.level, dtype=float))):
            raise ValueError(f"FirstPassage.level must be finite; got {self.level!r}")
        if np.ndim(self.level) > 1:
            raise ValueError(f"FirstPassage.level must be a number or one per path (n_paths,); got {self.level!r}")
        if math.isnan(self.start) or self.start == math.inf:
            raise ValueError(f"FirstPassage.start must be a number below +inf; got {self.start!r}")

    def arrays(self, dim: int, n_paths: int, t0: float, dt: float) -> tuple[tuple, tuple]:
        """The settings ``[k, sign, start]`` (3,) and, each (n_paths,), the per-path level, time (NaN) and signed
        distance.

        Parameters and returns as :meth:`solvers.recorders.StepRecorder.arrays`.
        """
        if self.coordinate >= dim:
            raise ValueError(f"FirstPassage.coordinate must be < dim={dim}; got {self.coordinate}")
        level = np.asarray(self.level, dtype=float)
        if level.ndim == 1 and level.shape != (n_paths,):
            raise ValueError(f"FirstPassage.level must have one entry per path ({n_paths}); got {level.shape}")
        sign = 1.0 if self.direction == "up" else -1.0
        settings = np.array([float(self.coordinate), sign, max(self.start, t0 - 1.0)])
        per_path = (np.broadcast_to(level, (n_paths,)).copy(), np.full(n_paths, np.nan), np.zeros(n_paths))
        return (settings,), per_path

    def result(self, per_path: tuple, flagged: np.ndarray) -> np.ndarray:
        """The first-passage times, a flagged path's crossing made before it was stopped kept.

        Parameters
        ----------
        per_path : tuple of ndarray
            Level, time and signed distance (n_paths,) each.
        flagged : ndarray of bool (n_paths,)
            Paths whose status is not ok (not used: a crossing recorded before the stop stands).

        Returns
        -------
        ndarray (n_paths,)
            NaN where no crossing happened before the end or the stop.
        """
        return per_path[1].copy()


@njit(inline="always")
def _phase_section_record(it, t, h, X, a, m, arrays):
    """``out[i, :, p]``: the state where ``X[k]`` first reaches ``first + i step`` (linear interpolation in
    the step); ``index[p]`` the next level's number, ``previous[:, p]`` the state at the last point."""
    settings, index, previous, out = arrays
    k = int(settings[0])
    first = settings[1]
    step = settings[2]
    count = int(settings[3])
    dim = X.shape[0]
    for j in range(m):
        p = a + j
        i = int(index[p])
        now = X[k, j]
        if it == 0:
            while i < count and first + i * step < now:  # levels behind the start are not reached
                i += 1
            if i < count and first + i * step == now:
                for r in range(dim):
                    out[i, r, p] = X[r, j]
                i += 1
        else:
            before = previous[k, p]
            while i < count and before < first + i * step <= now:
                f = (first + i * step - before) / (now - before)
                for r in range(dim):
                    out[i, r, p] = previous[r, p] + f * (X[r, j] - previous[r, p])
                i += 1
        index[p] = i
        for r in range(dim):
            previous[r, p] = X[r, j]


@dataclass(frozen=True)
class PhaseSection(StepRecorder):
    """A Poincare section on a phase coordinate: the state where ``x_k`` reaches ``start + i interval``.

    ``out[i] = x(t_i)`` with ``t_i`` the first time ``x_k`` reaches the level ``start + i interval``
    (``i = 0 .. count - 1``) from below, the state interpolated linearly inside the step (error O(h^2)
    for a smooth path). For a forcing driven by a phase state ``theta`` (``theta' = w`` plus noise),
    ``PhaseSection(k, 2 pi n0, 2 pi, count)`` is the stroboscopic section taken on the forcing's phase
    rather than on time. Levels below the initial phase are never reached (NaN), as are those not
    reached by ``t1``. The result (``Solution.recorded``) has the shape of a :class:`Samples` output,
    (count, dim, n_paths), NaN for flagged paths.

    Attributes
    ----------
    coordinate : int
        The phase's state index ``k``.
    start : float
        The first level.
    interval : float
        The distance between levels (> 0).
    count : int
        Levels recorded.
    """

    coordinate: int
    start: float
    interval: float
    count: int

    record = staticmethod(_phase_section_record)

    def __post_init__(self):
        if isinstance(self.coordinate, bool) or int(self.coordinate) != self.coordinate or self.coordinate < 0:
            raise ValueError(f"PhaseSection.coordinate must be a state index >= 0; got {self.coordinate!r}")
        if not math.isfinite(self.start):
            raise ValueError(f"PhaseSection.start must be finite; got {self.start!r}")
        if not (math.isfinite(self.interval) and self.interval > 0):
            raise ValueError(f"PhaseSection.interval must be > 0; got {self.interval!r}")
        if isinstance(self.count, bool) or int(self.count) != self.count or self.count < 1:
            raise ValueError(f"PhaseSection.count must be an integer >= 1; got {self.count!r}")

    def arrays(self, dim: int, n_paths: int, t0: float, dt: float) -> tuple[tuple, tuple]:
        """The settings ``[k, start, interval, count]`` (4,); per path the next level (n_paths,), the last state
        (dim, n_paths) and the output (count, dim, n_paths).

        Parameters and returns as :meth:`solvers.recorders.StepRecorder.arrays`.
        """
        if self.coordinate >= dim:
            raise ValueError(f"PhaseSection.coordinate must be < dim={dim}; got {self.coordinate}")
        check_memory({"phase section": self.count * dim * n_paths})
        settings = np.array([float(self.coordinate), float(self.start), float(self.interval), float(self.count)])
        per_path = (np.zeros(n_paths), np.zeros((dim, n_paths)), np.full((self.count, dim, n_paths), np.nan))
        return (settings,), per_path

    def result(self, per_path: tuple, flagged: np.ndarray) -> np.ndarray:
        """The section's states.

        Parameters
        ----------
        per_path : tuple of ndarray
            Next level, last state and output.
        flagged : ndarray of bool (n_paths,)
            Paths whose status is not ok.

        Returns
        -------
        ndarray (count, dim, n_paths)
        """
        out = per_path[2].copy()
        out[..., flagged] = np.nan
        return out


@njit(inline="always")
def _crossings_record(it, t, h, X, a, m, arrays):
    """Per level ``i`` and path ``p``: ``count[i, p]`` crossings of ``levels[i]`` by ``X[k]`` in the direction
    ``sign``, the first and last crossing times (linear interpolation inside the step); ``previous[i, p]`` holds
    the signed distance at the last point."""
    settings, levels, count, first, last, previous = arrays
    k = int(settings[0])
    sign = settings[1]
    counting = t - h >= settings[2] - 1e-9 * h  # the step (t - h, t] starts at or after ``start``
    n_levels = levels.shape[0]
    for j in range(m):
        p = a + j
        x = X[k, j]
        for i in range(n_levels):
            d = sign * (x - levels[i])
            if it > 0 and counting and previous[i, p] < 0.0 and d >= 0.0:
                crossed_at = t - h * d / (d - previous[i, p])
                if count[i, p] == 0.0:
                    first[i, p] = crossed_at
                last[i, p] = crossed_at
                count[i, p] += 1.0
            previous[i, p] = d


@dataclass(frozen=True)
class Crossings(StepRecorder):
    """Every crossing of a set of levels by a state coordinate, counted per path, with the first and last times.

    A crossing of ``levels[i]`` in the ``"up"`` direction is a step ``(t - h, t]`` at whose start
    ``x_k < levels[i]`` and at whose end ``x_k >= levels[i]`` (``"down"``: the reverse), on the step grid: the
    count is that of the sign changes of ``x_k - levels[i]`` over the grid points from ``start``, which a stored
    trajectory sampled at every step gives exactly. Two crossings inside one step are not seen, so for a
    diffusion the count is of the grid path (the time-continuous path crosses infinitely often near each
    crossing). The crossing times are located by linear interpolation inside the step. Nothing of the path is
    stored: O(levels) memory per path. ``Solution.recorded`` holds ``(count, first, last)``, each
    (n_levels, n_paths): the counts (float, exact integers) and the first and last crossing times (NaN where
    none). A path stopped by the engine (its status not ok: a blow-up past the bound) keeps what it recorded
    before it stopped, so that a crossing on the way out is not lost; its status says how far to trust it.

    Attributes
    ----------
    coordinate : int
        The state index ``k``.
    levels : float or sequence of float
        The levels, shared by every path.
    direction : {"up", "down"}
        The direction counted.
    start : float
        Crossings in steps that begin before ``start`` are not counted (default: from ``t0``).
    """

    coordinate: int
    levels: tuple
    direction: str = "up"
    start: float = -math.inf

    record = staticmethod(_crossings_record)

    def __post_init__(self):
        if isinstance(self.coordinate, bool) or int(self.coordinate) != self.coordinate or self.coordinate < 0:
            raise ValueError(f"Crossings.coordinate must be a state index >= 0; got {self.coordinate!r}")
        if self.direction not in ("up", "down"):
            raise ValueError(f"Crossings.direction must be 'up' or 'down'; got {self.direction!r}")
        levels = np.atleast_1d(np.asarray(self.levels, dtype=float))
        if levels.ndim != 1 or levels.size == 0 or not np.all(np.isfinite(levels)):
            raise ValueError(f"Crossings.levels must be one or more finite numbers; got {self.levels!r}")
        if math.isnan(self.start) or self.start == math.inf:
            raise ValueError(f"Crossings.start must be a number below +inf; got {self.start!r}")
        object.__setattr__(self, "levels", tuple(float(v) for v in levels))

    def arrays(self, dim: int, n_paths: int, t0: float, dt: float) -> tuple[tuple, tuple]:
        """The settings ``[k, sign, start]`` (3,) and the levels (n_levels,); per path the count, first and last
        time and signed distance, (n_levels, n_paths) each.

        Parameters and returns as :meth:`solvers.recorders.StepRecorder.arrays`.
        """
        if self.coordinate >= dim:
            raise ValueError(f"Crossings.coordinate must be < dim={dim}; got {self.coordinate}")
        n = len(self.levels)
        check_memory({"crossings": 4 * n * n_paths})
        sign = 1.0 if self.direction == "up" else -1.0
        settings = np.array([float(self.coordinate), sign, max(self.start, t0 - 1.0)])
        shape = (n, n_paths)
        per_path = (np.zeros(shape), np.full(shape, np.nan), np.full(shape, np.nan), np.zeros(shape))
        return (settings, np.array(self.levels)), per_path

    def result(self, per_path: tuple, flagged: np.ndarray) -> tuple:
        """The counts and the first and last crossing times, a flagged path's as it left them.

        Parameters
        ----------
        per_path : tuple of ndarray
            Count, first time, last time and signed distance, (n_levels, n_paths) each.
        flagged : ndarray of bool (n_paths,)
            Paths whose status is not ok (not used: their records up to the stop are kept).

        Returns
        -------
        tuple of 3 ndarray (n_levels, n_paths)
            ``(count, first, last)``.
        """
        return tuple(a.copy() for a in per_path[:3])
