r"""Run-up and coast-down: a parameter swept through a resonance at a finite rate (the gear's mesh frequency).

:func:`run_up` integrates a model whose parameter follows each of several profiles
(:class:`stochgear.Profile`, :meth:`stochgear.core.model.ModelBase.driven`), with any reading of the noise. In
the kernel it records every crossing of a level (:class:`solvers.Crossings`) and, in windows of a few forcing
periods, the extremes and mean of the response and of the model's load (:class:`solvers.Moments`). It reports:

* the **jump**: the profile's value at the first crossing (for the gear, ``x9`` down through ``b``: the teeth
  first separate, the jump onto the rattling branch in a run-up), and the **release**: its value at the last
  crossing (contact loss ends: the jump off that branch in a coast-down);
* the **swing jump**: the profile's value where the half peak-to-peak amplitude of the response changes most
  from one window to the next (a jump between branches of the steady response, whether or not the contact
  changes there);
* the envelope of the response over the windows, and the **peak response**: the largest half peak-to-peak
  amplitude of a window, and the profile's value there.

Near a saddle-node (fold) a slow sweep at rate ``r`` jumps late, by a lag ``~ c r^(2/3)``, since the normal
form ``x' = x^2 + r t`` escapes at ``r^(1/3) t = 2.3381`` (the magnitude of the first zero of ``Ai``). Given
the fold that continuation finds, :func:`lag_exponent` fits that exponent over the rates.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

import solvers
from solvers.checks import check_real
from stochgear.core.execution import ProgressBar
from stochgear.core.manifest import stamp
from stochgear.core.model import as_model, state_index
from stochgear.core.problem import build_problem
from stochgear.core.profile import Profile
from stochgear.core.registry import analysis
from stochgear.core.run import Run, as_run
from stochgear.core.status import status_variable, warn_diverged_before

DIRECTIONS = ("up", "down")


def _profiles(profiles) -> tuple:
    """``profiles`` as a non-empty tuple of :class:`Profile`."""
    seq = (profiles,) if isinstance(profiles, Profile) else tuple(profiles)
    if not seq or not all(isinstance(p, Profile) for p in seq):
        raise ValueError(f"profiles must be one or more stochgear.Profile; got {profiles!r}")
    return seq


def _replay(inputs: dict) -> dict:
    """A manifest's inputs as :func:`run_up` takes them: the profiles from their knots."""
    described = inputs["profiles"]
    if any("times" not in d for d in described):
        raise ValueError("a run-up with a compiled speed function cannot be rebuilt from its manifest")
    return inputs | {"profiles": [Profile.table(d["times"], d["values"]) for d in described]}


