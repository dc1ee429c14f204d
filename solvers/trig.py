r"""``sin`` and ``cos`` that vectorise over the paths, for system functions that need them per path.

The engine keeps the paths in the innermost loop so that the compiler can
vectorise it; a call of the C library's ``sin`` or ``cos`` inside that loop
stops the vectorisation of the whole loop (numba has no vector ``sin`` without
SVML), and a system whose forcing depends on its state (a phase ``theta``
integrated with it, ``cos(theta)``) then runs several times slower than one
whose forcing depends on time only (``time_terms``, evaluated once per stage
for all paths). :func:`sincos` is written in arithmetic alone, so that it
inlines and vectorises.

Method (the fdlibm kernels): ``k = round(2 x / pi)``, the argument reduced by
Cody-Waite in three parts, ``r = x - k pi/2`` (the first part has 33
significant bits, so ``k pi/2`` is exact for ``|k| < 2^20``, ``|x| < 1.6e6``),
then ``sin r`` and ``cos r`` by the degree-13 and degree-14 minimax
polynomials on ``[-pi/4, pi/4]``, and the quadrant ``k mod 4`` picks and signs
them. Measured against ``math.sin`` and ``math.cos``: within 2.3e-16 (about
one unit in the last place) for ``|x| <= 1e6``; beyond, the reduction loses
about ``|x| 1e-16`` (absolute).
"""

from __future__ import annotations

import math

from numba import njit

# pi/2 in three parts (fdlibm): the first with 33 significant bits
PIO2_1 = 1.57079632673412561417e00
PIO2_2 = 6.07710050630396597660e-11
PIO2_2T = 2.02226624879595063154e-21
TWO_OVER_PI = 6.36619772367581382433e-01
# minimax coefficients of sin r = r + r^3 S(r^2) and cos r = 1 - r^2/2 + r^4 C(r^2) on [-pi/4, pi/4] (fdlibm)
S1, S2, S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
S4, S5, S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
C1, C2, C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
C4, C5, C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@njit(inline="always")
def sincos(x):
    """``(sin x, cos x)`` in arithmetic alone (module docstring: method and accuracy).

    Parameters
    ----------
    x : float

    Returns
    -------
    tuple of 2 float
        ``sin x`` and ``cos x``.
    """
    k = math.floor(x * TWO_OVER_PI + 0.5)
    r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_2T
    z = r * r
    s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))))
    half = 0.5 * z
    w = 1.0 - half
    c = w + (((1.0 - w) - half) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))))
    quadrant = k - 4.0 * math.floor(0.25 * k)  # 0, 1, 2 or 3, as a float (selects on floats vectorise)
    odd = (quadrant == 1.0) | (quadrant == 3.0)
    sine = c if odd else s
    cosine = s if odd else c
    return (-sine if quadrant >= 2.0 else sine), (-cosine if (quadrant == 1.0) | (quadrant == 2.0) else cosine)
