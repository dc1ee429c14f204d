"""Results stored by an earlier release rerun bitwise: one small NetCDF file of each analysis that stamps a
manifest, written by stochgear 0.1 (``tests/data/make_stored_results.py``, the flat layout and the wide
signatures), for the gear and for ``stochgear.examples:DUFFING``."""

import json
from pathlib import Path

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
def test_a_result_stored_by_0_1_reruns_bitwise(path):
    with xr.open_dataset(path) as stored:
        assert json.loads(stored.attrs["manifest"])["versions"]["stochgear"] == "0.1.0"
        again = sg.rerun(stored)
    assert again.bitwise and again.ok
