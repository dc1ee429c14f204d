"""The arguments of :func:`solvers.solve` sorted by kind: what a run records, what noise it carries, and
how it steps and guards its paths.

``solve(system, x0, params, constants, t_span=..., method=..., dt=..., record=..., noise=..., options=...)``
takes every recorder in one sequence (``record``), every noise in another (``noise``) and the step control
and safety limits in one :class:`Options`. Each recorder and noise is told by its type, so the order within a
sequence does not matter, except among the :class:`~solvers.recorders.Samples` (and the step recorders),
whose results keep the order given.

The keywords of the earlier signature (``samples=``, ``maxima=``, ``tangent=``, ``variational=``,
``moments=``, ``histograms=``, ``recorders=``, ``perturbation=``, ``rtol=``, ``atol=``, ``max_steps=``,
``bound=``, ``chunk_size=``) are accepted for one release, with a ``DeprecationWarning``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from typing import NamedTuple

from .perturbations import OUParam, PiecewiseNormal, WhiteNoiseParam
from .recorders import Histogram, Maxima, Moments, Samples, StepRecorder, Tangent, Variational


@dataclass(frozen=True)
class Options:
    """How a run steps and guards its paths; each value is checked by :func:`solvers.solve`.

    Attributes
    ----------
    rtol, atol : float
        Relative and absolute tolerances of ``dopri5``, ``> 0``.
    max_steps : int
        Steps a ``dopri5`` path may take before it is stopped and flagged ``max_steps``.
    bound : float
        A path whose state leaves ``|x_k| <= bound`` is stopped and flagged (``inf``: none).
    chunk_size : int or None
        Paths per compiled call (default: :func:`solvers.chunks.chunk_size_for`; at most
        :data:`solvers.chunks.LANES` for fixed steps).
    compile : {"optimised", "development", "auto"} or None
        How the kernel is compiled (:mod:`solvers.development`): with the system's functions inlined
        (``"optimised"``), or called through pointers from an engine compiled once per state dimension, so
        that a changed drift compiles in about a second and runs several times slower (``"development"``);
        ``"auto"`` takes the optimised kernel where it is compiled and development mode while the
        system's functions keep changing. ``None``: the environment variable ``STOCHGEAR_COMPILE``, else
        ``"optimised"``.
    keep_before_stop : bool
        A path stopped because its state left the bound or went non-finite (status ``nonfinite`` or
        ``beyond_bound``) keeps the samples it recorded before the stop (NaN after it), for an analysis that
        reads events up to a divergence (residence times); by default every record of a flagged path is NaN.
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    max_steps: int = 50_000_000
    bound: float = 1e6
    chunk_size: int | None = None
    compile: str | None = None
    keep_before_stop: bool = False


class Records(NamedTuple):
    """The recorders of a run, by kind (each ``None`` or empty where absent).

    Attributes
    ----------
    samples : tuple of Samples
    maxima : Maxima or None
    tangent : Tangent or None
    variational : Variational or None
    moments : Moments or None
    histograms : tuple of Histogram
    recorders : tuple of StepRecorder
    """

    samples: tuple
    maxima: Maxima | None
    tangent: Tangent | None
    variational: Variational | None
    moments: Moments | None
    histograms: tuple
    recorders: tuple


_SINGLE = {"maxima": Maxima, "tangent": Tangent, "variational": Variational, "moments": Moments}
_RECORD_TYPES = (Samples, Maxima, Tangent, Variational, Moments, Histogram, StepRecorder)
_OPTIONS = ("rtol", "atol", "max_steps", "bound", "chunk_size")
_LEGACY_RECORDS = ("samples", "maxima", "tangent", "variational", "moments", "histograms", "recorders")


def _items(value) -> tuple:
    """``value`` as a tuple, the ``None`` entries of a sequence left out."""
    items = () if value is None else tuple(value) if isinstance(value, (list, tuple)) else (value,)
    return tuple(item for item in items if item is not None)


