"""The study's engineering section on a small configuration, and the run-up, crossings and fatigue commands
against the library calls they stand for."""

import contextlib

import numpy as np
import pytest
import xarray as xr

import stochgear as sg
from stochgear.cli import EXIT_BAD_INPUT, EXIT_OK, main
from stochgear.core.outputs import OutputFolder
from stochgear.paper.engineering import EngineeringConfig, engineering_section

SMALL = EngineeringConfig(
    figure_rates=(1e-4, 3e-4, 1e-3),
    fit_rates=(1e-4, 3e-4, 1e-3),
    noisy_realisations=2,
    reliability_eps=(0.3, 0.4),
    reliability_intensities=(0.1,),
    reliability_realisations=8,
    reliability_averaging=(20, 100),
    fatigue_realisations=2,
    fatigue_periods=(20, 100),
)


@pytest.mark.slow  # the spur pair's frequency form by continuation, and the driven forms' kernels
def test_the_engineering_section_on_a_small_configuration(tmp_path):
    stages = []

    @contextlib.contextmanager
    def stage(name):
        stages.append(name)
        yield

    result = engineering_section(sg.GearParams(), OutputFolder(tmp_path), stage, config=SMALL)
    assert stages == ["run-up and coast-down", "reliability against contact loss", "fatigue of the mesh force"]
    low, high = min(result.folds), max(result.folds)
    assert 0.6 < low < high < 1.0
    # a sweep jumps past the fold it leaves: later in a run-up, earlier in a coast-down
    assert np.all(result.sweeps["up"].swing_jump_value.values[:, 0, 0] > high)
    assert np.all(result.sweeps["down"].swing_jump_value.values[:, 0, 0] < low)
    assert result.fits["up"]["decades"] == pytest.approx(1.0)
    ds = next(iter(result.rates.values()))
    assert ds.sizes["eps"] == 2 and np.all(ds.rate_mean.values > 0)
    labels = [k for k in result.fatigue if k != "cases"]
    assert len(labels) == 5 and "lle" in result.fatigue["cases"]
    for name in ("run_up.png", "crossing_rates.png", "fatigue.png", "run_up_up.nc", "fatigue_cases.nc"):
        assert (tmp_path / name).stat().st_size > 0
    assert result.report.startswith("## What a gear engineer reports")
    assert "lag ~ r^a" in result.report and "Gaussian / hazard" in result.report


@pytest.mark.slow  # the helical phase form's driven kernel and the fatigue and crossing kernels
def test_the_engineering_commands_give_the_library_results(tmp_path, capsys):
    out = str(tmp_path)
    assert main(["run-up", "--quick", "--out", out]) == EXIT_OK
    ds = xr.open_dataset(tmp_path / "run_up.nc")
    ramps = [sg.Profile.ramp(0.30, 0.55, rate=1e-3), sg.Profile.ramp(0.55, 0.30, rate=1e-3)]
    direct = sg.run_up(sg.Gear(sg.GearParams(), "helical-phase"), [0.2], profiles=ramps)
    np.testing.assert_array_equal(ds.jump_value.values, direct.jump_value.values)
    assert f"w = {float(direct.jump_value[0, 0, 0]):.4f}" in capsys.readouterr().out
    assert main(["crossings", "--quick", "--out", out]) == EXIT_OK
    rates = xr.open_dataset(tmp_path / "crossing_rate.nc")
    assert rates.sizes["realisation"] == 8 and "rice_joint" in rates
    assert main(["fatigue", "--quick", "--out", out]) == EXIT_OK
    damage = xr.open_dataset(tmp_path / "fatigue.nc")
    direct = sg.fatigue(sg.GearParams(), [0.2], averaging=sg.Averaging(transient=50, periods=100))
    np.testing.assert_allclose(damage.damage_rate.values, direct.damage_rate.values, rtol=1e-12)
    for name in ("run_up.nc", "crossing_rate.nc", "fatigue.nc"):  # each reruns from its manifest, bitwise
        with xr.open_dataset(tmp_path / name) as stored:
            again = sg.rerun(stored)
        assert again.bitwise and again.ok, name
    assert main(["run-up", "--rates", "0", "--out", out]) == EXIT_BAD_INPUT
    assert "--rates must be > 0" in capsys.readouterr().err
