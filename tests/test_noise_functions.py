"""What white noise needs of a system: a missing noise function is refused before any work with its signature and
the guide page, and a system that declares its noise additive needs no derivative of its directions."""

import dataclasses

import numpy as np
import pytest

import solvers
from tests.conftest import PITCHFORK

# the pitchfork x' = a x - x^3 + c with white noise on c, without the derivative of its (constant) direction
NO_JVP = dataclasses.replace(PITCHFORK, name="test-pitchfork-no-jvp", noise_direction_jvp=None)
NO_DIRECTION = dataclasses.replace(NO_JVP, name="test-pitchfork-no-direction", noise_direction=None)


def _solve(system, method, record=()):
    n = 4
    noise = solvers.WhiteNoiseParam(1, np.full(n, 0.3), realisation=np.arange(n), seed=2)
    P = np.vstack([np.full(n, -1.0), np.zeros(n)])
    return solvers.solve(
        system, np.zeros((1, n)), P, (), t_span=(0.0, 2.0), method=method, dt=0.01, record=record, noise=noise
    )


@pytest.mark.parametrize(
    "system, method, record, needed, signature",
    [
        (NO_JVP, "srk", (), "white noise with method 'srk'", "noise_direction_jvp(t, tt, q, P, X, V, out, j, k)"),
        (NO_JVP, "milstein", (), "white noise with method 'milstein'", "out[:, j] = (d/dx (d a / d P[k])) V[:, j]"),
        (NO_JVP, "em", (solvers.Tangent(1, 1.0, 0.0, 2),), "a tangent under white noise", "noise_direction_jvp("),
        (NO_DIRECTION, "em", (), "white noise with method 'em'", "G[:, j] = d a / d P[k]"),
    ],
)
def test_a_missing_noise_function_is_named_with_its_signature_and_the_guide(system, method, record, needed, signature):
    with pytest.raises(ValueError) as caught:
        _solve(system, method, record)
    message = str(caught.value)
    assert message.startswith(f"{needed} needs system.")
    assert signature in message and "docs/guide/own_system.md" in message
    if "jvp" in signature or "d/dx" in signature:
        assert "noise_structure='additive'" in message


def test_an_additive_system_takes_the_zero_derivative():
    additive = dataclasses.replace(NO_JVP, name="test-pitchfork-additive", noise_structure="additive")
    assert additive.noise_direction_jvp is solvers.system.zero_direction_jvp
    assert NO_JVP.noise_direction_jvp is None  # nothing is assumed of an undeclared system


@pytest.mark.slow  # two em kernels with a tangent of their own
def test_an_additive_system_without_a_jvp_runs_as_one_with_a_hand_written_zero_jvp():
    additive = dataclasses.replace(NO_JVP, name="test-pitchfork-additive", noise_structure="additive")
    record = (solvers.Samples(0.0, 0.5, 5), solvers.Tangent(1, 0.5, 0.0, 4))
    mine, theirs = _solve(additive, "em", record), _solve(PITCHFORK, "em", record)
    np.testing.assert_array_equal(mine.samples[0], theirs.samples[0])
    np.testing.assert_array_equal(mine.tangent_log, theirs.tangent_log)
    assert np.all(np.isfinite(mine.tangent_log))


def test_a_constant_given_as_a_noise_target_or_a_swept_parameter_is_said_to_be_a_constant():
    import stochgear as sg
    from stochgear.noise.readings import WhiteNoise
    from tests.test_escape_systems import ROCKED  # x' = x - x^3 + A cos(omega t) + F, omega a constant

    model = sg.Model(ROCKED, params=(0.1, 0.0), constants=(1.0,), period=2 * np.pi, x0=[-1.0], check=False)
    advice = r"'omega' is a constant of system 'rocked_double_well' .* move 'omega' from constant_names to param_names"
    with pytest.raises(ValueError, match="noise target " + advice):
        sg.simulate(model, run=sg.Run(noise=WhiteNoise(0.1, target="omega")))
    with pytest.raises(ValueError, match="parameter " + advice):
        sg.bifurcation(model, [1.0, 1.2], parameter="omega")
    with pytest.raises(ValueError, match=r"noise target must be one of the parameters \('amplitude', 'force'\)"):
        sg.simulate(model, run=sg.Run(noise=WhiteNoise(0.1, target="mass")))
