"""Minimisation by L-BFGS that survives non-finite trials: the optimiser of the minimum-action escapes.

scipy's L-BFGS-B ends its search at a trial point where the objective is not finite, and reports convergence
there. An escape's controlled path meets such points whenever a trial step throws it past a saddle into a drift
that runs away in finite time (a cubic well, a potential that falls away); :func:`descend` shortens that step
instead.
"""

from __future__ import annotations

import numpy as np


def descend(
    fun, x: np.ndarray, *, gtol: float = 1e-10, ftol: float = 2.2e-9, maxiter: int = 4000, memory: int = 100
) -> tuple[np.ndarray, bool, str]:
    r"""Minimise a smooth function by L-BFGS with a backtracking line search that backs off from non-finite values.

    Each iteration takes the two-loop L-BFGS direction ``d = -H g`` (the last ``memory`` pairs, ``H_0`` scaled
    by ``s.y / y.y``; steepest descent where ``g.d >= 0``) and tries the steps ``1, 1/2, 1/4, ...`` (the first
    iteration's first step ``min(1, 1/|g|)``) until one is finite and meets Armijo's condition
    ``f(x + a d) <= f(x) + 10^-4 a g.d``. A trial that is not finite (a path thrown past a saddle into a drift
    that runs away in finite time) is a step to shorten, not the end of the search: that is what a solver
    that stops at a non-finite value (scipy's L-BFGS-B) cannot do. A pair with ``s.y <= 0`` is not stored.

    Parameters
    ----------
    fun : callable(x) -> (float, ndarray)
        The value and gradient, ``inf`` where the value is not defined.
    x : ndarray (n,)
        The start, where ``fun`` is finite.
    gtol : float
        Converged when ``max |g| <= gtol``.
    ftol : float
        ... or when an accepted step reduces ``f`` by at most ``ftol max(|f|, |f_new|, 1)``.
    maxiter : int
        The most iterations.
    memory : int
        The pairs ``(s, y)`` kept.

    Returns
    -------
    x : ndarray (n,)
        The last accepted point.
    converged : bool
    message : str
        Why it stopped, in words.
    """
    f, g = fun(x)
    if not np.isfinite(f):
        return x, False, "the start is not finite"
    pairs: list = []
    for iteration in range(maxiter):
        if float(np.max(np.abs(g))) <= gtol:
            return x, True, f"converged: the gradient's largest entry is below {gtol:g}"
        d = -g.copy()
        alphas = []
        for s_, y_, rho in reversed(pairs):
            a = rho * float(s_ @ d)
            alphas.append(a)
            d -= a * y_
        if pairs:
            s_, y_, _ = pairs[-1]
            d *= float(s_ @ y_) / float(y_ @ y_)
        for (s_, y_, rho), a in zip(pairs, reversed(alphas)):
            d += (a - rho * float(y_ @ d)) * s_
        slope = float(g @ d)
        if not slope < 0.0:
            pairs.clear()
            d, slope = -g, -float(g @ g)
        step = 1.0 if pairs or iteration else min(1.0, 1.0 / float(np.linalg.norm(g)))
        for _ in range(60):
            x_new = x + step * d
            f_new, g_new = fun(x_new)
            if np.isfinite(f_new) and f_new <= f + 1e-4 * step * slope:
                break
            step *= 0.5
        else:
            return x, False, "the line search found no step that lowers the objective (every trial worse or not finite)"
        s_, y_ = x_new - x, g_new - g
        sy = float(s_ @ y_)
        if sy > 1e-12 * float(np.linalg.norm(s_)) * float(np.linalg.norm(y_)):
            pairs.append((s_, y_, 1.0 / sy))
            del pairs[:-memory]
        reduced = f - f_new
        x, f, g = x_new, f_new, g_new
        if reduced <= ftol * max(abs(f), abs(f + reduced), 1.0):
            return x, True, f"converged: the relative reduction of the objective is below {ftol:g}"
    return x, False, f"the iterations ran out ({maxiter})"
