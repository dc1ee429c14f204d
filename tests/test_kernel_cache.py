"""The disk cache of compiled kernels, exercised as users meet it: in fresh processes.

Each run is a subprocess that integrates a small user system from a temporary module and prints its
result and this process's cache counters. A cold run compiles (a miss) and stores; a second process
loads (a hit) and must give the same bits; an edited drift, or an edited helper in another module,
must compile again and give the new result; reverting must find the first entry again.
"""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import solvers
from solvers import Samples, fingerprint, kernel_cache, solve

from conftest import BLOWUP, OSCILLATOR

RUN = textwrap.dedent("""
    import json, sys
    import numpy as np
    import solvers
    from solvers import kernel_cache
    from stochgear.core.execution import ProgressBar
    sys.path.insert(0, sys.argv[1])
    import user_system
    bar = ProgressBar(3, "decay run")
    sol = solvers.solve(user_system.SYSTEM, np.ones((1, 3)), np.array([[0.5, 1.0, 2.0]]), (), t_span=(0.0, 2.0),
                        method="rk4", dt=0.01, samples=[solvers.Samples(0.0, 0.5, 5)], progress=bar)
    bar.close()
    print(json.dumps({"hits": kernel_cache.STATS["hits"], "misses": kernel_cache.STATS["misses"],
                      "wait": kernel_cache.STATS["wait_seconds"], "final": sol.final_state[0].tolist(),
                      "bits": sol.samples[0].tobytes().hex()}))
""")

SYSTEM_MODULE = textwrap.dedent("""
    from numba import njit
    import solvers
    import user_helper

    @njit(inline="always")
    def time_terms(t, q):
        return (0.0,)

    @njit(inline="always")
    def drift(t, tt, q, P, X, D, j):
        D[0, j] = {factor} * user_helper.rate(P[0, j]) * X[0, j]

    SYSTEM = solvers.System(name="decay", state_names=("x",), param_names=("p",), constant_names=(),
                            drift=drift, time_terms=time_terms)
""")

HELPER_MODULE = textwrap.dedent("""
    from numba import njit

    @njit(inline="always")
    def rate(p):
        return -{power} * p
""")


def write_modules(folder, factor="1.0", power="1.0"):
    (folder / "user_system.py").write_text(SYSTEM_MODULE.format(factor=factor))
    (folder / "user_helper.py").write_text(HELPER_MODULE.format(power=power))


def run(folder, cache, check=True):
    env = dict(os.environ, STOCHGEAR_CACHE_DIR=str(cache), NUMBA_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-c", RUN, str(folder)], env=env, capture_output=True, text=True, check=False, timeout=600
    )
    if check:
        assert out.returncode == 0, out.stderr
    return out


def result(out):
    return json.loads(out.stdout.strip().splitlines()[-1])


def exact(rate):
    return np.exp(rate * np.array([0.5, 1.0, 2.0]) * 2.0)


@pytest.fixture
def user_folder(tmp_path):
    folder = tmp_path / "user"
    folder.mkdir()
    write_modules(folder)
    return folder


@pytest.mark.slow  # compiles new kernels on purpose, every run
def test_a_second_process_loads_the_kernel_and_gives_the_same_bits(user_folder, tmp_path):
    cache = tmp_path / "cache"
    cold = run(user_folder, cache)
    first = result(cold)
    # the kernel, and the non-inlined random-number functions it calls: compiled and stored
    assert first["misses"] >= 1 and first["hits"] == 0
    # the notice, in the progress bar, before the wait
    assert "decay run: compiling the fixed-step rk4 kernel for 'decay'" in cold.stderr
    np.testing.assert_allclose(first["final"], exact(-1.0), rtol=1e-8)
    warm = run(user_folder, cache)
    second = result(warm)
    assert second["hits"] == 1 and second["misses"] == 0  # the kernel, its callees linked in
    assert second["bits"] == first["bits"]
    assert "compiling" not in warm.stderr
    stored = kernel_cache.entries(cache)
    assert sum(e.hits for e in stored) == 1 and len(stored) >= 2
    # each entry says what it is (for `stochgear cache info`)
    assert "fixed-step rk4 kernel for 'decay'" in {e.description for e in stored}


