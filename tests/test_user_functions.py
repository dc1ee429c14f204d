"""User functions that write only part of their output, non-finite records, and memory no kernel may hand out.

The engine zeroes each output column before it calls a user function (the rule in ``solvers.system``);
a recorded output that is not finite flags its path (status 5, ``nonfinite_output``).
"""

import math

import numpy as np
import pytest
from numba import njit

import solvers
import stochgear as sg
from solvers import STATUS_MEANINGS, Histogram, Maxima, Moments, Samples, System, Tangent, solve
from solvers.system import column_calls

from conftest import BLOWUP, OSCILLATOR

ROESSLER_LLE = 0.0714  # a = b = 0.2, c = 5.7 (Sprott, Chaos and Time-Series Analysis, table A.1)


@njit(inline="always")
def _roessler_time_terms(t, q):
    return (0.0,)


@njit(inline="always")
def _roessler_drift(t, tt, q, P, X, D, j):
    x, y, z = X[0, j], X[1, j], X[2, j]
    D[0, j] = -y - z
    D[1, j] = x + P[0, j] * y
    D[2, j] = P[1, j] + z * (x - P[2, j])


@njit(inline="always")
def _roessler_jacobian_nonzero_entries(t, tt, q, P, X, J, j):
    # the natural way: only the six entries that are not identically zero
    J[0, 1, j] = -1.0
    J[0, 2, j] = -1.0
    J[1, 0, j] = 1.0
    J[1, 1, j] = P[0, j]
    J[2, 0, j] = X[2, j]
    J[2, 2, j] = X[0, j] - P[2, j]


@njit(inline="always")
def _roessler_jacobian_every_entry(t, tt, q, P, X, J, j):
    J[0, 0, j] = 0.0
    J[0, 1, j] = -1.0
    J[0, 2, j] = -1.0
    J[1, 0, j] = 1.0
    J[1, 1, j] = P[0, j]
    J[1, 2, j] = 0.0
    J[2, 0, j] = X[2, j]
    J[2, 1, j] = 0.0
    J[2, 2, j] = X[0, j] - P[2, j]


def _roessler(jacobian, name):
    return System(
        name=name,
        state_names=("x", "y", "z"),
        param_names=("a", "b", "c"),
        constant_names=(),
        drift=_roessler_drift,
        time_terms=_roessler_time_terms,
        jacobian=jacobian,
    )


ROESSLER_SPARSE = _roessler(_roessler_jacobian_nonzero_entries, "roessler-sparse-jacobian")
ROESSLER_FULL = _roessler(_roessler_jacobian_every_entry, "roessler-full-jacobian")
N_STARTS = 320


def _roessler_exponents(system, chunk_size=None):
    # N_STARTS starting points near the attractor; 200 time units after 100, QR every time unit
    rng = np.random.default_rng(11)
    x0 = np.array([1.0, 1.0, 0.0])[:, None] + rng.uniform(-2.0, 2.0, (3, N_STARTS)) * np.array([[1], [1], [0]])
    params = np.tile(np.array([[0.2], [0.2], [5.7]]), (1, N_STARTS))
    sol = solve(
        system,
        x0,
        params,
        (),
        t_span=(0.0, 300.0),
        method="rk4",
        dt=0.01,
        record=[Tangent(vectors=3, interval=1.0, start=100.0, count=200, begin=0.0)],
        options=solvers.Options(chunk_size=chunk_size),
    )
    return sol.status, sol.tangent_log.sum(axis=0) / 200.0  # (3, n)


@pytest.fixture(scope="module")
def roessler_runs():
    return {
        "sparse": _roessler_exponents(ROESSLER_SPARSE),
        "sparse again": _roessler_exponents(ROESSLER_SPARSE, 7),
        "full": _roessler_exponents(ROESSLER_FULL),
    }


@pytest.mark.slow  # two Rössler tangent kernels of its own
def test_a_jacobian_of_its_nonzero_entries_gives_the_exponents_of_the_full_one(roessler_runs):
    status, sparse = roessler_runs["sparse"]
    full_status, full = roessler_runs["full"]
    assert np.all(status == 0) and np.all(full_status == 0)
    # the same products term by term (a zero entry times v is exactly zero): equal, not only close
    np.testing.assert_array_equal(sparse, full)
    # and right: the published largest exponent, and a zero one
    assert np.mean(sparse[0]) == pytest.approx(ROESSLER_LLE, abs=0.006)
    assert abs(np.mean(sparse[1])) < 0.006


