"""Property tests over hostile inputs: every failure is the documented error, every result finite or flagged.

The documented error (docs/hostile_inputs.md) is a ``ValueError`` that names the
argument, raised before any work; the command line turns it into exit 2 with the
option or TOML key named. A run that is accepted returns paths that are either
``ok`` and finite, or flagged in ``status`` with NaN outputs.
"""

import dataclasses
import math
import os
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import stochgear as sg
from stochgear.cli import BadInput, parse
from stochgear.models.gear.checks import NegativeStiffnessWarning
from stochgear.noise.readings import ConstantSample, PerCycle
from stochgear.runs.sweep import SweepConfig

# the same examples on every run, so that CI is reproducible; STOCHGEAR_EXPLORE=N draws N fresh ones per test
EXPLORE = int(os.environ.get("STOCHGEAR_EXPLORE", "0"))
SETTINGS = settings(
    max_examples=EXPLORE or 100, derandomize=not EXPLORE, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)

# anything a caller might pass by mistake
HOSTILE = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**20), 10**20),
    st.integers(-3, 12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-2.0, 2.0),
    st.text(max_size=6),
    st.lists(st.floats(-1, 2), max_size=3),
    st.just([[0.1, 0.2]]),
)

# a valid, short diagram run; each example replaces one argument with a hostile value
BASE = dict(
    eps=[0.2, 0.6],
    transient=4,
    record=3,
    steps_per_period=64,
    realisations=2,
    seed=1,
    phase=0.0,
    tol=1e-4,
    bound=1e6,
    max_maxima=20,
    initial="fixed",
    method=None,
    lyapunov=False,
    first_realisation=0,
)
# the argument names a message may use for each keyword (steps_per_period: the stability limit moves with eps)
NAMES = {"eps": ("eps", "steps_per_period"), "steps_per_period": ("steps_per_period",)}


def _finite_or_flagged(ds):
    bad = ds.status.values != 0
    for var in ("poincare", "final_state"):
        v = ds[var].values.reshape(bad.shape + (-1,))
        assert np.all(np.isfinite(v[~bad])), var
        assert np.all(np.isnan(v[bad])), var
    assert set(ds.periodicity.values[bad]) <= {"diverged"}


# the keywords that belong to the Run; the others are the diagram's own
RUN_KEYS = ("noise", "realisations", "first_realisation", "seed", "method", "steps_per_period", "bound")


def _run(params, kw):
    """``bifurcation`` of ``kw`` (the case values under ``eps``), its run's keywords as a :class:`stochgear.Run`."""
    kw = dict(kw)
    eps = kw.pop("eps")
    run = {k: kw.pop(k) for k in RUN_KEYS if k in kw}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NegativeStiffnessWarning)  # documented and allowed
        return sg.bifurcation(params, eps, sg.Run(**run), **kw)


@SETTINGS
@given(
    name=st.sampled_from(sorted(BASE)),
    value=HOSTILE,
    noise=st.sampled_from([None, "constant", "per-cycle"]),
    sigma=st.floats(0.0, 0.2),
)
def test_bifurcation_refuses_by_name_or_runs_finite_or_flagged(name, value, noise, sigma):
    kw = {**BASE, name: value}
    # a valid but long run is not what is tested here (an integral float counts as an integer)
    number = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if number and name in ("transient", "record", "realisations", "max_maxima") and value > 12:
        kw[name] = 12
    if number and name == "steps_per_period" and value > 400:
        kw[name] = 400
    kw["noise"] = {
        None: None,
        "constant": ConstantSample(sigma, target="eps"),
        "per-cycle": PerCycle(sigma, target="eps"),
    }[noise]
    eps = kw.pop("eps")
    try:
        ds = _run(sg.GearParams(), dict(kw, eps=eps))
    except ValueError as exc:
        assert any(n in str(exc) for n in NAMES.get(name, (name,))), (name, value, str(exc))
        return
    _finite_or_flagged(ds)


PARAM_FIELDS = [f.name for f in dataclasses.fields(sg.GearParams) if f.type in ("float", float)]


