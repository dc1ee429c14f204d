"""Write the stored results that ``tests/test_stored_results.py`` reruns: one small NetCDF file per rerunnable
analysis, for the gear and for ``stochgear.examples:DUFFING``.

The files in ``tests/data/stored/`` were written by this script with stochgear 0.1.0 (the flat layout, before
the subpackages). Rerunning them with today's code must give the same bits: a result stored by an older
release keeps working. Run it again only to add a file; never to refresh one.

    python tests/data/make_stored_results.py
"""

from pathlib import Path

import numpy as np

import stochgear as sg
from stochgear.models.examples import duffing
from stochgear.noise.readings import ConstantSample, WhiteNoise

HERE = Path(__file__).parent / "stored"
GEAR = sg.GearParams()


def results() -> dict:
    """Every stored result, by file stem."""
    noise = WhiteNoise(0.02)
    box = {"x9": (-1.0, 3.0), "x10": (-1.5, 1.5)}
    model = duffing()
    return {
        "gear_simulate": lambda: sg.simulate(GEAR, [0.2, 0.5], periods=10, transient=50, stride=4),
        "gear_bifurcation": lambda: sg.bifurcation(GEAR, [0.3, 0.62], transient=50, record=20, lyapunov=True),
        "gear_bifurcation_constant_sample": lambda: sg.bifurcation(
            GEAR, [0.3], transient=20, record=8, noise=ConstantSample(0.05), realisations=3, seed=7
        ),
        "gear_lyapunov": lambda: sg.lyapunov(
            GEAR, [0.2, 0.7], transient=50, periods=100, spectrum=True, zero_one=False
        ),
        "gear_stationary_statistics": lambda: sg.stationary_statistics(
            GEAR, [0.2], noise=noise, realisations=3, seed=5, transient=20, periods=30, steps_per_period=256
        ),
        "gear_continuation": lambda: sg.continuation(GEAR, (0.2, 0.5), max_period=1),
        "gear_basins": lambda: sg.basins(
            GEAR, 0.35, x=("x9", np.linspace(-1, 3, 4)), y=("x10", np.linspace(-1.5, 1.5, 3)), transient=200, record=32
        ),
        "gear_basin_fractions": lambda: sg.basin_fractions(
            GEAR, [0.28, 0.43], starts=box, samples=12, seed=2, transient=200, record=32
        ),
        "duffing_bifurcation": lambda: sg.bifurcation(
            model, [0.24, 0.3], parameter="gamma", transient=20, record=16, lyapunov=True
        ),
        "duffing_simulate": lambda: sg.simulate(model, [0.24, 0.3], parameter="gamma", periods=5, transient=10),
        "duffing_lyapunov": lambda: sg.lyapunov(model, [0.3, 0.5], parameter="gamma", transient=20, periods=40),
        "duffing_first_passage": lambda: sg.first_passage(
            model,
            [0.3],
            parameter="gamma",
            level=0.0,
            periods=20,
            noise=WhiteNoise(0.05, target="gamma"),
            realisations=8,
            seed=3,
        ),
        "duffing_stationary_statistics": lambda: sg.stationary_statistics(
            model,
            [0.3],
            parameter="gamma",
            noise=WhiteNoise(0.05, target="gamma"),
            realisations=4,
            seed=1,
            transient=10,
            periods=20,
        ),
        "duffing_basins": lambda: sg.basins(
            model, x=("x", np.linspace(-1.5, 1.5, 4)), y=("v", np.linspace(-1, 1, 3)), transient=30, record=16
        ),
        "duffing_basin_fractions": lambda: sg.basin_fractions(
            model,
            [0.1, 0.15],
            parameter="gamma",
            starts={"x": (-1.5, 1.5), "v": (-1.0, 1.0)},
            samples=10,
            seed=4,
            transient=30,
            record=16,
        ),
        "duffing_continuation": lambda: sg.continuation(model, (0.1, 0.3), parameter="gamma", max_period=1),
    }


if __name__ == "__main__":
    HERE.mkdir(exist_ok=True)
    for stem, make in results().items():
        path = HERE / f"{stem}.nc"
        if path.exists():
            continue
        print(stem, flush=True)
        make().to_netcdf(path)
