"""Butcher tableaux stored as data, with their stability functions.

A tableau ``(A, b, c)`` defines the explicit Runge-Kutta step

    k_i = a(t + c_i h, x + h sum_j A_ij k_j),   x_{n+1} = x_n + h sum_i b_i k_i.

Embedded pairs carry a second weight vector ``b_hat`` for the error estimate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Tableau:
    """Coefficients of an explicit Runge-Kutta method.

    Attributes
    ----------
    name : str
    order : int
        Order of the propagated solution (weights ``b``).
    A : ndarray, shape (s, s)
        Strictly lower-triangular stage matrix.
    b : ndarray, shape (s,)
        Weights of the propagated solution.
    c : ndarray, shape (s,)
        Nodes, ``c_i = sum_j A_ij``.
    b_hat : ndarray or None, shape (s,)
        Weights of the embedded solution (error estimate), if any.
    """

    name: str
    order: int
    A: np.ndarray
    b: np.ndarray
    c: np.ndarray
    b_hat: np.ndarray | None = None

    def stability_function(self, z: np.ndarray) -> np.ndarray:
        """``R(z) = 1 + z b^T (I - z A)^{-1} 1`` for the test equation ``x' = lambda x``, ``z = h lambda``.

        ``A`` is strictly lower triangular (explicit method), so ``(I - zA)^{-1} = sum_k z^k A^k``
        and ``R(z) = 1 + sum_{k=0}^{s-1} (b^T A^k 1) z^{k+1}``, a polynomial.

        Parameters
        ----------
        z : array_like of complex
            Points ``h lambda`` of the complex plane, any shape.

        Returns
        -------
        ndarray of complex, the shape of ``z``
        """
        z = np.asarray(z, dtype=complex)
        coeffs = [1.0]
        v = np.ones(len(self.b))
        for _ in range(len(self.b)):
            coeffs.append(float(self.b @ v))
            v = self.A @ v
        return np.polynomial.polynomial.polyval(z, coeffs)

    def is_stable(self, z: np.ndarray) -> bool:
        """Whether ``|R(z)| <= 1`` for every ``z`` (eigenvalues times step).

        Parameters
        ----------
        z : array_like of complex
            Points ``h lambda``.

        Returns
        -------
        bool
        """
        return bool(np.all(np.abs(self.stability_function(z)) <= 1.0 + 1e-12))


RK4 = Tableau(
    name="rk4",
    order=4,
    A=np.array([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1.0, 0]], dtype=float),
    b=np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]),
    c=np.array([0.0, 0.5, 0.5, 1.0]),
)

# Dormand & Prince (1980), the pair behind MATLAB's ode45 and scipy's RK45.
DOPRI5 = Tableau(
    name="dopri5",
    order=5,
    A=np.array(
        [
            [0, 0, 0, 0, 0, 0, 0],
            [1 / 5, 0, 0, 0, 0, 0, 0],
            [3 / 40, 9 / 40, 0, 0, 0, 0, 0],
            [44 / 45, -56 / 15, 32 / 9, 0, 0, 0, 0],
            [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0, 0],
            [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0, 0],
            [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0],
        ],
        dtype=float,
    ),
    b=np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0]),
    c=np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1], dtype=float),
    b_hat=np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40]),
)

EULER = Tableau(name="euler", order=1, A=np.zeros((1, 1)), b=np.array([1.0]), c=np.array([0.0]))
HEUN = Tableau(
    name="heun", order=2, A=np.array([[0.0, 0.0], [1.0, 0.0]]), b=np.array([0.5, 0.5]), c=np.array([0.0, 1.0])
)

TABLEAUX = {t.name: t for t in (RK4, DOPRI5)}


def max_stable_step(tableau: Tableau, eigenvalues: np.ndarray) -> float:
    """Largest ``h`` with ``|R(h lambda)| <= 1`` for every eigenvalue with ``Re(lambda) <= 0``.

    Each ray ``h lambda`` is scanned outwards from 0 and the first crossing of
    the stability boundary refined by bisection. Eigenvalues with positive real
    part (growth of the system itself) and zeros impose no limit.

    Parameters
    ----------
    tableau : Tableau
        An explicit Runge-Kutta method.
    eigenvalues : array_like of complex
        Eigenvalues of the linearised drift.

    Returns
    -------
    float
        The step limit (``inf`` when no eigenvalue imposes one).
    """
    limit = np.inf
    for lam in np.atleast_1d(np.asarray(eigenvalues, dtype=complex)):
        if lam.real > 0 or abs(lam) == 0:
            continue
        s = np.linspace(0.0, 8.0, 1601)[1:]  # |h lambda| up to 8 covers explicit RK regions
        unstable = np.abs(tableau.stability_function(s * lam / abs(lam))) > 1.0 + 1e-12
        if not unstable.any():
            continue
        hi = s[np.argmax(unstable)]
        lo = hi - (s[1] - s[0])
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if abs(tableau.stability_function(mid * lam / abs(lam))) > 1.0 + 1e-12:
                hi = mid
            else:
                lo = mid
        limit = min(limit, lo / abs(lam))
    return float(limit)
