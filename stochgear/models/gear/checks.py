"""The gear's own check of a perturbation: the warning when a reading can make the mesh stiffness
``1 + (eps + epsD) cos(theta)`` negative."""

from __future__ import annotations

import warnings

import numpy as np

from stochgear.noise.combined import targets


class NegativeStiffnessWarning(UserWarning):
    """A realisation's stiffness amplitude can leave [0, 1], so 1 - (eps + epsD) cos(w t) can turn negative."""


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
