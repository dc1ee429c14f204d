r"""Parameters that follow a given function of time: a ramp, a table, or a compiled function.

A profile ``p(t)`` with knots ``(t_0, p_0), ..., (t_{n-1}, p_{n-1})`` (``t_0 < t_1 < ...``) is the piecewise-linear
function through them, held at ``p_0`` before ``t_0`` and at ``p_{n-1}`` after the last knot:

.. math:: p(t) = p_0 + \sum_{i=0}^{n-2} s_i \,\mathrm{clip}(t - t_i, 0, t_{i+1} - t_i), \qquad
          s_i = \frac{p_{i+1} - p_i}{t_{i+1} - t_i},

with the slope ``p'(t) = s_i`` on ``[t_i, t_{i+1})`` (0 outside the knots). The knots travel as per-path
parameters, ``2 n`` rows named :func:`knot_names`, so that every ramp (``n = 2``) runs on one compiled kernel,
and a table of ``n`` knots on one kernel per ``n``. A profile may instead be a compiled function
``value(t) -> (p, dp/dt)`` (a ``numba.njit`` function, ``inline="always"``), which is then part of the kernel.

:func:`drive_parameter` makes any :class:`~solvers.system.System` follow a profile in one of its parameters.
Each of the system's functions first writes the profile's value into that parameter's row of column ``j``,
then runs as written. This is the one place where a function writes an input. The engine's parameter array is
its own per-chunk copy, and every function writes that entry before it reads it, so each call sees ``p(t)`` at
its own time.
"""

from __future__ import annotations

from functools import cache

from numba import njit

from .system import System


def knot_names(n: int) -> tuple[str, ...]:
    """The per-path parameter rows of an ``n``-knot profile: ``profile_t0, profile_p0, profile_t1, ...``.

    Parameters
    ----------
    n : int
        Knots, ``>= 2``.

    Returns
    -------
    tuple of str (2 n,)
    """
    return tuple(name for i in range(n) for name in (f"profile_t{i}", f"profile_p{i}"))


def piecewise_linear(n: int):
    """The compiled profile of ``n`` knots read from the parameter rows ``row .. row + 2 n - 1``.

    Parameters
    ----------
    n : int
        Knots, ``>= 2``.

    Returns
    -------
    numba dispatcher
        ``profile(t, P, j, row) -> (p(t), p'(t))`` of lane ``j`` (the module docstring): branch-free, a sum
        over the ``n - 1`` segments.
    """

    @njit(inline="always")
    def profile(t, P, j, row):  # numpydoc ignore=GL08
        value = P[row + 1, j]
        slope = 0.0
        for i in range(n - 1):
            t_a, p_a = P[row + 2 * i, j], P[row + 2 * i + 1, j]
            t_b, p_b = P[row + 2 * i + 2, j], P[row + 2 * i + 3, j]
            s = (p_b - p_a) / (t_b - t_a)
            value += s * min(max(t - t_a, 0.0), t_b - t_a)
            slope += s if t_a <= t < t_b else 0.0
        return value, slope

    return profile


def compiled_function(value):
    """A compiled function of time as a profile with the signature of :func:`piecewise_linear`'s.

    Parameters
    ----------
    value : numba dispatcher
        ``value(t) -> (p, dp/dt)``.

    Returns
    -------
    numba dispatcher
        ``profile(t, P, j, row) -> value(t)``.
    """

    @njit(inline="always")
    def profile(t, P, j, row):  # numpydoc ignore=GL08
        return value(t)

    return profile


@cache
def drive_parameter(system: System, row: int, profile, n_rows: int) -> System:
    """``system`` with its parameter ``row`` following ``profile``.

    Parameters
    ----------
    system : System
    row : int
        The parameter row that follows the profile.
    profile : numba dispatcher
        ``profile(t, P, j, first) -> (p, dp/dt)``, with ``first`` the first of the profile's own rows
        (:func:`piecewise_linear`, :func:`compiled_function`).
    n_rows : int
        The profile's own parameter rows, appended after the system's: ``2 n`` for ``n`` knots, 0 for a compiled
        function.

    Returns
    -------
    System
        Named ``"<name>-driven-<parameter>"``, its parameters the system's then the profile's
        (:func:`knot_names`); its functions those of ``system``, each after ``P[row, j] = p(t)``.
    """
    first = len(system.param_names)

    def column(fn):  # numpydoc ignore=GL08
        @njit(inline="always")
        def call(t, tt, q, P, X, out, j):  # numpydoc ignore=GL08
            P[row, j] = profile(t, P, j, first)[0]
            fn(t, tt, q, P, X, out, j)

        return call

    def along(fn):  # numpydoc ignore=GL08
        @njit(inline="always")
        def call(t, tt, q, P, X, V, out, j):  # numpydoc ignore=GL08
            P[row, j] = profile(t, P, j, first)[0]
            fn(t, tt, q, P, X, V, out, j)

        return call

    def direction(fn):  # numpydoc ignore=GL08
        @njit(inline="always")
        def call(t, tt, q, P, X, G, j, k):  # numpydoc ignore=GL08
            P[row, j] = profile(t, P, j, first)[0]
            fn(t, tt, q, P, X, G, j, k)

        return call

    def direction_along(fn):  # numpydoc ignore=GL08
        @njit(inline="always")
        def call(t, tt, q, P, X, V, out, j, k):  # numpydoc ignore=GL08
            P[row, j] = profile(t, P, j, first)[0]
            fn(t, tt, q, P, X, V, out, j, k)

        return call

    def wrapped(name, wrap):  # numpydoc ignore=GL08
        fn = getattr(system, name)
        return None if fn is None else wrap(fn)

    return System(
        name=f"{system.name}-driven-{system.param_names[row]}",
        state_names=system.state_names,
        param_names=system.param_names + (knot_names(n_rows // 2) if n_rows else ()),
        constant_names=system.constant_names,
        drift=column(system.drift),
        time_terms=system.time_terms,
        jacobian=wrapped("jacobian", column),
        tangent=wrapped("tangent", along),
        noise_direction=wrapped("noise_direction", direction),
        noise_direction_jvp=wrapped("noise_direction_jvp", direction_along),
        observe=wrapped("observe", column),
        observable_names=system.observable_names,
        writes_every_entry=system.writes_every_entry,
        noise_structure=system.noise_structure,
    )
