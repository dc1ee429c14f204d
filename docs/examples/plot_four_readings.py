"""
The four readings of a random stiffness amplitude
=================================================

"A random perturbation of the mesh-stiffness amplitude" can be read four ways, each a
:mod:`stochgear.noise` model on the target ``eps``: one draw per run (the paper's), a new draw every mesh
period, an Ornstein-Uhlenbeck process and white noise of the matched intensity. The same diagram under each,
four realisations each, beside the deterministic one.
"""

import numpy as np

import stochgear as sg
from stochgear import plotting

params = sg.GearParams()
eps = np.linspace(0.1, 0.6, 21)
settings = dict(transient=150, record=24)
deterministic = sg.bifurcation(params, eps, **settings)
diagrams = {}
for name in ("constant", "per-cycle", "coloured", "white"):
    noise = sg.noise.reading(name, 0.03, params.period, target="eps")
    diagrams[name] = sg.bifurcation(params, eps, sg.Run(noise=noise, realisations=4, seed=1), **settings)
    spread = float(np.nanstd(diagrams[name].poincare.values[2]))
    print(f"{name:>10}: spread of the section at eps = {eps[2]:.3f}: {spread:.2e}")
fig = plotting.plot_sigma_diagrams(deterministic, diagrams)
