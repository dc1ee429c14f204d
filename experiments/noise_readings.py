"""The readings of the random perturbation side by side (figures for the documentation).

    python experiments/noise_readings.py [--out docs] [--quick]

1. the paper's smeared diagram: ConstantSample(0.03, target="eps"), realisations overlaid, against
   the deterministic diagram;
2. at eps = 0.2, the Poincare clouds and x9 histograms of the five readings at matched
   intensity (sigma = 0.03; OU correlation time one mesh period; white noise matched by
   s = sigma sqrt(2 tau)).
"""

import argparse
import time
from pathlib import Path

import numpy as np

import stochgear as sg
from stochgear import plotting as figures
from stochgear.noise.base import Deterministic
from stochgear.noise.readings import Coloured, ConstantSample, PerCycle, WhiteNoise
from stochgear.plotting.style import panels


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="docs")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = sg.GearParams()
    n_eps, transient, record, R = (41, 100, 30, 3) if args.quick else (201, 600, 100, 8)
    t0 = time.perf_counter()
    eps = np.linspace(0.0, 1.0, n_eps)
    det = sg.bifurcation(params, eps, transient=transient, record=record)
    noisy = sg.bifurcation(
        params,
        eps,
        transient=transient,
        record=record,
        run=sg.Run(noise=ConstantSample(0.03, target="eps"), realisations=R, seed=1),
    )
    fig = figures.plot_sigma_diagrams(det, {"ConstantSample(sigma = 0.03)": noisy})
    fig.savefig(out / "smeared_diagram.png", dpi=110)

    tau = params.period
    readings = {
        "deterministic": Deterministic(),
        "ConstantSample(0.03)": ConstantSample(0.03, target="eps"),
        "PerCycle(0.03)": PerCycle(0.03, target="eps"),
        "Coloured(0.03, tau=T)": Coloured(0.03, tau=tau, target="eps"),
        "WhiteNoise.matched(0.03, T)": WhiteNoise.matched(0.03, tau, target="eps"),
    }
    title = "eps = 0.2 under each reading of the random perturbation: Poincare map (top), local maxima (bottom)"
    with panels(2, len(readings), title=title, figsize=(3.2 * len(readings), 6.4)) as (fig, axes):
        for i, (name, noise) in enumerate(readings.items()):
            ds = sg.bifurcation(
                params,
                [0.2],
                transient=transient,
                record=record,
                run=sg.Run(noise=noise, realisations=1 if isinstance(noise, Deterministic) else 4 * R, seed=2),
            )
            figures.plot_poincare(ds, 0.2, ax=axes[0, i])
            axes[0, i].set_title(name)
            figures.plot_peak_histogram(ds, 0.2, ax=axes[1, i])
            axes[1, i].set_title("")
    fig.savefig(out / "noise_readings_eps02.png", dpi=100)
    print(f"figures in {out}/ after {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