@pytest.mark.slow  # the same two Rössler tangent kernels
def test_a_jacobian_of_its_nonzero_entries_is_bitwise_reproducible(roessler_runs):
    # another run in this process (fresh scratch memory) with another chunking
    np.testing.assert_array_equal(roessler_runs["sparse again"][1], roessler_runs["sparse"][1])
    np.testing.assert_array_equal(roessler_runs["sparse again"][0], roessler_runs["sparse"][0])


@njit(inline="always")
def _contact_jacobian_one_side(t, tt, q, P, X, J, j):
    # a stiffness acting in contact only (x > 1): the entry is written on that side and left alone elsewhere
    if X[0, j] > 1.0:
        J[1, 0, j] = -P[0, j]
    J[0, 1, j] = 1.0


@njit(inline="always")
def _direction_one_entry(t, tt, q, P, X, G, j, k):
    G[1, j] = X[0, j]


@njit(inline="always")
def _direction_jvp_accumulating(t, tt, q, P, X, V, out, j, k):
    out[1, j] += V[0, j]


@njit(inline="always")
def _observe_first_only(t, tt, q, P, X, out, j):
    out[0, j] = X[0, j] * X[1, j]


@njit(inline="always")
def _contact_drift(t, tt, q, P, X, D, j):
    D[0, j] = X[1, j]
    D[1, j] = -P[0, j] * max(X[0, j] - 1.0, 0.0)


CONTACT = System(
    name="contact-partial-writes",
    state_names=("x", "v"),
    param_names=("k",),
    constant_names=(),
    drift=_contact_drift,
    time_terms=_roessler_time_terms,
    jacobian=_contact_jacobian_one_side,
    noise_direction=_direction_one_entry,
    noise_direction_jvp=_direction_jvp_accumulating,
    observe=_observe_first_only,
    observable_names=("xv", "unwritten"),
)


def test_every_call_sees_a_zeroed_output_column_even_after_a_write_on_the_other_side():
    calls = column_calls(CONTACT)
    P = np.array([[3.0, 3.0]])
    tt = (0.0,)
    # column 0 in contact, column 1 not; the outputs start as stale garbage (NaN)
    X = np.array([[1.5, 0.5], [0.2, -0.4]])
    J = np.full((2, 2, 2), np.nan)
    for j in range(2):
        calls.jacobian(0.0, tt, (), P, X, J, j)
    np.testing.assert_array_equal(J[:, :, 0], [[0.0, 1.0], [-3.0, 0.0]])
    np.testing.assert_array_equal(J[:, :, 1], [[0.0, 1.0], [0.0, 0.0]])
    # the same scratch again, column 0 now out of contact: the entry written before is zero again
    X[0, 0] = 0.5
    calls.jacobian(0.0, tt, (), P, X, J, 0)
    np.testing.assert_array_equal(J[:, :, 0], [[0.0, 1.0], [0.0, 0.0]])
    G = np.full((2, 2), np.nan)
    calls.noise_direction(0.0, tt, (), P, X, G, 1, 0)
    np.testing.assert_array_equal(G[:, 1], [0.0, 0.5])
    assert np.all(np.isnan(G[:, 0]))  # other paths' columns are not touched
    out = np.full((2, 2), 7.0)
    calls.noise_direction_jvp(0.0, tt, (), P, X, np.ones((2, 2)), out, 0, 0)
    np.testing.assert_array_equal(out[:, 0], [0.0, 1.0])  # accumulated into zero, not into 7
    ob = np.full((2, 2), np.nan)
    calls.observe(0.0, tt, (), P, X, ob, 0)
    np.testing.assert_array_equal(ob[:, 0], [0.5 * 0.2, 0.0])
    D = np.full((2, 2), np.nan)
    calls.drift(0.0, tt, (), P, X, D, 1)
    np.testing.assert_array_equal(D[:, 1], [-0.4, 0.0])


def test_the_reference_adapters_use_the_zeroing_calls():
    jac = solvers.reference.scipy_jac(CONTACT, [3.0], ())
    np.testing.assert_array_equal(jac(0.0, np.array([1.5, 0.0])), [[0.0, 1.0], [-3.0, 0.0]])
    np.testing.assert_array_equal(jac(0.0, np.array([0.5, 0.0])), [[0.0, 1.0], [0.0, 0.0]])


