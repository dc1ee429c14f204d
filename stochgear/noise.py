r"""Readings of the paper's "random perturbation of the mesh-stiffness amplitude" (see the
README's readings section).

A noise model says how the perturbation ``epsD(t)`` of one *target* parameter
is drawn on each realisation. The target is a parameter name of the system the
run integrates, or its row index; it is resolved against the system's
parameter names when the run is built (:func:`stochgear.ensemble.build_problem`).
For the gear models the per-path parameters all enter the drift affinely:
``"eps"`` (stiffness amplitude, the default), ``"FT"`` (mean force: an
input-torque fluctuation), ``"Fe"`` (error amplitude), ``"z55"`` (mesh
damping) and ``"b"`` (backlash, through the mesh force). ``"w"`` (the mesh
frequency) runs the gear's phase form (:data:`stochgear.models.HELICAL_PHASE`,
:data:`~stochgear.models.SPUR_PHASE`): the mesh phase ``theta`` is a state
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

Matching rule between readings (used by :meth:`WhiteNoise.matched`): an OU
perturbation with variance ``sigma^2`` and correlation time ``tau`` has the
spectral intensity ``2 sigma^2 tau``; white noise of intensity
``s = sigma sqrt(2 tau)`` has the same low-frequency power. ``tau -> inf``
recovers the constant sample, ``tau -> 0`` at fixed ``s`` the white noise.
"""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass, field

import numpy as np

import solvers
from solvers import random as rnd


class NegativeStiffnessWarning(UserWarning):
    """A realisation's stiffness amplitude can leave [0, 1], so 1 - (eps + epsD) cos(w t) can turn negative."""


