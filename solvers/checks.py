"""Argument checks shared by every entry point: a bad value is refused by name before any work."""

from __future__ import annotations

import math
import os

import numpy as np


def check_int(value, name: str, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an int; a bool, a non-integral number or anything not a number is refused.

    An integral float (``256.0``, as a TOML or JSON file may give) is accepted.

    Parameters
    ----------
    value : object
        The value given.
    name : str
        The argument's name, for the error message.
    minimum, maximum : int or None
        Inclusive bounds (``None``: none).

    Returns
    -------
    int
        ``value`` as a Python int.

    Raises
    ------
    ValueError
        Naming ``name``, the allowed range and the value given.
    """
    ok = isinstance(value, (int, np.integer)) or (
        isinstance(value, (float, np.floating)) and math.isfinite(value) and float(value).is_integer()
    )
    if isinstance(value, (bool, np.bool_)) or not ok:
        raise ValueError(f"{name} must be an integer{_range(minimum, maximum)}; got {value!r}")
    out = int(value)
    if (minimum is not None and out < minimum) or (maximum is not None and out > maximum):
        raise ValueError(f"{name} must be an integer{_range(minimum, maximum)}; got {value!r}")
    return out


def check_real(
    value,
    name: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    allow_inf: bool = False,
) -> float:
    """``value`` as a float in the given range (finite unless ``allow_inf``); a bool, NaN, or anything not
    a real number is refused.

    Parameters
    ----------
    value, name
        As :func:`check_int` takes them.
    low, high : float or None
        Bounds (``None``: none).
    low_open, high_open : bool
        Whether the bound itself is excluded.
    allow_inf : bool
        Whether ``+-inf`` is accepted (within the bounds).

    Returns
    -------
    float
        ``value`` as a Python float.

    Raises
    ------
    ValueError
        As :func:`check_int`'s, with the allowed interval.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a real number{_interval(low, high, low_open, high_open)}; got {value!r}")
    out = float(value)
    bad = math.isnan(out) or (math.isinf(out) and not allow_inf)
    if low is not None:
        bad |= out <= low if low_open else out < low
    if high is not None:
        bad |= out >= high if high_open else out > high
    if bad:
        raise ValueError(
            f"{name} must be a {'' if allow_inf else 'finite '}number"
            f"{_interval(low, high, low_open, high_open)}; got {value!r}"
        )
    return out


def check_memory(doubles: dict) -> None:
    """Refuse arrays that would not fit in this machine's memory, before any is allocated.

    Parameters
    ----------
    doubles : dict of str to int
        ``{what: number of float64 values}`` of the arrays a call is about to allocate.

    Raises
    ------
    ValueError
        Naming each part and its size when the total exceeds the physical memory.
    """
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # no such query here: leave it to the allocator
        return
    need = 8 * sum(doubles.values())
    if need > total:
        parts = ", ".join(f"{k} {8 * v / 2**30:.3g} GiB" for k, v in doubles.items() if v)
        raise ValueError(
            f"this run needs {need / 2**30:.3g} GiB ({parts}), more than this machine's "
            f"{total / 2**30:.3g} GiB: record fewer samples or maxima, or run fewer paths per call "
            f"(a sweep's chunks)"
        )


def _range(minimum, maximum) -> str:
    if minimum is not None and maximum is not None:
        return f" in [{minimum}, {maximum}]"
    if minimum is not None:
        return f" >= {minimum}"
    return f" <= {maximum}" if maximum is not None else ""


def _interval(low, high, low_open, high_open) -> str:
    if low is not None and high is not None:
        return f" in {'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
    if low is not None:
        return f" {'>' if low_open else '>='} {low}"
    return f" {'<' if high_open else '<='} {high}" if high is not None else ""
