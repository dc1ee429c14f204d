"""The package layout: the old module paths import for one release with a DeprecationWarning and give the
same objects; no module is named like a function it exports; the package imports in milliseconds."""

import importlib
import pkgutil
import subprocess
import sys
import warnings

import pytest

import stochgear
from stochgear import _moved


@pytest.fixture(autouse=True)
def _package_as_it_was():
    """An old path imported here rebinds ``stochgear.<name>`` to its module: put back what was there, so that
    the tests after these see the functions."""
    before, modules = dict(vars(stochgear)), set(sys.modules)
    yield
    for name in set(vars(stochgear)) - set(before):
        delattr(stochgear, name)
    vars(stochgear).update(before)
    for name in set(sys.modules) - modules:
        if name in _moved.MOVED:
            del sys.modules[name]


@pytest.mark.parametrize("old", sorted(_moved.MOVED))
def test_an_old_module_path_imports_with_a_deprecation_warning_and_gives_the_moved_objects(old):
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=old.replace(".", r"\.") + " has moved to"):
        module = importlib.import_module(old)
    names = [n for m in _moved.MOVED[old] for n in vars(importlib.import_module(m)) if not n.startswith("_")]
    assert names
    for name in names[:20]:
        assert getattr(module, name) is getattr(importlib.import_module(_moved.new_place(old, name)), name)


def test_a_from_import_of_an_old_path_works():
    sys.modules.pop("stochgear.ensemble", None)
    with pytest.warns(DeprecationWarning):
        from stochgear.ensemble import Model, build_problem  # noqa: F401 (the old spelling)
    from stochgear.core.model import Model as new

    assert Model is new


def test_an_old_path_named_like_a_function_still_calls_that_function():
    for name in ("lyapunov", "basins", "switching"):
        sys.modules.pop(f"stochgear.{name}", None)
        with pytest.warns(DeprecationWarning):
            module = importlib.import_module(f"stochgear.{name}")
        function = getattr(module, name)
        assert callable(module) and function.__name__ == name
        assert getattr(stochgear, name) in (function, module)  # the package attribute still calls it


def test_no_module_is_named_like_a_function_it_exports():
    clashes = []
    for info in pkgutil.walk_packages(stochgear.__path__, "stochgear."):
        module = importlib.import_module(info.name)
        short = info.name.rpartition(".")[2]
        if callable(getattr(module, short, None)) and not isinstance(getattr(module, short), type(module)):
            clashes.append(info.name)
    assert clashes == []


def test_moved_names_of_the_noise_and_models_packages_warn_and_resolve():
    with pytest.warns(DeprecationWarning, match="stochgear.models.gear.checks"):
        warning = stochgear.noise.NegativeStiffnessWarning
    assert warning is stochgear.models.gear.checks.NegativeStiffnessWarning
    with pytest.warns(DeprecationWarning, match="stochgear.models.gear.kernels"):
        assert stochgear.models.P_EPS == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert stochgear.models.HELICAL is stochgear.HELICAL  # a name the package keeps


def test_import_stochgear_loads_no_analysis_and_no_numba():
    code = "import sys, stochgear; print(sorted(m for m in sys.modules if m.startswith(('numba', 'stochgear.'))))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    # the analyses' package holds only their one table and its lazy names
    assert out.strip() == "['stochgear._lazy', 'stochgear._moved', 'stochgear.analysis']"
