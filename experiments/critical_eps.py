"""The onset of complex dynamics against sigma for each reading of the perturbation, with intervals.

    python experiments/critical_eps.py [--out docs] [--quick]

Critical eps of a realisation: the first eps of the grid with LLE - 2 s.e. > 0 and
0-1 test K > 0.5; per sigma and reading, the median over realisations with a 95 %
percentile-bootstrap interval. Readings at matched intensity: constant sample (the
paper), per-cycle resampling, coloured noise with correlation time one mesh period
T, and the white noise matched to it (s = sigma sqrt(2 T)). Writes critical_eps.png,
critical_eps.nc and critical_eps.md into --out.
"""

import argparse
import time
from pathlib import Path

import numpy as np

import stochgear as sg
from stochgear import plotting as figures
from stochgear.noise.catalogue import READING_LABELS
from stochgear.paper.comparison import concat_readings
from stochgear.paper.readings import onset_by_reading


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="docs")
    parser.add_argument("--quick", action="store_true", help="coarse grid, few realisations")
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.quick:
        eps, sigmas, R, transient, periods = np.round(np.arange(0.50, 0.701, 0.02), 10), [0.0, 0.05], 4, 100, 100
        readings = ("constant", "per-cycle")
    else:
        eps, sigmas, R, transient, periods = (
            np.round(np.arange(0.50, 0.7501, 0.005), 10),
            [0.0, 0.01, 0.02, 0.03, 0.04, 0.05],
            16,
            200,
            200,
        )
        readings = ("constant", "per-cycle", "coloured", "white")
    t0 = time.perf_counter()
    run, averaging = sg.Run(realisations=R, seed=args.seed), sg.Averaging(transient=transient, periods=periods)
    curves = onset_by_reading(sg.GearParams(), eps, sigmas, readings, run=run, averaging=averaging)
    concat_readings(curves).to_netcdf(out / "critical_eps.nc")
    figures.plot_critical_eps({READING_LABELS[k]: v for k, v in curves.items()}).savefig(
        out / "critical_eps.png", dpi=120
    )
    lines = [
        "# Critical eps against sigma (experiments/critical_eps.py)",
        "",
        f"eps {eps[0]}..{eps[-1]} ({eps.size} values), {R} realisations, {transient} + {periods} periods; "
        "median [95 % bootstrap]; '<=': complex at the first eps of the grid.",
        "",
        "| reading | " + " | ".join(f"sigma {s}" for s in sigmas) + " |",
        "|---|" + "---|" * len(sigmas),
    ]
    for name, c in curves.items():
        cells = [
            ("<= " if v <= eps[0] else "") + f"{float(v):.3f} [{float(lo):.3f}, {float(hi):.3f}]"
            for v, lo, hi in zip(c.critical_eps.values, c.ci_low.values, c.ci_high.values)
        ]
        lines.append(f"| {READING_LABELS[name]} | " + " | ".join(cells) + " |")
    lines.append(f"\nTotal time {time.perf_counter() - t0:.0f} s.")
    (out / "critical_eps.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