@pytest.mark.slow  # compiles new kernels on purpose, every run
def test_an_edited_drift_or_helper_compiles_again_and_reverting_finds_the_old_entry(user_folder, tmp_path):
    cache = tmp_path / "cache"
    original = result(run(user_folder, cache))
    stored = len(kernel_cache.entries(cache))
    write_modules(user_folder, factor="3.0")  # the drift itself: a new kernel, the rest loaded
    edited = result(run(user_folder, cache))
    assert edited["misses"] == 1 and edited["hits"] >= 1
    np.testing.assert_allclose(edited["final"], exact(-3.0), rtol=1e-5)
    write_modules(user_folder, power="2.0")  # a helper in another module, the drift unchanged
    helper = result(run(user_folder, cache))
    assert helper["misses"] == 1
    np.testing.assert_allclose(helper["final"], exact(-2.0), rtol=1e-5)
    write_modules(user_folder)  # back to the first version
    back = result(run(user_folder, cache))
    assert back["hits"] == 1 and back["misses"] == 0 and back["bits"] == original["bits"]
    assert len(kernel_cache.entries(cache)) == stored + 2


@pytest.mark.slow
@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere: a read-only folder cannot be made")
def test_an_unwritable_cache_directory_warns_and_still_computes(user_folder, tmp_path):
    cache = tmp_path / "locked"
    cache.mkdir()
    cache.chmod(0o500)
    out = run(user_folder, cache / "kernels")
    assert "KernelCacheWarning" in out.stderr and "cannot be written" in out.stderr
    np.testing.assert_allclose(result(out)["final"], exact(-1.0), rtol=1e-8)


@pytest.mark.slow  # compiles new kernels on purpose, every run
def test_a_cache_path_that_is_a_file_warns_and_still_computes(user_folder, tmp_path):
    # (what an unwritable folder does for a user who is not root: the folder cannot be made or written)
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    out = run(user_folder, blocker / "kernels")
    assert "KernelCacheWarning" in out.stderr and "cannot be written" in out.stderr
    got = result(out)
    assert got["hits"] == got["misses"] == 0  # compiled without the cache
    np.testing.assert_allclose(got["final"], exact(-1.0), rtol=1e-8)


@pytest.mark.slow  # compiles new kernels on purpose, every run
def test_two_processes_needing_one_kernel_at_once_compile_it_once(user_folder, tmp_path):
    cache = tmp_path / "cache"
    env = dict(os.environ, STOCHGEAR_CACHE_DIR=str(cache), NUMBA_NUM_THREADS="1")
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", RUN, str(user_folder)],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=600) for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1] for o in outs]
    got = sorted((json.loads(o[0].strip().splitlines()[-1]) for o in outs), key=lambda r: r["misses"])
    assert len({r["bits"] for r in got}) == 1
    # one compiled and stored; the other waited on the entry's lock (the compile takes seconds) and loaded it
    assert got[1]["misses"] >= 1 and got[0]["misses"] == 0 and got[0]["hits"] >= 1, got
    assert got[0]["wait"] > 1.0, got
    # the entry they left is valid: a third process loads it
    third = result(run(user_folder, cache))
    assert third["misses"] == 0 and third["hits"] >= 1 and third["bits"] == got[0]["bits"]


