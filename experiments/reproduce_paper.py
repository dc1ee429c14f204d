"""Reproduce the paper's deterministic study of the helical gear pair.

    python experiments/reproduce_paper.py [--out results] [--quick]

Writes NetCDF files, PNG figures and summary.md into --out and prints the
landmark table (claim | paper | measured | agrees) with the wall time.
"""
import argparse
import time

import stochgear
from stochgear.paper import reproduce


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="results", help="output folder (default: results)")
    parser.add_argument("--quick", action="store_true", help="coarse grid and short runs (under a minute)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = parser.parse_args()
    t0 = time.perf_counter()
    reproduce(args.out, quick=args.quick, progress=not args.no_progress)
    print(f"stochgear {stochgear.__version__}: study finished in {time.perf_counter() - t0:.1f} s "
          f"(compilation included); results in {args.out}/")


if __name__ == "__main__":
    main()
