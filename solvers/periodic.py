r"""Periodic orbits of a periodically forced system: shooting, Floquet multipliers, continuation.

For a system forced with period ``T`` the period-``k`` stroboscopic map is

.. math::  \Phi_k(x, p) = x(t_0 + k T) \quad\text{from}\quad x(t_0) = x,

with ``p`` one per-path parameter row (the continuation parameter). A period-``k``
orbit is a fixed point ``\Phi_k(x, p) = x``. The engine integrates the
variational equations with the state (:class:`~solvers.recorders.Variational`),
so one call gives ``\Phi_k``, the monodromy ``M = \partial\Phi_k/\partial x`` and
``\partial\Phi_k/\partial p`` (the exact derivatives of the discrete map).

* :func:`shoot`: Newton on ``\Phi_k(x) - x = 0`` from a guess;
* the Floquet multipliers are the eigenvalues of ``M``; the orbit is stable when
  all lie inside the unit circle;
* :func:`continue_branch`: pseudo-arclength continuation of ``u = (x, p)`` along
  ``F(u) = \Phi_k(x, p) - x = 0``, with the tangent the null vector of
  ``[M - I, \partial_p\Phi_k]``, and bifurcations detected by sign changes of test
  functions between consecutive points, then located by Brent's method along the
  arclength:

  =============== ==================================================== ======================
  type            test function                                        multiplier
  =============== ==================================================== ======================
  fold            ``tau_p``, the parameter component of the tangent    ``+1`` (turning point)
  period-doubling ``det(M + I) = prod (mu_i + 1)``                     ``-1``
  Neimark-Sacker  ``prod_{i<j} (mu_i mu_j - 1)`` (bialternate)         ``e^{+-i theta}``
  branch point    ``det(M - I)`` without a turn of ``tau_p``           ``+1``
  =============== ==================================================== ======================

  A sign change of the Neimark-Sacker function with no complex pair on the unit
  circle at the located point (a neutral saddle, ``mu_i mu_j = 1`` for two real
  multipliers) is dropped.
* :func:`period_doubled_branch`: the period-``2k`` branch born at a
  period-doubling point, started along the eigenvector of the multiplier ``-1``.

The module knows nothing about gears: it works on any :class:`~solvers.System`
with a ``tangent`` (or ``jacobian``) and, for continuation, a
``noise_direction`` (the derivative of the drift in a parameter row).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import brentq

from .arguments import Options
from .checks import check_int, check_real
from .engine import solve
from .kernels import STATUS_OK
from .recorders import Samples, Variational
from .system import System

BIFURCATION_KINDS = ("fold", "period-doubling", "neimark-sacker", "branch-point")


@dataclass(frozen=True)
class MapValue:
    """``Phi_k(x, p)`` and its derivatives at one point.

    ``x_end`` (dim,); ``monodromy`` (dim, dim) ``d Phi_k / d x``; ``d_parameter``
    (dim,) ``d Phi_k / d p``; ``section`` (k, dim) the state at ``t0 + j T``,
    ``j = 0..k-1``; ``ok`` False when the path diverged (the rest is then NaN).
    """

    x_end: np.ndarray
    monodromy: np.ndarray
    d_parameter: np.ndarray
    section: np.ndarray
    ok: bool


@dataclass(frozen=True, eq=False)
class PeriodMap:
    """The stroboscopic map of ``system`` at the parameters ``params`` with row ``parameter`` free.

    Attributes
    ----------
    system : System
    params : array (n_params,)
        The per-path parameters; row ``parameter`` is replaced by ``p`` at each call.
    constants : tuple
    parameter : int
        The continued parameter row.
    period : float
        Forcing period ``T``.
    steps_per_period : int
        Fixed steps of ``method`` per period (``rk4``), or the first step's guess (``dopri5``).
    t0 : float
        Section time (the phase of the map).
    method : str
        ``dopri5`` (default): adaptive, with the variational columns in the error norm, so the
        steps shrink where the Jacobian jumps (a backlash contact opening or closing) and the
        monodromy stays accurate there. ``rk4``: fixed steps, for smooth systems (faster).
    rtol, atol : float
        Tolerances of ``dopri5``.
    """

    system: System
    params: np.ndarray
    constants: tuple
    parameter: int
    period: float
    steps_per_period: int = 256
    t0: float = 0.0
    method: str = "dopri5"
    rtol: float = 1e-10
    atol: float = 1e-12
    bound: float = 1e6
    evaluations: list = field(default_factory=lambda: [0], repr=False)  # map calls made (a counter)

    def __post_init__(self):
        params = np.asarray(self.params, dtype=float).reshape(-1)
        if params.shape != (len(self.system.param_names),) or not np.all(np.isfinite(params)):
            raise ValueError(
                f"params must be finite with shape ({len(self.system.param_names)},) "
                f"{self.system.param_names}; got {np.shape(self.params)}"
            )
        object.__setattr__(self, "params", params)
        check_int(self.parameter, "parameter", 0, len(self.system.param_names) - 1)
        check_real(self.period, "period", low=0.0, low_open=True)
        check_int(self.steps_per_period, "steps_per_period", 1)
        check_real(self.t0, "t0")

    @property
    def dim(self) -> int:
        """The state dimension.

        Returns
        -------
        int
        """
        return self.system.dim

    def __call__(self, x, p: float, k: int = 1, derivatives: bool = True) -> MapValue:
        """``Phi_k(x, p)``, with the monodromy and ``d Phi_k / d p`` (NaN without ``derivatives``)."""
        x = np.asarray(x, dtype=float).reshape(self.dim, 1)
        P = self.params.copy().reshape(-1, 1)
        P[self.parameter, 0] = p
        T = self.period
        self.evaluations[0] += 1
        sol = solve(
            self.system,
            x,
            P,
            self.constants,
            t_span=(self.t0, self.t0 + k * T),
            method=self.method,
            dt=T / self.steps_per_period,
            record=(Samples(self.t0, T, k), Variational(parameter=self.parameter) if derivatives else None),
            options=Options(rtol=self.rtol, atol=self.atol, bound=self.bound),
        )
        ok = bool(sol.status[0] == STATUS_OK)
        if derivatives:
            V = sol.variational[:, :, 0]
            M, dp = V[:, : self.dim], V[:, self.dim]
        else:
            M, dp = np.full((self.dim, self.dim), np.nan), np.full(self.dim, np.nan)
        return MapValue(sol.final_state[:, 0].copy(), M.copy(), dp.copy(), sol.samples[0][:, :, 0].copy(), ok)


def multipliers(monodromy: np.ndarray) -> np.ndarray:
    """Floquet multipliers, the eigenvalues of the monodromy, by decreasing modulus.

    Parameters
    ----------
    monodromy : ndarray (dim, dim)
        The derivative of the period map at the orbit.

    Returns
    -------
    ndarray of complex (dim,)
    """
    mu = np.linalg.eigvals(monodromy)
    return mu[np.lexsort((-mu.imag, -np.abs(mu)))]


@dataclass(frozen=True)
class Orbit:
    """A period-``k`` orbit: fixed point ``x`` (dim,) of ``Phi_k`` at parameter ``p``.

    ``section`` (k, dim) its ``k`` points on the section; ``monodromy`` (dim, dim);
    ``d_parameter`` (dim,); ``multipliers`` (dim,) by decreasing modulus;
    ``residual`` ``|Phi_k(x) - x|``; ``iterations`` Newton steps taken.
    """

    x: np.ndarray
    p: float
    k: int
    section: np.ndarray
    monodromy: np.ndarray
    d_parameter: np.ndarray
    multipliers: np.ndarray
    residual: float
    iterations: int = 0

    @property
    def stable(self) -> bool:
        """Whether all multipliers lie strictly inside the unit circle.

        Returns
        -------
        bool
        """
        return bool(np.max(np.abs(self.multipliers)) < 1.0)

    @property
    def unstable_count(self) -> int:
        """The number of multipliers outside the unit circle.

        Returns
        -------
        int
        """
        return int(np.sum(np.abs(self.multipliers) > 1.0))


def _orbit(x, p, k, value: MapValue, iterations: int) -> Orbit:
    return Orbit(
        np.asarray(x, dtype=float).copy(),
        float(p),
        int(k),
        value.section,
        value.monodromy,
        value.d_parameter,
        multipliers(value.monodromy),
        float(np.linalg.norm(value.x_end - x)),
        iterations,
    )


class ShootingError(RuntimeError):
    """Newton's iteration on the stroboscopic map did not converge (or the path diverged)."""


