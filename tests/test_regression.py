"""Seeded runs for regression suites: the digest, re-running from the manifest, the dynamics-aware compare,
the pytest fixture and ``stochgear rerun`` (the kernels of the fast diagram checks)."""

import json

import numpy as np
import pytest
import xarray as xr

import stochgear as sg
from solvers import kernel_cache
from stochgear.cli import main
from stochgear.core.manifest import digest, manifest_digest
from stochgear.models.examples import duffing
from stochgear.runs.regression import Rules, call_from_manifest, compare, rerun

PARAMS = sg.GearParams()
PERIODIC, CHAOTIC = 0.3, 0.62  # the paper's gear: period 1 below the jump, chaotic at 0.62
RUN = dict(transient=300, record=100, lyapunov=True)
KERNELS = kernel_cache.cache_directory()  # before pytester gives a test a HOME of its own


@pytest.fixture(scope="module")
def diagram():
    return sg.bifurcation(PARAMS, [PERIODIC, CHAOTIC], **RUN)


def _with_manifest(ds, change, sealed=True):
    """A copy of ``ds`` whose manifest ``change(record)`` edited; ``sealed``: with the manifest's own digest
    computed again (a manifest written that way), else as a hand edit leaves it."""
    out = ds.copy()
    record = json.loads(ds.attrs["manifest"])
    change(record)
    if sealed and isinstance(record, dict):
        record["manifest_digest"] = manifest_digest(record)
    out.attrs["manifest"] = json.dumps(record)
    return out


def test_the_digest_is_of_the_arrays_and_survives_a_netcdf_round_trip(diagram, tmp_path):
    record = json.loads(diagram.attrs["manifest"])
    assert record["digest"] == digest(diagram)
    assert {"system", "machine"} <= set(record["platform"]) and "llvmlite" in record["versions"]
    diagram.to_netcdf(tmp_path / "d.nc")
    with xr.open_dataset(tmp_path / "d.nc") as back:
        assert digest(back) == record["digest"]
    changed = diagram.copy(deep=True)
    changed["poincare"][0, 0, 0] += 1e-15
    assert digest(changed) != record["digest"]


def test_a_stored_result_reruns_bitwise(diagram, tmp_path):
    diagram.to_netcdf(tmp_path / "d.nc")
    again = sg.rerun(tmp_path / "d.nc")
    assert again.bitwise and again.ok
    assert digest(again.result) == digest(diagram)


def test_a_user_systems_result_reruns_from_its_module():
    model = duffing()
    ds = sg.bifurcation(
        model, [0.24, 0.3], parameter="gamma", transient=20, record=16, lyapunov=True
    )  # the kernel test_duffing compiles
    assert json.loads(ds.attrs["manifest"])["inputs"]["system_path"] == "stochgear.models.examples:DUFFING"
    assert rerun(ds).bitwise


def test_a_chaotic_eps_passes_the_statistical_compare_and_fails_the_pathwise_one(diagram):
    x0 = np.tile(sg.HELICAL.equilibrium(PARAMS), (2, 1))
    x0[:, 8] += 1e-12
    nudged = sg.bifurcation(sg.Gear(PARAMS, x0=x0), [PERIODIC, CHAOTIC], **RUN)
    auto = compare(diagram, nudged)
    assert auto.regimes == {PERIODIC: "periodic", CHAOTIC: "statistical"}
    assert auto.ok, str(auto)
    pathwise = compare(diagram, nudged, rules=Rules(mode="pathwise"))
    assert pathwise.cases_differing() == [CHAOTIC]  # the periodic response forgets the nudge
    assert "case 0.62: poincare: pathwise" in str(pathwise)
    # the 0.1 keywords: the same comparison, with a warning that spells the new call
    with pytest.warns(DeprecationWarning, match=r"compare\(mode=\) is deprecated .*rules=Rules\(mode='pathwise'\)"):
        old = compare(diagram, nudged, mode="pathwise")
    assert old == pathwise
    with pytest.raises(TypeError, match=r"unexpected keyword arguments \['tolerance'\]"):
        compare(diagram, nudged, tolerance=1e-6)


def test_a_real_change_fails_both_and_is_reported_at_the_eps_where_it_differs(diagram):
    changed = sg.bifurcation(sg.GearParams(FT=0.0102), [PERIODIC, CHAOTIC], **RUN)
    for mode in ("auto", "pathwise"):
        found = compare(diagram, changed, rules=Rules(mode=mode))
        assert not found.ok and PERIODIC in found.cases_differing(), (mode, str(found))
    with pytest.raises(AssertionError, match=r"case 0.3: final_state: pathwise: largest difference"):
        compare(diagram, changed).raise_if_different()
    # a changed parameter in the manifest: the rerun differs from the stored arrays
    edited = _with_manifest(diagram, lambda r: r["inputs"]["params"].update(FT=0.0102))
    again = rerun(edited)
    assert not again.bitwise and not again.ok and PERIODIC in again.comparison.cases_differing()


