"""Reproduce the paper's whole study of the helical gear pair.

    python experiments/reproduce_paper.py [--out results] [--quick] [--seed N] [--no-progress]

Deterministic diagram with the LLE beneath it; sweeps up and down; at eps = 0.2
the deterministic response beside sigma = 0.03 (time history, phase portrait,
Poincare map, LLE); diagrams for sigma = 0.01 ... 0.05 and their effects,
computed; the other readings of the perturbation. Writes NetCDF files, PNG
figures and report.md (claim | paper | measured | agrees) into --out and prints
the report with its own wall time.
"""

import argparse
import time

import stochgear
from solvers import kernel_cache
from stochgear.paper.reproduction import reproduce


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="results", help="output folder (default: results)")
    parser.add_argument("--quick", action="store_true", help="coarse grids and short runs (about a minute)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    reproduce(args.out, quick=args.quick, seed=args.seed, progress=not args.no_progress)
    wall = time.perf_counter() - t0
    kernels = kernel_cache.STATS
    spent = kernels["compile_seconds"] + kernels["load_seconds"]
    print(
        f"stochgear {stochgear.__version__}: study finished in {wall:.1f} s; kernels: {kernels['misses']} compiled "
        f"in {kernels['compile_seconds']:.1f} s, {kernels['hits']} loaded from the cache in "
        f"{kernels['load_seconds']:.1f} s ({100 * spent / wall:.1f} % of the wall time); results in {args.out}/"
    )


if __name__ == "__main__":
    main()
