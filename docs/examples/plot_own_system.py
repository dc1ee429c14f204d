"""
Your own system through every analysis: the Duffing oscillator
==============================================================

:func:`stochgear.models.examples.duffing` declares ``x'' + delta x' + alpha x + beta x^3 = gamma cos(omega t)``
as a :class:`stochgear.Model`; its source is the template for a system of your own. The same calls as for
the gear: a diagram with the exponent over ``gamma``, a periodic orbit with its Floquet multipliers, and the
continuation of the hardening oscillator's frequency response through its two folds.
"""

import numpy as np

import stochgear as sg
from stochgear import plotting
from stochgear.models.examples import duffing

gammas = np.round(np.arange(0.20, 0.56, 0.01), 3)
diagram = sg.bifurcation(duffing(), gammas, parameter="gamma", transient=300, record=48, lyapunov=True)
print("periodicity at gamma 0.20, 0.28, 0.40:", diagram.periodicity.sel(gamma=[0.2, 0.28, 0.4]).values[:, 0])

orbit = sg.periodic_orbit(duffing(), 0.2, parameter="gamma")
print("period-1 orbit at gamma = 0.2, |multipliers|:", np.abs(orbit.multipliers).round(4))

hardening = duffing(delta=0.2, alpha=1.0, beta=1.0, gamma=0.3, x0=(0.0, 0.0))
branch = sg.continuation(hardening, (0.8, 2.0), parameter="omega", max_period=1)
folds = [r["omega"] for r in sg.analysis.orbits.bifurcation_table(branch) if r["kind"] == "fold"]
print("folds of the frequency response at omega =", np.round(folds, 4))
fig = plotting.plot_bifurcation_lle(diagram)