def test_an_edited_manifest_is_refused_before_any_work(diagram):
    # a hand edit of an input (or a version): refused, not rerun and blamed on reproducibility
    for change in (
        lambda r: r["inputs"]["params"].update(FT=0.0102),
        lambda r: r["inputs"].update(transient=10**12),
        lambda r: r["versions"].update(stochgear="0.0.1"),
    ):
        with pytest.raises(ValueError, match="does not match its own digest: its inputs"):
            rerun(_with_manifest(diagram, change, sealed=False))
    with pytest.raises(ValueError, match="versions.stochgear 'banana', which is not a version"):
        rerun(_with_manifest(diagram, lambda r: r["versions"].update(stochgear="banana")))
    with pytest.raises(ValueError, match="the result's manifest is not a manifest: a JSON list"):
        rerun(_with_manifest(diagram, lambda r: r.clear() or None, sealed=False).assign_attrs(manifest="[1, 2, 3]"))
    with pytest.raises(ValueError, match="the result's manifest has no 'inputs' object"):
        rerun(_with_manifest(diagram, lambda r: r.pop("inputs")))
    with pytest.raises(ValueError, match="the manifest has no 'inputs' object"):
        call_from_manifest({"analysis": "bifurcation"})
    with pytest.raises(ValueError, match="the manifest's inputs cannot be replayed"):
        call_from_manifest({**json.loads(diagram.attrs["manifest"]), "inputs": {"model": "helical-6dof"}})


def test_hostile_manifests_are_refused_with_what_is_wrong(diagram, tmp_path):
    with pytest.raises(ValueError, match=r"made by stochgear 99.0, newer than this one"):
        rerun(_with_manifest(diagram, lambda r: r["versions"].update(stochgear="99.0")))
    with pytest.raises(ValueError, match="do not match the digest in its manifest"):
        rerun(_with_manifest(diagram, lambda r: r.update(digest="0" * 64)))
    model = duffing()
    ds = sg.bifurcation(model, [0.24], parameter="gamma", transient=20, record=16, lyapunov=True)
    with pytest.raises(ValueError, match="system module 'no_such_lab_module' cannot be imported"):
        rerun(_with_manifest(ds, lambda r: r["inputs"].update(system_path="no_such_lab_module:SYSTEM")))
    with pytest.raises(ValueError, match="has no manifest"):
        rerun(xr.Dataset({"x": ("t", [1.0])}))
    with pytest.raises(ValueError, match="does not exist"):
        rerun(tmp_path / "missing.nc")
    for bad, match in (
        (dict(mode="roughly"), "mode must be one of"),
        (dict(rtol=-1.0), "rtol must be a finite number >= 0"),
        (dict(z=float("inf")), "z must be a finite number >= 0"),
        (dict(alpha=1.0), r"alpha must be in \(0, 1\)"),
        (dict(atol=True), "atol must be a finite number >= 0"),
    ):
        with pytest.raises(ValueError, match=match):
            Rules(**bad)
    with pytest.raises(ValueError, match="rules must be a stochgear.runs.regression.Rules; got dict"):
        compare(diagram, diagram, rules={"mode": "bitwise"})


def test_the_rerun_command_exits_0_on_a_match_1_on_a_difference_2_on_bad_input(diagram, tmp_path, capsys):
    diagram.to_netcdf(tmp_path / "same.nc")
    assert main(["rerun", str(tmp_path / "same.nc")]) == 0
    assert "bitwise identical" in capsys.readouterr().out
    _with_manifest(diagram, lambda r: r["inputs"]["params"].update(FT=0.0102)).to_netcdf(tmp_path / "edited.nc")
    assert main(["rerun", str(tmp_path / "edited.nc"), "--save", str(tmp_path / "new.nc")]) == 1
    out = capsys.readouterr().out
    assert "case 0.3" in out and (tmp_path / "new.nc").exists()
    _with_manifest(diagram, lambda r: r.update(digest="0" * 64)).to_netcdf(tmp_path / "tampered.nc")
    assert main(["rerun", str(tmp_path / "tampered.nc")]) == 2
    assert "do not match the digest" in capsys.readouterr().err
    assert main(["rerun", str(tmp_path / "nothing.nc")]) == 2
    assert main(["rerun", str(tmp_path / "same.nc"), "--mode", "roughly"]) == 2


PINNED = """
import stochgear as sg


def test_pinned_diagram(stochgear_regression):
    ds = sg.bifurcation(sg.GearParams(FT={ft}), [0.3, 0.62], transient=300, record=100, lyapunov=True)
    stochgear_regression.check(ds)
"""


@pytest.mark.slow  # four fresh pytest processes (about 25 s)
def test_the_fixture_writes_a_reference_then_compares_and_regenerates_on_request(pytester, monkeypatch):
    # pytester's runs have a HOME of their own: point them at this session's kernel cache
    monkeypatch.setenv("STOCHGEAR_CACHE_DIR", str(KERNELS) if KERNELS is not None else "off")
    pytester.makepyfile(test_pinned=PINNED.format(ft=0.01))
    first = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    first.assert_outcomes(failed=1)
    first.stdout.fnmatch_lines(["*File not found in data directory, created*"])
    reference = pytester.path / "test_pinned" / "test_pinned_diagram.nc"
    assert reference.exists()
    pytester.runpytest_subprocess("-p", "no:cacheprovider").assert_outcomes(passed=1)
    pytester.makepyfile(test_pinned=PINNED.format(ft=0.0102))
    changed = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    changed.assert_outcomes(failed=1)
    changed.stdout.fnmatch_lines(["*case 0.3: final_state: pathwise*"])
    regen = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--force-regen")
    regen.assert_outcomes(failed=1)  # pytest-regressions reports the rewritten file
    regen.stdout.fnmatch_lines(["*--force-regen set, regenerating file*"])
    with xr.open_dataset(reference) as ds:  # the reference is now this run's
        assert json.loads(ds.attrs["manifest"])["inputs"]["params"]["FT"] == 0.0102
        assert rerun(ds).bitwise