@dataclass(frozen=True)
class NoiseModel:
    """Base class: a perturbation of the parameter ``target`` (keyword only)."""

    target: str = field(default="eps", kw_only=True)

    def __post_init__(self):
        if isinstance(self.target, (int, np.integer)) and not isinstance(self.target, bool):
            if self.target < 0:
                raise ValueError(f"noise target as a parameter row index must be >= 0; got {self.target}")
        elif not (isinstance(self.target, str) and self.target.isidentifier()):
            raise ValueError(
                "noise target must be a parameter name (the gear: 'eps', 'FT', 'Fe', 'z55', 'b' or 'w') "
                f"or a parameter row index; got {self.target!r}"
            )

    def target_row(self, system: solvers.System) -> int:
        """The parameter row of ``target`` in ``system``.

        Parameters
        ----------
        system : solvers.System

        Returns
        -------
        int

        Raises
        ------
        ValueError
            When ``target`` names no parameter of ``system``, or its row index is out of range.
        """
        names = system.param_names
        if isinstance(self.target, str):
            if self.target not in names:
                raise ValueError(
                    f"noise target must be one of the parameters {names} of {system.name!r} "
                    f"(or a row index); got {self.target!r}"
                )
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
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        n_cycles : int
            Forcing periods of the run.
        row : int
            The target's parameter row (its draws' stream).

        Returns
        -------
        xarray.DataArray or None
        """
        return None


def _check_sigma(sigma, truncate):
    if not (np.isfinite(sigma) and sigma >= 0):
        raise ValueError(f"sigma must be finite and >= 0; got {sigma}")
    if not (truncate > 0):
        raise ValueError(f"truncate must be > 0 (in units of sigma; inf for none); got {truncate}")


@dataclass(frozen=True)
class Deterministic(NoiseModel):
    """No perturbation: ``epsD = 0``."""

    @property
    def is_random(self) -> bool:
        """``False``: nothing is drawn.

        Returns
        -------
        bool
        """
        return False

    def prepare(self, P, realisation, seed, period, row):
        """``P`` unchanged, no engine keyword.

        Parameters
        ----------
        P : ndarray (n_params, n_paths)
            The per-path parameters.
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        period : float
            The forcing period (the interval of a per-cycle redraw).
        row : int
            The target's parameter row.

        Returns
        -------
        P : ndarray (n_params, n_paths)
            The parameters the paths run with.
        noise : dict
            The keyword ``solve`` takes for it (``noise=`` or ``perturbation=``), empty for none.
        """
        return P, {}


@dataclass(frozen=True)
class ConstantSample(NoiseModel):
    r"""The paper's reading: one draw ``epsD ~ N(0, sigma^2)`` per realisation, held for the whole run.

    The draw is truncated to ``|epsD| <= truncate * sigma`` by resampling (not
    clipping), so its standard deviation is that of the truncated law
    (0.9866 sigma at 3 sigma).
    """

    sigma: float = 0.03
    truncate: float = 3.0

    def __post_init__(self):
        super().__post_init__()
        _check_sigma(self.sigma, self.truncate)

    def draws(self, realisation, seed: int, row: int = 0) -> np.ndarray:
        """``epsD`` (the target's offset) of each realisation: ``sigma z``, ``z`` the truncated normal of the
        realisation's constant stream for the target's row (``target_stream(STREAM_CONSTANT, row)``).

        Parameters
        ----------
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        row : int
            The target's parameter row.

        Returns
        -------
        ndarray (n_paths,)
        """
        r = np.atleast_1d(np.asarray(realisation, dtype=np.int64))
        z = rnd.truncated_normals(
            np.uint64(rnd.check_seed(seed)),
            r,
            rnd.target_stream(rnd.STREAM_CONSTANT, row),
            np.zeros(1, np.int64),
            float(self.truncate),
        )[0]
        return self.sigma * z

    def prepare(self, P, realisation, seed, period, row):
        """``P`` with each realisation's draw added to row ``row``; no engine keyword.

        Parameters
        ----------
        P : ndarray (n_params, n_paths)
            The per-path parameters.
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        period : float
            The forcing period (the interval of a per-cycle redraw).
        row : int
            The target's parameter row.

        Returns
        -------
        P : ndarray (n_params, n_paths)
            The parameters the paths run with.
        noise : dict
            The keyword ``solve`` takes for it (``noise=`` or ``perturbation=``), empty for none.
        """
        P = P.copy()
        P[row] += self.draws(realisation, seed, row)
        return P, {}

    def offset_range(self, realisation, seed, row=0):
        """The drawn values themselves.

        Parameters
        ----------
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        row : int
            The target's parameter row.

        Returns
        -------
        ndarray (k,)
            Offsets of the target from its base value.
        """
        return self.draws(realisation, seed, row)

    def inspect(self, realisation, seed, n_cycles, row=0):
        """The drawn constant perturbation per realisation, dims ``(realisation,)``.

        Parameters
        ----------
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        n_cycles : int
            Forcing periods of the run.
        row : int
            The target's parameter row.

        Returns
        -------
        xarray.DataArray or None
        """
        import xarray as xr

        return xr.DataArray(
            self.draws(realisation, seed, row),
            dims=("realisation",),
            attrs={"long_name": f"drawn constant perturbation of {self.target} per realisation"},
        )


@dataclass(frozen=True)
class PerCycle(NoiseModel):
    r"""A fresh truncated draw ``epsD_k ~ N(0, sigma^2)`` on every mesh cycle ``[kT, (k+1)T)``.

    The edges sit on the phase of ``cos(w t)`` (``t = kT``); no integration step
    straddles an edge (fixed steps: the edges are step boundaries; DOPRI5 lands
    on them). Between edges the system is an ODE.
    """

    sigma: float = 0.03
    truncate: float = 3.0
    engine_kind = "piecewise"

    def __post_init__(self):
        super().__post_init__()
        _check_sigma(self.sigma, self.truncate)

    def draws(self, realisation, seed: int, cycles, row: int = 0) -> np.ndarray:
        """``epsD`` per cycle and realisation: ``sigma z``, ``z`` the truncated normal of (realisation, cycle)
        in the stream of the target's row (``target_stream(STREAM_CYCLE, row)``).

        Parameters
        ----------
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        cycles : array_like of int (n_cycles,)
            Cycle numbers.
        row : int
            The target's parameter row.

        Returns
        -------
        ndarray (n_cycles, n_paths)
        """
        r = np.atleast_1d(np.asarray(realisation, dtype=np.int64))
        c = np.atleast_1d(np.asarray(cycles, dtype=np.int64))
        stream = rnd.target_stream(rnd.STREAM_CYCLE, row)
        z = rnd.truncated_normals(np.uint64(rnd.check_seed(seed)), r, stream, c, float(self.truncate))
        return self.sigma * z

    def prepare(self, P, realisation, seed, period, row):
        """``P`` unchanged and a :class:`solvers.PiecewiseNormal` perturbation of row ``row``, redrawn every period.

        Parameters
        ----------
        P : ndarray (n_params, n_paths)
            The per-path parameters.
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        period : float
            The forcing period (the interval of a per-cycle redraw).
        row : int
            The target's parameter row.

        Returns
        -------
        P : ndarray (n_params, n_paths)
            The parameters the paths run with.
        noise : dict
            The keyword ``solve`` takes for it (``noise=`` or ``perturbation=``), empty for none.
        """
        pert = solvers.PiecewiseNormal(
            param=row,
            interval=period,
            start=0.0,
            sigma=np.full(P.shape[1], self.sigma),
            realisation=realisation,
            seed=seed,
            truncate=self.truncate,
        )
        return P, {"perturbation": pert}

    def offset_range(self, realisation, seed, row=0):
        """The truncation band ``+-truncate sigma``.

        Parameters
        ----------
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        row : int
            The target's parameter row.

        Returns
        -------
        ndarray (k,)
            Offsets of the target from its base value.
        """
        return np.array([-1.0, 1.0]) * self.truncate * self.sigma

    def inspect(self, realisation, seed, n_cycles, row=0):
        """The perturbation on each mesh cycle, dims ``(realisation, cycle)``.

        Parameters
        ----------
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        n_cycles : int
            Forcing periods of the run.
        row : int
            The target's parameter row.

        Returns
        -------
        xarray.DataArray or None
        """
        import xarray as xr

        return xr.DataArray(
            self.draws(realisation, seed, np.arange(n_cycles), row),
            dims=("cycle", "realisation"),
            attrs={"long_name": f"perturbation of {self.target} on mesh cycle [kT, (k+1)T)"},
        )


@dataclass(frozen=True)
class WhiteNoise(NoiseModel):
    r"""White noise on the target: ``target dt -> target dt + intensity dW``.

    The SDE is ``dx = a dt + intensity (d a / d target) dW`` in the given
    ``calculus`` (``"ito"`` or ``"stratonovich"``). For the stiffness target the
    noise direction depends on x9 only and acts on velocities, so the
    Ito-Stratonovich correction ``1/2 g' g`` vanishes; for the damping target
    it does not (:meth:`correction_drift`). Default method ``srk``.
    Use :meth:`matched` for the intensity that matches an OU reading.
    """

    intensity: float = 0.03
    calculus: str = "ito"
    default_method = "srk"
    engine_kind = "white"

    def __post_init__(self):
        super().__post_init__()
        if not (np.isfinite(self.intensity) and self.intensity >= 0):
            raise ValueError(f"intensity must be finite and >= 0; got {self.intensity}")
        if self.calculus not in solvers.perturbations.CALCULI:
            raise ValueError(f"calculus must be one of {solvers.perturbations.CALCULI}; got {self.calculus!r}")

    @classmethod
    def matched(cls, sigma: float, tau: float, **kwargs) -> WhiteNoise:
        """White noise at the zero-frequency intensity of ``Coloured(sigma, tau)``: ``s = sigma sqrt(2 tau)``.

        Parameters
        ----------
        sigma : float
            The OU process's standard deviation.
        tau : float
            Its correlation time.
        **kwargs
            Other fields of :class:`WhiteNoise` (``calculus``, ``target``, ``method``).

        Returns
        -------
        WhiteNoise
        """
        _check_sigma(sigma, 1.0)
        if not (np.isfinite(tau) and tau > 0):
            raise ValueError(f"tau must be > 0; got {tau}")
        return cls(intensity=float(sigma * np.sqrt(2.0 * tau)), **kwargs)

    def offset_range(self, realisation, seed, row=0):
        """White noise has no pointwise value: no stiffness warning.

        Parameters
        ----------
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        row : int
            The target's parameter row.

        Returns
        -------
        ndarray (k,)
            Offsets of the target from its base value.
        """
        return np.zeros(1)

    def prepare(self, P, realisation, seed, period, row):
        """``P`` unchanged and a :class:`solvers.WhiteNoiseParam` of intensity ``intensity`` on row ``row``.

        Parameters
        ----------
        P : ndarray (n_params, n_paths)
            The per-path parameters.
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        period : float
            The forcing period (the interval of a per-cycle redraw).
        row : int
            The target's parameter row.

        Returns
        -------
        P : ndarray (n_params, n_paths)
            The parameters the paths run with.
        noise : dict
            The keyword ``solve`` takes for it (``noise=`` or ``perturbation=``), empty for none.
        """
        return P, {
            "noise": solvers.WhiteNoiseParam(
                param=row,
                sigma=np.full(P.shape[1], self.intensity),
                realisation=realisation,
                seed=seed,
                calculus=self.calculus,
            )
        }

    def correction_drift(self, model, params, x, t=0.0, eps=None):
        """Ito-to-Stratonovich correction ``1/2 s^2 (d g / d x) g`` at states ``x``.

        Parameters
        ----------
        model : stochgear.models.GearModel
        params : stochgear.GearParams
            The gear (its ``eps`` unless ``eps`` is given).
        x : ndarray (dim, n)
            States.
        t : float
            Time.
        eps : float or None
            The stiffness amplitude.

        Returns
        -------
        ndarray (dim, n)
        """
        eps = params.eps if eps is None else eps
        P = model.parameters(params, np.full(x.shape[1], eps))
        q = model.constants(params)
        row = self.target_row(model.system)
        g = model.system.evaluate_noise_direction(t, x, P, q, row)
        return 0.5 * self.intensity**2 * model.system.evaluate_noise_direction(t, x, P, q, row, along=g)


@dataclass(frozen=True)
class Coloured(NoiseModel):
    r"""Ornstein-Uhlenbeck perturbation: stationary ``N(0, sigma^2)``, correlation ``exp(-|lag| / tau)``.

    Starts from the stationary law and is sampled from the exact transition
    over each step (an augmented state of the kernel); the gear between steps
    is integrated by RK4 with the perturbation interpolated linearly.
    """

    sigma: float = 0.03
    tau: float = 17.95
    default_method = "rk4"
    engine_kind = "ou"

    def __post_init__(self):
        super().__post_init__()
        _check_sigma(self.sigma, 1.0)
        if not (np.isfinite(self.tau) and self.tau > 0):
            raise ValueError(f"tau must be > 0; got {self.tau}")

    def prepare(self, P, realisation, seed, period, row):
        """``P`` unchanged and a :class:`solvers.OUParam` of ``sigma`` and ``tau`` on row ``row``.

        Parameters
        ----------
        P : ndarray (n_params, n_paths)
            The per-path parameters.
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        period : float
            The forcing period (the interval of a per-cycle redraw).
        row : int
            The target's parameter row.

        Returns
        -------
        P : ndarray (n_params, n_paths)
            The parameters the paths run with.
        noise : dict
            The keyword ``solve`` takes for it (``noise=`` or ``perturbation=``), empty for none.
        """
        return P, {
            "noise": solvers.OUParam(
                param=row, sigma=np.full(P.shape[1], self.sigma), tau=self.tau, realisation=realisation, seed=seed
            )
        }

    def offset_range(self, realisation, seed, row=0):
        """Four standard deviations: beyond, the OU value is reached with probability < 1e-4 per sample.

        Parameters
        ----------
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        row : int
            The target's parameter row.

        Returns
        -------
        ndarray (k,)
            Offsets of the target from its base value.
        """
        return np.array([-4.0, 4.0]) * self.sigma


@dataclass(frozen=True)
class Combined:
    r"""Several noise models at once, each on a target of its own: ``noise=[ConstantSample(0.03),
    WhiteNoise(0.01, target="FT"), Coloured(0.02, 17.95, target="Fe")]``.

    Each model draws from the streams of its kind and its target's row
    (:func:`solvers.random.target_stream`): its draws are the same as when it
    runs alone, and adding or removing another model leaves them unchanged. The
    white-noise models are the columns of one vector Wiener process; Milstein
    and ``srk`` need them to commute (checked when the run starts; ``em`` and
    ``heun`` take any). An OU model alongside white noise is held over each
    step of ``em``, ``milstein`` and ``heun`` and moves through the stages of
    ``srk``'s drift step.

    Attributes
    ----------
    models : tuple of NoiseModel
        At least one, none ``Deterministic``, on distinct targets, the white ones in one calculus.
    """

    models: tuple

    def __post_init__(self):
        models = tuple(self.models) if isinstance(self.models, (list, tuple)) else (self.models,)
        if not models:
            raise ValueError("noise must name at least one model; got an empty sequence")
        for model in models:
            if isinstance(model, Combined) or not isinstance(model, NoiseModel):
                raise ValueError(f"each noise must be a NoiseModel ({', '.join(NOISE_MODELS)}); got {model!r}")
            if not model.is_random:
                raise ValueError("Deterministic cannot be combined: leave it out of the list")
        targets = [m.target for m in models]
        if len(set(targets)) != len(targets):
            raise ValueError(f"two noise models on one target cannot be composed; the targets given are {targets}")
        calculi = {m.calculus for m in models if m.engine_kind == "white"}
        if len(calculi) > 1:
            raise ValueError(f"the white-noise models must share one calculus; got {sorted(calculi)}")
        object.__setattr__(self, "models", models)

    @property
    def target(self) -> tuple:
        """Every model's target.

        Returns
        -------
        tuple
        """
        return tuple(m.target for m in self.models)

    def target_row(self, system: solvers.System) -> tuple:
        """The parameter row of each model's target in ``system``.

        Parameters
        ----------
        system : solvers.System

        Returns
        -------
        tuple of int

        Raises
        ------
        ValueError
            When a target names no parameter of ``system``, or two resolve to one row.
        """
        rows = tuple(m.target_row(system) for m in self.models)
        if len(set(rows)) != len(rows):
            raise ValueError(f"two noise models on one parameter row cannot be composed; rows {list(rows)}")
        return rows

    @property
    def is_random(self) -> bool:
        """``True``.

        Returns
        -------
        bool
        """
        return True

    @property
    def default_method(self) -> str:
        """``srk`` with white noise among the models, else ``rk4``.

        Returns
        -------
        str
        """
        return "srk" if any(m.engine_kind == "white" for m in self.models) else "rk4"

    @property
    def engine_kind(self) -> tuple:
        """The engine kinds of the models that reach the engine (a constant sample does not).

        Returns
        -------
        tuple of str
        """
        return tuple(m.engine_kind for m in self.models if m.engine_kind != "none") or ("none",)

    @property
    def calculus(self) -> str | None:
        """The white-noise models' calculus (``None`` without white noise).

        Returns
        -------
        str or None
        """
        return next((m.calculus for m in self.models if m.engine_kind == "white"), None)

    def describe(self) -> dict:
        """Each model's name and parameters, for the manifest.

        Returns
        -------
        dict
            ``{"model": "Combined", "models": [model.describe(), ...]}``.
        """
        return {"model": "Combined", "models": [m.describe() for m in self.models]}

    def prepare(self, P, realisation, seed, period, row):
        """Each model's ``prepare`` in turn on its row; the engine keywords gathered into sequences.

        Parameters
        ----------
        P : ndarray (n_params, n_paths)
            The per-path parameters.
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        period : float
            The forcing period (the interval of a per-cycle redraw).
        row : tuple of int
            The targets' parameter rows (:meth:`target_row`).

        Returns
        -------
        P : ndarray (n_params, n_paths)
            The parameters the paths run with.
        noise : dict
            ``{"noise": (...), "perturbation": (...)}`` for ``solve``, the empty ones left out.
        """
        gathered = {"noise": [], "perturbation": []}
        for model, r in zip(self.models, row):
            P, engine = model.prepare(P, realisation, seed, period, r)
            for key, value in engine.items():
                gathered[key].append(value)
        return P, {key: tuple(value) for key, value in gathered.items() if value}

    def offset_range(self, realisation, seed, row):
        """The extreme offsets of the models on the stiffness amplitude ``eps`` (the others: none).

        Parameters
        ----------
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        row : tuple of int
            The targets' parameter rows.

        Returns
        -------
        ndarray (k,)
            Offsets of eps from its base value.
        """
        found = [m.offset_range(realisation, seed, r) for m, r in zip(self.models, row) if m.target == "eps"]
        return np.concatenate(found) if found else np.zeros(1)

    def inspect(self, realisation, seed, n_cycles, row):
        """The drawn values of each model that draws per realisation, by target.

        Parameters
        ----------
        realisation : ndarray of int64 (n_paths,)
            The realisation number of each path.
        seed : int
            The run's seed.
        n_cycles : int
            Forcing periods of the run.
        row : tuple of int
            The targets' parameter rows.

        Returns
        -------
        dict
            ``{target: xarray.DataArray}``.
        """
        drawn = {m.target: m.inspect(realisation, seed, n_cycles, r) for m, r in zip(self.models, row)}
        return {target: values for target, values in drawn.items() if values is not None}


NOISE_MODELS = {cls.__name__: cls for cls in (Deterministic, ConstantSample, PerCycle, WhiteNoise, Coloured)}


def check_noise(noise) -> NoiseModel:
    """The noise model a run uses.

    Parameters
    ----------
    noise : NoiseModel, Combined, a sequence of NoiseModel, or None
        ``None``: deterministic; a sequence: the models combined (:class:`Combined`).

    Returns
    -------
    NoiseModel or Combined

    Raises
    ------
    ValueError
        For anything else, naming the noise models.
    """
    if noise is None:
        return Deterministic()
    if isinstance(noise, (list, tuple)):
        return Combined(tuple(noise))
    if not isinstance(noise, (NoiseModel, Combined)):
        raise ValueError(
            f"noise must be a NoiseModel ({', '.join(NOISE_MODELS)}), a sequence of them, or None; got {noise!r}"
        )
    return noise


def targets(noise) -> tuple:
    """The targets a noise perturbs: every model's of a :class:`Combined`, else the model's own.

    Parameters
    ----------
    noise : NoiseModel or Combined

    Returns
    -------
    tuple
    """
    return noise.target if isinstance(noise, Combined) else (noise.target,)


def warn_if_stiffness_can_turn_negative(noise, eps: np.ndarray, realisation: np.ndarray, seed: int, row) -> None:
    """Warn when ``eps + epsD`` can leave [0, 1] (allowed, but the mesh stiffness then changes sign).

    Parameters
    ----------
    noise : NoiseModel or Combined
    eps : ndarray (n_eps,)
        The stiffness amplitudes of the run.
    realisation : ndarray of int64 (n_paths,)
    seed : int
    row : int or tuple of int
        The noise's parameter row(s).
    """
    if "eps" not in targets(noise) or not noise.is_random:
        return
    total = np.asarray(eps)[:, None] + noise.offset_range(realisation, seed, row)[None, :]
    worst = float(np.abs(total).max())
    if worst > 1.0:
        warnings.warn(
            f"{type(noise).__name__}: eps + epsD reaches {worst:.3f} > 1 on some realisation; "
            f"the mesh stiffness 1 - (eps + epsD) cos(w t) turns negative there",
            NegativeStiffnessWarning,
            stacklevel=3,
        )


READINGS = ("deterministic", "constant", "per-cycle", "coloured", "white")
READING_LABELS = {
    "deterministic": "deterministic",
    "constant": "constant sample (the paper)",
    "per-cycle": "per-cycle resampling",
    "coloured": "coloured (OU)",
    "white": "white, matched to the OU",
}


def reading(name: str, sigma: float, tau: float, *, target: str = "eps") -> NoiseModel:
    """The noise model of one reading at matched intensity (README, "The readings of random perturbation").

    ``constant``: ConstantSample(sigma); ``per-cycle``: PerCycle(sigma); ``coloured``: Coloured(sigma, tau);
    ``white``: WhiteNoise.matched(sigma, tau), intensity ``sigma sqrt(2 tau)``; ``deterministic``, or
    ``sigma = 0``: Deterministic().

    Parameters
    ----------
    name : str
        One of :data:`READINGS`.
    sigma : float
        Standard deviation of the perturbation.
    tau : float
        Correlation time of the coloured reading (and the white reading's match).
    target : str
        The perturbed parameter.

    Returns
    -------
    NoiseModel
    """
    if name not in READINGS:
        raise ValueError(f"reading must be one of {READINGS}; got {name!r}")
    _check_sigma(sigma, 3.0)
    if not (np.isfinite(tau) and tau > 0):
        raise ValueError(f"tau must be > 0; got {tau}")
    if name == "deterministic" or sigma == 0:
        return Deterministic(target=target)
    if name == "constant":
        return ConstantSample(sigma, target=target)
    if name == "per-cycle":
        return PerCycle(sigma, target=target)
    if name == "coloured":
        return Coloured(sigma, tau, target=target)
    return WhiteNoise.matched(sigma, tau, target=target)


def from_spec(spec: str, sigma: float, tau: float, *, target: str = "eps"):
    """The noise of a reading spec: ``READING[@TARGET][=SIGMA]``, several joined by ``+``.

    ``"constant"`` is :func:`reading` ``("constant", sigma, tau)`` on ``target``;
    ``"constant+white@FT"`` is the constant sample on ``target`` together with
    white noise on ``FT``, both at ``sigma``; ``"constant+white@FT=0.01"`` gives
    the torque noise its own intensity. Deterministic members (or ``sigma = 0``)
    drop out of a combination.

    Parameters
    ----------
    spec : str
        One member, or several joined by ``+``.
    sigma : float
        The intensity of the members that do not give their own.
    tau : float
        Correlation time of the coloured members (and the white members' match).
    target : str
        The target of the members that do not name their own.

    Returns
    -------
    NoiseModel or Combined
        The one model; a :class:`Combined` of the random members when there are several.

    Raises
    ------
    ValueError
        Naming the member and what is allowed: an unknown reading, a ``=SIGMA`` that is not a number, two
        members on one target.
    """
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"a reading spec must be a non-empty string READING[@TARGET][=SIGMA][+...]; got {spec!r}")
    models = []
    for member in spec.split("+"):
        name, _, value = member.partition("=")
        name, _, aim = name.partition("@")
        if name not in READINGS:
            raise ValueError(f"reading must be one of {', '.join(READINGS)}; got {name!r} in {spec!r}")
        try:
            level = sigma if not value else float(value)
        except ValueError:
            raise ValueError(f"=SIGMA must be a number; got {value!r} in {spec!r}") from None
        models.append(reading(name, level, tau, target=aim or target))
    random = [m for m in models if m.is_random]
    if len(models) == 1 or not random:
        return models[0]
    return Combined(tuple(random)) if len(random) > 1 else random[0]
