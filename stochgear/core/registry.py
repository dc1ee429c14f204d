"""The analyses, registered where they are defined: their names in manifests, what :func:`stochgear.rerun`
replays, and the flat keywords of the earlier signatures, accepted for one release.

An analysis is a function ``f(system, values=None, run=None, *, parameter=None, **options)`` decorated with
:func:`analysis`. Before, the run's description (``noise=``, ``realisations=``, ``seed=``, ...) and a user
system's (``params=``, ``x0=``, ...) were keywords of every analysis; such a call still runs, with a
``DeprecationWarning`` that shows the new spelling, and gives the same bits.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import inspect
import warnings
from collections.abc import Callable
from dataclasses import dataclass, fields

import solvers
from stochgear.core.model import Model, ModelBase, as_model
from stochgear.core.run import Run, as_run

ANALYSES: dict[str, Analysis] = {}
RUN_KEYWORDS = tuple(f.name for f in fields(Run))
SYSTEM_KEYWORDS = ("model", "x0", "params", "constants", "period", "response")


@dataclass(frozen=True)
class Analysis:
    """A registered analysis.

    Attributes
    ----------
    name : str
        Its name in manifests.
    function : callable
        The analysis.
    replay : callable or None
        ``replay(inputs) -> dict`` turns a manifest's flat inputs into the analysis' own options where they
        differ from its keywords (``None``: the inputs that name a keyword are passed as they are).
    groups : dict
        Option objects the earlier flat keywords fold into: ``{keyword: (class, {old name: field})}``.
    """

    name: str
    function: Callable
    replay: Callable | None
    groups: dict
    stamps: bool = True

    @property
    def grouped(self) -> dict:
        """The flat names of the earlier signature that fold into an option object: ``{old: (keyword, class,
        field)}``.

        Returns
        -------
        dict
        """
        return {old: (key, cls, new) for key, (cls, names) in self.groups.items() for old, new in names.items()}


def analysis(name: str, *, replay: Callable | None = None, groups: dict | None = None, stamps: bool = True) -> Callable:
    """Register an analysis under ``name`` and accept, for one release, the flat keywords of its old signature.

    Parameters
    ----------
    name : str
        The analysis' name in manifests (:func:`stochgear.rerun` finds it by this name).
    replay : callable or None
        As ``Analysis.replay``.
    groups : dict or None
        As ``Analysis.groups``.
    stamps : bool
        Whether its results carry a manifest (and so can be rerun).

    Returns
    -------
    callable
        The decorator.
    """

    def register(function: Callable) -> Callable:  # numpydoc ignore=GL08
        own = inspect.signature(function).parameters
        grouped = {old: (key, cls, new) for key, (cls, names) in (groups or {}).items() for old, new in names.items()}

        @functools.wraps(function)
        def wrapper(*args, **kwargs):  # numpydoc ignore=GL08
            moved = {k: kwargs.pop(k) for k in list(kwargs) if _is_old(k, own, grouped, kwargs)}
            if moved:
                args, kwargs = _fold(name, function, args, kwargs, moved, grouped)
            return function(*args, **kwargs)

        ANALYSES[name] = Analysis(name, wrapper, replay, dict(groups or {}), stamps)
        return wrapper

    return register


def _is_old(key: str, own, grouped: dict, kwargs: dict) -> bool:
    """Whether ``key`` is a keyword of the earlier signature that is not one of the analysis' own now."""
    if key in grouped and key in own:  # a name both used, now for an option object: old when not that object
        cls = grouped[key][1]
        return not isinstance(kwargs[key], cls) and kwargs[key] is not None
    return key not in own and (key in RUN_KEYWORDS or key in SYSTEM_KEYWORDS or key in grouped or key == "eps")


