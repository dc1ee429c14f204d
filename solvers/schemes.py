"""What each integration method supports, declared as data and checked before any work.

``solve`` refuses a method that cannot integrate the problem, with a message
that names what to use instead.
"""

from __future__ import annotations

from dataclasses import dataclass

from .tableau import DOPRI5, EULER, HEUN, RK4, Tableau


@dataclass(frozen=True)
class Method:
    """An integration method and its capabilities.

    Attributes
    ----------
    name : str
    tableau : Tableau
        The deterministic part (its stability region limits the step).
    noises : tuple of str
        Problem kinds it integrates: ``"none"`` (ODE), ``"piecewise"`` (ODE between
        redraws), ``"white"`` (SDE, white noise on one or more parameters), ``"ou"``
        (coloured parameters).
    alongside : tuple of str
        For an SDE method: the kinds it integrates together with white noise (an OU
        parameter is held over each step of a single-stage scheme and moves through
        the stages of ``srk``'s drift step; a piecewise redraw changes a parameter
        on its edges).
    calculi : tuple of str
        For white noise: ``"ito"`` and/or ``"stratonovich"``.
    strong_order, weak_order : float or None
        For white scalar noise (``None`` for ODE methods).
    adaptive : bool
    """

    name: str
    tableau: Tableau
    noises: tuple
    calculi: tuple = ()
    alongside: tuple = ()
    strong_order: float | None = None
    weak_order: float | None = None
    adaptive: bool = False


MIXED = ("ou", "piecewise")  # what the SDE schemes integrate together with white noise

METHOD_TABLE = {
    m.name: m
    for m in (
        Method("rk4", RK4, ("none", "piecewise", "ou")),
        Method("dopri5", DOPRI5, ("none", "piecewise"), adaptive=True),
        Method("em", EULER, ("white",), ("ito",), MIXED, strong_order=0.5, weak_order=1.0),
        Method("milstein", EULER, ("white",), ("ito", "stratonovich"), MIXED, strong_order=1.0, weak_order=1.0),
        Method("heun", HEUN, ("white",), ("stratonovich",), MIXED, strong_order=1.0, weak_order=1.0),
        # drift by RK4, then a Milstein substep for the diffusion (Lie splitting): RK4-stable
        Method("srk", RK4, ("white",), ("ito", "stratonovich"), MIXED, strong_order=1.0, weak_order=1.0),
    )
}


def check_method(method: str, noise, calculus: str | None = None) -> Method:
    """The :class:`Method` named ``method``, checked against the noise it is asked to integrate.

    Parameters
    ----------
    method : str
        A key of :data:`METHOD_TABLE`.
    noise : str or tuple of str
        The run's noise kind, ``"none"``, ``"piecewise"``, ``"white"`` or ``"ou"``, or the kinds of
        a run with several noises.
    calculus : str or None
        ``"ito"`` or ``"stratonovich"`` for white noise.

    Returns
    -------
    Method

    Raises
    ------
    ValueError
        For an unknown method, or one that does not integrate ``noise`` / ``calculus``,
        naming the methods that do.
    """
    if method not in METHOD_TABLE:
        raise ValueError(f"method must be one of {tuple(METHOD_TABLE)}; got {method!r}")
    kinds = (noise,) if isinstance(noise, str) else tuple(dict.fromkeys(noise)) or ("none",)
    m = METHOD_TABLE[method]
    if not _integrates(m, kinds, None):
        fits = [k for k, v in METHOD_TABLE.items() if _integrates(v, kinds, calculus)]
        what = kinds[0] if len(kinds) == 1 else " + ".join(kinds)
        raise ValueError(f"method {method!r} does not integrate {what!r} noise; use one of {fits}")
    if "white" in kinds and calculus not in m.calculi:
        fits = [k for k, v in METHOD_TABLE.items() if "white" in v.noises and calculus in v.calculi]
        raise ValueError(f"method {method!r} solves {' / '.join(m.calculi)} SDEs, not {calculus}; use one of {fits}")
    return m


def _integrates(m: Method, kinds: tuple, calculus: str | None) -> bool:
    """Whether ``m`` integrates a run of these noise kinds (in ``calculus``, unless ``None``)."""
    if "white" in kinds:
        if "white" not in m.noises or (calculus is not None and calculus not in m.calculi):
            return False
        return all(k in m.alongside for k in kinds if k != "white")
    return all(k in m.noises for k in kinds)
