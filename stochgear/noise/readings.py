"""The random readings: a constant sample per run, per-cycle resampling, white noise (Ito or Stratonovich)
and coloured (Ornstein-Uhlenbeck) noise, each a :class:`~stochgear.noise.base.NoiseModel`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import solvers
from solvers import random as rnd
from stochgear.noise.base import Deterministic, NoiseModel, check_sigma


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
        check_sigma(self.sigma, self.truncate)

    def draws(self, realisation, seed: int, row: int = 0) -> np.ndarray:
        """``epsD`` (the target's offset) of each realisation: ``sigma z``, ``z`` the truncated normal of the
        realisation's constant stream for the target's row (``target_stream(STREAM_CONSTANT, row)``).

        Parameters
        ----------
        realisation, seed, row
            As :meth:`stochgear.noise.base.NoiseModel.prepare`.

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

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.prepare`.
        """
        P = P.copy()
        P[row] += self.draws(realisation, seed, row)
        return P, {}

    def offset_range(self, realisation, seed, row=0):
        """The drawn values themselves.

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.offset_range`.
        """
        return self.draws(realisation, seed, row)

    def inspect(self, realisation, seed, n_cycles, row=0):
        """The drawn constant perturbation per realisation, dims ``(realisation,)``.

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.inspect`.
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
        check_sigma(self.sigma, self.truncate)

    def draws(self, realisation, seed: int, cycles, row: int = 0) -> np.ndarray:
        """``epsD`` per cycle and realisation: ``sigma z``, ``z`` the truncated normal of (realisation, cycle)
        in the stream of the target's row (``target_stream(STREAM_CYCLE, row)``).

        Parameters
        ----------
        realisation, seed
            As :meth:`stochgear.noise.base.NoiseModel.prepare`.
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

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.prepare`.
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

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.offset_range`.
        """
        return np.array([-1.0, 1.0]) * self.truncate * self.sigma

    def inspect(self, realisation, seed, n_cycles, row=0):
        """The perturbation on each mesh cycle, dims ``(realisation, cycle)``.

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.inspect`.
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
        check_sigma(sigma, 1.0)
        if not (np.isfinite(tau) and tau > 0):
            raise ValueError(f"tau must be > 0; got {tau}")
        return cls(intensity=float(sigma * np.sqrt(2.0 * tau)), **kwargs)

    def offset_range(self, realisation, seed, row=0):
        """White noise has no pointwise value: no stiffness warning.

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.offset_range`.
        """
        return np.zeros(1)

    def prepare(self, P, realisation, seed, period, row):
        """``P`` unchanged and a :class:`solvers.WhiteNoiseParam` of intensity ``intensity`` on row ``row``.

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.prepare`.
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
        model : stochgear.models.gear.forms.GearModel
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
        check_sigma(self.sigma, 1.0)
        if not (np.isfinite(self.tau) and self.tau > 0):
            raise ValueError(f"tau must be > 0; got {self.tau}")

    def prepare(self, P, realisation, seed, period, row):
        """``P`` unchanged and a :class:`solvers.OUParam` of ``sigma`` and ``tau`` on row ``row``.

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.prepare`.
        """
        return P, {
            "noise": solvers.OUParam(
                param=row, sigma=np.full(P.shape[1], self.sigma), tau=self.tau, realisation=realisation, seed=seed
            )
        }

    def offset_range(self, realisation, seed, row=0):
        """Four standard deviations: beyond, the OU value is reached with probability < 1e-4 per sample.

        Parameters and returns as :meth:`stochgear.noise.base.NoiseModel.offset_range`.
        """
        return np.array([-4.0, 4.0]) * self.sigma


NOISE_MODELS = {cls.__name__: cls for cls in (Deterministic, ConstantSample, PerCycle, WhiteNoise, Coloured)}