def _fold(name: str, function: Callable, args: tuple, kwargs: dict, moved: dict, grouped: dict) -> tuple:
    """The call with the earlier flat keywords folded into the run, the model and the option objects."""
    signature = inspect.signature(function)
    call = dict(signature.bind_partial(*args, **kwargs).arguments)
    old_names = sorted(moved)
    if "eps" in moved:  # a user system's swept values were called eps
        call["value" if "values" not in signature.parameters else "values"] = moved.pop("eps")
    run_part = {k: moved.pop(k) for k in list(moved) if k in RUN_KEYWORDS}
    system_part = {k: moved.pop(k) for k in list(moved) if k in SYSTEM_KEYWORDS}
    spelled = {}
    if run_part:
        call["run"] = as_run(call.get("run")).replace(**run_part)
        spelled["run"] = "run=sg.Run(" + ", ".join(f"{k}=..." for k in run_part) + ")"
    if system_part:
        call["system"] = _model_with(call.get("system"), system_part)
        spelled["system"] = "the system as a stochgear.Model or stochgear.Gear with " + ", ".join(system_part)
    call.update(_fold_into(signature, call, moved, grouped))
    for key in dict.fromkeys(grouped[old][0] for old in moved):
        fields_ = ", ".join(f"{grouped[old][2]}=..." for old in moved if grouped[old][0] == key)
        spelled[key] = f"{key}=sg.{grouped[next(o for o in moved if grouped[o][0] == key)][1].__name__}({fields_})"
    warnings.warn(
        f"{name}: the keywords {', '.join(old_names)} of the old signature go in the next release; "
        f"pass {', '.join(spelled.values())}",
        DeprecationWarning,
        stacklevel=3,
    )
    return (), call


def _model_with(system, part: dict) -> ModelBase:
    """The model of the earlier spelling: a bare ``solvers.System`` with its ``params``, ``x0``, ... keywords,
    or a model with some fields changed (a user model's ``x0``; the gear's ``model``, its form, or ``x0``)."""
    if isinstance(system, solvers.System):
        return Model(
            system,
            params=part.get("params"),
            constants=() if part.get("constants") is None else part["constants"],
            period=1.0 if part.get("period") is None else part["period"],
            x0=part.get("x0"),
            response=part.get("response", 0),
        )
    model = as_model(system)
    try:
        return model.replace(**part)
    except TypeError:
        raise ValueError(f"{model.name} takes none of {sorted(part)}") from None


def _fold_into(signature: inspect.Signature, call: dict, flat: dict, grouped: dict) -> dict:
    """The option objects with the flat values folded in, each from the call's object or the default."""
    out = {}
    for old, value in flat.items():
        key, cls, new = grouped[old]
        current = out.get(key, call.get(key, signature.parameters[key].default))
        current = current if isinstance(current, cls) else cls()
        out[key] = dataclasses.replace(current, **{new: value})
    return out


def fold_groups(entry: Analysis, options: dict) -> dict:
    """``options`` with the flat names of :attr:`Analysis.grouped` folded into their option objects (what a
    manifest's inputs hold: it records the options field by field).

    Parameters
    ----------
    entry : Analysis
    options : dict

    Returns
    -------
    dict
    """
    grouped = entry.grouped
    signature = inspect.signature(entry.function)
    flat = {k: v for k, v in options.items() if k in grouped and not isinstance(v, grouped[k][1])}
    rest = {k: v for k, v in options.items() if k not in flat}
    return rest | _fold_into(signature, rest, flat, grouped)


def registered() -> dict[str, Analysis]:
    """Every analysis whose results carry a manifest, by name: the modules of the analyses' one table
    (:data:`stochgear.analysis.ANALYSES`) imported first, so that a fresh process finds them all.

    Returns
    -------
    dict

    Raises
    ------
    RuntimeError
        Where a module of the table does not register the analysis it is listed with.
    """
    from stochgear.analysis import ANALYSES as TABLE

    for name, module in TABLE.items():
        importlib.import_module(f"stochgear.analysis.{module}")
        if name not in ANALYSES:
            raise RuntimeError(f"stochgear.analysis.{module} does not register the analysis {name!r} it is listed with")
    return {name: entry for name, entry in ANALYSES.items() if entry.stamps}
