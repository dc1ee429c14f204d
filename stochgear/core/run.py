"""How a batch of paths is integrated: one :class:`Run` for every analysis.

An analysis takes the system and its cases, one ``Run`` and its own options::

    sg.bifurcation(sg.GearParams(), eps, sg.Run(noise=WhiteNoise(0.01), realisations=8, seed=3), record=64)

The run says what the noise is, how many realisations of it and of which seed, the integration method, its
fixed steps per forcing period (the first-step guess of the adaptive methods), the adaptive tolerances and
the bound beyond which a path is stopped as diverged. Each value is checked here, once, when the ``Run`` is
made; what depends on the system too (the method against the noise, the gear's stability limit) is checked
when the problem is built (:func:`stochgear.core.problem.build_problem`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from solvers.checks import check_int, check_real
from solvers.random import check_seed
from stochgear.noise.combined import check_noise

MAX_REALISATION = 2**62  # realisation indices stay well inside int64
FIELDS = ("noise", "realisations", "first_realisation", "seed", "method", "steps_per_period", "rtol", "atol", "bound")


@dataclass(frozen=True)
class Run:
    """How every path of an analysis is integrated.

    Attributes
    ----------
    noise : NoiseModel, a sequence of them, Combined, or None
        The reading of the perturbation (:mod:`stochgear.noise`); ``None`` is deterministic; a sequence is
        the models at once, each on its own target (:class:`~stochgear.noise.combined.Combined`).
    realisations : int
        Realisations per case, ``>= 1`` (realisation ``r`` uses the same noise at every case).
    first_realisation : int
        The index of the first: the realisations are ``first_realisation ... first_realisation +
        realisations - 1`` of ``seed``, so that a run can be split into pieces with the same bits.
    seed : int
        Seed of the counter-based streams.
    method : str or None
        An engine method (:data:`solvers.METHOD_TABLE`); ``None``: the noise model's default.
    steps_per_period : int
        Fixed steps per forcing period (the first-step guess of the adaptive methods).
    rtol, atol : float
        Tolerances of an adaptive method, ``> 0``.
    bound : float
        A path whose state leaves ``|x_k| <= bound`` is stopped and flagged (status, NaN records); ``inf``
        for none.
    """

    noise: object = None
    realisations: int = 1
    first_realisation: int = 0
    seed: int = 0
    method: str | None = None
    steps_per_period: int = 256
    rtol: float = 1e-9
    atol: float = 1e-11
    bound: float = 1e6

    def __post_init__(self):
        if self.method is not None and not isinstance(self.method, str):
            raise ValueError(f"method must be a method name or None; got {self.method!r}")
        realisations = check_int(self.realisations, "realisations", 1)
        checked = {
            "noise": check_noise(self.noise),
            "realisations": realisations,
            "first_realisation": check_int(
                self.first_realisation, "first_realisation", 0, MAX_REALISATION - realisations
            ),
            "seed": check_seed(self.seed),
            "steps_per_period": check_int(self.steps_per_period, "steps_per_period", 1),
            "rtol": check_real(self.rtol, "rtol", low=0.0, low_open=True),
            "atol": check_real(self.atol, "atol", low=0.0, low_open=True),
            "bound": check_real(self.bound, "bound", low=0.0, low_open=True, allow_inf=True),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def replace(self, **changes) -> Run:
        """A copy with some fields changed (checked again).

        Parameters
        ----------
        **changes
            Fields of :class:`Run` and their new values.

        Returns
        -------
        Run
        """
        return dataclasses.replace(self, **changes)


def as_run(run) -> Run:
    """``run`` as a :class:`Run`: ``None`` is the default run.

    Parameters
    ----------
    run : Run or None

    Returns
    -------
    Run

    Raises
    ------
    ValueError
        For anything else, naming what is allowed.
    """
    if run is None:
        return Run()
    if not isinstance(run, Run):
        raise ValueError(
            f"run must be a stochgear.Run (noise, realisations, seed, method, steps_per_period, rtol, atol, "
            f"bound) or None; got {type(run).__name__}"
        )
    return run
