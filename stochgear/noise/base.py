r"""The interface of a reading of "random perturbation" (:class:`NoiseModel`), and :class:`Deterministic`.

A noise model says how the perturbation ``epsD(t)`` of one *target* parameter
is drawn on each realisation. The target is a parameter name of the system the
run integrates, or its row index; it is resolved against the system's
parameter names when the run is built (:func:`stochgear.core.problem.build_problem`).
For the gear models the per-path parameters all enter the drift affinely:
``"eps"`` (stiffness amplitude), ``"FT"`` (mean force: an
input-torque fluctuation), ``"Fe"`` (error amplitude), ``"z55"`` (mesh
damping) and ``"b"`` (backlash, through the mesh force). ``"w"`` (the mesh
frequency) runs the gear's phase form (:data:`stochgear.models.gear.forms.HELICAL_PHASE`,
:data:`~stochgear.models.gear.forms.SPUR_PHASE`): the mesh phase ``theta`` is a state
with ``theta' = w`` plus the reading's perturbation, the forcing reads
``cos(theta)`` and ``sin(theta + phi_h)``, and the section is taken where
``theta`` reaches a multiple of ``2 pi``.

Randomness is counter-based (:mod:`solvers.random`): the draws of realisation
``r`` are a pure function of ``(seed, r, draw number)``, so a realisation is
the same whatever the number of realisations, the batch, chunking or thread
count. Realisation ``r`` uses the same noise at every eps of a sweep (common
random numbers across the diagram).

Interface for a model of your own: subclass :class:`NoiseModel`, validate in
``__post_init__``, and implement ``prepare(P, realisation, seed, period, row)``:
given the per-path parameters ``P`` (n_params, n_paths), each path's
realisation index and the target's parameter row, return ``(P_new, engine)`` where ``P_new`` holds any
per-realisation constant offsets and ``engine`` is a dict of keywords for
:func:`solvers.solve` (``{}``, ``{"perturbation": PiecewiseNormal(...)}`` or
``{"noise": WhiteNoiseParam(...) / OUParam(...)}``). Set ``default_method`` and
``engine_kind``, and return the extreme offsets from ``offset_range`` (for the
negative-stiffness warning).

Matching rule between readings (used by :meth:`stochgear.noise.readings.WhiteNoise.matched`): an OU
perturbation with variance ``sigma^2`` and correlation time ``tau`` has the
spectral intensity ``2 sigma^2 tau``; white noise of intensity
``s = sigma sqrt(2 tau)`` has the same low-frequency power. ``tau -> inf``
recovers the constant sample, ``tau -> 0`` at fixed ``s`` the white noise.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

import solvers


@dataclass(frozen=True)
class NoiseModel:
    """Base class: a perturbation of the parameter ``target`` (keyword only, required: a parameter name of the
    system the run integrates, or its row index)."""

    target: str | int | None = field(default=None, kw_only=True)

    def __post_init__(self):
        if self.target is None and self.is_random:
            raise ValueError(
                f"{type(self).__name__} needs target=: the parameter it perturbs, a name of the system's "
                "param_names (the gear's stiffness amplitude: target='eps') or a row index"
            )
        if self.target is None:
            return
        if isinstance(self.target, (int, np.integer)) and not isinstance(self.target, bool):
            if self.target < 0:
                raise ValueError(f"noise target as a parameter row index must be >= 0; got {self.target}")
        elif not (isinstance(self.target, str) and self.target.isidentifier()):
            raise ValueError(f"noise target must be a parameter name or a parameter row index; got {self.target!r}")

    def target_row(self, system: solvers.System) -> int:
        """The parameter row of ``target`` in ``system``.

        Parameters
        ----------
        system : solvers.System

        Returns
        -------
        int
            The target's row in ``system``'s per-path parameters.

        Raises
        ------
        ValueError
            When ``target`` names no parameter of ``system``, or its row index is out of range.
        """
        names = system.param_names
        if isinstance(self.target, str):
            if self.target not in names:
                raise ValueError(system.not_a_parameter(self.target, "noise target") + " (or a row index)")
            return names.index(self.target)
        if self.target >= len(names):
            raise ValueError(f"noise target row {self.target} is beyond the {len(names)} parameters {names}")
        return int(self.target)

    default_method = "rk4"
    engine_kind = "none"  # what the engine integrates: none, piecewise, white, ou
    calculus = None

    @property
    def is_random(self) -> bool:
        """Whether the model draws anything (``False`` only for :class:`Deterministic`).

        Returns
        -------
        bool
        """
        return True

    def describe(self) -> dict:
        """Name and parameters, for the manifest.

        Returns
        -------
        dict
            ``{"model": class name, field: value, ...}``.
        """
        return {"model": type(self).__name__, **asdict(self)}

    def prepare(self, P: np.ndarray, realisation: np.ndarray, seed: int, period: float, row: int):
        """``(P_new, engine keywords)`` for the paths; see the module docstring.

        Parameters
        ----------
        P : ndarray (n_params, n_paths)
            Per-path parameters (not modified).
        realisation : ndarray (n_paths,) of int
            Each path's realisation index.
        seed : int
        period : float
            The forcing period (the per-cycle reading redraws once per period).
        row : int
            The target's parameter row.
        """
        raise NotImplementedError

    def offset_range(self, realisation: np.ndarray, seed: int, row: int = 0) -> np.ndarray:
        """The extreme values of the target's offset a run can meet (for the stiffness warning).

        Parameters
        ----------
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        row : int
            The target's parameter row (its draws' stream).

        Returns
        -------
        ndarray (k,)
            Offsets of the target from its base value.
        """
        return np.zeros(1)

    def inspect(self, realisation: np.ndarray, seed: int, n_cycles: int, row: int = 0):
        """The drawn values as an ``xarray.DataArray`` for the result, or ``None``.

        Parameters
        ----------
        realisation, seed, row
            As :meth:`offset_range`.
        n_cycles : int
            Forcing periods of the run.

        Returns
        -------
        xarray.DataArray or None
        """
        return None


def check_sigma(sigma, truncate) -> None:
    """Refuse a ``sigma`` that is not finite and >= 0 or a ``truncate`` that is not > 0.

    Parameters
    ----------
    sigma, truncate : float

    Raises
    ------
    ValueError
        Naming the argument.
    """
    if not (np.isfinite(sigma) and sigma >= 0):
        raise ValueError(f"sigma must be finite and >= 0; got {sigma}")
    if not (truncate > 0):
        raise ValueError(f"truncate must be > 0 (in units of sigma; inf for none); got {truncate}")


@dataclass(frozen=True)
class Deterministic(NoiseModel):
    """No perturbation (``target`` is not needed)."""

    def describe(self) -> dict:
        """``{"model": "Deterministic"}``: nothing is drawn, so no target is named.

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.describe`.
        """
        return {"model": type(self).__name__}

    @property
    def is_random(self) -> bool:
        """``False``: nothing is drawn.

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.is_random`.
        """
        return False

    def prepare(self, P, realisation, seed, period, row):
        """``P`` unchanged, no engine keyword.

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.prepare`.
        """
        return P, {}
