"""Per-path status: the codes the engine sets, the Dataset variable, and their counts.

Codes (:data:`solvers.STATUS_MEANINGS`): 0 ``ok``; 1 ``nonfinite`` and 2
``beyond_bound`` (the path diverged); 3 ``step_underflow`` and 4 ``max_steps``
(adaptive step control gave up); 5 ``nonfinite_output`` (the state stayed
finite, a recorded output did not: an overflowing tangent vector, say). A path
with a non-zero status has NaN outputs; the other paths of the batch are
unaffected.
"""

from __future__ import annotations

import warnings

import numpy as np

import solvers

MEANINGS = tuple(solvers.STATUS_MEANINGS.split())


FLAG_VALUES = np.arange(len(MEANINGS), dtype=np.int8)


def status_variable(status: np.ndarray, dims: tuple) -> tuple:
    """The ``status`` Dataset variable with CF flag attributes.

    Parameters
    ----------
    status : ndarray of int8
        The engine's per-path codes (``solvers.STATUS_MEANINGS``).
    dims : tuple of str
        Its dimensions.

    Returns
    -------
    tuple
        ``(dims, status, attrs)``.
    """
    return (
        dims,
        np.asarray(status, dtype=np.int8),
        {"long_name": "path status", "flag_values": FLAG_VALUES, "flag_meanings": solvers.STATUS_MEANINGS},
    )


def status_counts(*statuses) -> dict:
    """The number of paths of each status over one or more status arrays, every code listed.

    Parameters
    ----------
    *statuses : ndarray or xarray.DataArray

    Returns
    -------
    dict of str to int
        ``{meaning: number of paths}``.
    """
    counts = dict.fromkeys(MEANINGS, 0)
    for status in statuses:
        values = np.asarray(status).ravel()
        for code, name in enumerate(MEANINGS):
            counts[name] += int(np.count_nonzero(values == code))
    return counts


def status_summary(counts: dict) -> str:
    """One line such as ``"120 paths: 118 ok, 2 beyond_bound"``; the codes with no path are left out.

    Parameters
    ----------
    counts : dict of str to int
        As :func:`status_counts` returns them.

    Returns
    -------
    str
    """
    total = sum(counts.values())
    parts = [f"{n} {name}" for name, n in counts.items() if n]
    return f"{total} path{'' if total == 1 else 's'}: " + (", ".join(parts) if parts else "none")


class DivergedBeforeEventWarning(UserWarning):
    """Paths stopped (diverged) before the event an analysis reads from them: neither seen nor censored."""


def warn_diverged_before(count: int, total: int, event: str, analysis: str, variable: str) -> None:
    """Warn, naming how many, where paths were stopped before their first event was seen.

    Such a path is neither an event (it was never seen to happen) nor censored at the end of the run (it
    was not watched to the end), so an analysis reports it apart and leaves it out of its fractions and
    survival curves.

    Parameters
    ----------
    count : int
        Paths stopped before the event.
    total : int
        Paths of the run.
    event : str
        The event, in words (``"crossed the level"``).
    analysis : str
        The analysis, named in the message.
    variable : str
        The result's variable that holds the counts.
    """
    if count:
        warnings.warn(
            f"{analysis}: {int(count)} of {int(total)} paths diverged (status not ok) before they {event}; "
            f"they are reported apart ({variable!r}: neither counted nor censored) and left out of the "
            "fractions and survival curves",
            DivergedBeforeEventWarning,
            stacklevel=3,
        )