def sort_records(record) -> Records:
    """``record`` (one recorder, a sequence of them, or ``None``) sorted by kind.

    Parameters
    ----------
    record : recorder, sequence of recorders, or None
        ``None`` entries are left out. :class:`~solvers.recorders.Samples`, :class:`~solvers.recorders.Maxima`,
        :class:`~solvers.recorders.Tangent`, :class:`~solvers.recorders.Variational`,
        :class:`~solvers.recorders.Moments`, :class:`~solvers.recorders.Histogram` or a
        :class:`~solvers.recorders.StepRecorder`; at most one each of the maxima, tangent, variational and
        moments recorders.

    Returns
    -------
    Records

    Raises
    ------
    ValueError
        Naming ``record`` and the allowed types, or the recorder given twice.
    """
    items = _items(record)
    for item in items:
        if not isinstance(item, _RECORD_TYPES):
            allowed = ", ".join(t.__name__ for t in _RECORD_TYPES)
            raise ValueError(f"record must hold {allowed} objects; got {type(item).__name__}")
    single = {}
    for name, kind in _SINGLE.items():
        found = [item for item in items if isinstance(item, kind)]
        if len(found) > 1:
            raise ValueError(f"record holds {len(found)} {kind.__name__} recorders; a run takes at most one")
        single[name] = found[0] if found else None
    return Records(
        samples=tuple(item for item in items if isinstance(item, Samples)),
        histograms=tuple(item for item in items if isinstance(item, Histogram)),
        recorders=tuple(item for item in items if isinstance(item, StepRecorder)),
        **single,
    )


def sort_noise(noise) -> tuple[tuple, tuple]:
    """``noise`` split into the continuous noises and the piecewise redraws.

    Parameters
    ----------
    noise : WhiteNoiseParam, OUParam, PiecewiseNormal, a sequence of them, or None

    Returns
    -------
    continuous : tuple of WhiteNoiseParam and OUParam
    piecewise : tuple of PiecewiseNormal

    Raises
    ------
    ValueError
        Naming ``noise`` and the allowed types.
    """
    items = _items(noise)
    for item in items:
        if not isinstance(item, (WhiteNoiseParam, OUParam, PiecewiseNormal)):
            raise ValueError(
                "noise must be WhiteNoiseParam, OUParam or PiecewiseNormal, a sequence of them, or None; "
                f"got {type(item).__name__}"
            )
    piecewise = tuple(item for item in items if isinstance(item, PiecewiseNormal))
    return tuple(item for item in items if not isinstance(item, PiecewiseNormal)), piecewise


def fold_legacy(record, noise, options: Options, legacy: dict) -> tuple:
    """The earlier signature's keywords folded into ``record``, ``noise`` and ``options``, with a
    ``DeprecationWarning`` that names the new form.

    Parameters
    ----------
    record, noise
        As given to :func:`solvers.solve`.
    options : Options
    legacy : dict
        The other keywords given.

    Returns
    -------
    record : tuple
    noise : tuple
    options : Options

    Raises
    ------
    TypeError
        For a keyword that is neither a field of the earlier signature nor of this one.
    """
    unknown = sorted(set(legacy) - set(_LEGACY_RECORDS) - set(_OPTIONS) - {"perturbation"})
    if unknown:
        raise TypeError(f"solve() got unexpected keyword arguments {unknown}")
    if not legacy:
        return record, noise, options
    warnings.warn(
        f"solve({', '.join(f'{k}=' for k in legacy)}) is deprecated: give the recorders as record=[...], the "
        "piecewise perturbations among noise=[...] and the tolerances and limits as options=solvers.Options(...)",
        DeprecationWarning,
        stacklevel=3,
    )
    record = _items(record) + tuple(item for name in _LEGACY_RECORDS for item in _items(legacy.get(name)))
    noise = _items(noise) + _items(legacy.get("perturbation"))
    options = replace(options, **{name: legacy[name] for name in _OPTIONS if name in legacy})
    return record, noise, options