def test_the_size_cap_removes_the_entries_used_longest_ago(tmp_path):
    for age, name in enumerate(["new", "middle", "old"]):
        for suffix, size in ((".nbi", 100), (".1.nbc", 1000), (".hits", 2)):
            path = tmp_path / f"k-{name}{suffix}"
            path.write_bytes(b"x" * size)
            os.utime(path, (1e9 - age * 100, 1e9 - age * 100))
    found = kernel_cache.entries(tmp_path)
    assert [e.name for e in found] == ["k-new", "k-middle", "k-old"] and found[0].hits == 2
    removed = kernel_cache.prune(tmp_path, 1500)  # 1102 bytes each
    assert [e.name for e in removed] == ["k-old", "k-middle"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k-new.1.nbc", "k-new.hits", "k-new.nbi"]
    assert kernel_cache.clear(tmp_path) == 1 and not list(tmp_path.iterdir())


def test_a_bad_size_cap_is_refused_by_name(monkeypatch):
    monkeypatch.setenv("STOCHGEAR_CACHE_MAX_MB", "-3")
    with pytest.raises(ValueError, match="STOCHGEAR_CACHE_MAX_MB must be a number of megabytes > 0; got '-3'"):
        kernel_cache.max_bytes()


def test_fingerprints_follow_code_constants_and_closures_and_refuse_what_they_cannot_describe():
    from numba import njit

    def make(c, helper):
        @njit
        def f(x):
            return helper(x) + c

        return f

    @njit
    def one(x):
        return x + 1.0

    @njit
    def two(x):
        return x + 2.0

    base = fingerprint.fingerprint(make(1.0, one))
    assert base == fingerprint.fingerprint(make(1.0, one))  # the same composition, built again
    assert base != fingerprint.fingerprint(make(2.0, one))  # a closure constant
    assert base != fingerprint.fingerprint(make(1.0, two))  # a function it calls
    assert fingerprint.fingerprint(make(object(), one)) is None  # never guess
    arr = np.arange(3.0)
    assert fingerprint.fingerprint(arr) != fingerprint.fingerprint(arr + 1) != fingerprint.fingerprint(arr[:2])


@pytest.mark.slow  # compiles new kernels on purpose, every run
def test_the_second_kernel_of_a_process_is_built_like_the_first(monkeypatch):
    # numba's ParallelOptions empties a dict it is given: the second kernel (or signature) compiled in a process
    # then got the full parallel pipeline, which turns the kernel's array allocations into parallel loops
    monkeypatch.setenv("STOCHGEAR_CACHE_DIR", "off")  # compile here, so that numba's own diagnostics exist
    solvers.kernels._fixed_step_kernel.cache_clear()
    try:
        kernels = []
        for system, x0, p in (
            (OSCILLATOR, np.array([[1.0], [0.0], [1.0]]), [[1.0]]),
            (BLOWUP, np.ones((1, 1)), [[0.1]]),
        ):
            solve(
                system, x0, np.array(p), (), t_span=(0.0, 1.0), method="rk4", dt=0.01, record=[*[Samples(0.0, 0.5, 3)]]
            )
            # the arguments solve gives (the lru cache keys on them)
            kernel = solvers.kernels._fixed_step_kernel(system, solvers.RK4, "rk", False, 0, (), False, False)
            kernels.append(kernel.dispatcher)
        parfors = [
            len(d.overloads[sig].metadata["parfor_diagnostics"].initial_parfors)
            for d in kernels
            for sig in d.signatures
        ]
        assert len(parfors) == 2 and parfors == [0, 0]
        options = [d.targetoptions["parallel"] for d in kernels]
        assert options[0] is options[1] is solvers.kernels.NO_PARFORS and not _any_transformation_on(options[0])
    finally:
        solvers.kernels._fixed_step_kernel.cache_clear()  # later tests get their disk-cached kernels again


def _any_transformation_on(options):
    return any(
        getattr(options, name)
        for name in ("comprehension", "prange", "setitem", "reduction", "numpy", "stencil", "fusion", "inplace_binop")
    )


def test_a_progress_bar_says_why_it_waits_until_it_first_moves():
    from stochgear.core.execution import ProgressBar

    on_cluster = ProgressBar.open(True, 10, "basins", client=object())
    assert on_cluster.bar.desc == f"basins: {ProgressBar.CLUSTER_NOTICE}"
    on_cluster.update(2)  # the first chunk is in: the notice has done its work
    assert on_cluster.bar.desc == "basins" and on_cluster.bar.n == 2
    on_cluster.close()
    here = ProgressBar.open(True, 10, "simulate")
    assert here.bar.desc == "simulate"
    here.compiling("compiling the fixed-step rk4 kernel (about 20 s here before)")
    assert here.bar.desc == "simulate: compiling the fixed-step rk4 kernel (about 20 s here before)"
    here(5)
    assert here.bar.desc == "simulate" and here.bar.n == 5
    here.close()
    assert ProgressBar.open(False, 10, "off") is None


MONODROMY = """
import json, sys
import numpy as np
from stochgear.analysis.orbits import period_map
from stochgear.models.examples import double_well

pm = period_map(double_well(), parameter="force")
x = np.array([1.0, 0.0])
if sys.argv[1] == "values":
    print(json.dumps(pm(x, 0.0, derivatives=False).x_end.tolist()))
else:
    print(json.dumps(np.diag(pm(x, 0.0).monodromy).tolist()))
"""


@pytest.mark.slow  # compiles two kernels on purpose, in separate processes
def test_two_variants_of_one_kernel_stored_by_different_processes_keep_their_own_code(tmp_path):
    """The adaptive kernel without and with variational columns, compiled in two processes, then both loaded
    in a third: the monodromy at the well (1, 0) of the double well over 0.25 is diag(e^-0.5, e^-0.25)."""
    env = dict(os.environ, STOCHGEAR_CACHE_DIR=str(tmp_path / "cache"), NUMBA_NUM_THREADS="1")

    def call(what):  # numpydoc ignore=GL08
        out = subprocess.run(
            [sys.executable, "-c", MONODROMY, what], env=env, capture_output=True, text=True, timeout=600, check=False
        )
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout.strip().splitlines()[-1])

    call("values")  # stores the kernel without variational columns
    for _ in range(2):  # compiles and stores the one with them; then loads both
        np.testing.assert_allclose(call("monodromy"), np.exp([-0.5, -0.25]), rtol=1e-8)