@njit(inline="always")
def _linear_drift(t, tt, q, P, X, D, j):
    D[0, j] = -X[0, j]


@njit(inline="always")
def _tangent_breaks_after_one(t, tt, q, P, X, V, out, j):
    # path parameter 1: the linearisation turns infinite after t = 1 while the state stays finite
    out[0, j] = math.inf * V[0, j] if P[0, j] > 0.5 and t > 1.0 else -V[0, j]


BROKEN_TANGENT = System(
    name="broken-tangent",
    state_names=("x",),
    param_names=("broken",),
    constant_names=(),
    drift=_linear_drift,
    time_terms=_roessler_time_terms,
    tangent=_tangent_breaks_after_one,
)


@pytest.mark.slow  # a tangent kernel of its own
def test_a_non_finite_exponent_is_flagged_and_its_outputs_are_nan():
    sol = solve(
        BROKEN_TANGENT,
        np.ones((1, 3)),
        np.array([[0.0, 1.0, 0.0]]),
        (),
        t_span=(0.0, 4.0),
        method="rk4",
        dt=0.01,
        record=[*[Samples(0.0, 0.5, 9)], Tangent(vectors=1, interval=0.5, start=0.0, count=8)],
    )
    meanings = STATUS_MEANINGS.split()
    assert [meanings[s] for s in sol.status] == ["ok", "nonfinite_output", "ok"]
    assert np.all(np.isnan(sol.tangent_log[:, :, 1])) and np.all(np.isnan(sol.samples[0][:, :, 1]))
    # the state itself was fine: it is kept; the other paths have the exponent -1 of x' = -x
    np.testing.assert_allclose(sol.final_state[0], np.exp(-4.0), rtol=1e-8)
    np.testing.assert_allclose(sol.tangent_log[:, 0, [0, 2]].sum(axis=0) / 4.0, -1.0, rtol=1e-9)
    # and the analyses count it like any flagged path
    assert sg.status_counts(sol.status)["nonfinite_output"] == 1


def test_no_uninitialised_record_past_a_path_end_or_beyond_the_maxima_count():
    # x' = p x^2 from 1: the path with p = 1 blows up at t = 1; the others record everything
    p = np.array([[0.1, 1.0, 0.2]])
    sol = solve(
        BLOWUP,
        np.ones((1, 3)),
        p,
        (),
        t_span=(0.0, 2.0),
        method="rk4",
        dt=1e-3,
        record=[
            *[Samples(0.0, 0.25, 9)],
            Moments((0,), start=0.5, batches=3),
            *[Histogram((0,), 0.0, 3.0, 6, start=0.0)],
        ],
        options=solvers.Options(bound=1e6),
    )
    assert sol.status[0] == sol.status[2] == 0
    assert STATUS_MEANINGS.split()[sol.status[1]] in ("nonfinite", "beyond_bound")
    ok = [0, 2]
    assert np.all(np.isfinite(sol.samples[0][:, :, ok])) and np.all(np.isnan(sol.samples[0][:, :, 1]))
    # every ok path's moments are the sums over its points, checked against the exact solution
    t = 0.5 + 1e-3 * np.arange(1501)
    exact = 1.0 / (1.0 - p[0, ok] * t[:, None])
    assert sol.moment_counts.sum() == t.size
    np.testing.assert_allclose(sol.moments[:, 0, 4, ok].min(axis=0), exact.min(axis=0), rtol=1e-9)
    np.testing.assert_allclose(sol.moments[:, 0, 5, ok].max(axis=0), exact.max(axis=0), rtol=1e-9)
    assert np.all(np.isnan(sol.moments[..., 1])) and np.all(np.isnan(sol.moment_shift[:, 1]))
    # a flagged path counts no point; an ok path counts every grid point once
    assert sol.histograms[0][:, 1].sum() == 0 and np.all(sol.histograms[0][:, ok].sum(axis=0) == 2001)
    # maxima: x1 = cos(w t) has 4 maxima in (0, 30] for w = 1; the store holds 2, the rest is NaN, never garbage
    few = solve(
        OSCILLATOR,
        np.array([[1.0], [0.0], [1.0]]),
        np.array([[1.0]]),
        (),
        t_span=(0.0, 30.0),
        method="rk4",
        dt=0.01,
        record=[Maxima(0, 1.0, 2)],
    )
    assert few.maxima_count[0] == 4 and few.status[0] == 0
    np.testing.assert_allclose(few.maxima_values[:, 0], 1.0, atol=1e-6)
    roomy = solve(
        OSCILLATOR,
        np.array([[1.0], [0.0], [1.0]]),
        np.array([[1.0]]),
        (),
        t_span=(0.0, 30.0),
        method="rk4",
        dt=0.01,
        record=[Maxima(0, 1.0, 9)],
    )
    assert np.all(np.isnan(roomy.maxima_values[4:, 0])) and np.all(np.isnan(roomy.maxima_times[4:, 0]))


