"""The gear's coexisting attractors against the folds and orbits its continuation locates.

The continuation (shooting with dopri5, independent of the fixed-step runs and of the identification)
locates the period-1 branch's folds; the basin fractions of random starts must show one attractor
outside the band and two inside it, and the attractors must be the continuation's stable orbits.
"""

import numpy as np
import pytest

import stochgear as sg
from stochgear.analysis.basin import Settle, basin_fractions, basins
from stochgear.analysis.transitions import switching
from stochgear.noise.readings import ConstantSample
from stochgear.paper.coexistence import contact_names, continued_orbits_at, match_continued

SETTLE = Settle(transient=1000, record=32)
BOX = {"x9": (-1.0, 3.0), "x10": (-1.5, 1.5)}


@pytest.fixture(scope="module")
def folds():
    cont = sg.continuation(sg.GearParams(), (0.2, 0.5), max_period=1)
    kinds, where = cont.bifurcation_kind.values, cont.bifurcation_eps.values
    return cont, sorted(float(e) for k, e in zip(kinds, where) if k == "fold")


@pytest.fixture(scope="module")
def band_basins():
    """The (x9, x10) basins at eps = 0.35, a coarse grid."""
    return basins(
        sg.GearParams(), 0.35, x=("x9", np.linspace(-1, 3, 12)), y=("x10", np.linspace(-1.5, 1.5, 12)), settle=SETTLE
    )


def test_a_continuation_reruns_bitwise_from_its_manifest(folds):
    again = sg.rerun(folds[0])
    assert again.bitwise and again.ok


def test_the_fractions_show_one_attractor_outside_the_folds_and_two_inside(folds):
    cont, (low, high) = folds
    eps = np.array([0.26, 0.28, 0.41, 0.43])
    assert eps[0] < low < eps[1] and eps[2] < high < eps[3]  # the grid brackets each fold
    fr = basin_fractions(sg.GearParams(), eps, starts=BOX, samples=128, run=sg.Run(seed=2), settle=SETTLE)
    present = np.isfinite(fr.fraction.values)
    assert present.sum(axis=1).tolist() == [1, 2, 2, 1]
    assert np.allclose(np.nansum(fr.fraction.values, axis=1), 1.0)
    outside = [
        fr.isel(eps=0, attractor=np.flatnonzero(present[0])),
        fr.isel(eps=3, attractor=np.flatnonzero(present[3])),
    ]
    assert outside[0].fraction.values.tolist() == [1.0] and outside[1].fraction.values.tolist() == [1.0]
    names = [contact_names(sg.GearParams(), e, one)[0] for e, one in zip((0.26, 0.43), outside)]
    assert names[0].startswith("non-impacting") and names[1].startswith("impacting")
    # inside the band: at 0.28 both attractors are orbits the continuation finds stable there; at 0.41,
    # past the Neimark-Sacker point of the impacting orbit, one is and the other is the torus around it
    stable = {
        c: sorted(m for m, p in zip(match_continued(fr.isel(eps=c), cont, eps[c]), present[c]) if p) for c in (1, 2)
    }
    assert stable[1] == ["stable period-1 of the continuation"] * 2
    assert stable[2] == ["-", "stable period-1 of the continuation"]
    assert [s for _, s in continued_orbits_at(cont, eps[2])].count(True) == 1
    assert len(continued_orbits_at(cont, 0.35)) == 3  # the branch passes 0.35 three times: two stable, one saddle


def test_the_basins_at_eps_035_hold_a_rattling_and_a_quiet_orbit(band_basins, folds):
    names = contact_names(sg.GearParams(), 0.35, band_basins)
    assert sorted(names) == ["impacting period-1", "non-impacting period-1"]
    assert match_continued(band_basins, folds[0], 0.35) == ["stable period-1 of the continuation"] * 2
    assert 0.2 < float(band_basins.fraction.min()) and float(band_basins.fraction.sum()) == 1.0


def test_a_constant_sample_leaves_the_quiet_orbit_where_its_draw_carries_eps_past_the_fold(band_basins, folds):
    _, (low, high) = folds
    quiet = contact_names(sg.GearParams(), 0.35, band_basins).index("non-impacting period-1")
    sw = switching(
        sg.GearParams(),
        0.35,
        attractors=band_basins,
        start=quiet,
        noises=ConstantSample(0.06, target="eps"),
        periods=400,
        coordinates=("x9", "x10"),
        run=sg.Run(realisations=48, seed=5),
    )
    eps = 0.35 + sw.draw.values[0]
    ended = sw.final_attractor.values[0]
    assert np.all(ended[eps > high] != quiet)  # the quiet orbit does not exist there
    assert np.all(ended[eps < low] == quiet)  # the only attractor there
    assert np.any(eps > high) and np.any(eps < low)
    assert float(sw.switched[0]) == np.mean(ended != quiet)  # no switch back and forth in time


@pytest.mark.slow  # the quick study through the command line: the per-cycle reading's kernel without a tangent
def test_coexistence_subcommand_writes_the_study(tmp_path, capsys):
    from stochgear.cli import EXIT_OK, main

    assert main(["coexistence", "--quick", "--out", str(tmp_path), "--no-progress"]) == EXIT_OK
    out = capsys.readouterr().out
    assert "## Coexisting attractors" in out and "nearest located point: fold" in out
    for name in ("coexistence.md", "coexistence_basins.png", "coexistence_fractions.png", "coexistence_residence.png"):
        assert (tmp_path / name).exists(), name
    assert main(["coexistence", "--quick", "--grid", "1", "--out", str(tmp_path), "--no-progress"]) == 2


def test_the_basin_panels_name_each_attractor_by_identity_with_its_contact_as_a_qualifier():
    from stochgear.paper.coexistence import identity_names

    p = sg.GearParams()  # b = 1: a lowest x9 of 0.9999 grazes the backlash
    near_the_fold = identity_names(p, [0.9999, 0.42])  # the quiet orbit grazes at eps = 0.4
    in_the_band = identity_names(p, [0.31, 1.05])  # the attractors in the other order
    assert near_the_fold == ["quiet orbit, grazing", "rattling orbit, impacting"]
    assert in_the_band == ["rattling orbit, impacting", "quiet orbit, no impacts"]
    assert identity_names(p, [np.nan, -1.2, 0.5]) == [
        "absent",
        "rattling orbit, double-sided impacts",
        "quiet orbit, impacting",
    ]