def shoot(pmap: PeriodMap, x_guess, p: float, k: int = 1, *, tol: float = 1e-10, max_iter: int = 30) -> Orbit:
    """Period-``k`` orbit at ``p`` by Newton on ``G(x) = Phi_k(x, p) - x``: ``(M - I) dx = -G``.

    The step is halved (at most 10 times) while it does not reduce ``|G|``. Converged when
    ``|G| <= tol (1 + |x|)``.

    Parameters
    ----------
    pmap : PeriodMap
        The period map ``Phi`` and its derivatives.
    x_guess : array_like (dim,)
        Starting state on the section.
    p : float
        The parameter.
    k : int
        The period, in forcing periods.
    tol : float
        Convergence tolerance.
    max_iter : int
        Newton iterations at most.

    Returns
    -------
    Orbit
        The orbit with its monodromy ``M`` and multipliers.

    Raises
    ------
    ShootingError
        When Newton does not converge.
    """
    k = check_int(k, "k", 1)
    tol = check_real(tol, "tol", low=0.0, low_open=True)
    x = np.asarray(x_guess, dtype=float).reshape(-1).copy()
    if x.shape != (pmap.dim,) or not np.all(np.isfinite(x)):
        raise ValueError(f"x_guess must be finite with shape ({pmap.dim},); got {np.shape(x_guess)}")
    I = np.eye(pmap.dim)
    value = pmap(x, p, k)
    if not value.ok:
        raise ShootingError(f"the path from the guess diverged (p={p})")
    for it in range(max_iter + 1):
        g = value.x_end - x
        if np.linalg.norm(g) <= tol * (1.0 + np.linalg.norm(x)):
            return _orbit(x, p, k, value, it)
        dx = np.linalg.lstsq(value.monodromy - I, -g, rcond=None)[0]
        lam = 1.0
        for _ in range(11):
            trial = pmap(x + lam * dx, p, k)
            if trial.ok and np.linalg.norm(trial.x_end - x - lam * dx) < np.linalg.norm(g):
                break
            lam *= 0.5
        else:
            break
        x, value = x + lam * dx, trial
    raise ShootingError(
        f"Newton on the period-{k} map did not converge at p={p} in {max_iter} iterations "
        f"(residual {np.linalg.norm(value.x_end - x):.3g})"
    )