@SETTINGS
@given(
    field=st.sampled_from(PARAM_FIELDS),
    value=st.one_of(
        st.floats(allow_nan=True, allow_infinity=True), st.floats(-5, 5), st.floats(1e-6, 1e6), st.text(max_size=3)
    ),
)
def test_gear_parameters_refuse_by_name_or_run_finite_or_flagged(field, value):
    try:
        params = sg.GearParams(**{field: value})
    except ValueError as exc:
        assert f"GearParams.{field}" in str(exc), (field, value, str(exc))
        return
    try:
        ds = _run(params, dict(eps=[0.3], transient=4, record=3, steps_per_period=128))
    except ValueError as exc:  # a stiff parameter set needs more steps than given: said so, before any work
        assert "steps_per_period" in str(exc), (field, value, str(exc))
        return
    _finite_or_flagged(ds)


SWEEP_BASE = dict(
    eps=[0.2, 0.4],
    sigmas=[0.03],
    readings=["constant"],
    realisations=2,
    tau_periods=1.0,
    transient=4,
    record=3,
    steps_per_period=64,
    eps_chunk=1,
    realisation_chunk=1,
    seed=0,
    initial="fixed",
    lyapunov=False,
    bound=1e6,
    model="helical",
)
SWEEP_NAMES = {
    "tau_periods": ("tau_periods",),
    "eps": ("eps", "steps_per_period"),
    "readings": ("readings",),
    "sigmas": ("sigmas", "steps_per_period"),
}


@SETTINGS
@given(name=st.sampled_from(sorted(SWEEP_BASE)), value=HOSTILE)
def test_sweep_configuration_refuses_by_name(name, value):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NegativeStiffnessWarning)
            cfg = SweepConfig(**{**SWEEP_BASE, name: value})
    except ValueError as exc:
        assert any(n in str(exc) for n in SWEEP_NAMES.get(name, (name,))), (name, value, str(exc))
        return
    assert cfg.chunks() and len(cfg.hash) == 64


def _toml_value(value):
    """``value`` written as TOML (a string, a number, a boolean or a list)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        return (
            "nan"
            if math.isnan(value)
            else ("inf" if value == math.inf else "-inf" if value == -math.inf else repr(value))
        )
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return str(value)


TOML_KEYS = [
    "eps",
    "transient",
    "record",
    "steps-per-period",
    "method",
    "noise",
    "sigma",
    "tau",
    "realisations",
    "initial",
    "lyapunov",
    "seed",
    "quick",
    "model",
    "frobnicate",
    "eps-chunk",
    "scheduler",
]


@SETTINGS
@given(
    command=st.sampled_from(["bifurcation", "sweep"]),
    key=st.sampled_from(TOML_KEYS),
    value=st.one_of(
        st.booleans(),
        st.integers(-(10**6), 10**6),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(alphabet=st.characters(codec="ascii", categories=["L", "N", "P", "Zs"]), max_size=6),
        st.lists(st.floats(-1, 2), max_size=4),
    ),
    in_table=st.booleans(),
)
def test_toml_values_are_refused_by_key_or_taken(tmp_path_factory, command, key, value, in_table):
    path = tmp_path_factory.mktemp("toml") / "run.toml"
    path.write_text((f"[{command}]\n" if in_table else "") + f"{key} = {_toml_value(value)}\n")
    try:
        args = parse([command, "--config", str(path)])
    except BadInput as exc:
        assert repr(key) in str(exc), (key, value, str(exc))
        return
    dest = key.replace("-", "_")
    got = getattr(args, dest)
    assert (
        got == value
        or (isinstance(value, list) and got == [float(v) for v in value])
        or (isinstance(value, (int, float)) and not isinstance(value, bool) and got == float(value))
        or (isinstance(value, float) and math.isnan(value) and math.isnan(got))
    ), (key, value, got)


@SETTINGS
@given(
    option=st.sampled_from(
        ["--sigma", "--tau", "--realisations", "--transient", "--steps-per-period", "--noise", "--initial", "--seed"]
    ),
    text=st.text(alphabet="abc-.1e0 ", min_size=1, max_size=5),
)
def test_flag_values_are_refused_by_option_or_taken(option, text):
    try:
        args = parse(["bifurcation", option, text])
    except BadInput as exc:
        assert option in str(exc), (option, text, str(exc))
        return
    assert getattr(args, option[2:].replace("-", "_")) is not None


@pytest.mark.parametrize("bad", [{"eps": ["0.2", "a"]}, {"eps": {"a": 1}}])
def test_non_numeric_eps_is_named(bad):
    with pytest.raises(ValueError, match="eps must be a number or a sequence of numbers"):
        sg.bifurcation(sg.GearParams(), bad["eps"])