def test_the_bytecode_of_imported_modules_is_written_once_and_read_with_writing_off(tmp_path):
    """byte_compile_imported writes the cached bytecode an import would, which a process with
    PYTHONDONTWRITEBYTECODE set reads: the source changed to a same-size, same-time text is not compiled again
    (the bytecode's value is the one imported); a second call finds nothing to write."""
    import importlib
    import os
    import subprocess
    import sys

    from stochgear.runs.warmup import byte_compile_imported

    source = tmp_path / "stale_probe.py"
    source.write_text("VALUE = 1\n")
    sys.path.insert(0, str(tmp_path))
    before, sys.dont_write_bytecode = sys.dont_write_bytecode, True
    try:
        module = importlib.import_module("stale_probe")
    finally:
        sys.dont_write_bytecode = before
        sys.path.remove(str(tmp_path))
        sys.modules.pop("stale_probe", None)
    cached = importlib.util.cache_from_source(str(source))
    assert not os.path.exists(cached)
    assert byte_compile_imported([module]) == 1 and os.path.exists(cached)
    assert byte_compile_imported([module]) == 0
    stamp = os.stat(source)
    source.write_text("VALUE = 2\n")
    os.utime(source, ns=(stamp.st_atime_ns, stamp.st_mtime_ns))
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "PYTHONPATH": str(tmp_path)}
    code = "import stale_probe; print(stale_probe.VALUE)"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "1"


def test_the_set_ups_imports_pass_over_a_module_whose_optional_dependency_is_missing(monkeypatch):
    """``make setup`` installs no pytest, and the bytecode step must not fail on the pytest plugin."""
    import importlib

    from stochgear.runs import warmup

    real, skipped = importlib.import_module, []

    def without_pytest(name, package=None):
        if name == "stochgear.runs.pytest_plugin":
            skipped.append(name)
            raise ModuleNotFoundError("No module named 'pytest'", name="pytest")
        return real(name, package)

    monkeypatch.setattr(warmup.importlib, "import_module", without_pytest)
    assert warmup.import_everything() > 0 and skipped == ["stochgear.runs.pytest_plugin"]