@dataclass
class Bifurcation:
    """A located bifurcation of a period-``k`` branch.

    ``kind`` one of :data:`BIFURCATION_KINDS`; ``orbit`` the orbit at the point;
    ``critical`` the multiplier on the unit circle (``+1``, ``-1`` or ``e^{i theta}``);
    ``index`` the branch point after which it lies; ``eigenvector`` (dim,) of ``critical``
    (real part; the direction of the period-doubled orbit for a period-doubling).
    """

    kind: str
    orbit: Orbit
    critical: complex
    index: int
    eigenvector: np.ndarray

    @property
    def p(self) -> float:
        """The parameter at the bifurcation.

        Returns
        -------
        float
        """
        return self.orbit.p


@dataclass
class Branch:
    """Points ``orbits`` of one period-``k`` branch, in arclength order, and its located ``bifurcations``.

    ``stop`` says why the continuation ended (``left the range``, ``max_points``,
    ``step too small``, ``merged``: a period-``2j`` branch that came back onto its period-``j``
    parent, ``closed loop``: a bifurcation met a second time, the branch retracing itself).
    """

    k: int
    orbits: list
    bifurcations: list
    stop: str

    @property
    def p(self) -> np.ndarray:
        """The parameter of each orbit of the branch.

        Returns
        -------
        ndarray (n_orbits,)
        """
        return np.array([o.p for o in self.orbits])


def _null_tangent(orbit: Orbit, previous: np.ndarray | None) -> np.ndarray:
    """Unit null vector (dim + 1,) of ``[M - I, d_p Phi]``, oriented along ``previous``."""
    A = np.hstack([orbit.monodromy - np.eye(len(orbit.x)), orbit.d_parameter[:, None]])
    tau = np.linalg.svd(A)[2][-1]
    if previous is not None and tau @ previous < 0:
        tau = -tau
    return tau


def _test_functions(orbit: Orbit, tau: np.ndarray) -> np.ndarray:
    """``[tau_p, det(M + I), prod_{i<j}(mu_i mu_j - 1), det(M - I)]`` at one point."""
    mu = orbit.multipliers
    iu = np.triu_indices(len(mu), 1)
    ns = np.prod(mu[iu[0]] * mu[iu[1]] - 1.0).real
    return np.array([tau[-1], np.prod(mu + 1.0).real, ns, np.prod(mu - 1.0).real])


