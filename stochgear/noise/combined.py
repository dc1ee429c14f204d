"""Several readings at once, each on its own target parameter (:class:`Combined`), and the check of a run's
``noise`` argument."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import solvers
from stochgear.noise.base import Deterministic, NoiseModel
from stochgear.noise.readings import NOISE_MODELS


@dataclass(frozen=True)
class Combined:
    r"""Several noise models at once, each on a target of its own: ``noise=[ConstantSample(0.03, target="eps"),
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

        Parameters as :meth:`stochgear.noise.base.NoiseModel.target_row`.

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
        """``True``: a combination of noises always draws.

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.is_random`.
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
        P, realisation, seed, period
            As :meth:`stochgear.noise.base.NoiseModel.prepare`.
        row : tuple of int
            The targets' parameter rows (:meth:`target_row`), one per model.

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
        realisation, seed
            As :meth:`stochgear.noise.base.NoiseModel.offset_range`.
        row : tuple of int
            The targets' parameter rows, one per model.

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
        realisation, seed, n_cycles
            As :meth:`stochgear.noise.base.NoiseModel.inspect`.
        row : tuple of int
            The targets' parameter rows, one per model.

        Returns
        -------
        dict
            ``{target: xarray.DataArray}``.
        """
        drawn = {m.target: m.inspect(realisation, seed, n_cycles, r) for m, r in zip(self.models, row)}
        return {target: values for target, values in drawn.items() if values is not None}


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
        For any other value: the error names the noise models of :mod:`stochgear.noise`.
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

    A target is a name among the system's ``param_names``; :meth:`Combined.target_row` gives their rows.

    Parameters
    ----------
    noise : NoiseModel or Combined

    Returns
    -------
    tuple of str
    """
    return noise.target if isinstance(noise, Combined) else (noise.target,)