@pytest.mark.parametrize("method", ["rk4", "dopri5"])
def test_a_sample_at_the_end_of_the_span_to_rounding_is_recorded(method):
    # the span admits samples up to t1 (1 + 1e-9); the last one lies just past t1 and is the final state
    t1 = 2.0
    smp = Samples(0.0, t1 * (1 + 4e-10) / 4, 5)
    sol = solve(
        OSCILLATOR,
        np.array([[1.0], [0.0], [1.0]]),
        np.array([[1.0]]),
        (),
        t_span=(0.0, t1),
        method=method,
        dt=0.01,
        record=[*[smp]],
        options=solvers.Options(rtol=1e-10, atol=1e-12),
    )
    assert sol.status[0] == 0
    np.testing.assert_array_equal(sol.samples[0][-1, :, 0], sol.final_state[:, 0])
    assert np.isfinite(sol.samples[0]).all()


@pytest.mark.parametrize(
    "model",
    ["helical", "spur"] + [pytest.param(m, marks=pytest.mark.slow) for m in ("helical-phase", "spur-phase")],
)
def test_the_gear_functions_write_every_entry_on_both_sides_of_each_contact(model):
    # the built-in models skip the engine's zeroing (writes_every_entry); their pure-Python form, run on
    # NaN-filled outputs at states in both contacts and in the backlash gap, must leave no NaN behind
    from stochgear.models.gear.forms import get_model

    gear = get_model(model)
    system = gear.system
    assert system.writes_every_entry == {n for n in solvers.system.COLUMN_FUNCTIONS if getattr(system, n)}
    params = sg.GearParams()
    q = gear.constants(params)
    rng = np.random.default_rng(3)
    n = 8
    X = rng.normal(0.0, 0.3, (system.dim, n))
    X[gear.response] = [-1.6, -1.2, -0.8, -0.1, 0.1, 0.8, 1.2, 1.6]  # x9 (or x) across both contacts
    P = gear.parameters(params, rng.uniform(0.0, 1.0, n))
    V = rng.normal(size=(system.dim, n))
    for t in rng.uniform(0.0, 50.0, 3):
        tt = system.time_terms.py_func(t, q)
        for j in range(n):
            out = np.full((system.dim, n), np.nan)
            system.drift.py_func(t, tt, q, P, X, out, j)
            assert np.isfinite(out[:, j]).all()
            J = np.full((system.dim, system.dim, n), np.nan)
            system.jacobian.py_func(t, tt, q, P, X, J, j)
            assert np.isfinite(J[:, :, j]).all()
            out = np.full((system.dim, n), np.nan)
            system.tangent.py_func(t, tt, q, P, X, V, out, j)
            np.testing.assert_allclose(out[:, j], J[:, :, j] @ V[:, j], rtol=1e-12, atol=1e-12)
            ob = np.full((len(system.observable_names), n), np.nan)
            system.observe.py_func(t, tt, q, P, X, ob, j)
            assert np.isfinite(ob[:, j]).all()
            for k in range(len(system.param_names)):
                G = np.full((system.dim, n), np.nan)
                system.noise_direction.py_func(t, tt, q, P, X, G, j, k)
                assert np.isfinite(G[:, j]).all(), (system.param_names[k], G[:, j])
                GV = np.full((system.dim, n), np.nan)
                system.noise_direction_jvp.py_func(t, tt, q, P, X, V, GV, j, k)
                assert np.isfinite(GV[:, j]).all(), (system.param_names[k], GV[:, j])


def test_writes_every_entry_names_defined_functions_only():
    with pytest.raises(
        ValueError,
        match=r"writes_every_entry must name functions that system 'bad' defines "
        r"\('drift',\); got \['jacobian'\]",
    ):
        System(
            name="bad",
            state_names=("x",),
            param_names=("p",),
            constant_names=(),
            drift=_linear_drift,
            time_terms=_roessler_time_terms,
            writes_every_entry=frozenset({"jacobian"}),
        )