def _correct(
    pmap: PeriodMap, u_pred: np.ndarray, normal: np.ndarray, k: int, tol: float, max_iter: int
) -> tuple[Orbit, int] | None:
    """Newton on ``[Phi_k(x, p) - x; normal . (u - u_pred)] = 0`` from ``u_pred``; None if it fails."""
    dim = pmap.dim
    u = u_pred.copy()
    I = np.eye(dim)
    for it in range(max_iter + 1):
        value = pmap(u[:dim], u[dim], k)
        if not value.ok:
            return None
        g = np.concatenate([value.x_end - u[:dim], [normal @ (u - u_pred)]])
        if np.linalg.norm(g) <= tol * (1.0 + np.linalg.norm(u)) and it > 0:
            return _orbit(u[:dim], u[dim], k, value, it), it
        if it == max_iter:
            return None
        J = np.vstack([np.hstack([value.monodromy - I, value.d_parameter[:, None]]), normal[None, :]])
        try:
            du = np.linalg.solve(J, -g)
        except np.linalg.LinAlgError:
            return None
        u = u + du
        if np.linalg.norm(du) > 10.0 * (1.0 + np.linalg.norm(u_pred - u)):
            return None
    return None


def _u(orbit: Orbit) -> np.ndarray:
    return np.concatenate([orbit.x, [orbit.p]])


def _eigenvector(M: np.ndarray, target: complex) -> np.ndarray:
    mu, vecs = np.linalg.eig(M)
    v = vecs[:, np.argmin(np.abs(mu - target))]
    v = v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))]))
    v = v.real
    return v / np.linalg.norm(v)


def _classify(kind_index: int, orbit: Orbit) -> tuple[str, complex] | None:
    """The type and critical multiplier of a located zero of test function ``kind_index``; None if spurious."""
    mu = orbit.multipliers
    if kind_index in (0, 3):
        c = mu[np.argmin(np.abs(mu - 1.0))]
        return ("fold" if kind_index == 0 else "branch-point"), complex(c)
    if kind_index == 1:
        return "period-doubling", complex(mu[np.argmin(np.abs(mu + 1.0))])
    pairs = mu[(np.abs(mu.imag) > 1e-6 * np.abs(mu))]
    if pairs.size == 0:
        return None
    c = pairs[np.argmin(np.abs(np.abs(pairs) - 1.0))]
    if abs(abs(c) - 1.0) > 1e-3:
        return None  # a neutral saddle: two real multipliers with mu_i mu_j = 1
    return "neimark-sacker", complex(c.real, abs(c.imag))


@dataclass(frozen=True)
class ArcSteps:
    """The arclength steps of :func:`continue_branch`, checked when made.

    Attributes
    ----------
    ds, ds_min, ds_max : float
        First, smallest and largest arclength step, each ``> 0``.
    max_points : int
        Points of a branch at most, ``>= 1``.
    """

    ds: float = 0.01
    ds_min: float = 1e-6
    ds_max: float = 0.05
    max_points: int = 2000

    def __post_init__(self):
        for name in ("ds", "ds_min", "ds_max"):
            object.__setattr__(self, name, check_real(getattr(self, name), name, low=0.0, low_open=True))
        object.__setattr__(self, "max_points", check_int(self.max_points, "max_points", 1))


