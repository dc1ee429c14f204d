"""Gear models: analytic Jacobians, invariants, equilibrium, parameters (independent checks)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stochgear as sg
from stochgear.models.gear.forms import HELICAL, HELICAL_PHASE, SPUR, SPUR_PHASE
from stochgear.models.gear.params import Bearings, Mesh, Wheel


def finite_difference_jacobian(model, params, t, x, eps):
    sys_ = model.system
    q = model.constants(params)
    P = model.parameters(params, [eps])
    J = np.empty((sys_.dim, sys_.dim))
    for c in range(sys_.dim):
        h = 1e-6 * max(1.0, abs(x[c]))
        xp, xm = x.copy(), x.copy()
        xp[c] += h
        xm[c] -= h
        J[:, c] = (
            sys_.evaluate_drift(t, xp[:, None], P, q)[:, 0] - sys_.evaluate_drift(t, xm[:, None], P, q)[:, 0]
        ) / (2 * h)
    return J


def _random_state(rng, model):
    """A random state, in contact (70 %) or inside the backlash band, away from its edges."""
    x = rng.normal(0.0, 0.5, model.system.dim)
    x[model.response] = rng.choice([-1, 1]) * rng.uniform(1.05, 2.0) if rng.random() < 0.7 else rng.uniform(-0.95, 0.95)
    return x


# the phase forms' batch functions compile for about a minute on a new machine: their checks run in the slow set
FORMS = [
    pytest.param((HELICAL, SPUR), id="time-forced"),
    pytest.param((HELICAL_PHASE, SPUR_PHASE), id="phase-forms", marks=pytest.mark.slow),
]


@pytest.mark.parametrize("models", FORMS)
@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    eps=st.floats(0.0, 1.0),
    t=st.floats(0.0, 100.0),
    which=st.integers(0, 1),
)
def test_analytic_jacobian_matches_finite_differences(models, seed, eps, t, which):
    model = models[which]
    rng = np.random.default_rng(seed)
    params = sg.GearParams()
    x = _random_state(rng, model)
    J = model.system.evaluate_jacobian(t, x[:, None], model.parameters(params, [eps]), model.constants(params))[:, :, 0]
    np.testing.assert_allclose(J, finite_difference_jacobian(model, params, t, x, eps), atol=1e-6)


@pytest.mark.parametrize("models", FORMS)
@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    eps=st.floats(0.0, 1.0),
    t=st.floats(0.0, 100.0),
    which=st.integers(0, 1),
)
def test_tangent_is_the_finite_difference_derivative_along_v(models, seed, eps, t, which):
    model = models[which]
    rng = np.random.default_rng(seed)
    params = sg.GearParams()
    x = _random_state(rng, model)
    v = rng.normal(size=model.system.dim)
    P, q = model.parameters(params, [eps]), model.constants(params)
    Jv = model.system.evaluate_tangent(t, x[:, None], v[:, None], P, q)[:, 0]
    np.testing.assert_allclose(Jv, finite_difference_jacobian(model, params, t, x, eps) @ v, atol=1e-6)


def test_helical_divergence_is_the_tables_constant():
    params = sg.GearParams()
    rng = np.random.default_rng(1)
    x = rng.normal(0, 1.0, (10, 20))
    J = HELICAL.system.evaluate_jacobian(
        3.3, x, HELICAL.parameters(params, np.linspace(0, 1, 20)), HELICAL.constants(params)
    )
    # -2(z11+z22+z33+z44) - 2 z55 - 2 z15 - 2 z35 with the paper's table
    expected = -2 * (4 * 0.01) - 2 * 0.05 - 2 * 0.012 - 2 * 0.012
    np.testing.assert_allclose(np.trace(J), expected, atol=1e-14)
    assert HELICAL.jacobian_trace(params) == pytest.approx(-0.228, abs=1e-12)


@pytest.mark.parametrize("model", [HELICAL, SPUR])
def test_static_equilibrium_is_a_rest_point_of_the_mean_system(model):
    params = sg.GearParams(Fe=0.0)
    x = model.equilibrium(params)
    d = model.system.evaluate_drift(0.7, x[:, None], model.parameters(params, [0.0]), model.constants(params))
    np.testing.assert_allclose(d, 0.0, atol=1e-15)
    assert x[model.response] == pytest.approx(1.0 + params.FT)


@pytest.mark.slow  # a kernel of its own
def test_helical_without_coupling_reduces_to_the_spur_model():
    # zero coupling decouples the bearings; started at their static deflection they stay there
    params = sg.GearParams(coupling_pinion=0.0, coupling_gear=0.0, z15=0.0, z25=0.0, z35=0.0, z45=0.0)
    h = sg.simulate(sg.Gear(params, model="helical"), [0.3, 0.6], periods=30)
    s = sg.simulate(sg.Gear(params, model="spur"), [0.3, 0.6], periods=30)
    np.testing.assert_allclose(h.x.sel(state="x9").values, s.x.sel(state="x").values, atol=1e-12)
    np.testing.assert_allclose(h.x.sel(state="x10").values, s.x.sel(state="v").values, atol=1e-12)


def test_gear_params_defaults_are_the_papers_table():
    p = sg.GearParams()
    assert (p.b, p.Fe, p.FT, p.Fb1, p.Fb2, p.z55, p.w, p.beta_deg) == (1.0, 0.05, 0.01, 0.2, 0.2, 0.05, 0.35, 15.0)
    assert p.z11 == p.z22 == p.z33 == p.z44 == 0.01 and p.k11 == p.k22 == p.k33 == p.k44 == 1.5
    assert p.z15 == p.z25 == p.z35 == p.z45 == 0.012
    assert p.coupling_pinion == p.coupling_gear == 0.24
    assert p.period == pytest.approx(17.952, abs=1e-3)
    assert p.replace(eps=0.5).eps == 0.5 and p.eps == 0.2


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(z55=-0.01), "z55 .*must be >= 0"),
        (dict(k11=0.0), "k11 must be > 0"),
        (dict(FT=float("nan")), "FT must be a finite number"),
        (dict(eps=1.5), "eps must lie in"),
        (dict(beta_deg=95.0), "beta_deg"),
        (dict(coupling_gear=1.5), "coupling_gear"),
        (dict(colour=1.0), "unknown GearParams field"),
    ],
)
def test_bad_parameters_are_refused(change, match):
    with pytest.raises(ValueError, match=match):
        sg.GearParams().replace(**change)


def test_from_physical_identical_solid_discs():
    # identical solid discs: I = m r^2 / 2, so m_c = m / 4 and m_c / m_i = 0.25
    m, r, k = 2.0, 0.05, 2e8
    I = m * r**2 / 2
    omega_n = math.sqrt(k / (m / 4))
    wheel = Wheel(mass=m, inertia=I, base_radius=r)
    p = sg.GearParams.from_physical(
        pinion=wheel,
        gear=wheel,
        mesh=Mesh(stiffness_mean=k, stiffness_amplitude=0.3 * k, damping=500.0, backlash=2e-4, error_amplitude=5e-6),
        bearings=Bearings(stiffness=(3e8,) * 4, damping=(100.0,) * 4, forces=(10.0, 20.0)),
        torque=100.0,
        mesh_frequency=0.5 * omega_n,
    )
    assert p.coupling_pinion == pytest.approx(0.25) and p.coupling_gear == pytest.approx(0.25)
    assert p.eps == pytest.approx(0.3) and p.w == pytest.approx(0.5)
    assert p.z55 == pytest.approx(500.0 / (2 * (m / 4) * omega_n))
    assert p.z15 == pytest.approx(0.25 * p.z55)
    assert p.k11 == pytest.approx(3e8 / (m * omega_n**2))
    assert p.FT == pytest.approx((100.0 / r) / (k * 1e-4))
    assert p.Fe == pytest.approx(5e-6 / 1e-4)
    assert p.Fb2 == pytest.approx(20.0 / (m * omega_n**2 * 1e-4))
    with pytest.raises(ValueError, match="m1 must be > 0"):
        sg.GearParams.from_physical(
            pinion=Wheel(-1.0, I, r),
            gear=wheel,
            mesh=Mesh(k, 0.0, 0.0, 1e-4, 0.0),
            bearings=Bearings((1.0,) * 4, (0.0,) * 4),
            torque=0.0,
            mesh_frequency=1.0,
        )
