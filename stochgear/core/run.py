"""How a batch of paths is integrated: one :class:`Run` for every analysis.

An analysis takes the system and its cases, one ``Run`` and its own options::

    run = sg.Run(noise=WhiteNoise(0.01, target="eps"), realisations=8, seed=3)
    sg.bifurcation(sg.GearParams(), eps, run, record=64)

The run says what the noise is, how many realisations of it and of which seed, the integration method, its
fixed steps per forcing period (the first-step guess of the adaptive methods), the adaptive tolerances and
the bound beyond which a path is stopped as diverged. Each value is checked here, once, when the ``Run`` is
made; what depends on the system too (the method against the noise, the gear's stability limit) is checked
when the problem is built (:func:`stochgear.core.problem.build_problem`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from solvers.checks import check_int, check_real
from solvers.development import check_compile
from solvers.random import check_seed
from stochgear.noise.combined import check_noise

MAX_REALISATION = 2**62  # realisation indices stay well inside int64
AVERAGING_FIELDS = ("transient", "periods", "batches", "warmup", "confidence")
# the flat keywords of the earlier signatures that fold into an Averaging
AVERAGING_KEYWORDS = {name: name for name in AVERAGING_FIELDS}
FIELDS = (
    "noise",
    "realisations",
    "first_realisation",
    "seed",
    "method",
    "steps_per_period",
    "rtol",
    "atol",
    "bound",
    "compile",
)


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
    compile : {"optimised", "development", "auto"} or None
        How the engine compiles the kernel (:mod:`solvers.development`): ``"optimised"``, the system's
        functions inlined (the fastest run, tens of seconds to compile a changed system);
        ``"development"``, an engine compiled once per state dimension that calls the functions through
        pointers (a changed drift compiles in about a second, the run is several times slower, the last bits
        may differ); ``"auto"``, the optimised kernel where it is compiled and development mode while the
        system's functions keep changing. ``None``: the environment variable ``STOCHGEAR_COMPILE``, else
        ``"optimised"``. A manifest records a mode other than ``"optimised"``.
    progress : bool
        Show a progress bar.
    client : distributed.Client or None
        Run the chunks on a Dask cluster, for the analyses that split their paths into chunks (the same bits
        as here).

    Notes
    -----
    ``progress`` and ``client`` say where and how visibly the paths run, not what they compute: a manifest
    records the other fields.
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
    compile: str | None = None
    progress: bool = False
    client: object = field(default=None, repr=False, compare=False)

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
            "compile": check_compile(self.compile),
        }
        if not isinstance(self.progress, bool):
            raise ValueError(f"progress must be True or False; got {self.progress!r}")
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


@dataclass(frozen=True)
class Averaging:
    """The averaging window of the per-path estimates: Lyapunov exponents and stationary statistics.

    Each path runs ``transient`` forcing periods, then ``periods`` more over which its time averages are
    taken; their standard errors come from ``batches`` batch means, and every interval is at level
    ``confidence``. Tangent vectors run over the last ``warmup`` transient periods already, to align with
    the leading directions before the exponents count.

    Attributes
    ----------
    transient : int
        Forcing periods discarded, ``>= 0``.
    periods : int
        Forcing periods averaged over, ``>= 2``.
    batches : int
        Batches of the batch-means standard errors, ``>= 2``.
    warmup : int
        Transient periods the tangent vectors run, ``>= 0``.
    confidence : float
        Level of the intervals, in (0, 1).
    """

    transient: int = 200
    periods: int = 500
    batches: int = 10
    warmup: int = 100
    confidence: float = 0.95

    def __post_init__(self):
        checked = {
            "transient": check_int(self.transient, "transient", 0),
            "periods": check_int(self.periods, "periods", 2),
            "batches": check_int(self.batches, "batches", 2),
            "warmup": check_int(self.warmup, "warmup", 0),
            "confidence": check_real(self.confidence, "confidence", low=0.0, high=1.0, low_open=True, high_open=True),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def to_dict(self) -> dict:
        """The fields, for a manifest.

        Returns
        -------
        dict
        """
        return dataclasses.asdict(self)


def as_averaging(averaging) -> Averaging:
    """``averaging`` checked to be an :class:`Averaging`.

    Parameters
    ----------
    averaging : Averaging

    Returns
    -------
    Averaging

    Raises
    ------
    ValueError
        For anything else.
    """
    if not isinstance(averaging, Averaging):
        raise ValueError(
            "averaging must be a stochgear.Averaging (transient, periods, batches, warmup, confidence); "
            f"got {type(averaging).__name__}"
        )
    return averaging