def continue_branch(
    pmap: PeriodMap,
    start: Orbit,
    p_range: tuple[float, float],
    *,
    direction: int = 1,
    tangent: np.ndarray | None = None,
    steps: ArcSteps = ArcSteps(),
    tol: float = 1e-10,
    locate_tol: float = 1e-10,
    parent_k: int | None = None,
    tests=BIFURCATION_KINDS,
) -> Branch:
    """Pseudo-arclength continuation of the period-``k`` orbit ``start`` while ``p`` stays in ``p_range``.

    Predictor ``u + ds tau``; corrector Newton in the hyperplane through it normal to ``tau``, with
    ``u = (x, p)`` and ``tau`` the unit tangent of the branch. The step grows by 1.5 after a corrector
    of at most 3 iterations (up to ``ds_max``) and is halved when the corrector fails, takes more than
    6, or the tangent turns by more than 30 degrees (down to ``ds_min``). Between consecutive points
    the sign changes of the test functions (module docstring) are located to ``locate_tol`` in
    arclength by Brent's method.

    Parameters
    ----------
    pmap : PeriodMap
    start : Orbit
        A converged orbit (from :func:`shoot`).
    p_range : (low, high)
        The branch stops when ``p`` leaves it.
    direction : {1, -1}
        The initial sign of ``dp`` unless ``tangent`` is given.
    tangent : ndarray (dim + 1,) or None
        The initial tangent.
    steps : ArcSteps
        The first, smallest and largest arclength step and the most points.
    tol : float
        Corrector tolerance.
    locate_tol : float
        Arclength tolerance of the located bifurcations.
    parent_k : int or None
        Stop when a period-``k`` orbit falls back onto a period-``parent_k`` one.
    tests : sequence of str
        The kinds of :data:`BIFURCATION_KINDS` looked for (a conservative system, whose
        multipliers stay on the unit circle, needs ``neimark-sacker`` left out).

    Returns
    -------
    Branch
        The orbits, their stability and the located bifurcations.
    """
    tests = tuple(tests)
    if not tests or any(t not in BIFURCATION_KINDS for t in tests):
        raise ValueError(f"tests must be a non-empty subset of {BIFURCATION_KINDS}; got {tests!r}")
    watched = [BIFURCATION_KINDS.index(t) for t in tests]
    lo, hi = (check_real(v, "p_range") for v in p_range)
    if not lo < hi or not lo <= start.p <= hi:
        raise ValueError(f"p_range must be (low, high) with low < high around the start {start.p}; got {p_range}")
    if direction not in (1, -1):
        raise ValueError(f"direction must be +1 or -1; got {direction!r}")
    if not isinstance(steps, ArcSteps):
        raise ValueError(f"steps must be an ArcSteps; got {steps!r}")
    ds, ds_min, ds_max, max_points = steps.ds, steps.ds_min, steps.ds_max, steps.max_points
    k = start.k
    if tangent is None:
        tau = _null_tangent(start, None)
        if tau[-1] * direction < 0:
            tau = -tau
    else:
        tau = np.asarray(tangent, dtype=float) / np.linalg.norm(tangent)
    orbits, taus = [start], [tau]
    psi = [_test_functions(start, tau)]
    bifurcations: list[Bifurcation] = []
    stop = "max_points"
    h = min(ds, ds_max)
    while len(orbits) < max_points:
        u0, tau0 = _u(orbits[-1]), taus[-1]
        step = None
        while h >= ds_min:
            res = _correct(pmap, u0 + h * tau0, tau0, k, tol, 8)
            if res is not None:
                orbit, its = res
                tau1 = _null_tangent(orbit, tau0)
                if tau1 @ tau0 > np.cos(np.pi / 6):
                    step = orbit, tau1, its
                    break
            h *= 0.5
        if step is None:
            stop = "step too small"
            break
        orbit, tau1, its = step
        psi1 = _test_functions(orbit, tau1)
        for i in np.nonzero(np.sign(psi1) != np.sign(psi[-1]))[0]:
            if i not in watched:
                continue
            if i == 3 and np.sign(psi1[0]) != np.sign(psi[-1][0]):
                continue  # det(M - I) changes sign at a fold too: counted once, as the fold
            found = _locate(pmap, u0, tau0, h, k, i, psi[-1][i], psi1[i], tol, locate_tol)
            if found is None:
                continue
            if any(b.kind == found.kind and _same_orbit(b.orbit, found.orbit) for b in bifurcations):
                # met again: the branch has come round a closed loop (through the k copies of
                # the orbit's section points), or the map's rounding flipped a sign twice
                closed = not _same_orbit(bifurcations[-1].orbit, found.orbit) or h > 1e3 * locate_tol
                if closed:
                    stop = "closed loop"
                    break
                continue
            bifurcations.append(replace(found, index=len(orbits) - 1))
        if stop == "closed loop":
            break
        if parent_k is not None and _merged(orbit, parent_k):
            orbits.append(orbit)
            taus.append(tau1)
            stop = "merged"
            break
        if not lo <= orbit.p <= hi:
            stop = "left the range"
            break
        orbits.append(orbit)
        taus.append(tau1)
        psi.append(psi1)
        h = min(h * 1.5, ds_max) if its <= 3 else (h * 0.5 if its > 6 else h)
    return Branch(k=k, orbits=orbits, bifurcations=bifurcations, stop=stop)


