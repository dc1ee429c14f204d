"""Time-dependent perturbations of a per-path parameter, applied inside the kernels."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .random import STREAM_CYCLE, STREAM_OU, STREAM_WIENER, check_seed, target_stream

CALCULI = ("ito", "stratonovich")


class ParameterNoise:
    """What the perturbations of a parameter row share: their draws' stream and the check of their arrays.

    A subclass names the kind of its draws in ``STREAM`` (a stream id of :mod:`solvers.random`) and has the
    fields ``param`` (the row), ``sigma`` and ``realisation`` (n_paths,).
    """

    STREAM = 0

    @property
    def draw_stream(self) -> int:
        """The stream the draws come from, ``target_stream(STREAM, param)``: the row's own for each kind.

        Returns
        -------
        int
        """
        return target_stream(self.STREAM, self.param)

    def check_paths(self, n_params: int, n_paths: int) -> None:
        """Refuse a parameter row or per-path arrays that do not fit the run.

        Parameters
        ----------
        n_params : int
            Rows of the run's parameter array.
        n_paths : int
            Paths of the run.

        Raises
        ------
        ValueError
            Naming the attribute, what is allowed and what was given.
        """
        if not 0 <= self.param < n_params:
            raise ValueError(f"perturbation.param must be a parameter row in [0, {n_params}); got {self.param}")
        for name in ("sigma", "realisation"):
            if np.shape(getattr(self, name)) != (n_paths,):
                raise ValueError(
                    f"perturbation.{name} must have shape (n_paths={n_paths},); got {np.shape(getattr(self, name))}"
                )


@dataclass(frozen=True, eq=False)
class PiecewiseNormal(ParameterNoise):
    r"""Parameter row ``param`` plus a fresh truncated normal draw on each interval.

    On ``[start + c L, start + (c + 1) L)`` path ``j`` uses
    ``P[param, j] + sigma[j] * z(seed, realisation[j], stream, c)``, with ``z`` the
    standard normal truncated to ``|z| <= truncate`` by resampling
    (:func:`solvers.random.truncated_normal`). The fixed-step kernel requires
    the edges on step boundaries (no step straddles an edge); the adaptive
    kernel lands a step on every edge. Several perturbations of one run (on
    distinct rows) share their interval and start.

    Attributes
    ----------
    param : int
    interval : float (L > 0); start : float
    sigma : ndarray (n_paths,), >= 0
    realisation : ndarray (n_paths,) of int >= 0
    seed : int; truncate : float > 0
    stream : int or None
        The stream id; ``None``: ``target_stream(STREAM_CYCLE, param)``, the row's own.
    """

    param: int
    interval: float
    start: float
    sigma: np.ndarray
    realisation: np.ndarray
    seed: int
    truncate: float = 3.0
    stream: int | None = None

    STREAM = STREAM_CYCLE

    @property
    def draw_stream(self) -> int:
        """The stream the redraws come from: ``stream``, else the row's own.

        Parameters and returns as :meth:`ParameterNoise.draw_stream`.
        """
        return super().draw_stream if self.stream is None else int(self.stream)

    def __post_init__(self):
        if not (np.isfinite(self.interval) and self.interval > 0):
            raise ValueError(f"PiecewiseNormal.interval must be > 0; got {self.interval}")
        if not (self.truncate > 0):
            raise ValueError(f"PiecewiseNormal.truncate must be > 0; got {self.truncate}")
        sigma = np.asarray(self.sigma, dtype=float)
        if np.any(~np.isfinite(sigma)) or np.any(sigma < 0):
            raise ValueError("PiecewiseNormal.sigma must be finite and >= 0")
        check_seed(self.seed)


def _check_common(name, param, sigma, realisation, seed):
    sigma = np.asarray(sigma, dtype=float)
    if np.any(~np.isfinite(sigma)) or np.any(sigma < 0):
        raise ValueError(f"{name}.sigma must be finite and >= 0")
    check_seed(seed)


@dataclass(frozen=True, eq=False)
class WhiteNoiseParam(ParameterNoise):
    r"""White noise on parameter row ``param``: ``P[param] dt -> P[param] dt + sigma dW``.

    The SDE is ``dx = a dt + sigma (d a / d P[param]) dW`` (scalar noise), read
    in the ``calculus`` given (``"ito"`` or ``"stratonovich"``). The Wiener
    increments of path ``j`` come from the stream ``target_stream(STREAM_WIENER,
    param)`` of ``realisation[j]`` (:func:`solvers.random.wiener_increments`), or
    from ``increments`` (n_steps, n_paths) when given (to feed another solver's
    path, or nested paths). Several on distinct rows make a vector Wiener
    process, one independent column each.
    """

    param: int
    sigma: np.ndarray
    realisation: np.ndarray
    seed: int
    calculus: str = "ito"
    increments: np.ndarray | None = None

    def __post_init__(self):
        _check_common("WhiteNoiseParam", self.param, self.sigma, self.realisation, self.seed)
        if self.calculus not in CALCULI:
            raise ValueError(f"calculus must be one of {CALCULI}; got {self.calculus!r}")

    STREAM = STREAM_WIENER


@dataclass(frozen=True, eq=False)
class OUParam(ParameterNoise):
    r"""Ornstein-Uhlenbeck perturbation ``eta`` of parameter row ``param``.

    ``d eta = -eta / tau dt + sigma sqrt(2 / tau) dW``: stationary law
    ``N(0, sigma^2)``, correlation ``exp(-|lag| / tau)``. It starts from the
    stationary law and is sampled from its exact transition
    ``eta_{n+1} = rho eta_n + sigma sqrt(1 - rho^2) xi``, ``rho = exp(-h / tau)``,
    the normals from the stream ``target_stream(STREAM_OU, param)``; within a
    Runge-Kutta step the kernel interpolates it linearly.
    """

    param: int
    sigma: np.ndarray
    tau: float
    realisation: np.ndarray
    seed: int

    def __post_init__(self):
        _check_common("OUParam", self.param, self.sigma, self.realisation, self.seed)
        if not (np.isfinite(self.tau) and self.tau > 0):
            raise ValueError(f"tau must be > 0; got {self.tau}")

    STREAM = STREAM_OU
