"""A pytest fixture that pins a seeded result: ``stochgear_regression`` (registered as a pytest plugin).

::

    def test_my_gear_diagram(stochgear_regression):
        ds = sg.bifurcation(sg.GearParams(), [0.3, 0.6], transient=100, record=20, seed=1)
        stochgear_regression.check(ds)

The first run writes the reference, ``<test file's folder>/<test file's name>/<test name>.nc``, and fails
to say so (there was nothing to compare with); later runs compare with it by
:func:`stochgear.runs.regression.compare` (path by path where the response is periodic, by its statistics where
it is not) and fail with the report of what differs, case by case. ``pytest --force-regen`` rewrites the
references of the tests that fail, ``pytest --regen-all`` every reference.

Built on pytest-regressions (``pytest_regressions.common.perform_regression_check``): it brings the data
folder beside the test, the ``--force-regen`` and ``--regen-all`` options and the obtained file kept beside
the reference when a check fails; the comparison is ours. (syrupy's snapshots compare serialised values for
equality, which a chaotic response cannot meet.)
"""

from __future__ import annotations

import pytest


class RegressionCheck:
    """The fixture's object: :meth:`check` a result against its stored reference.

    Parameters
    ----------
    request : pytest.FixtureRequest
    """

    def __init__(self, request):
        self._request = request

    def check(self, ds, *, basename: str | None = None, rules=None, **legacy) -> None:
        """Compare ``ds`` with the stored reference (written on the first run).

        Parameters
        ----------
        ds : xarray.Dataset
            A result of a stochgear analysis.
        basename : str or None
            The reference's file name without ``.nc`` (default: the test's name).
        rules : stochgear.runs.regression.Rules or None
            How the result is compared with the reference (default ``Rules()``:
            :func:`stochgear.runs.regression.compare`).
        **legacy
            The 0.1 keywords ``mode``, ``rtol``, ``atol``, ``alpha``, ``z``, for one release.

        Raises
        ------
        AssertionError
            (through pytest) when the results differ, with the report.
        """
        __tracebackhide__ = True
        try:
            from pytest_regressions.common import perform_regression_check
        except ImportError:
            pytest.fail("stochgear_regression needs pytest-regressions: pip install pytest-regressions")
        from stochgear.runs.regression import Rules, compare, folded_rules, load_result

        rules = folded_rules(Rules() if rules is None else rules, legacy, "stochgear_regression.check")
        request = self._request

        def dump(path):  # numpydoc ignore=GL08
            ds.to_netcdf(path)

        def check(obtained, expected):  # numpydoc ignore=GL08
            __tracebackhide__ = True
            comparison = compare(load_result(expected), load_result(obtained), rules=rules)
            if not comparison.ok:  # an AssertionError, which pytest-regressions turns into a rewrite on request
                raise AssertionError(f"{comparison}\n(reference {expected}; this run {obtained})")

        perform_regression_check(
            datadir=request.getfixturevalue("datadir"),
            original_datadir=request.getfixturevalue("original_datadir"),
            request=request,
            check_fn=check,
            dump_fn=dump,
            extension=".nc",
            basename=basename,
        )


@pytest.fixture
def stochgear_regression(request) -> RegressionCheck:
    """Pin a seeded result: ``stochgear_regression.check(ds)`` (module docstring).

    Parameters
    ----------
    request : pytest.FixtureRequest

    Returns
    -------
    RegressionCheck
    """
    return RegressionCheck(request)
