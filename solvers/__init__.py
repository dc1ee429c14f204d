"""Generic compiled batch integrators; they know nothing about gears."""

from . import random
from .arguments import Options
from .chunks import chunk_size_for
from .engine import ADAPTIVE_METHODS, FIXED_STEP_METHODS, METHODS, Solution, solve
from .kernels import STATUS_MEANINGS
from .perturbations import OUParam, PiecewiseNormal, WhiteNoiseParam
from .recorders import (
    Crossings,
    FirstPassage,
    Histogram,
    Maxima,
    Moments,
    PhaseSection,
    Samples,
    StepRecorder,
    Tangent,
    Variational,
)
from .schemes import METHOD_TABLE, Method, check_method
from .system import System
from .tableau import DOPRI5, EULER, HEUN, RK4, TABLEAUX, Tableau, max_stable_step

__all__ = [
    "Options",
    "System",
    "Samples",
    "Maxima",
    "Tangent",
    "Variational",
    "Moments",
    "Histogram",
    "StepRecorder",
    "FirstPassage",
    "Crossings",
    "PhaseSection",
    "PiecewiseNormal",
    "WhiteNoiseParam",
    "OUParam",
    "random",
    "Method",
    "METHOD_TABLE",
    "check_method",
    "EULER",
    "HEUN",
    "Solution",
    "solve",
    "chunk_size_for",
    "Tableau",
    "RK4",
    "DOPRI5",
    "TABLEAUX",
    "max_stable_step",
    "METHODS",
    "FIXED_STEP_METHODS",
    "ADAPTIVE_METHODS",
    "STATUS_MEANINGS",
    "scipy_rhs",
    "solve_ivp_path",
]


def __getattr__(name):
    # the scipy reference adapters import scipy.integrate: only when asked for
    if name in ("scipy_rhs", "solve_ivp_path", "reference"):
        from importlib import import_module

        reference = import_module(".reference", __name__)
        return reference if name == "reference" else getattr(reference, name)
    raise AttributeError(f"module 'solvers' has no attribute {name!r}")
