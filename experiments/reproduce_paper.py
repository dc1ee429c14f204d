"""Reproduce the paper's whole study of the helical gear pair.

    python experiments/reproduce_paper.py [--out results] [--quick] [--seed N] [--no-progress] [--no-compile-ahead]

Deterministic diagram with the LLE beneath it; sweeps up and down; at eps = 0.2
the deterministic response beside sigma = 0.03 (time history, phase portrait,
Poincare map, LLE); diagrams for sigma = 0.01 ... 0.05 and their effects,
computed; the other readings of the perturbation. Writes NetCDF files, PNG
figures and report.md (claim | paper | measured | agrees) into --out and prints
the report with its own wall time.

A kernel compiles on one core. While the study runs, a second process (``stochgear cache warm``) compiles
the standard compositions into the kernel cache on the other, so that the study finds most of its kernels
compiled when it reaches them (where both need one, one compiles it and the other loads it); with the
kernels already cached it only loads them. ``--no-compile-ahead`` leaves it out.
"""

import argparse
import subprocess
import sys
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
    parser.add_argument("--no-compile-ahead", action="store_true", help="no second process compiling kernels")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    ahead = None
    if not (args.no_compile_ahead or args.quick):
        warm = [sys.executable, "-m", "stochgear.cli", "cache", "warm"]
        ahead = subprocess.Popen(warm, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        reproduce(args.out, quick=args.quick, seed=args.seed, progress=not args.no_progress)
    finally:
        if ahead is not None:
            ahead.terminate()  # done by now, or compiling what the study did not need
            ahead.wait()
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
