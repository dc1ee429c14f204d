"""Command line: ``stochgear reproduce | bifurcation | simulate``.

Exit codes: 0 success, 2 bad input (the message names the argument), 1 any other failure.

Examples::

    stochgear reproduce --out results            # the paper's deterministic study
    stochgear reproduce --quick --out /tmp/q     # coarse and fast
    stochgear bifurcation --eps 0.3 0.5 81 --initial continue-up --out sweep.nc --plot sweep.png
    stochgear simulate --eps 0.2 --periods 50 --transient 600 --out eps02.nc --plot eps02.png
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="stochgear", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)

    rep = sub.add_parser("reproduce", help="run the paper's deterministic study into --out")
    rep.add_argument("--out", default="results")
    rep.add_argument("--quick", action="store_true", help="coarse grid and short runs")
    rep.add_argument("--no-progress", action="store_true")

    def common(p):
        p.add_argument("--transient", type=int, default=600, help="mesh periods discarded (default 600)")
        p.add_argument("--steps-per-period", type=int, default=256)
        p.add_argument("--method", default="rk4", help="rk4 or dopri5")
        p.add_argument("--model", default="helical", help="helical or spur")
        p.add_argument("--out", help="NetCDF file to write")
        p.add_argument("--plot", help="PNG file to write")

    bif = sub.add_parser("bifurcation", help="bifurcation diagram over eps")
    bif.add_argument("--eps", nargs=3, type=float, metavar=("START", "STOP", "COUNT"), default=(0.0, 1.0, 401))
    bif.add_argument("--record", type=int, default=100, help="mesh periods recorded (default 100)")
    bif.add_argument("--initial", default="fixed", help="fixed, continue-up or continue-down")
    common(bif)

    sim = sub.add_parser("simulate", help="time history at one or more eps")
    sim.add_argument("--eps", nargs="+", type=float, default=[0.2])
    sim.add_argument("--periods", type=int, default=50)
    sim.add_argument("--stride", type=int, default=1)
    common(sim)
    return parser


def _run(args) -> None:
    import stochgear
    from stochgear import figures

    if args.command == "reproduce":
        from stochgear.paper import reproduce

        reproduce(args.out, quick=args.quick, progress=not args.no_progress)
        return
    params = stochgear.GearParams()
    if args.command == "bifurcation":
        start, stop, count = args.eps
        if count != int(count) or count < 1:
            raise ValueError(f"--eps COUNT must be a positive integer; got {count}")
        ds = stochgear.bifurcation(params, np.linspace(start, stop, int(count)), transient=args.transient,
                                   record=args.record, steps_per_period=args.steps_per_period,
                                   method=args.method, initial=args.initial, model=args.model, progress=True)
        fig = figures.plot_bifurcation(ds) if args.plot else None
        labels, counts = np.unique(ds.periodicity.values, return_counts=True)
        print("regimes:", ", ".join(f"{lab}: {n}" for lab, n in zip(labels, counts)))
    else:
        ds = stochgear.simulate(params, args.eps, periods=args.periods, transient=args.transient,
                                steps_per_period=args.steps_per_period, method=args.method,
                                stride=args.stride, model=args.model, progress=True)
        fig = figures.plot_overview(ds, args.eps[0]) if args.plot else None
    print(f"flagged paths: {int((ds.status != 0).sum())} of {ds.status.size}")
    if args.out:
        ds.to_netcdf(args.out)
        print(f"wrote {args.out}")
    if fig is not None:
        fig.savefig(args.plot, dpi=150)
        print(f"wrote {args.plot}")


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    t0 = time.perf_counter()
    try:
        _run(args)
    except ValueError as exc:
        print(f"stochgear: error: {exc}", file=sys.stderr)
        return 2
    print(f"done in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