def _same_orbit(a: Orbit, b: Orbit, tol: float = 1e-6) -> bool:
    """The same period-k orbit: the section points agree up to a cyclic shift (the k copies of a fixed
    point of ``Phi_k``), and so do the parameters."""
    if a.k != b.k or abs(a.p - b.p) > tol:
        return False
    scale = tol * (1.0 + np.max(np.abs(a.section)))
    return any(np.max(np.abs(a.section - np.roll(b.section, j, axis=0))) < scale for j in range(a.k))


def _merged(orbit: Orbit, parent_k: int) -> bool:
    """The period-``k`` orbit repeats after ``parent_k`` periods (it is the parent's orbit)."""
    sec = orbit.section
    scale = 1.0 + np.max(np.abs(sec))
    return bool(np.max(np.abs(sec[parent_k:] - sec[:-parent_k])) < 1e-6 * scale)


def _locate(pmap, u0, tau0, h, k, i, psi0, psi1, tol, locate_tol) -> Bifurcation | None:
    """Zero of test function ``i`` on the branch between ``s = 0`` (``u0``) and ``s = h``."""
    cache = {}

    def on_branch(s):
        if s not in cache:
            res = _correct(pmap, u0 + s * tau0, tau0, k, tol, 12)
            if res is None:
                raise ShootingError("corrector failed while locating a bifurcation")
            orbit = res[0]
            tau = _null_tangent(orbit, tau0)
            cache[s] = orbit, tau, _test_functions(orbit, tau)[i]
        return cache[s]

    def f(s):
        if s == 0.0:
            return psi0
        return on_branch(s)[2]

    try:
        s_star = brentq(f, 0.0, h, xtol=locate_tol, rtol=4 * np.finfo(float).eps)
    except (ShootingError, ValueError):
        return None
    orbit = on_branch(s_star)[0] if s_star > 0.0 else on_branch(locate_tol)[0]
    typed = _classify(i, orbit)
    if typed is None:
        return None
    kind, critical = typed
    return Bifurcation(kind, orbit, critical, -1, _eigenvector(orbit.monodromy, critical))


def period_doubled_branch(
    pmap: PeriodMap, bif: Bifurcation, p_range: tuple[float, float], *, offsets=(1e-4, 1e-3, 1e-5), **kwargs
) -> Branch:
    """Continue the period-``2k`` branch born at the period-doubling ``bif`` of a period-``k`` branch.

    At the point the period-``2k`` map has a pitchfork: its new branch leaves ``(x*, p*)``
    along ``(v, 0)``, ``v`` the unit eigenvector of the multiplier ``-1``, with
    ``p - p* = O(a^2)`` at distance ``a``. The first point is corrected from ``x* + a v`` in
    the hyperplane normal to ``(v, 0)``, for the first offset ``a`` that gives a period-``2k``
    orbit (not the parent's) within ``0.01`` of ``p*``; the branch is then continued away from
    ``x*`` and stops when it returns onto the period-``k`` orbit.

    Parameters
    ----------
    pmap : PeriodMap
    bif : Bifurcation
        A period-doubling point of a period-``k`` branch.
    p_range : (low, high)
        The new branch stops when ``p`` leaves it.
    offsets : sequence of float
        The distances ``a`` tried in turn.
    **kwargs
        Passed to :func:`continue_branch`.

    Returns
    -------
    Branch
    """
    if bif.kind != "period-doubling":
        raise ValueError(f"bif must be a period-doubling point; got a {bif.kind}")
    k2 = 2 * bif.orbit.k
    u0 = _u(bif.orbit)
    normal = np.concatenate([bif.eigenvector, [0.0]])
    tol = kwargs.get("tol", 1e-10)
    for a in offsets:
        res = _correct(pmap, u0 + a * normal, normal, k2, tol, 20)
        if res is not None and abs(res[0].p - bif.p) < 1e-2 and not _merged(res[0], bif.orbit.k):
            first = res[0]
            tau = _null_tangent(first, _u(first) - u0)
            return continue_branch(pmap, first, p_range, tangent=tau, parent_k=bif.orbit.k, **kwargs)
    raise ShootingError(
        f"no period-{k2} orbit found next to the period-doubling at p={bif.p:.8f} "
        f"(offsets {list(offsets)} along its eigenvector)"
    )
