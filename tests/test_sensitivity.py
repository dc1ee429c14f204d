"""The sensitivity of the paper's landmarks: the rules on hand-made diagrams, the fit's statistics, the quick study."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from stochgear.cli import EXIT_OK, main
from stochgear.paper.landmarks import PAPER_VALUES, landmark_values
from stochgear.paper.sensitivity import LANDMARKS, MISSING_DISTANCE, chi2, maxima_labels, profile_interval

ROOT = Path(__file__).resolve().parents[1]


def _labels(eps, runs):
    """Labels along eps from ``[(upper end, label), ...]`` (each label holds up to its end, exclusive)."""
    out = []
    for e in eps:
        out.append(next(lab for end, lab in runs if e < end))
    return np.array(out)


def test_landmark_rules_find_each_landmark_of_a_hand_made_diagram():
    eps = np.round(np.arange(0.0, 1.0001, 0.01), 2)
    runs = [
        (0.33, "period-1"),
        (0.47, "quasi-periodic"),
        (0.61, "period-1"),
        (0.64, "period-2"),
        (0.72, "irregular"),
        (0.77, "period-4"),
        (0.91, "irregular"),
        (0.93, "period-3"),
        (2.0, "irregular"),
    ]
    labels = _labels(eps, runs)
    level = np.where(eps < 0.3, 1.0, 1.5)  # the response jumps between 0.29 and 0.30
    order = np.random.default_rng(0).permutation(eps.size)  # any order of the cases
    found = landmark_values(eps[order], labels[order], level[order])
    assert found.jump == pytest.approx(0.30)
    assert (found.qp_start, found.qp_end) == (pytest.approx(0.33), pytest.approx(0.47))
    assert found.doubling == pytest.approx(0.61) and found.onset == pytest.approx(0.64)
    assert found.window == pytest.approx(0.74) and found.window_label == "period-4 0.720-0.760"
    assert found.chaos == pytest.approx(0.92)  # period-3 at 0.91-0.92 is the last periodic run
    assert found.qp_share == 1.0 and found.chaos_share == 1.0  # 0.93 ... 1.0 all irregular
    # a window that does not hold 0.74: its nearest edge
    shifted = _labels(eps, [*runs[:5], (0.81, "irregular"), (0.85, "period-2"), *runs[6:]])
    assert landmark_values(eps, shifted, level).window == pytest.approx(0.81)


def _maxima_dataset(rows, record):
    """A one-realisation diagram with the given maxima per eps (NaN-padded) and a section label for each."""
    width = max(len(m) for m, _ in rows)
    maxima = np.full((len(rows), 1, width), np.nan)
    for i, (m, _) in enumerate(rows):
        maxima[i, 0, : len(m)] = m
    return xr.Dataset(
        {
            "maxima": (("eps", "realisation", "peak"), maxima),
            "periodicity": (("eps", "realisation"), np.array([[lab] for _, lab in rows])),
            "poincare": (("eps", "realisation", "sample"), np.zeros((len(rows), 1, record))),
        },
        coords={"eps": np.linspace(0.1, 0.5, len(rows))},
    )


def test_maxima_are_read_as_branches_per_peak_of_a_period():
    record = 20
    rng = np.random.default_rng(1)
    rows = [
        (np.full(record, 1.2), "period-1"),  # one peak a period, one branch
        (np.tile([1.1, 1.3], record), "period-1"),  # two peaks a period, two branches: still period 1
        (np.tile([1.1, 1.3], record // 2), "period-2"),  # one peak a period, two branches
        (np.tile([1.0, 1.1, 1.2, 1.3], record // 4), "period-4"),
        (1.0 + rng.random(record), "quasi-periodic"),  # a cloud: the section's type stands
        (1.0 + rng.random(3 * record // 2), "irregular"),
    ]
    labels = maxima_labels(_maxima_dataset(rows, record))
    assert list(labels) == ["period-1", "period-1", "period-2", "period-4", "quasi-periodic", "irregular"]


def test_chi2_counts_each_landmark_in_reading_precisions_and_a_missing_one_as_far():
    paper = np.array([PAPER_VALUES[name] for name in LANDMARKS])
    assert chi2(paper) == 0.0
    off = paper.copy()
    off[2] += 0.03
    assert chi2(off) == pytest.approx(9.0)
    off[0] = np.nan
    assert chi2(off) == pytest.approx(9.0 + (MISSING_DISTANCE / 0.01) ** 2)


def test_profile_interval_of_a_parabola_is_one_standard_error():
    grid = np.linspace(0.1, 0.4, 301)
    best, lo, hi = profile_interval(grid, ((grid - 0.3) / 0.05) ** 2 + 2.0)
    assert best == pytest.approx(0.3) and lo == pytest.approx(0.25, abs=1e-6) and hi == pytest.approx(0.35, abs=1e-6)
    best, lo, hi = profile_interval(grid, ((grid - 0.12) / 0.05) ** 2)  # the interval reaches the grid's end
    assert lo == 0.1 and hi == pytest.approx(0.17, abs=1e-6)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    path = ROOT / "experiments" / "paper_sensitivity.py"
    spec = importlib.util.spec_from_file_location("paper_sensitivity", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path_factory.mktemp("sensitivity")
    return module.main(["--quick", "--out", str(out)]), out


def test_quick_study_writes_every_figure_and_the_report_section(quick):
    result, out = quick
    for name in ("integrator", "reading", "initial_state", "transient", "section_phase", "TE_phase", "coupling", "fit"):
        assert (out / f"sensitivity_{name}.png").stat().st_size > 20_000, name
    stored = xr.open_dataset(out / "sensitivity.nc")
    assert set(stored.unknown.values) >= {"default", "integrator", "coupling (together)", "TE phase"}
    text = (out / "sensitivity.md").read_text()
    assert text == result.report
    for name in LANDMARKS:
        assert f"| {PAPER_VALUES[name]:.2f} |" in text
    assert text.count("\n- ") == len(LANDMARKS)  # one verdict per landmark
    # the plain answer matches the diagrams measured: is any one of them within 0.02 on all five?
    paper = np.array([PAPER_VALUES[name] for name in LANDMARKS])
    every = np.concatenate([result.table.location.values.reshape(-1, 5), result.joint.location.values.reshape(-1, 5)])
    reproduced = bool(np.any(np.all(np.abs(every - paper) <= 0.02, axis=1)))
    claim = "one consistent set of choices brings all five" if reproduced else "no consistent set of choices tried"
    assert claim in text


def test_the_continued_folds_bound_the_brute_force_sweeps(quick):
    # the sweep up jumps where the non-impacting orbit ends (the upper fold), the sweep down where the impacting
    # one ends (the lower fold): the brute-force sweeps against the continuation, to the quick grid's step
    result, _ = quick
    table, continued = result.table, result.continued.sel(ratio=0.24)
    step = 1.0 / 40
    jump = dict(zip(table.value.values, table.location.sel(reading="section", landmark="jump").values))
    assert abs(jump["sweep up"] - float(continued.fold_high)) <= step
    assert abs(jump["sweep down"] - float(continued.fold_low)) <= step


@pytest.mark.slow  # the quick study once more, through the command line
def test_sensitivity_subcommand(tmp_path, capsys):
    assert main(["sensitivity", "--quick", "--out", str(tmp_path), "--no-progress"]) == EXIT_OK
    assert "## Why three landmarks differ" in capsys.readouterr().out
    assert (tmp_path / "sensitivity.md").exists()


def test_the_fit_is_a_grid_point_of_least_misfit_even_with_two_minima():
    # chi2 depends on pinion + gear only, with its least value on the anti-diagonal: two minima of equal depth at
    # (0.1, 0.3) and (0.3, 0.1); each ratio's profile has its minimum at 0.1, which is not a least point jointly
    from stochgear.paper.sensitivity import best_fits

    grid = np.array([0.1, 0.2, 0.3])
    paper = np.array([PAPER_VALUES[name] for name in LANDMARKS])
    location = np.empty((3, 3, 2, len(LANDMARKS)))
    for i in range(3):
        for j in range(3):
            location[i, j] = paper + 0.01 * abs(i + j - 2) + (0.005 if (i, j) == (1, 1) else 0.0)
    joint = xr.Dataset(
        {"location": (("pinion", "gear", "reading", "landmark"), location)},
        coords={"pinion": grid, "gear": grid, "reading": ["section", "maxima"], "landmark": list(LANDMARKS)},
    )
    joint["chi2"] = (("pinion", "gear", "reading"), chi2(location))
    table = xr.Dataset(
        {
            "location": (("case", "reading", "landmark"), location[[0, 1, 2], [0, 1, 2]]),
            "unknown": ("case", np.array(["default", "coupling (together)", "coupling (together)"])),
            "value": ("case", np.array(["rk4, section", "0.2", "0.3"])),
        },
        coords={"reading": ["section", "maxima"], "landmark": list(LANDMARKS)},
    )
    import stochgear as sg

    fit = best_fits(joint, table, sg.GearParams(coupling_pinion=0.1, coupling_gear=0.1))[0]
    assert (fit.pinion[0], fit.gear[0]) in ((0.1, 0.3), (0.3, 0.1))
    assert fit.chi2 == pytest.approx(chi2(location[0, 2, 0]))
    assert (fit.pinion[1] <= fit.pinion[0] <= fit.pinion[2]) and (fit.gear[1] <= fit.gear[0] <= fit.gear[2])
