"""
The gear's bifurcation diagram with its largest Lyapunov exponent
=================================================================

The helical pair of the paper, its stiffness amplitude ``eps`` swept: the Poincaré section of the relative
mesh displacement ``x9`` and the largest Lyapunov exponent along each orbit. Period 1 at small ``eps``, the
jump onto the impacting branch, the quasi-periodic band, and the cascade into chaos, where the exponent turns
positive.
"""

import numpy as np

import stochgear as sg
from stochgear import plotting

params = sg.GearParams()
eps = np.linspace(0.05, 0.95, 46)
diagram = sg.bifurcation(params, eps, transient=300, record=48, lyapunov=True)

chaotic = eps[diagram.lle.values[:, 0] > 0.01]
print(f"exponent above 0.01 at {chaotic.size} of {eps.size} eps, the first at eps = {chaotic.min():.2f}")
fig = plotting.plot_bifurcation_lle(diagram)
