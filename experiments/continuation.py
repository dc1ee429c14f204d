"""Periodic orbits of the deterministic gear by continuation, against the brute-force diagram.

    python experiments/continuation.py [--out docs] [--quick]

Times, in one run: the compile of the variational kernel (apart), the
continuation of the period-1 branch over eps in [0, 1], the whole branch tree
(period-1, -2 and -4), and the brute-force diagram on a grid (the reference: a
bifurcation point is known from it only to the grid spacing). Prints the located
points with their type and the brute-force regime on either side, and writes
continuation.png (branches over the diagram) and continuation.nc into --out.
"""

import argparse
import time
from pathlib import Path

import numpy as np

import stochgear as sg
from stochgear import plotting as figures
from stochgear.analysis.orbits import bifurcation_table, continuation, periodic_orbit
from stochgear.paper.landmarks import CASCADE_WINDOW


def regime_at(diagram, eps: float) -> str:
    """The periodicity label of the brute-force diagram at the grid value nearest ``eps``."""
    i = int(np.argmin(np.abs(diagram.eps.values - eps)))
    return f"{str(diagram.periodicity.values[i, 0])} at {diagram.eps.values[i]:.3f}"


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="docs")
    ap.add_argument("--quick", action="store_true", help="period-1 and -2 only, a coarse brute-force grid")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = sg.GearParams()

    t = time.perf_counter()
    periodic_orbit(params, 0.2, transient=10)
    compile_s = time.perf_counter() - t
    t = time.perf_counter()
    one = continuation(params, (0.0, 1.0), max_period=1)
    t_one = time.perf_counter() - t
    t = time.perf_counter()
    tree = continuation(params, (0.0, 1.0), max_period=2 if args.quick else 4)
    t_tree = time.perf_counter() - t
    n_grid = 101 if args.quick else 401
    t = time.perf_counter()
    diagram = sg.bifurcation(
        params, np.linspace(0.0, 1.0, n_grid), transient=200 if args.quick else 600, record=64 if args.quick else 100
    )
    t_brute = time.perf_counter() - t

    print(f"compile of the variational kernel (first call, apart): {compile_s:.1f} s")
    print(f"{'run':<52}{'wall s':>9}{'map calls':>11}")
    print(f"{'period-1 branch over eps in [0, 1] (continuation)':<52}{t_one:>9.2f}{one.attrs['map_evaluations']:>11}")
    print(
        f"{'branch tree, periods 1..' + str(int(tree.branch_period.max())):<52}{t_tree:>9.2f}"
        f"{tree.attrs['map_evaluations']:>11}"
    )
    print(f"{f'brute-force diagram, {n_grid} eps (reference)':<52}{t_brute:>9.2f}")
    print(
        f"period-1 continuation / brute force: {t_brute / t_one:.1f}x faster, and its points are located to "
        f"1e-6 in eps against the grid's {1.0 / (n_grid - 1):.4f}"
    )
    if tree.attrs["failures"]:
        print("could not start:", tree.attrs["failures"])

    print(f"\n{'type':<17}{'period':>7}{'eps':>12}  {'critical multiplier':<22}brute force below / above")
    step = 1.0 / (n_grid - 1)
    for row in bifurcation_table(tree):
        c = row["critical"]
        print(
            f"{row['kind']:<17}{row['period']:>7}{row['eps']:>12.7f}  {c.real:+.6f}{c.imag:+.6f}i   "
            f"{regime_at(diagram, row['eps'] - step)} / {regime_at(diagram, row['eps'] + step)}"
        )
    print(
        "\nbranches: "
        + "; ".join(
            f"period-{int(k)} ({int((tree.on_branch == b).sum())} points, {s})"
            for b, (k, s) in enumerate(zip(tree.branch_period.values, tree.branch_stop.values))
        )
    )
    fig = figures.plot_continuation_overview(tree, diagram, window=CASCADE_WINDOW)
    fig.savefig(out / "continuation.png", dpi=130)
    tree.to_netcdf(out / "continuation.nc")
    return {
        "compile": compile_s,
        "one": t_one,
        "tree": t_tree,
        "brute": t_brute,
        "continuation": tree,
        "period1": one,
        "diagram": diagram,
    }


if __name__ == "__main__":
    main()
