"""The readings of the random perturbation side by side (figures for the README).

    python experiments/noise_readings.py [--out docs] [--quick]

1. the paper's smeared diagram: ConstantSample(0.03), realisations overlaid, against
   the deterministic diagram;
2. at eps = 0.2, the Poincare clouds and x9 histograms of the five readings at matched
   intensity (sigma = 0.03; OU correlation time one mesh period; white noise matched by
   s = sigma sqrt(2 tau)).
"""

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import stochgear as sg  # noqa: E402
from stochgear import figures  # noqa: E402
from stochgear.noise import Coloured, ConstantSample, Deterministic, PerCycle, WhiteNoise  # noqa: E402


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
        params, eps, transient=transient, record=record, noise=ConstantSample(0.03), realisations=R, seed=1
    )
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True, constrained_layout=True)
    figures.plot_bifurcation(det, ax=axes[0])
    axes[0].set_title("deterministic")
    figures.plot_bifurcation(noisy, ax=axes[1], color="tab:red")
    axes[1].set_title(f"ConstantSample(sigma = 0.03): {R} realisations overlaid")
    fig.savefig(out / "smeared_diagram.png", dpi=110)

    tau = params.period
    readings = {
        "deterministic": Deterministic(),
        "ConstantSample(0.03)": ConstantSample(0.03),
        "PerCycle(0.03)": PerCycle(0.03),
        "Coloured(0.03, tau=T)": Coloured(0.03, tau=tau),
        "WhiteNoise.matched(0.03, T)": WhiteNoise.matched(0.03, tau),
    }
    fig, axes = plt.subplots(2, len(readings), figsize=(3.2 * len(readings), 6), constrained_layout=True)
    for i, (name, noise) in enumerate(readings.items()):
        ds = sg.bifurcation(
            params,
            [0.2],
            transient=transient,
            record=record,
            noise=noise,
            realisations=1 if isinstance(noise, Deterministic) else 4 * R,
            seed=2,
        )
        sec = ds.section.isel(eps=0)
        axes[0, i].plot(sec.sel(state="x9").values.ravel(), sec.sel(state="x10").values.ravel(), ".", ms=2)
        axes[0, i].set_title(name, fontsize=9)
        axes[0, i].set_xlabel("x9")
        axes[0, i].ticklabel_format(useOffset=False)
        peaks = ds.maxima.values[np.isfinite(ds.maxima.values)]
        axes[1, i].hist(peaks, bins=40, range=(peaks.min() - 1e-4, peaks.max() + 1e-4))
        axes[1, i].set_xlabel("local maxima of x9")
        for ax in axes[:, i]:
            ax.locator_params(axis="x", nbins=3)
            ax.ticklabel_format(useOffset=False)
    axes[0, 0].set_ylabel("x10 (Poincare section)")
    fig.suptitle("eps = 0.2: the readings of the random perturbation")
    fig.savefig(out / "noise_readings_eps02.png", dpi=100)
    print(f"figures in {out}/ after {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
