r"""Fatigue damage of a load history: rainflow counting with Miner's rule, and the spectral estimates from its PSD.

The S-N curve is Basquin's, in the load amplitude ``S`` (half the rainflow range):

.. math:: N(S)\, S^k = C, \qquad C = N_{knee}\, S_{knee}^k,

and Miner's rule sums ``D = sum_i 1 / N(S_i)`` over the counted cycles. Rainflow counting is fatpack's
(:func:`rainflow_damage`); the spectral methods are FLife's, from the one-sided PSD of the history
(:func:`spectral_damage`): the narrow-band closed form

.. math:: D / T = \nu_0 \,(\sqrt{2 m_0})^k\, \Gamma(1 + k/2) / C

(``nu0`` the mean up-crossing rate ``sqrt(m2/m0) / 2 pi``, ``m_i`` the spectral moments), Dirlik's and
Tovo-Benasciutti's. The mean load is not corrected for (no Goodman or Gerber line): a gear tooth's root stress
is pulsating, and an S-N curve measured in pulsating tests (the ISO 6336 curves) already holds that mean.

:func:`fatigue` runs a model and streams its load (the gear: the dynamic mesh force) at every step after the
transient, then gives each path's damage rate by each method. With :class:`Scales` (the gear's from
:meth:`stochgear.models.gear.params.GearParams.physical_scales`) the S-N curve is in newtons and the life in
hours.

The tools are the optional extra ``stochgear[fatigue]`` (fatpack, FLife).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

import solvers
from solvers.checks import check_int, check_real
from stochgear.analysis import statistics as st
from stochgear.analysis.exponents import BATCHES, exponents_from_logs, lle_variables
from stochgear.core.execution import ProgressBar
from stochgear.core.manifest import stamp
from stochgear.core.problem import Problem, build_problem
from stochgear.core.registry import analysis
from stochgear.core.run import AVERAGING_KEYWORDS, Averaging, Run, as_averaging, as_run
from stochgear.core.status import status_variable

#: the spectral methods by name, and FLife's class for each
SPECTRAL_METHODS = {"narrowband": "Narrowband", "dirlik": "Dirlik", "tovo_benasciutti": "TovoBenasciutti"}
RAINFLOW_CLASSES = 4096  # fatpack's load classes between the history's extremes: a range is known to 1/4096 of it


def _fatigue_tools():
    """fatpack and FLife, or an ImportError that names the extra."""
    try:
        import fatpack
        import FLife
    except ImportError as error:  # pragma: no cover - the extra is installed by the test set-up
        raise ImportError("the fatigue analysis needs fatpack and FLife: pip install 'stochgear[fatigue]'") from error
    return fatpack, FLife


@dataclass(frozen=True)
class SNCurve:
    r"""Basquin's S-N curve ``N S^k = C`` in the load amplitude ``S``.

    The defaults are ISO 6336-3's life curve of tooth-root bending for case-hardened steel: the slope
    ``k = 8.738`` (its life factor ``(3e6 / N)^0.1144``) down to the knee at ``3e6`` cycles. Miner's
    elementary rule keeps that slope beyond the knee (no endurance limit). The amplitude at the knee is given
    in the load's units; the default 1 suits a dimensionless load, and then only ratios of damage mean
    anything, since ``D`` scales as ``S_knee^-k``.

    Attributes
    ----------
    exponent : float
        ``k > 0``.
    knee_cycles : float
        ``N_knee > 0``, the cycles to failure at ``S_knee``.
    knee_amplitude : float
        ``S_knee > 0``.
    """

    exponent: float = 8.738
    knee_cycles: float = 3e6
    knee_amplitude: float = 1.0

    def __post_init__(self):
        for name in ("exponent", "knee_cycles", "knee_amplitude"):
            value = getattr(self, name)
            object.__setattr__(self, name, check_real(value, f"SNCurve.{name}", low=0.0, low_open=True))

    @property
    def intercept(self) -> float:
        """``C = N_knee S_knee^k``.

        Returns
        -------
        float
        """
        return self.knee_cycles * self.knee_amplitude**self.exponent

    def cycles_to_failure(self, amplitude) -> np.ndarray:
        """``N(S) = C / S^k``.

        Parameters
        ----------
        amplitude : array_like
            Load amplitudes ``S``.

        Returns
        -------
        ndarray
        """
        return self.intercept / np.asarray(amplitude, dtype=float) ** self.exponent

    def scaled(self, force: float) -> SNCurve:
        """The curve for a load measured in units ``force`` times smaller: ``S_knee / force``.

        Parameters
        ----------
        force : float
            The physical load of one unit of the history (N per unit).

        Returns
        -------
        SNCurve
        """
        return SNCurve(self.exponent, self.knee_cycles, self.knee_amplitude / force)


@dataclass(frozen=True)
class Scales:
    """Physical units of a dimensionless model: what one unit of its load and of its time are.

    Attributes
    ----------
    force : float
        Newtons per unit of the load (the gear: ``K_hm b``), ``> 0``.
    time : float
        Seconds per unit of time (the gear: ``1 / omega_n``), ``> 0``.
    """

    force: float
    time: float

    def __post_init__(self):
        for name in ("force", "time"):
            object.__setattr__(self, name, check_real(getattr(self, name), f"Scales.{name}", low=0.0, low_open=True))


def rainflow_damage(history, dt: float, sn: SNCurve) -> dict:
    """Miner's damage rate of a load history by rainflow counting (fatpack, the residue closed by repeating it).

    Parameters
    ----------
    history : array_like (n,)
        The load at the times ``k dt``.
    dt : float
        The sample interval.
    sn : SNCurve

    Returns
    -------
    dict
        ``damage_rate`` (damage per unit time), ``cycle_rate`` (cycles per unit time), ``cycles`` (the number
        counted) and ``amplitudes`` (ndarray, half of each rainflow range).
    """
    fatpack, _ = _fatigue_tools()
    y = np.asarray(history, dtype=float)
    duration = (y.size - 1) * dt
    if y.size < 3 or np.ptp(y) == 0.0:
        return dict(damage_rate=0.0, cycle_rate=0.0, cycles=0, amplitudes=np.zeros(0))
    try:
        ranges = fatpack.find_rainflow_ranges(y, k=RAINFLOW_CLASSES)
    except ValueError:  # no cycle in the history
        ranges = np.zeros(0)
    amplitudes = ranges / 2.0
    damage = float(np.sum(1.0 / sn.cycles_to_failure(amplitudes[amplitudes > 0])))
    rates = dict(damage_rate=damage / duration, cycle_rate=amplitudes.size / duration)
    return rates | dict(cycles=amplitudes.size, amplitudes=amplitudes)


def spectral_damage(
    history=None,
    dt: float | None = None,
    sn: SNCurve = SNCurve(),
    methods=tuple(SPECTRAL_METHODS),
    segment: int = 4096,
    *,
    psd=None,
    frequency=None,
) -> dict:
    """The spectral methods' damage rates from the PSD of a load (FLife's): of a history (Welch's PSD with a Hann
    window), or a one-sided PSD given.

    Parameters
    ----------
    history : array_like (n,) or None
        The load at the times ``k dt``; its mean is removed by the PSD.
    dt : float or None
        The sample interval of ``history``.
    sn : SNCurve
    methods : sequence of str
        Keys of :data:`SPECTRAL_METHODS`.
    segment : int
        Samples per Welch segment (at most the history's length).
    psd, frequency : array_like (m,) or None
        Instead of a history: the one-sided PSD (load^2 per unit frequency) at the frequencies (cycles per unit
        time, uniformly spaced from 0).

    Returns
    -------
    dict
        ``{method: damage per unit time}``, and ``"moments"``: the spectral moments ``m0, m1, m2, m4`` and
        ``"bandwidth"``: the irregularity factor ``alpha2 = m2 / sqrt(m0 m4)`` (1 narrow band).

    Raises
    ------
    ValueError
        Unless exactly one of a history (with ``dt``) and a PSD (with ``frequency``) is given.
    """
    _, FLife = _fatigue_tools()
    methods = _check_methods(methods)
    if (
        (history is None) == (psd is None)
        or (history is not None and dt is None)
        or (psd is not None and frequency is None)
    ):
        raise ValueError("spectral_damage takes a history with dt, or a psd with its frequency")
    if history is not None:
        y = np.asarray(history, dtype=float)
        data = FLife.SpectralData(input={"time_history": y, "dt": dt}, nperseg=min(segment, y.size))
    else:
        data = FLife.SpectralData(input={"PSD": np.asarray(psd, dtype=float), "f": np.asarray(frequency, dtype=float)})
    out = {}
    for method in methods:
        life = getattr(FLife, SPECTRAL_METHODS[method])(data).get_life(C=sn.intercept, k=sn.exponent)
        out[method] = 1.0 / life if life > 0 else math.inf
    m = data.moments
    out["moments"] = {name: float(m[i]) for name, i in (("m0", 0), ("m1", 1), ("m2", 2), ("m4", 4))}
    out["bandwidth"] = float(m[2] / math.sqrt(m[0] * m[4])) if m[0] > 0 and m[4] > 0 else math.nan
    return out


def _check_methods(methods) -> tuple:
    methods = tuple(methods)
    unknown = [m for m in methods if m not in SPECTRAL_METHODS]
    if unknown:
        raise ValueError(f"methods must be among {sorted(SPECTRAL_METHODS)}; got {unknown}")
    return methods


def load_history(problem: Problem, quantity: int, start: float, stride: int, points: int, progress, tangent=None):
    """A quantity of every path at the step points ``start + i stride h``, ``i < points``, recorded in the kernel.

    The moments recorder with one point per batch keeps each point's value as that batch's extremes, so a state
    or an observable (computed in the kernel, with every perturbation of the run) comes back as a history
    without a recorder of its own.

    Parameters
    ----------
    problem : Problem
    quantity : int
        The quantity index (a state, or an observable ``dim + i``).
    start : float
        The first point's time (a step point).
    stride, points : int
    progress : bool
    tangent : solvers.Tangent or None
        A tangent vector riding on the run (the Lyapunov exponent).

    Returns
    -------
    history : ndarray (points, n_paths)
        NaN for the flagged paths.
    solution : solvers.Solution
    """
    moments = solvers.Moments((quantity,), start, points, stride)
    bar = ProgressBar.open(progress, problem.n_paths, "load history")
    sol = problem.run(start + (points - 1) * stride * problem.dt, moments=moments, tangent=tangent, progress=bar)
    if bar is not None:
        bar.close()
    history = sol.moments[:, 0, 4, :].copy()  # the batch minimum of a one-point batch is the point
    history[:, sol.status != 0] = np.nan
    return history, sol


def _replay(inputs: dict) -> dict:
    """A manifest's inputs as :func:`fatigue` takes them: the S-N curve and the scales as their objects."""
    scales = inputs.get("scales")
    return inputs | {"sn": SNCurve(*inputs["sn"]), "scales": None if scales is None else Scales(*scales)}


@analysis("fatigue", replay=_replay, groups={"averaging": (Averaging, AVERAGING_KEYWORDS)})
def fatigue(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    quantity: str | None = None,
    sn: SNCurve = SNCurve(),
    scales: Scales | None = None,
    averaging: Averaging = Averaging(transient=100, periods=500),
    points_per_period: int | None = None,
    methods=tuple(SPECTRAL_METHODS),
    segment_periods: int = 32,
    lyapunov: bool = False,
) -> xr.Dataset:
    """The fatigue damage rate and life of a model's load, by rainflow and Miner and by the spectral methods.

    Each path runs ``averaging.transient`` periods; its load is then recorded over ``averaging.periods`` more
    and counted.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept parameter: :func:`~stochgear.core.problem.build_problem`.
    quantity : str or None
        The load: a state or an observable; ``None`` is the model's (the gear's dynamic mesh force).
    sn : SNCurve
        In the load's units, or in newtons with ``scales``.
    scales : Scales or None
        The physical force and time of one unit: the load is multiplied by ``scales.force`` before counting,
        and the rates are per second, the life in hours. ``None``: dimensionless, per unit time.
    averaging : Averaging
        ``transient`` and ``periods``: the forcing periods discarded, then recorded, and ``confidence``, the level
        of the intervals (:class:`stochgear.Averaging`).
    points_per_period : int or None
        Load points per period (``None``: every step). A peak between two points is cut, by about
        ``(pi / n)^2 / 2`` of its amplitude for ``n`` points per load cycle.
    methods : sequence of str
        The spectral methods (:data:`SPECTRAL_METHODS`).
    segment_periods : int
        Periods per Welch segment of the PSD.
    lyapunov : bool
        Also the largest Lyapunov exponent of each path over the recorded periods (as :func:`stochgear.simulate`
        gives it); its tangent vector rides on the same run, from ``averaging.warmup`` periods before the end of
        the transient.

    Returns
    -------
    xarray.Dataset
        ``damage_rate`` (case, realisation, estimate): damage per unit time (per second with ``scales``) by
        ``"rainflow"`` and each spectral method; ``damage_rate_mean``, ``damage_rate_low``, ``damage_rate_high``
        (case, estimate) over the realisations; ``life`` (case, estimate): ``1 / damage_rate_mean`` (hours with
        ``scales``, else units of time); ``deviation`` (case, estimate): each method's mean rate over rainflow's,
        minus 1; ``cycle_rate`` (case, realisation): rainflow cycles per unit time; ``load_mean``,
        ``load_std``, ``bandwidth`` (case, realisation): the load's mean, standard deviation and irregularity
        factor ``alpha2``; ``status``; with ``lyapunov`` the variables of :func:`stochgear.lyapunov` ``lle``...

    Raises
    ------
    ValueError
        For bad settings (an S-N curve with a non-positive exponent is refused where it is made), naming the
        argument, before any path runs.
    ImportError
        Without the extra ``stochgear[fatigue]``.
    """
    _fatigue_tools()
    if not isinstance(sn, SNCurve):
        raise ValueError(f"sn must be a stochgear.analysis.damage.SNCurve; got {type(sn).__name__}")
    if scales is not None and not isinstance(scales, Scales):
        raise ValueError(f"scales must be a stochgear.analysis.damage.Scales or None; got {type(scales).__name__}")
    methods = _check_methods(methods)
    averaging = as_averaging(averaging)
    transient, periods = averaging.transient, averaging.periods
    segment_periods = check_int(segment_periods, "segment_periods", 1)
    run = as_run(run)
    problem = build_problem(system, values, run, parameter=parameter)
    if solvers.METHOD_TABLE[problem.method].adaptive:
        raise ValueError(f"fatigue needs a fixed-step method; got {problem.method!r}")
    spp = problem.steps_per_period
    points_per_period = spp if points_per_period is None else check_int(points_per_period, "points_per_period", 1, spp)
    name = quantity if quantity is not None else problem.source.load_quantity
    if name is None:
        raise ValueError(f"quantity is required: {problem.model} names no load of its own (the gear's is mesh_force)")
    q = problem.system.quantity_index(name)
    stride = spp // points_per_period
    points = periods * spp // stride + 1
    T = problem.period
    if not isinstance(lyapunov, bool):
        raise ValueError(f"lyapunov must be True or False; got {lyapunov!r}")
    begin = max(0, transient - averaging.warmup) * T  # the tangent vector's warm-up
    tangent = problem.tangent(1, transient * T, periods, begin) if lyapunov else None
    history, sol = load_history(problem, q, transient * T, stride, points, run.progress, tangent)
    force, time = (1.0, 1.0) if scales is None else (scales.force, scales.time)
    dt = stride * problem.dt * time
    rates, extras = _damage_rates(history * force, dt, sn, methods, segment_periods * points_per_period)
    data = _variables(problem, rates, extras, scales, averaging.confidence)
    data["status"] = status_variable(problem.split(sol.status, 0), (problem.case_name, "realisation"))
    if lyapunov:
        est = exponents_from_logs(sol.tangent_log, T, BATCHES)
        lle, stderr = (problem.split(est[key][0], 0) for key in ("exponents", "stderr"))
        data.update(lle_variables(lle, stderr, problem.case_name, BATCHES))
    coords = problem.coords()
    del coords["state"]
    coords["estimate"] = ("estimate", ["rainflow", *methods], {"long_name": "how the damage is estimated"})
    attrs = problem.attrs(
        "fatigue",
        "fatigue damage",
        quantity=name,
        sn=[sn.exponent, sn.knee_cycles, sn.knee_amplitude],
        scales=None if scales is None else [scales.force, scales.time],
        **averaging.to_dict(),
        points_per_period=points_per_period,
        methods=list(methods),
        segment_periods=segment_periods,
        lyapunov=lyapunov,
    )
    attrs |= {"quantity": name, "rate_unit": "1/s" if scales else "1/unit time", "life_unit": "h" if scales else "1"}
    return stamp(xr.Dataset(data, coords=coords, attrs=attrs))


def _damage_rates(history: np.ndarray, dt: float, sn: SNCurve, methods: tuple, segment: int) -> tuple:
    """Per path: the damage rates (rainflow, then each method) (n_paths, 1 + methods), and the rainflow cycle
    rate, load mean, standard deviation and irregularity factor, (4, n_paths)."""
    n = history.shape[1]
    rates = np.full((n, 1 + len(methods)), np.nan)
    extras = np.full((4, n), np.nan)
    for p in range(n):
        y = history[:, p]
        if not np.all(np.isfinite(y)):
            continue
        counted = rainflow_damage(y, dt, sn)
        spectral = spectral_damage(y, dt, sn, methods, segment)
        rates[p] = [counted["damage_rate"], *(spectral[m] for m in methods)]
        extras[:, p] = counted["cycle_rate"], y.mean(), y.std(), spectral["bandwidth"]
    return rates, extras


def _variables(problem: Problem, rates: np.ndarray, extras: np.ndarray, scales, confidence: float) -> dict:
    """The Dataset variables of :func:`fatigue` but the status."""
    case, split = problem.case_name, problem.split
    per_path = split(rates, 0)  # (case, realisation, estimate)
    mean, low, high = st.mean_interval(per_path, 1, confidence)
    with np.errstate(divide="ignore", invalid="ignore"):
        life = 1.0 / mean / (3600.0 if scales is not None else 1.0)
        deviation = mean / mean[:, :1] - 1.0
    unit = "1/s" if scales is not None else "1/unit time"
    per = (case, "realisation")
    cycle_rate, load_mean, load_std, bandwidth = (split(e, 0) for e in extras)
    return {
        "damage_rate": ((*per, "estimate"), per_path, {"long_name": "fatigue damage rate", "units": unit}),
        "damage_rate_mean": ((case, "estimate"), mean, {"long_name": "damage rate, mean over realisations"}),
        "damage_rate_low": ((case, "estimate"), low, {"long_name": f"{confidence:.0%} t-interval, low"}),
        "damage_rate_high": ((case, "estimate"), high, {"long_name": f"{confidence:.0%} t-interval, high"}),
        "life": ((case, "estimate"), life, {"long_name": "fatigue life", "units": "h" if scales is not None else "1"}),
        "deviation": ((case, "estimate"), deviation, {"long_name": "mean damage rate over rainflow's, minus 1"}),
        "cycle_rate": (per, cycle_rate, {"long_name": "rainflow cycles per unit time"}),
        "load_mean": (per, load_mean, {"long_name": "mean load"}),
        "load_std": (per, load_std, {"long_name": "standard deviation of the load"}),
        "bandwidth": (per, bandwidth, {"long_name": "irregularity factor alpha2 = m2 / sqrt(m0 m4)"}),
    }
