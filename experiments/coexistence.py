"""The gear's coexisting attractors, and the speed of finding them.

    python experiments/coexistence.py [--out results/coexistence] [--quick]
    python experiments/coexistence.py --benchmark [--grid 200]

The study (:func:`stochgear.paper.coexistence.coexistence_study`): the basins on the (x9, x10) plane at a
few eps of the hysteresis band, the basin fractions of random starts across eps beside the folds
located by continuation, and the mean residence time on the non-impacting orbit against sigma under
each reading. Writes the figures, the Datasets and coexistence.md into --out and prints the section.

``--benchmark`` times, in one process:

1. the basins of the gear at eps = 0.35 on a ``grid x grid`` plane (200 x 200: 40 000 paths, 1000
   transient + 32 recorded periods, rk4 at 256 steps a period), warm (its kernel loaded first on a
   small grid), with its throughput in path-steps per second;
2. the same engine on the same paths without the identification: the bare kernel's throughput, so
   the ratio is what the recording and the grouping cost;
3. the reference: ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-6, atol 1e-9; the drift is the same
   compiled function) on 4 of the starts, extrapolated linearly to the grid;
4. the basin-fraction continuation over the hysteresis band (eps 0.26 ... 0.43 by 0.01, 256 starts
   each).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import solvers
import stochgear as sg
from stochgear.analysis.basin import basin_fractions, basins
from stochgear.core.outputs import run_study
from stochgear.core.problem import build_problem
from stochgear.paper import coexistence

TRANSIENT, RECORD = 1000, 32


def benchmark(grid: int) -> None:
    params = sg.GearParams()
    axes = dict(x=("x9", np.linspace(-1.0, 3.0, grid)), y=("x10", np.linspace(-1.5, 1.5, grid)))
    basins(
        params,
        0.35,
        x=("x9", np.linspace(-1, 3, 4)),
        y=("x10", np.linspace(-1.5, 1.5, 4)),
        settle=sg.Settle(transient=2, record=4, max_period=2),
    )
    n = grid * grid
    steps = n * (TRANSIENT + RECORD + 1) * 256
    t0 = time.perf_counter()
    ds = basins(params, 0.35, settle=sg.Settle(transient=TRANSIENT, record=RECORD), **axes)
    t_basins = time.perf_counter() - t0
    print(f"1. basins {grid} x {grid} at eps 0.35: {t_basins:.1f} s, {steps / t_basins / 1e6:.1f} M path-steps/s")
    print(f"   attractors: {list(zip(ds.kind.values, np.round(ds.fraction.values, 4)))}")

    problem = build_problem(params, [0.35], run=sg.Run(realisations=n))
    x0 = np.repeat(problem.x0, n, axis=1)
    gx, gy = np.meshgrid(axes["x"][1], axes["y"][1])
    x0[8], x0[9] = gx.ravel(), gy.ravel()
    t0 = time.perf_counter()
    problem.run((TRANSIENT + RECORD + 1) * problem.period, x0=x0)
    t_bare = time.perf_counter() - t0
    print(f"2. the bare kernel on the same paths: {t_bare:.1f} s; basins / bare = {t_basins / t_bare:.3f}")

    P = problem.path_parameters([0])[0][:, 0]
    t0 = time.perf_counter()
    for j in range(4):
        solvers.solve_ivp_path(
            problem.system,
            x0[:, j * (n // 4)],
            P,
            problem.constants,
            (0.0, (TRANSIENT + RECORD) * problem.period),
            t_eval=(TRANSIENT + np.arange(RECORD)) * problem.period,
            method="RK45",
            rtol=1e-6,
            atol=1e-9,
        )
    t_ref = (time.perf_counter() - t0) / 4 * n
    print(
        f"3. solve_ivp RK45 on 4 starts, extrapolated to {n}: {t_ref:.0f} s; basins are {t_ref / t_basins:.0f}x faster"
    )

    band = np.round(np.arange(0.26, 0.435, 0.01), 2)
    box = {"x9": (-1.0, 3.0), "x10": (-1.5, 1.5)}
    t0 = time.perf_counter()
    fr = basin_fractions(params, band, starts=box, samples=256, settle=sg.Settle(transient=TRANSIENT, record=RECORD))
    t_fr = time.perf_counter() - t0
    print(f"4. basin fractions over the band, {band.size} eps x 256 starts: {t_fr:.1f} s")
    print(f"   attractors followed: {fr.sizes['attractor']}, unsettled starts at most {float(fr.unsettled.max()):.3f}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/coexistence")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--benchmark", action="store_true", help="time the basins and the fraction continuation")
    parser.add_argument("--grid", type=int, default=200, help="starts per axis of the benchmark's basins")
    args = parser.parse_args(argv)
    if args.benchmark:
        return benchmark(args.grid)
    return run_study(coexistence.coexistence_study, args.out, coexistence.QUICK if args.quick else coexistence.FULL)


if __name__ == "__main__":
    main()
