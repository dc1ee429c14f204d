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
        redraws), ``"white"`` (SDE, scalar noise), ``"ou"`` (coloured parameter).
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
    strong_order: float | None = None
    weak_order: float | None = None
    adaptive: bool = False


METHOD_TABLE = {
    m.name: m
    for m in (
        Method("rk4", RK4, ("none", "piecewise", "ou")),
        Method("dopri5", DOPRI5, ("none", "piecewise"), adaptive=True),
        Method("em", EULER, ("white",), ("ito",), strong_order=0.5, weak_order=1.0),
        Method("milstein", EULER, ("white",), ("ito", "stratonovich"), strong_order=1.0, weak_order=1.0),
        Method("heun", HEUN, ("white",), ("stratonovich",), strong_order=1.0, weak_order=1.0),
        # drift by RK4, then a Milstein substep for the diffusion (Lie splitting): RK4-stable
        Method("srk", RK4, ("white",), ("ito", "stratonovich"), strong_order=1.0, weak_order=1.0),
    )
}


def check_method(method: str, noise: str, calculus: str | None = None) -> Method:
    """The :class:`Method` named ``method``, checked against the noise it is asked to integrate.

    Parameters
    ----------
    method : str
        A key of :data:`METHOD_TABLE`.
    noise : str
        The run's noise kind: ``"none"``, ``"piecewise"``, ``"white"`` or ``"ou"``.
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
    m = METHOD_TABLE[method]
    if noise not in m.noises:
        fits = [
            k
            for k, v in METHOD_TABLE.items()
            if noise in v.noises and (calculus is None or calculus in v.calculi or not v.calculi)
        ]
        raise ValueError(f"method {method!r} does not integrate {noise!r} noise; use one of {fits}")
    if noise == "white" and calculus not in m.calculi:
        fits = [k for k, v in METHOD_TABLE.items() if "white" in v.noises and calculus in v.calculi]
        raise ValueError(f"method {method!r} solves {' / '.join(m.calculi)} SDEs, not {calculus}; use one of {fits}")
    return m