@analysis("run_up", replay=_replay)
def run_up(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    profiles,
    driven: str | None = None,
    level: float | None = None,
    coordinate=None,
    direction: str = "down",
    window_periods: float = 2.0,
) -> xr.Dataset:
    """Sweep a model's parameter along each profile and record where each path jumps and how large it swings.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run and the swept case parameter (the gear's eps):
        :func:`~stochgear.core.problem.build_problem`.
    profiles : Profile or sequence of Profile
        The sweeps: each runs for its duration (rounded up to whole steps), the paths of all cases and
        realisations together.
    driven : str or None
        The parameter the profiles drive; ``None``: the model's own (the gear's mesh frequency ``w``, of a
        phase form).
    level : float or None
        The level whose crossings are the jumps; ``None``: the model's contact level (the gear's ``b``).
    coordinate : int, str or None
        The coordinate that crosses it and whose envelope is recorded; ``None``: the response (``x9``).
    direction : {"down", "up"}
        The crossings counted (the gear's contact loss is downward).
    window_periods : float
        The envelope's window, in forcing periods (the model's; a driven gear's is that of its fastest speed),
        ``> 0``: a profile of duration ``D`` has ``floor(D / (window_periods T))`` windows, at least two. The
        swing jump is located to one window, ``rate x window`` in the profile's value.

    Returns
    -------
    xarray.Dataset
        ``jump_time``, ``release_time`` (profile, case, realisation): the first and last crossing (NaN: none);
        ``jump_value``, ``release_value``: the profile's value there; ``crossings``: their number (a path
        that diverged keeps its jump, made before it; its release and count are NaN); ``diverged_before``
        (profile, case): the paths flagged before their first crossing (with a
        :class:`~stochgear.core.status.DivergedBeforeEventWarning`);
        ``swing_jump_value`` (profile, case, realisation): the profile's value between the two windows whose
        half peak-to-peak amplitudes of the coordinate differ most;
        ``peak``, ``peak_value`` (profile, case, realisation, quantity): the largest half peak-to-peak amplitude
        over the windows and the profile's value there; ``envelope_low``, ``envelope_high``,
        ``envelope_mean`` (profile, case, realisation, window, quantity); ``window_value`` (profile, window):
        the profile's value at each window's middle (NaN past a shorter profile's windows); ``rate``,
        ``start_value``, ``end_value``, ``duration`` (profile); ``status`` (profile, case, realisation). The
        quantities are the coordinate and the model's load (the gear's mesh force).

    Raises
    ------
    ValueError
        For bad settings, naming the argument, before any path runs.
    """
    profiles = _profiles(profiles)
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be 'up' or 'down'; got {direction!r}")
    window_periods = check_real(window_periods, "window_periods", low=0.0, low_open=True)
    run = as_run(run)
    model = as_model(system)
    problems = [build_problem(model.driven(p, driven), values, run, parameter=parameter) for p in profiles]
    first = problems[0]
    if solvers.METHOD_TABLE[first.method].adaptive:
        raise ValueError(f"run_up needs a fixed-step method; got {first.method!r}")
    k = first.response if coordinate is None else state_index(first.system, coordinate, "coordinate")
    if level is None:
        level = first.source.contact_level
        if level is None:
            raise ValueError(f"level is required: {first.model} has no contact level of its own (the gear's is b)")
    level = check_real(level, "level")
    load = first.source.load_quantity
    quantities = (k,) + (() if load is None else (first.system.quantity_index(load),))
    parts = [
        _sweep(problem, profile, k, level, direction, quantities, window_periods, run.progress)
        for problem, profile in zip(problems, profiles)
    ]
    return _dataset(first, profiles, parts, quantities, (level, direction, window_periods, driven))


