"""
Basins and noise-induced switching on the double well
=====================================================

The sheared double well ``x' = u - u^3 - 2 a y^2 + F, y' = -y`` (``u = x - a y^2``) of
:mod:`stochgear.models.examples` has closed-form basins (the separatrix is the parabola ``x = a y^2``) and
rates. The basins on a grid, then the residence times in each well under white noise on ``F``, against the
noise intensity, with their Arrhenius fit.
"""

import numpy as np

import stochgear as sg
from stochgear import plotting
from stochgear.analysis.basin import basins
from stochgear.analysis.transitions import arrhenius_fit, switching
from stochgear.models.examples import double_well

settle = sg.Settle(transient=160, record=8, max_period=4)
grid = basins(double_well(a=0.3), x=("x", np.linspace(-2, 2, 61)), y=("y", np.linspace(-2, 2, 61)), settle=settle)
print("attractors:", list(grid.kind.values), "fractions:", grid.fraction.values.round(3))
fig_basins = plotting.plot_basins(grid, title="basins of the sheared double well (a = 0.3)")

wells = basins(double_well(), x=("x", np.linspace(-2, 2, 8)), y=("y", [-1.0, 1.0]), settle=settle)
noises = [sg.noise.WhiteNoise(s, target="force") for s in (0.45, 0.5, 0.6)]
run = sg.Run(realisations=60, seed=7, method="em", steps_per_period=2)
sw = switching(double_well(interval=0.01), run=run, attractors=wells, start=0, noises=noises, periods=20000, radius=0.2)
print("mean residence (time units), per noise and well:", sw.mean_residence.values.round(1))
curves = {
    f"well {a}": (
        sw.sigma.values,
        *(sw[v].values[:, a] for v in ("mean_residence", "mean_residence_ci_low", "mean_residence_ci_high")),
    )
    for a in range(sw.sizes["attractor"])
}
fits = {name: arrhenius_fit(*curve) for name, curve in curves.items()}
print("Arrhenius barriers (2 dV = 0.5 exactly):", [round(f["barrier"], 3) for f in fits.values()])
fig = plotting.plot_residence(curves, fits=fits, title="mean residence time in each well")
