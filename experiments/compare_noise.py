"""The four readings of the random perturbation side by side at matched intensity (see the documentation's
readings section).

    python experiments/compare_noise.py [--out results/compare] [--quick] [--sigma 0.03] [--tau 1]

Constant sample (the paper), per-cycle resampling, coloured (OU, variance sigma^2,
correlation time tau mesh periods) and the white noise matched to it
(s = sigma sqrt(2 tau)): diagrams, critical eps against sigma, moments and gear
indicators, LLE distributions, and the OU correlation time swept from the
white-noise limit to the constant-sample limit. Writes NetCDF, PNG and
compare.md (claim | paper | measured | agrees) into --out.
"""

import argparse
import dataclasses
import time

from stochgear.paper.comparison import QUICK_COMPARE, CompareConfig, compare_readings


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="results/compare")
    parser.add_argument("--quick", action="store_true", help="coarse grids, few realisations")
    parser.add_argument("--sigma", type=float, default=0.03)
    parser.add_argument("--tau", type=float, default=1.0, help="OU correlation time in mesh periods")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    cfg = dataclasses.replace(QUICK_COMPARE if args.quick else CompareConfig(), sigma=args.sigma, tau_periods=args.tau)
    t0 = time.perf_counter()
    compare_readings(args.out, config=cfg, seed=args.seed, progress=not args.no_progress)
    print(f"comparison finished in {time.perf_counter() - t0:.1f} s; results in {args.out}/")


if __name__ == "__main__":
    main()
