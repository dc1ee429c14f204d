r"""The small-noise response of a stable periodic orbit: the covariance of the deviation, for every reading of
"random perturbation", without Monte Carlo.

Around a stable orbit ``x*(t)`` of period ``K T`` (``T`` the forcing period) a small perturbation ``eta`` of a
parameter ``p`` moves the state by ``d = x - x*``, which to first order obeys

.. math:: d' = A(t) d + g(t)\,\eta(t), \qquad A = \partial f / \partial x, \quad g = \partial f / \partial p,

both evaluated on the orbit. With ``Phi(t)`` the fundamental matrix from the section time ``t0``
(``Phi(t0) = I``, ``M = Phi(t0 + K T)`` the monodromy) and ``b(t) = \int_{t0}^t Phi(t, s) g(s) ds`` the
response to a unit step of ``p`` from ``t0``, each reading is one covariance ``C(t)`` (per unit sigma; the
prediction at sigma is ``sigma^2 C``):

* **white noise** (``WhiteNoise(s)``, Ito or Stratonovich: the same at first order),
  ``C' = A C + C A^T + g g^T``. Its periodic solution starts from the discrete Lyapunov equation
  ``C0 = M C0 M^T + Q``, ``Q`` the covariance gained over one orbit period from ``C = 0``
  (``scipy.linalg.solve_discrete_lyapunov``); then ``C(t) = Phi C0 Phi^T + Q(t)``.
* **coloured noise** (``Coloured(sigma, tau)``): the same for the state augmented by the OU variable,
  ``eta' = -eta / tau + sqrt(2 / tau) xi``, so that ``A_aug = [[A, g], [0, -1/tau]]``; the state's block of
  the augmented covariance.
* **per-cycle resampling** (``PerCycle(sigma)``): a new ``eta_j`` each forcing period, independent of the
  state it meets. Over period ``j``, ``d(t) = Phi(t, jT) d_j + beta_j(t) eta_j`` with
  ``beta_j(t) = b(t) - Phi(t, jT) b(jT)``, so ``C(t) = Phi(t, jT) C_j Phi(t, jT)^T + v beta_j beta_j^T``;
  the section's covariance is the fixed point over the ``K`` periods (for ``K = 1``,
  ``C0 = M C0 M^T + v b b^T``, ``b = dPhi/dp``).
* **a constant sample** (``ConstantSample(sigma)``, the paper's reading): one ``eta`` per run moves the orbit
  itself, ``x*(t; p + eta) = x* + x' eta + x'' eta^2 / 2``, with ``x'(t0) = (I - M)^{-1} b(t0 + K T)`` (the
  fixed point's derivative) and ``x'(t) = Phi x'(t0) + b(t)``; ``x''`` from the orbits at ``p +- h``. So the
  mean moves by ``x'' v sigma^2 / 2`` and the variance is ``x' x'^T v sigma^2 + x'' x''^T (m4 - v^2)
  sigma^4 / 4``.
* **several noises at once** (a ``Combined``): independent parts, so their covariances (and mean shifts) add.

``v`` and ``m4`` are the second and fourth moments of the standard normal truncated to ``+-truncate``
(1 and 3 without truncation). The prediction is undefined where a multiplier reaches the unit circle (the
deviation is not damped); such an orbit is refused.

**A non-smooth drift.** The gear's backlash ``f(u) = u - b`` above the band, 0 inside, ``u + b`` below, is
continuous with a jump in its slope. Where ``x9`` crosses ``+-b`` the vector field is continuous, so the
saltation matrix ``S = I + (f^+ - f^-) n^T / (n^T f^-)`` is the identity: ``A(t)`` jumps, the linearisation
does not. The variational and covariance equations are integrated through the crossings by adaptive steps
(``dopri5``-like ``DOP853``, steps shrinking at the kink), so no correction is applied, orbit inside one
contact region or not; the tests compare the monodromy with finite differences on an orbit that loses
contact every period.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from solvers.checks import check_int, check_real
from solvers.periodic import Orbit, PeriodMap, ShootingError, shoot
from stochgear.analysis.linearisation import (
    OrbitFields,
    coloured_covariance,
    linearise,
    orbit_curvature,
    orbit_derivative,
    per_cycle_covariance,
    truncated_moments,
    white_covariance,
)
from stochgear.analysis.orbits import period_map, periodic_orbit
from stochgear.analysis.statistics import cloud_spread
from stochgear.core.manifest import stamp
from stochgear.core.model import as_model
from stochgear.core.problem import build_problem
from stochgear.core.registry import analysis
from stochgear.core.run import Run, as_run
from stochgear.noise.combined import Combined
from stochgear.noise.readings import Coloured, ConstantSample, PerCycle, WhiteNoise

#: the readings the linear response covers, by the noise model's class
READINGS = (WhiteNoise, Coloured, PerCycle, ConstantSample)

#: how near the unit circle (in modulus) a multiplier makes the prediction undefined
MARGIN = 1e-6


def _checked_orbit(orbit: Orbit) -> None:
    worst = float(np.max(np.abs(orbit.multipliers)))
    if worst >= 1.0:
        raise ValueError(
            f"the orbit is unstable (largest multiplier modulus {worst:.6g} >= 1): a small-noise response is "
            "defined around a stable orbit only"
        )
    if worst > 1.0 - MARGIN:
        raise ValueError(
            f"a multiplier lies within {MARGIN:g} of the unit circle (modulus {worst:.9g}): the deviation is not "
            "damped there and the linear response is undefined (a fold, period doubling or torus is at hand)"
        )


def _parts(noise) -> tuple:
    parts = noise.models if isinstance(noise, Combined) else (noise,)
    for part in parts:
        if not isinstance(part, READINGS):
            names = ", ".join(cls.__name__ for cls in READINGS)
            raise ValueError(f"run.noise: the linear response covers {names}; got {type(part).__name__}")
    return parts


def _label(part) -> str:
    return f"{type(part).__name__}@{part.target}"


def _strength(part) -> float:
    return float(part.intensity if isinstance(part, WhiteNoise) else part.sigma)


def _peaks(values: np.ndarray) -> np.ndarray:
    """Indices of the local maxima of a periodic series (the last point repeats the first)."""
    v = values[:-1]
    if np.ptp(v) <= 1e-9 * (1.0 + np.max(np.abs(v))):  # a fixed point: no maxima
        return np.array([], dtype=int)
    return np.flatnonzero((v > np.roll(v, 1)) & (v >= np.roll(v, -1)))


@analysis("linear_response")
def linear_response(
    system,
    value: float | None = None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    orbit_period: int = 1,
    orbit: Orbit | None = None,
    points: int = 128,
    transient: int = 300,
    phase: float = 0.0,
) -> xr.Dataset:
    """The small-noise covariance of a stable periodic orbit under ``run.noise``, with no Monte Carlo.

    Each reading of the noise (module docstring) gives a covariance of the deviation from the orbit over its
    period; the prediction at the noise's sigma is ``sigma^2`` times the one per unit sigma (plus, for a
    constant sample, the second-order mean shift and variance). A ``Combined`` noise sums its parts.

    Parameters
    ----------
    system, value, run, parameter
        The model, the swept parameter's value at the orbit, the run (its ``noise``, and its ``rtol`` and
        ``atol`` for the orbit's shooting and the integration along it) and the swept parameter
        (:func:`~stochgear.core.problem.build_problem`).
    orbit_period : int
        The orbit's period in forcing periods ``K`` (with ``orbit=None``).
    orbit : solvers.periodic.Orbit or None
        The orbit (from :func:`~stochgear.analysis.orbits.periodic_orbit` or a continuation branch); default:
        found by :func:`~stochgear.analysis.orbits.periodic_orbit` at ``value``.
    points : int
        Grid points a forcing period (>= 8).
    transient : int
        Forcing periods simulated for the orbit's guess (with ``orbit=None``).
    phase : float in [0, 1)
        The section at ``t0 = phase T``.

    Returns
    -------
    xarray.Dataset
        Over ``reading`` (each noise model, ``"total"`` last), ``time`` (the grid over one orbit period) and
        ``state``: ``orbit`` (time, state); ``covariance`` (reading, time, state, ``state_``), ``sd`` and
        ``mean_shift`` (reading, time, state) at the noise's sigma; ``sd_per_sigma`` (reading, time, state),
        first order; ``section_covariance`` (reading, point, state, ``state_``) at the ``K`` section times;
        ``poincare_spread`` (reading): the RMS distance of the Poincare cloud of the response coordinate to
        the orbit's section points; ``maxima_spread`` (reading, peak): the standard deviation of the
        response at each local maximum of the orbit (a maximum moves by the deviation there, to first
        order); ``multiplier_modulus`` (multiplier); with a model's ``contact_level`` (the gear: ``x9 = b``),
        ``contact_sigma`` (reading): the sigma at which the 3-sigma band of the response first reaches it
        (:func:`level_sigma`).

    Raises
    ------
    ValueError
        Before any integration: no noise, a reading it does not cover, an unstable orbit, or a multiplier
        within ``1e-6`` of the unit circle.
    """
    run = as_run(run)
    if not run.noise.is_random:
        raise ValueError("run.noise is needed: the linear response is the response to a noise")
    parts = _parts(run.noise)
    orbit_period = check_int(orbit_period, "orbit_period", 1, 64)
    points = check_int(points, "points", 8)
    rtol, atol = run.rtol, run.atol
    if orbit is not None and not isinstance(orbit, Orbit):
        raise ValueError(f"orbit must be a solvers.periodic.Orbit or None; got {type(orbit).__name__}")
    if orbit is not None:
        value = float(orbit.p)  # the orbit's own value, so that the manifest replays it
    problem = build_problem(system, None if value is None else [value], run, parameter=parameter)
    value = float(problem.cases[0]) if value is None else value
    if orbit is None:
        orbit = periodic_orbit(
            system,
            value,
            parameter=parameter,
            period=orbit_period,
            transient=transient,
            phase=phase,
            rtol=rtol,
            atol=atol,
        )
    _checked_orbit(orbit)
    model = as_model(system)
    sys_, params, constants = problem.system, problem.params[:, 0].copy(), problem.constants
    swept = model.row(parameter or model.default_parameter) if (parameter or model.default_parameter) else None
    if swept is not None:
        params[swept] = orbit.p
    T = problem.period
    t0 = check_real(phase, "phase", low=0.0, high=1.0, high_open=True) * T
    tolerances = (rtol, atol)
    covs, shifts, units = [], [], []
    lin = None
    for part in parts:
        row = part.target_row(sys_)
        fields = OrbitFields(sys_, params, constants, row)
        lin = linearise(fields, orbit.x, t0, T, orbit.k, points, tolerances)
        s2 = _strength(part) ** 2
        shift = np.zeros_like(lin.state)
        if isinstance(part, WhiteNoise):
            unit = white_covariance(lin)
        elif isinstance(part, Coloured):
            unit = coloured_covariance(fields, lin, float(part.tau), tolerances)
        elif isinstance(part, PerCycle):
            unit = per_cycle_covariance(lin, truncated_moments(part.truncate)[0])
        else:
            v, m4 = truncated_moments(part.truncate)
            first = orbit_derivative(lin)
            pmap = PeriodMap(sys_, params, constants, row, T, t0=t0, rtol=rtol, atol=atol)

            def fields_at(value, row=row):  # numpydoc ignore=GL08
                moved = params.copy()
                moved[row] = value
                return OrbitFields(sys_, moved, constants, row)

            second = orbit_curvature(pmap, orbit.x, float(params[row]), lin, fields_at, tolerances)
            unit = v * first[:, :, None] * first[:, None, :]
            shift = 0.5 * v * s2 * second
        cov = unit * s2
        if isinstance(part, ConstantSample):  # the second-order variance
            cov = cov + 0.25 * (m4 - v * v) * s2 * s2 * second[:, :, None] * second[:, None, :]
        covs.append(cov)
        shifts.append(shift)
        units.append(unit)
    covs.append(sum(covs))
    shifts.append(sum(shifts))
    units.append(np.full_like(units[0], np.nan))  # the total has no one sigma
    labels = [_label(p) for p in parts] + ["total"]
    strengths = [_strength(p) for p in parts]
    result = _dataset(problem, orbit, lin, (np.array(covs), np.array(shifts), np.array(units)), labels, T)
    result.attrs["sigma"] = strengths
    result.attrs["manifest"] = problem.manifest(
        "linear_response", orbit_period=orbit.k, points=points, transient=transient, phase=phase
    )
    return stamp(_with_contact(result, model))


def _diagonal_std(covs: np.ndarray) -> np.ndarray:
    """The standard deviations (..., dim) of covariances (..., dim, dim)."""
    return np.sqrt(np.clip(np.diagonal(covs, axis1=-2, axis2=-1), 0.0, None))


def _dataset(problem, orbit, lin, moments, labels, T) -> xr.Dataset:
    """The result (:func:`linear_response`'s Returns) from the covariances, mean shifts and first-order
    covariances per unit sigma, each (reading, time, ...)."""
    covs, shifts, units = moments
    names = list(problem.system.state_names)
    r = problem.response
    std, per_sigma = _diagonal_std(covs), _diagonal_std(units)
    sections = np.arange(orbit.k) * lin.per_period
    section_cov = covs[:, sections]
    spread = np.sqrt(np.mean(section_cov[:, :, r, r] + shifts[:, sections, r] ** 2, axis=1))
    peaks = _peaks(lin.state[:, r])
    coords = {
        "reading": ("reading", labels),
        "time": ("time", lin.times, {"long_name": "time over one orbit period", "units": "1"}),
        "state": ("state", names),
        "state_": ("state_", names),
        "point": ("point", np.arange(orbit.k), {"long_name": "section point of the orbit"}),
        "peak": ("peak", np.arange(peaks.size), {"long_name": "local maximum of the response on the orbit"}),
        "multiplier": ("multiplier", np.arange(orbit.multipliers.size)),
    }
    data = {
        "orbit": (("time", "state"), lin.state, {"long_name": "the periodic orbit"}),
        "covariance": (("reading", "time", "state", "state_"), covs, {"long_name": "covariance of the deviation"}),
        "sd": (("reading", "time", "state"), std, {"long_name": "standard deviation of the deviation"}),
        "sd_per_sigma": (("reading", "time", "state"), per_sigma, {"long_name": "std per unit sigma, first order"}),
        "mean_shift": (("reading", "time", "state"), shifts, {"long_name": "mean of the deviation (second order)"}),
        "section_covariance": (("reading", "point", "state", "state_"), section_cov),
        "poincare_spread": (("reading",), spread, {"long_name": f"RMS distance of the section cloud of {names[r]}"}),
        "maxima_time": (("peak",), lin.times[peaks]),
        "maxima_spread": (("reading", "peak"), std[:, peaks, r], {"long_name": f"std of {names[r]} at its maxima"}),
        "multiplier_modulus": (("multiplier",), np.abs(orbit.multipliers)),
    }
    attrs = {
        "title": f"stochgear linear response, {problem.model}",
        "model": problem.model,
        "response": names[r],
        "value": float(orbit.p),
        "orbit_period": int(orbit.k),
        "forcing_period": float(T),
        "period_name": problem.source.period_name,
        "state_units": problem.source.state_units,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _with_contact(ds: xr.Dataset, model) -> xr.Dataset:
    """``ds`` with ``contact_sigma`` where the model has a contact level (the gear: ``x9 = b``)."""
    level = model.contact_level
    if level is None:
        return ds
    response = ds.attrs["response"]
    sigmas = [level_sigma(ds.isel(reading=i), response, level) for i in range(ds.sizes["reading"] - 1)]
    ds["contact_sigma"] = (
        ("reading",),
        np.array(sigmas + [np.nan]),
        {"long_name": f"sigma at which the 3-sigma band of {response} reaches {level:g}"},
    )
    ds.attrs["contact_level"] = float(level)
    return ds


def level_sigma(result: xr.Dataset, coordinate: str, level: float, band: float = 3.0) -> float:
    """The sigma at which the ``band``-sigma band of ``coordinate`` first reaches ``level``, to first order.

    ``min_t |x*(t) - level| / (band s(t))`` with ``s`` the standard deviation per unit sigma; 0 when the orbit
    itself reaches the level.

    Parameters
    ----------
    result : xarray.Dataset
        One reading of a :func:`linear_response` result (``result.isel(reading=i)``).
    coordinate : str
        A state name.
    level : float
    band : float
        How many standard deviations wide the band is.

    Returns
    -------
    float
    """
    x = result.orbit.sel(state=coordinate).values
    s = result.sd_per_sigma.sel(state=coordinate).values
    gap = x - level
    if np.any(gap <= 0) != np.all(gap <= 0) or np.any(gap == 0):
        return 0.0
    with np.errstate(divide="ignore"):
        return float(np.min(np.abs(gap) / (band * s)))


def section_ellipse(result: xr.Dataset, coordinates, point: int = 0, levels=(1, 2, 3), n: int = 73) -> np.ndarray:
    """The ``levels``-sigma ellipses of the section covariance in two coordinates, around the section point.

    Parameters
    ----------
    result : xarray.Dataset
        One reading of a :func:`linear_response` result.
    coordinates : (str, str)
        Two state names.
    point : int
        The section point (``0 .. K - 1``).
    levels : sequence of float
        The ellipses' sizes in standard deviations.
    n : int
        Points a closed ellipse.

    Returns
    -------
    ndarray (n_levels, n, 2)
        For level ``k``, ``centre + k L (cos a, sin a)``, ``L L^T`` the 2 x 2 covariance.
    """
    a, b = coordinates
    C = result.section_covariance.isel(point=point).sel(state=[a, b], state_=[a, b]).values
    index = int(point) * (result.time.size - 1) // int(result.attrs["orbit_period"])
    centre = result.orbit.isel(time=index).sel(state=[a, b]).values
    centre = centre + result.mean_shift.isel(time=index).sel(state=[a, b]).values
    w, V = np.linalg.eigh(C)
    L = V * np.sqrt(np.clip(w, 0.0, None))
    angle = np.linspace(0.0, 2.0 * np.pi, n)
    circle = np.stack([np.cos(angle), np.sin(angle)], axis=-1)  # (n, 2)
    return np.array([centre + k * circle @ L.T for k in levels])


@analysis("linear_response_along")
def linear_response_along(
    system,
    values=None,
    run: Run | None = None,
    *,
    parameter: str | None = None,
    orbit_period: int = 1,
    points: int = 64,
    transient: int = 300,
    phase: float = 0.0,
) -> xr.Dataset:
    """:func:`linear_response` along the branch of one orbit over the cases, followed from the first.

    The orbit at the smallest value is found by :func:`~stochgear.analysis.orbits.periodic_orbit` and followed
    value by value by Newton from the previous one. The prediction grows as a multiplier approaches the unit
    circle (at a fold, a period doubling or a torus the deviation is no longer damped); past the last orbit
    within ``1e-6`` of it, or where Newton fails, the cases are NaN.

    Parameters
    ----------
    system, values, run, parameter
        The model, its cases, the run (its noise and tolerances) and the swept parameter
        (:func:`~stochgear.core.problem.build_problem`).
    orbit_period, points, transient, phase
        As :func:`linear_response` takes them.

    Returns
    -------
    xarray.Dataset
        Over the cases (``eps`` for the gear) and ``reading``: ``poincare_spread`` at the noise's sigma and
        ``spread_per_sigma`` (the response's section standard deviation per unit sigma, first order);
        ``contact_sigma`` with a model's contact level; ``largest_multiplier`` (case), its modulus;
        ``section`` (case, state), the orbit's section point; attribute ``manifest``.
    """
    run = as_run(run)
    problem = build_problem(system, values, run, parameter=parameter)
    values = np.sort(problem.cases.astype(float))
    pmap = period_map(system, parameter=parameter, phase=phase, rtol=run.rtol, atol=run.atol)
    orbit = periodic_orbit(
        system,
        values[0],
        parameter=parameter,
        period=orbit_period,
        transient=transient,
        phase=phase,
        rtol=run.rtol,
        atol=run.atol,
    )
    rows = []
    for value in values:
        if orbit is not None:
            try:
                orbit = shoot(pmap, orbit.x, float(value), orbit.k)
            except ShootingError:
                orbit = None
        if orbit is None or np.max(np.abs(orbit.multipliers)) > 1.0 - MARGIN:
            rows.append(None)
            orbit = None  # the branch has ended or lost stability: not followed past it
            continue
        rows.append(
            (linear_response(system, value, run, parameter=parameter, orbit=orbit, points=points, phase=phase), orbit)
        )
    return stamp(_along_dataset(problem, values, rows, run, (orbit_period, points, transient, phase)))


def _along_dataset(problem, values, rows, run, options) -> xr.Dataset:
    """:func:`linear_response_along`'s Dataset from the per-case results (``None`` where there is none)."""
    first = next((r[0] for r in rows if r is not None), None)
    if first is None:
        raise ValueError("no stable orbit on the branch from its first value: nothing to predict")
    labels, names, response = list(first.reading.values), list(first.state.values), first.attrs["response"]
    n, k, d = values.size, len(labels), len(names)
    spread, per_sigma, contact = np.full((n, k), np.nan), np.full((n, k), np.nan), np.full((n, k), np.nan)
    largest, section = np.full(n, np.nan), np.full((n, d), np.nan)
    for i, row in enumerate(rows):
        if row is None:
            continue
        ds, orbit = row
        spread[i] = ds.poincare_spread.values
        per_sigma[i] = ds.sd_per_sigma.isel(time=0).sel(state=response).values
        if "contact_sigma" in ds:
            contact[i] = ds.contact_sigma.values
        largest[i], section[i] = np.max(np.abs(orbit.multipliers)), orbit.x
    case = problem.case_name
    data = {
        "poincare_spread": (
            (case, "reading"),
            spread,
            {"long_name": f"RMS distance of the section cloud of {response}"},
        ),
        "spread_per_sigma": ((case, "reading"), per_sigma, {"long_name": "section sd of the response per unit sigma"}),
        "largest_multiplier": ((case,), largest, {"long_name": "largest multiplier modulus"}),
        "section": ((case, "state"), section, {"long_name": "the orbit's section point"}),
    }
    if "contact_sigma" in first:
        data["contact_sigma"] = ((case, "reading"), contact, first.contact_sigma.attrs)
    coords = {case: (case, values, problem.case_attrs), "reading": ("reading", labels), "state": ("state", names)}
    orbit_period, points, transient, phase = options
    options = dict(orbit_period=orbit_period, points=points, transient=transient, phase=phase)
    attrs = {
        **problem.attrs("linear_response_along", "linear response along a branch", **options),
        "response": response,
        "sigma": first.attrs["sigma"],
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def early_warning(along: xr.Dataset, deterministic: xr.Dataset, noisy: xr.Dataset, threshold: float = 0.2):
    """Where a Monte Carlo diagram's spread departs from the prediction, ahead of the branch's end.

    The measured spread at each case is the RMS distance of the noisy diagram's section samples (every
    realisation) to the nearest deterministic sample at that case
    (:func:`~stochgear.analysis.statistics.cloud_spread`); the prediction is ``along``'s ``poincare_spread``
    of its first reading. The departure is the first case on the branch from which the two differ by more
    than ``threshold`` relatively all the way to the branch's end (its last stable case).

    Parameters
    ----------
    along : xarray.Dataset
        A :func:`linear_response_along` result at the noisy diagram's sigma.
    deterministic, noisy : xarray.Dataset
        :func:`~stochgear.analysis.response.bifurcation` results over the same cases, without and with the
        noise.
    threshold : float
        The relative departure, ``|measured / predicted - 1|``.

    Returns
    -------
    dict
        ``departure`` (the case value, NaN when none), ``end`` (the last case with a stable orbit), ``ahead``
        (``end - departure``), and ``ratio`` (n_cases,), measured over predicted.
    """
    case = next(iter(along.poincare_spread.dims))
    grid = along[case].values
    predicted = along.poincare_spread.isel(reading=0).values
    clean = deterministic.poincare.sel({case: grid}, method="nearest").values[:, 0, :]  # (case, sample)
    cloud = noisy.poincare.sel({case: grid}, method="nearest").values  # (case, realisation, sample)
    measured = np.array([cloud_spread(cloud[i], clean[i]) for i in range(grid.size)])
    ratio = measured / predicted
    stable = np.flatnonzero(np.isfinite(predicted))
    end = float(grid[stable[-1]]) if stable.size else float("nan")
    # the departure that lasts to the branch's end: the first stable case after the last one within the threshold
    on = stable[np.isfinite(ratio[stable])]
    within = on[np.abs(ratio[on] - 1.0) <= threshold]
    after = on[on > within[-1]] if within.size else on
    departure = float(grid[after[0]]) if after.size else float("nan")
    return {"departure": departure, "end": end, "ahead": end - departure, "ratio": ratio}
