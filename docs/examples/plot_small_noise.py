"""
The noisy response predicted without Monte Carlo
================================================

The gear's quiet period-1 orbit at ``eps = 0.2`` under white noise on ``eps`` (``s = 0.01``): the 1-, 2- and
3-sigma ellipses of the predicted section covariance (``stochgear.linear_response``) over the Monte Carlo
cloud of 200 realisations, and, along the branch, the predicted spread of the Poincaré cloud over the one a
noisy diagram measures, per unit sigma. A realisation of a diagram sees the same noise at every eps, so the
Monte Carlo points scatter about the prediction together, not one by one.
"""

import matplotlib.pyplot as plt
import numpy as np

import stochgear as sg
from stochgear.analysis.small_noise import linear_response_along, section_ellipse
from stochgear.analysis.statistics import cloud_spread
from stochgear.noise.readings import WhiteNoise

params, s = sg.GearParams(), 0.01
noise = WhiteNoise(s, target="eps")
predicted = sg.linear_response(params, 0.2, sg.Run(noise=noise))
cloud = sg.bifurcation(params, [0.2], sg.Run(noise=noise, realisations=200, seed=1), transient=300, record=10)

eps = np.linspace(0.05, 0.34, 30)
along = linear_response_along(params, eps, sg.Run(noise=noise), points=32)
clean = sg.bifurcation(params, eps, transient=300, record=4)
noisy = sg.bifurcation(params, eps, sg.Run(noise=noise, realisations=16, seed=2), transient=300, record=10)
measured = [cloud_spread(noisy.poincare.values[i], clean.poincare.values[i]) for i in range(eps.size)]

fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
points = cloud.section.values[0].reshape(-1, cloud.state.size)  # (realisation x sample, state)
left.plot(points[:, 8], points[:, 9], ".", ms=2, color="0.6", label="Monte Carlo, 200 realisations")
for k, curve in zip((1, 2, 3), section_ellipse(predicted.isel(reading=0), ("x9", "x10"))):
    left.plot(curve[:, 0], curve[:, 1], lw=1.2, label=f"predicted {k}-sigma ellipse")
left.set_xlabel("x9 on the section (dimensionless)")
left.set_ylabel("x10 on the section (dimensionless)")
left.set_title("eps = 0.2, white noise s = 0.01")
left.legend(fontsize=8, loc="upper left")
right.plot(eps, along.spread_per_sigma.values[:, 0], label="predicted (linear response)")
right.plot(eps, np.array(measured) / s, "o", ms=3, label="Monte Carlo diagram, 16 realisations")
right.set_xlabel("eps (mesh-stiffness variation amplitude)")
right.set_ylabel("Poincaré spread of x9 per unit s")
right.set_title("the spread along the quiet branch")
right.legend(fontsize=8)

# the share of the cloud inside the 3-sigma ellipse: about 99 % for a Gaussian cloud in two dimensions
offset = points[:, 8:10] - predicted.orbit.isel(time=0).values[8:10]
inverse = np.linalg.inv(predicted.section_covariance.isel(reading=0, point=0).values[8:10, 8:10])
inside = np.mean(np.einsum("ni,ij,nj->n", offset, inverse, offset) <= 9.0)
print(f"predicted spread {float(predicted.poincare_spread[0]):.3e}; "
      f"{100 * inside:.1f} % of the cloud inside the 3-sigma ellipse")