def _sweep(problem, profile: Profile, k: int, level: float, direction: str, quantities: tuple, periods, progress):
    """One profile's run: the crossings and the windows' moments; the per-path arrays of :func:`run_up`."""
    n_steps = math.ceil(profile.duration / problem.dt - 1e-9)
    t_end = n_steps * problem.dt
    windows = max(2, int(t_end // (periods * problem.period)))
    if n_steps + 1 < windows:
        raise ValueError(f"the profile of duration {profile.duration:g} is shorter than two steps")
    moments = solvers.Moments(quantities, 0.0, windows, 1)
    crossings = solvers.Crossings(k, (level,), direction)
    bar = ProgressBar.open(progress, problem.n_paths, "run-up")
    sol = problem.run(t_end, moments=moments, recorders=[crossings], progress=bar)
    if bar is not None:
        bar.close()
    count, first, last = (a[0] for a in sol.recorded[0])  # (n_paths,) each
    edges = np.concatenate([[0], np.cumsum(sol.moment_counts)]) * problem.dt
    middle = (edges[:-1] + edges[1:] - problem.dt) / 2.0  # the middle of each window's points
    low, high = sol.moments[:, :, 4, :], sol.moments[:, :, 5, :]  # (windows, quantities, paths)
    mean = sol.moments[:, :, 0, :] / sol.moment_counts[:, None, None] + sol.moment_shift[None]
    return dict(count=count, first=first, last=last, low=low, high=high, mean=mean, middle=middle, status=sol.status)


def _padded(arrays: list, axis: int) -> np.ndarray:
    """``arrays`` stacked on a new first axis, each padded with NaN along ``axis`` to the longest."""
    n = max(a.shape[axis] for a in arrays)
    out = []
    for a in arrays:
        pad = [(0, 0)] * a.ndim
        pad[axis] = (0, n - a.shape[axis])
        out.append(np.pad(a.astype(float), pad, constant_values=np.nan))
    return np.stack(out)


def _swing_jumps(swing: np.ndarray, window_value: np.ndarray) -> np.ndarray:
    """The profile's value between the two consecutive windows whose swings differ most, (profile, case,
    realisation), from the swings (profile, case, realisation, window) and the windows' values (profile, window)."""
    change = np.abs(np.diff(swing, axis=3))
    change = np.where(np.isfinite(change), change, -np.inf)
    where = np.argmax(change, axis=3)  # (profile, case, realisation)
    between = (window_value[:, :-1] + window_value[:, 1:]) / 2.0  # (profile, window - 1)
    value = np.take_along_axis(np.broadcast_to(between[:, None, None, :], change.shape), where[..., None], axis=3)
    return np.where(np.max(change, axis=3) > 0, value[..., 0], np.nan)


def _dataset(problem, profiles, parts, quantities, settings: tuple) -> xr.Dataset:
    """The Dataset of :func:`run_up` from the profiles' runs; ``settings`` its ``(level, direction,
    window_periods, driven)``."""
    level, direction, window_periods, driven = settings
    split = problem.split
    case = problem.case_name
    names = problem.system.quantity_names
    per = ("profile", case, "realisation")

    def stack(key, axis=-1):  # numpydoc ignore=GL08
        return _padded([split(part[key], axis) for part in parts], 2)

    def value_at(times):  # numpydoc ignore=GL08
        return np.stack([p.evaluate(np.nan_to_num(t, nan=0.0))[0] for p, t in zip(profiles, times)])

    first, last = np.stack([split(part["first"]) for part in parts]), np.stack([split(part["last"]) for part in parts])
    jump, release = np.where(np.isnan(first), np.nan, value_at(first)), np.where(np.isnan(last), np.nan, value_at(last))
    low, high, mean = (stack(key) for key in ("low", "high", "mean"))  # (profile, case, realisation, window, quantity)
    middle = _padded([part["middle"] for part in parts], 0)  # (profile, window), NaN past a profile's windows
    window_value = np.stack(
        [np.where(np.isnan(m), np.nan, p.evaluate(np.nan_to_num(m))[0]) for p, m in zip(profiles, middle)]
    )
    swing = (high - low) / 2.0
    where = np.nanargmax(np.where(np.isfinite(swing), swing, -np.inf), axis=3)  # (profile, case, real, quantity)
    peak = np.take_along_axis(swing, where[:, :, :, None, :], axis=3)[:, :, :, 0, :]
    values = np.broadcast_to(window_value[:, None, None, :, None], swing.shape)
    peak_value = np.take_along_axis(values, where[:, :, :, None, :], axis=3)[:, :, :, 0, :]
    status = np.stack([split(part["status"], 0) for part in parts])
    swing_jump = _swing_jumps(swing[..., 0], window_value)
    flagged = status != 0
    peak[flagged], peak_value[flagged], swing_jump[flagged] = np.nan, np.nan, np.nan
    # a first crossing (the jump) made before a path diverged stands; its last crossing and count do not
    release[flagged], last[flagged] = np.nan, np.nan
    count = np.stack([split(part["count"]) for part in parts])
    count[flagged] = np.nan
    diverged_before = (flagged & np.isnan(first)).sum(axis=2)  # (profile, case)
    warn_diverged_before(
        diverged_before.sum(),
        flagged.size,
        "crossed the level",
        "run_up",
        "diverged_before",
    )
    coords = problem.coords()
    del coords["state"]
    coords |= {
        "profile": ("profile", np.arange(len(profiles)), {"long_name": "profile index"}),
        "window": ("window", np.arange(window_value.shape[1]), {"long_name": "time window of the envelope"}),
        "quantity": ("quantity", [names[q] for q in quantities], {"long_name": "recorded quantity"}),
    }
    quantity = names[quantities[0]]
    data = {
        "jump_time": (per, first, {"long_name": f"first {direction}ward crossing of {level:g} by {quantity}"}),
        "release_time": (per, last, {"long_name": f"last {direction}ward crossing of {level:g} by {quantity}"}),
        "jump_value": (per, jump, {"long_name": "the profile's value at the first crossing"}),
        "release_value": (per, release, {"long_name": "the profile's value at the last crossing"}),
        "crossings": (per, count, {"long_name": "crossings counted (NaN: diverged)"}),
        "diverged_before": (per[:2], diverged_before, {"long_name": "paths flagged before their first crossing"}),
        "swing_jump_value": (per, swing_jump, {"long_name": "the profile's value where the swing jumps most"}),
        "peak": ((*per, "quantity"), peak, {"long_name": "largest half peak-to-peak amplitude of a window"}),
        "peak_value": ((*per, "quantity"), peak_value, {"long_name": "the profile's value at the peak"}),
        "envelope_low": ((*per, "window", "quantity"), low, {"long_name": "smallest value in the window"}),
        "envelope_high": ((*per, "window", "quantity"), high, {"long_name": "largest value in the window"}),
        "envelope_mean": ((*per, "window", "quantity"), mean, {"long_name": "mean over the window"}),
        "window_value": (("profile", "window"), window_value, {"long_name": "the profile's value mid-window"}),
        "rate": (("profile",), [p.rate for p in profiles], {"long_name": "largest |dp/dt| of the profile"}),
        "start_value": (("profile",), [p.evaluate(0.0)[0] for p in profiles], {"long_name": "value at t = 0"}),
        "end_value": (("profile",), [p.evaluate(p.duration)[0] for p in profiles], {"long_name": "final value"}),
        "duration": (("profile",), [p.duration for p in profiles], {"long_name": "duration", "units": "1"}),
        "status": status_variable(status, per),
    }
    attrs = problem.attrs(
        "run_up",
        "run-up",
        profiles=[p.describe() for p in profiles],
        driven=driven,
        level=level,
        coordinate=quantity,
        direction=direction,
        window_periods=window_periods,
    )
    attrs |= {"level": level, "coordinate": quantity, "direction": direction}
    return stamp(xr.Dataset(data, coords=coords, attrs=attrs))


def lag_exponent(rates, lags, confidence: float = 0.95) -> dict:
    r"""The exponent ``a`` of ``lag = c r^a``, by least squares on ``log lag`` against ``log r``.

    Parameters
    ----------
    rates : array_like (n,)
        Sweep rates, ``> 0``.
    lags : array_like (n,)
        The jumps' distances past the fold (``|jump - fold|``), ``> 0``; non-finite ones are left out.
    confidence : float
        Level of the exponent's t-interval.

    Returns
    -------
    dict
        ``exponent``, ``exponent_low``, ``exponent_high``, ``coefficient`` (``c``) and ``decades`` (the span of
        the rates used, in decades).

    Raises
    ------
    ValueError
        With fewer than three usable points.
    """
    from scipy import stats

    confidence = check_real(confidence, "confidence", low=0.0, high=1.0, low_open=True, high_open=True)
    r, lag = np.asarray(rates, dtype=float), np.abs(np.asarray(lags, dtype=float))
    use = np.isfinite(r) & np.isfinite(lag) & (r > 0) & (lag > 0)
    if use.sum() < 3:
        raise ValueError(f"lag_exponent needs at least three rates with a lag; got {int(use.sum())}")
    fit = stats.linregress(np.log(r[use]), np.log(lag[use]))
    half = stats.t.ppf(0.5 + confidence / 2.0, use.sum() - 2) * fit.stderr
    return dict(
        exponent=fit.slope,
        exponent_low=fit.slope - half,
        exponent_high=fit.slope + half,
        coefficient=math.exp(fit.intercept),
        decades=float(np.log10(r[use].max() / r[use].min())),
    )
