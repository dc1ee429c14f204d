r"""A parameter as a given function of time: a linear ramp, a tabulated profile, or a compiled function.

The gear's mesh frequency follows one in a run-up or coast-down (``sg.Gear(params, "helical-phase",
speed=Profile.ramp(0.2, 0.5, rate=1e-4))``); any other model's parameter follows one through
:meth:`stochgear.core.model.ModelBase.driven`. A ramp and a table are piecewise linear (:mod:`solvers.profiles`):
their knots travel as per-path parameters, so every ramp runs on one compiled kernel and a table of ``n`` knots
on one kernel per ``n``. A compiled function is part of its kernel, compiled once per function.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from solvers.checks import check_real
from solvers.profiles import compiled_function, knot_names, piecewise_linear

FUNCTION_SAMPLES = 4097  # where a compiled profile is checked to be finite (and, for a speed, positive)


@dataclass(frozen=True, eq=False)
class Profile:
    """A parameter ``p(t)`` over ``0 <= t <= duration``: piecewise linear through knots, or a compiled function.

    Make one with :meth:`ramp`, :meth:`table` or :meth:`function`. Beyond its knots a table holds its first
    and last values.

    Attributes
    ----------
    times, values : tuple of float or None
        The knots ``(t_i, p_i)``, ``t_0 = 0 < t_1 < ...``; ``None`` for a compiled function.
    value : numba dispatcher or None
        A compiled ``value(t) -> (p(t), p'(t))`` (``numba.njit(inline="always")``); ``None`` for knots.
    duration : float
        How long it runs, ``> 0``: the last knot's time, or the given duration of a function.
    """

    times: tuple | None
    values: tuple | None
    value: object
    duration: float

    @classmethod
    def ramp(cls, start: float, end: float, *, rate: float | None = None, duration: float | None = None) -> Profile:
        """A linear ramp from ``start`` to ``end`` at ``|rate|`` per unit time (or over ``duration``).

        Parameters
        ----------
        start, end : float
            The values at ``t = 0`` and at the end (``end < start`` for a coast-down).
        rate : float or None
            ``|dp/dt| > 0``; give it or ``duration``.
        duration : float or None
            ``> 0``.

        Returns
        -------
        Profile

        Raises
        ------
        ValueError
            For non-finite values, ``start == end``, or neither or both of ``rate`` and ``duration``.
        """
        start, end = check_real(start, "start"), check_real(end, "end")
        if start == end:
            raise ValueError(f"a ramp needs end != start; got start = end = {start}")
        if (rate is None) == (duration is None):
            raise ValueError("a ramp needs one of rate= (|dp/dt| > 0) or duration= (> 0)")
        if rate is not None:
            duration = abs(end - start) / check_real(rate, "rate", low=0.0, low_open=True)
        duration = check_real(duration, "duration", low=0.0, low_open=True)
        return cls.table([0.0, duration], [start, end])

    @classmethod
    def table(cls, times, values) -> Profile:
        """The piecewise-linear profile through the knots ``(times[i], values[i])``.

        Parameters
        ----------
        times : array_like (n,)
            ``0 = t_0 < t_1 < ... < t_{n-1}``, ``n >= 2``.
        values : array_like (n,)
            Finite.

        Returns
        -------
        Profile

        Raises
        ------
        ValueError
            Naming what is wrong.
        """
        t = np.asarray(times, dtype=float)
        p = np.asarray(values, dtype=float)
        if t.ndim != 1 or t.shape != p.shape or t.size < 2:
            raise ValueError(f"a table needs times and values of one length >= 2; got shapes {t.shape}, {p.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(p))):
            raise ValueError("a table's times and values must be finite")
        if t[0] != 0.0 or not np.all(np.diff(t) > 0):
            raise ValueError(f"a table's times must start at 0 and increase strictly; got {t.tolist()}")
        return cls(tuple(t.tolist()), tuple(p.tolist()), None, float(t[-1]))

    @classmethod
    def function(cls, value, duration: float) -> Profile:
        """A compiled function of time as a profile (its own kernel, compiled once per function).

        Parameters
        ----------
        value : numba dispatcher
            ``value(t) -> (p(t), dp/dt)``, ``numba.njit(inline="always")``.
        duration : float
            ``> 0``.

        Returns
        -------
        Profile

        Raises
        ------
        ValueError
            For a value that is not a numba function, or one that is not finite on ``[0, duration]``.
        """
        if not hasattr(value, "py_func"):
            raise ValueError(f"value must be a numba.njit function t -> (p, dp/dt); got {type(value).__name__}")
        duration = check_real(duration, "duration", low=0.0, low_open=True)
        profile = cls(None, None, value, duration)
        p, dp = profile._samples
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(dp))):
            raise ValueError("the profile's value and derivative must be finite on [0, duration]")
        return profile

    @property
    def knots(self) -> int:
        """The number of knots (0 for a compiled function).

        Returns
        -------
        int
        """
        return 0 if self.times is None else len(self.times)

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray]:
        """``p(t)`` and ``p'(t)``.

        Parameters
        ----------
        t : array_like
            Times.

        Returns
        -------
        value, slope : ndarray
            Of the shape of ``t``; the slope of a table is that of the segment ``[t_i, t_{i+1})`` holding ``t``
            (0 outside the knots).
        """
        t = np.asarray(t, dtype=float)
        if self.value is not None:
            pairs = [self.value.py_func(float(s)) for s in t.ravel()]
            return (np.array([a for a, _ in pairs]).reshape(t.shape), np.array([b for _, b in pairs]).reshape(t.shape))
        knots_t, knots_p = np.array(self.times), np.array(self.values)
        slopes = np.diff(knots_p) / np.diff(knots_t)
        inside = (t >= knots_t[0]) & (t < knots_t[-1])
        segment = np.clip(np.searchsorted(knots_t, t, side="right") - 1, 0, slopes.size - 1)
        return np.interp(t, knots_t, knots_p), np.where(inside, slopes[segment], 0.0)

    @functools.cached_property
    def _samples(self) -> tuple[np.ndarray, np.ndarray]:
        """A compiled function's value and derivative at :data:`FUNCTION_SAMPLES` points of ``[0, duration]``,
        evaluated once (its extremes, rate and checks read them)."""
        return self.evaluate(np.linspace(0.0, self.duration, FUNCTION_SAMPLES))

    @property
    def extremes(self) -> tuple[float, float]:
        """The smallest and largest value over ``[0, duration]`` (a function's on a fine grid).

        Returns
        -------
        (float, float)
        """
        if self.values is not None:
            return min(self.values), max(self.values)
        p, _ = self._samples
        return float(p.min()), float(p.max())

    @property
    def rate(self) -> float:
        """The largest ``|p'|`` over the profile (a ramp's rate).

        Returns
        -------
        float
        """
        if self.values is not None:
            return float(np.max(np.abs(np.diff(self.values) / np.diff(self.times))))
        _, dp = self._samples
        return float(np.max(np.abs(dp)))

    def engine(self) -> tuple:
        """What the compiled forms take: ``(profile, rows)`` of :mod:`solvers.profiles`.

        Returns
        -------
        profile : numba dispatcher
            ``profile(t, P, j, first) -> (p, p')``.
        rows : int
            The per-path parameter rows it reads: ``2 n`` knots' (:func:`solvers.profiles.knot_names`), 0 for a
            function.
        """
        if self.value is not None:
            return _compiled(self.value), 0
        return _piecewise(self.knots), 2 * self.knots

    def rows(self, n_paths: int) -> np.ndarray:
        """The knots as per-path parameter rows, ``t_0, p_0, t_1, p_1, ...``.

        Parameters
        ----------
        n_paths : int

        Returns
        -------
        ndarray (2 n, n_paths)
            Empty (0, n_paths) for a compiled function.
        """
        if self.times is None:
            return np.zeros((0, n_paths))
        knots = np.array([v for pair in zip(self.times, self.values) for v in pair])
        return np.repeat(knots[:, None], n_paths, axis=1)

    def row_names(self) -> tuple[str, ...]:
        """The names of :meth:`rows`.

        Returns
        -------
        tuple of str
        """
        return knot_names(self.knots) if self.knots else ()

    def describe(self) -> dict:
        """The profile for a manifest: its knots, or the function's qualified name and duration.

        Returns
        -------
        dict
        """
        if self.value is not None:
            fn = self.value.py_func
            return {"function": f"{fn.__module__}.{fn.__qualname__}", "duration": self.duration}
        return {"times": list(self.times), "values": list(self.values)}

    def check_positive(self, name: str) -> None:
        """Refuse a profile that is not everywhere ``> 0`` (a speed).

        Parameters
        ----------
        name : str
            What the profile is, for the message.

        Raises
        ------
        ValueError
        """
        low, _ = self.extremes
        if not (math.isfinite(low) and low > 0.0):
            raise ValueError(f"{name} must stay > 0 and finite over its profile; its smallest value is {low}")


# one compiled profile per knot count (so that every ramp's system is the same object) and per function
_piecewise = functools.cache(piecewise_linear)
_compiled = functools.cache(compiled_function)
