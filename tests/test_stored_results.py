"""Results stored by an earlier release rerun bitwise: one small NetCDF file of each analysis that stamps a
manifest, written by stochgear 0.1 (``tests/data/make_stored_results.py``, the flat layout and the wide
signatures), for the gear and for ``stochgear.examples:DUFFING``."""

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import stochgear as sg
from stochgear.core.registry import registered
from stochgear.runs import regression  # noqa: F401 (imports every analysis, so that each is registered)

STORED = sorted((Path(__file__).parent / "data" / "stored").glob("*.nc"))
# the files whose kernels no fast test compiles (a Duffing composition of its own each): in the slow set
OWN_KERNELS = {"duffing_simulate", "duffing_first_passage", "duffing_stationary_statistics"}


# the analyses 0.1 did not have: their reruns are checked where they are tested (tests/test_small_noise.py,
# tests/test_engineering.py)
SINCE_0_2 = {"linear_response", "linear_response_along", "escape", "crossing_rate", "fatigue", "run_up"}


def test_every_analysis_that_stamps_a_manifest_has_a_stored_result():
    analyses = {json.loads(xr.open_dataset(p).attrs["manifest"])["analysis"] for p in STORED}
    assert analyses == set(registered()) - {"switching"} - SINCE_0_2  # switching's 0.1 manifests held no attractors


@pytest.mark.parametrize(
    "path",
    [pytest.param(p, marks=pytest.mark.slow) if p.stem in OWN_KERNELS else p for p in STORED],
    ids=lambda p: p.stem,
)
def test_a_result_stored_by_0_1_reruns_bitwise_or_to_its_last_bits_on_another_cpu(path):
    with xr.open_dataset(path) as stored:
        assert json.loads(stored.attrs["manifest"])["versions"]["stochgear"] == "0.1.0"
        again = sg.rerun(stored)
        assert again.ok and (again.bitwise or last_bits_apart(stored, again.result))


def last_bits_apart(stored: xr.Dataset, new: xr.Dataset) -> bool:
    """Whether two results differ only in the last bits of their floating-point arrays (within 1e-14 relative,
    1e-16 absolute), every other array equal: numpy sums in an order that follows the CPU's vector width, so
    the statistics it derives from the engine's streamed sums (a batch-means interval) can differ by an ulp
    on a machine unlike the one that stored them. Prints what differs."""
    for name in stored.data_vars:
        a, b = stored[name].values, new[name].values
        if a.dtype.kind == "f" and a.shape == b.shape:
            if not np.allclose(a, b, rtol=1e-14, atol=1e-16, equal_nan=True):
                print(name, "differs beyond the last bits")
                return False
        elif not np.array_equal(a, b):
            print(name, "differs")
            return False
    return True


def _since_0_2() -> dict:
    """A small result of each analysis 0.1 did not have, on the models the other tests use, by analysis name."""
    import numpy as np

    from stochgear.analysis.basin import basins
    from stochgear.analysis.small_noise import linear_response, linear_response_along
    from stochgear.analysis.transitions import switching
    from stochgear.models.examples import double_well
    from stochgear.noise.readings import Coloured, PerCycle, WhiteNoise
    from tests.conftest import LINEAR
    from tests.linear_systems import oscillator

    ou = sg.Model(LINEAR, params=(-0.5, 0.5), constants=(), period=2.0 * np.pi, x0=(0.3,))
    grid = basins(double_well(), x=("x", np.linspace(-2, 2, 3)), y=("y", np.linspace(-1, 1, 3)))
    white = sg.Run(noise=WhiteNoise(0.1, target="force"), steps_per_period=8)
    coloured = sg.Run(noise=Coloured(0.5, 2.0, target="F"), realisations=8, seed=1, steps_per_period=64)
    return {
        "linear_response": lambda: linear_response(ou, 0.5, sg.Run(noise=PerCycle(0.2, target="c")), parameter="c"),
        "linear_response_along": lambda: linear_response_along(
            ou, [0.4, 0.5], sg.Run(noise=PerCycle(0.2, target="c")), parameter="c", points=16
        ),
        "escape": lambda: sg.escape(double_well(), run=white, start=[-1.0, 0.0], target=[0.0, 0.0], periods=24),
        "crossing_rate": lambda: sg.crossing_rate(
            oscillator(0.25), None, coloured, levels=[0.0], velocity="v", averaging=sg.Averaging(periods=20)
        ),
        "fatigue": lambda: sg.fatigue(sg.GearParams(), [0.2], averaging=sg.Averaging(transient=50, periods=100)),
        "run_up": lambda: sg.run_up(
            sg.Gear(sg.GearParams(), "helical-phase"), [0.2], profiles=[sg.Profile.ramp(0.30, 0.55, rate=1e-3)]
        ),
        "switching": lambda: switching(
            double_well(interval=0.01),
            run=sg.Run(realisations=8, seed=11, method="em", steps_per_period=2),
            attractors=grid,
            start=1,
            noises=[WhiteNoise(0.5, target="force")],
            periods=100,
        ),
    }


@pytest.mark.slow  # every analysis' kernels
def test_a_result_of_every_registered_analysis_reruns_in_a_fresh_process(tmp_path):
    # the fresh process has imported nothing but stochgear: an analysis missing from the analyses' one table is
    # not registered there, and its result does not rerun
    import shutil
    import subprocess
    import sys

    paths = [shutil.copy(p, tmp_path / p.name) for p in STORED]  # the reruns are written beside them
    for name, make in _since_0_2().items():
        make().to_netcdf(tmp_path / f"{name}.nc")
        paths.append(str(tmp_path / f"{name}.nc"))
    script = (
        "import json, sys\nimport xarray as xr\nimport stochgear as sg\n"
        "from stochgear.core.registry import registered\n"
        "out = {'registered': sorted(registered()), 'reruns': {}}\n"
        "for path in sys.argv[1:]:\n"
        "    with xr.open_dataset(path) as ds:\n"
        "        name = json.loads(ds.attrs['manifest'])['analysis']\n"
        "        again = sg.rerun(ds)\n"
        "        again.result.to_netcdf(path + '.again.nc')\n"
        "    out['reruns'].setdefault(name, []).append([path, bool(again.ok), bool(again.bitwise)])\n"
        "print(json.dumps(out))\n"
    )
    done = subprocess.run([sys.executable, "-c", script, *paths], capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr[-3000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert set(out["reruns"]) == set(out["registered"]), "an analysis without a stored result to rerun"
    for runs in out["reruns"].values():
        for path, ok, bitwise in runs:
            with xr.open_dataset(path) as stored, xr.open_dataset(path + ".again.nc") as again:
                assert ok and (bitwise or last_bits_apart(stored, again)), path
