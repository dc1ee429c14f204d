"""The shape of the public API: narrow signatures, one run description, the gear a model like any other, and
the earlier wide spelling still running (with a DeprecationWarning) to the same bits."""

import ast
import inspect
from pathlib import Path

import numpy as np
import pytest

import stochgear as sg
from stochgear.core.model import ModelBase, as_model
from stochgear.core.registry import registered
from stochgear.models.examples import duffing
from stochgear.noise.readings import ConstantSample, WhiteNoise
from stochgear.runs import regression  # noqa: F401 (imports every analysis, so that each is registered)

PACKAGE = Path(sg.__file__).parent
PARAMS = sg.GearParams()


def _compiled(node) -> bool:
    """Whether a function is compiled by numba (its arrays are its arguments, positionally)."""
    return any(word in ast.unparse(d) for d in node.decorator_list for word in ("njit", "numba", "kernel_part"))


def _public_functions():
    """(module path, qualified name, parameter count) of every public function and method in the package and
    the engine, the engine's compiled functions left out."""
    for path in sorted([*PACKAGE.rglob("*.py"), *(PACKAGE.parent / "solvers").rglob("*.py")]):
        tree = ast.parse(path.read_text())
        for node in tree.body:
            items = [(node.name, node)] if isinstance(node, ast.FunctionDef) and not _compiled(node) else []
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                items += [(f"{node.name}.{f.name}", f) for f in node.body if isinstance(f, ast.FunctionDef)]
            for name, fn in items:
                if name.split(".")[-1].startswith("_"):
                    continue
                a = fn.args
                n = (
                    len(a.posonlyargs)
                    + len(a.args)
                    + len(a.kwonlyargs)
                    + (a.vararg is not None)
                    + (a.kwarg is not None)
                )
                n -= bool(a.args) and a.args[0].arg in ("self", "cls")
                yield path.relative_to(PACKAGE.parent), name, n


def test_no_public_function_takes_more_than_twelve_parameters():
    wide = [f"{p}:{name} ({n})" for p, name, n in _public_functions() if n > 12]
    assert wide == []


def _function_lengths(path: Path):
    """(name, lines) of every function in ``path``, nested ones too, its docstring not counted."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.FunctionDef):
            body = node.body
            doc = isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant)
            doc_lines = body[0].end_lineno - body[0].lineno + 1 if doc else 0
            yield node.name, node.end_lineno - node.lineno + 1 - doc_lines


def test_no_function_exceeds_120_lines():
    paths = [*PACKAGE.rglob("*.py"), *(PACKAGE.parent / "solvers").glob("*.py")]
    long = [f"{p.name}:{name} ({n})" for p in paths for name, n in _function_lengths(p) if n > 120]
    assert long == []


def test_no_module_exceeds_800_lines():
    paths = [*PACKAGE.rglob("*.py"), *(PACKAGE.parent / "solvers").glob("*.py")]
    lines = {str(p.relative_to(PACKAGE.parent)): len(p.read_text().splitlines()) for p in paths}
    long = {p: n for p, n in lines.items() if n > 800}
    assert long == {}


def test_the_analyses_take_the_system_its_cases_and_one_run():
    for name, entry in registered().items():
        params = list(inspect.signature(entry.function).parameters)
        assert params[0] == "system", name
        if "run" in params:
            assert params[1] in ("values", "value") and params[2] == "run", name


def test_the_gear_is_a_model_and_its_parameters_stand_for_it():
    gear = as_model(PARAMS)
    assert isinstance(gear, ModelBase) and isinstance(gear, sg.Gear) and gear.params is PARAMS
    assert gear.contact_level == PARAMS.b and gear.default_parameter == "eps"
    assert duffing().contact_level is None and duffing().default_parameter is None
    with pytest.raises(ValueError, match="wrap|stochgear.Model"):
        as_model(duffing().system)
    with pytest.raises(ValueError, match="system must be"):
        as_model("helical")


def test_a_run_checks_each_value_once_where_it_enters():
    with pytest.raises(ValueError, match="realisations must be"):
        sg.Run(realisations=0)
    with pytest.raises(ValueError, match="seed must be"):
        sg.Run(seed=-1)
    with pytest.raises(ValueError, match="progress must be"):
        sg.Run(progress="yes")
    with pytest.raises(ValueError, match="run must be a stochgear.Run"):
        sg.simulate(PARAMS, 0.2, {"noise": None})
    with pytest.raises(ValueError, match="periods must be"):
        sg.Averaging(periods=1)
    assert sg.Run(seed=3).replace(realisations=4) == sg.Run(seed=3, realisations=4)


def test_a_noise_model_names_its_target():
    with pytest.raises(ValueError, match="needs target="):
        WhiteNoise(0.1)
    assert sg.noise.Deterministic().describe() == {"model": "Deterministic"}


def test_the_old_wide_spelling_runs_with_a_deprecation_warning_and_gives_the_same_bits():
    noise = ConstantSample(0.05, target="eps")
    new = sg.bifurcation(PARAMS, [0.3], sg.Run(noise=noise, realisations=3, seed=7), transient=20, record=8)
    with pytest.warns(DeprecationWarning, match=r"run=sg.Run\(noise=..., realisations=..., seed=...\)"):
        old = sg.bifurcation(PARAMS, eps=[0.3], noise=noise, realisations=3, seed=7, transient=20, record=8)
    np.testing.assert_array_equal(old.poincare.values, new.poincare.values)
    assert old.attrs["manifest"].split('"platform"')[0] == new.attrs["manifest"].split('"platform"')[0]
    with pytest.warns(DeprecationWarning, match=r"averaging=sg.Averaging\(transient=..., periods=...\)"):
        a = sg.lyapunov(PARAMS, [0.3], transient=20, periods=30, zero_one=False)
    b = sg.lyapunov(PARAMS, [0.3], averaging=sg.Averaging(transient=20, periods=30), zero_one=False)
    np.testing.assert_array_equal(a.lle.values, b.lle.values)
    with pytest.warns(DeprecationWarning, match="stochgear.Model or stochgear.Gear"):
        spur = sg.simulate(PARAMS, 0.3, model="spur", periods=2)
    assert spur.attrs["model"] == sg.Gear(PARAMS, "spur").name
