"""
A seeded result pinned by a regression test
===========================================

A seeded run gives the same bits on any machine and any split of its paths, and its manifest records every
input. :func:`stochgear.rerun` runs a stored result again from its manifest and compares; in a test suite
the ``stochgear_regression`` fixture (:mod:`stochgear.runs.pytest_plugin`) stores the reference on the first
run and compares after. Here a noisy diagram is stored, reread and rerun.
"""

import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

import stochgear as sg
from stochgear import plotting

run = sg.Run(noise=sg.noise.PerCycle(0.03, target="eps"), realisations=3, seed=42)
result = sg.bifurcation(sg.GearParams(), np.linspace(0.15, 0.45, 13), run, transient=100, record=16)

folder = Path(tempfile.mkdtemp())
result.to_netcdf(folder / "pinned.nc")
stored = xr.load_dataset(folder / "pinned.nc")
again = sg.rerun(stored)
print(again)  # bitwise: the digests of the stored and the new run agree
fig = plotting.plot_bifurcation(stored)
