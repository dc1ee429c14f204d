"""What the random mesh frequency costs: the gear's phase form against the time-forced gear.

    python experiments/phase_cost.py [--cases 32] [--realisations 8] [--periods 60] [--repeats 5] [--record FILE.json]

A noise on the mesh frequency ``w`` runs the gear's phase form: the mesh phase
``theta`` is one more state, the forcing ``cos(theta)``, ``sin(theta + phi_h)``
is evaluated per path and stage (the time-forced gear evaluates ``cos(w t)``
once per stage for every path) and the section is recorded where the phase
reaches each multiple of ``2 pi`` (a compiled recorder, with the state
interpolated in the step). This runs bifurcation diagrams (section, maxima)
of the helical pair on both, interleaved, and prints the best-of-repeats
wall-clock and CPU times and their ratios:

* ``rk4``: deterministic, ``helical`` against ``helical-phase``;
* ``srk``: white noise on ``eps`` (time-forced) against white noise on ``w``
  (phase form), at the same intensity.

The kernels are compiled (or loaded from the kernel cache) before the timing.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from record import recording

import stochgear as sg
from stochgear.noise.readings import WhiteNoise

# (label, (the time-forced gear, its noise), (the phase form, its noise))
PAIRS = (
    ("rk4, deterministic", ("helical", None), ("helical-phase", None)),
    ("srk, white noise", ("helical", WhiteNoise(0.01, target="eps")), ("helical", WhiteNoise(0.01, target="w"))),
)


def timed(run) -> tuple[float, float]:
    """Wall-clock and CPU seconds of ``run()``."""
    wall, cpu = time.perf_counter(), time.process_time()
    run()
    return time.perf_counter() - wall, time.process_time() - cpu


def main(argv=None) -> None:
    """Time the pairs and print the ratios phase form / time-forced."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=32)
    ap.add_argument("--realisations", type=int, default=8)
    ap.add_argument("--periods", type=int, default=60)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--record", type=Path, default=None, help="also write the results as a record file (JSON)")
    args = ap.parse_args(argv)
    params = sg.GearParams()
    eps = np.linspace(0.2, 0.8, args.cases)
    common = dict(transient=args.periods // 2, record=args.periods - args.periods // 2)
    size = f"{args.cases} eps x {args.realisations} realisations, {args.periods} mesh periods, 256 steps per period"
    command = (
        f"python experiments/phase_cost.py --cases {args.cases} --realisations {args.realisations} "
        f"--periods {args.periods} --repeats {args.repeats}"
    )
    with recording(args.record, title="What the random mesh frequency costs", command=command) as tables:
        print(size)
        print(f"{'':22s} {'time-forced':>22s} {'phase form':>22s} {'ratio':>14s}")
        print(f"{'':22s} {'wall s':>10s} {'CPU s':>11s} {'wall s':>10s} {'CPU s':>11s} {'wall':>6s} {'CPU':>7s}")
        rows = []
        for label, before, after in PAIRS:
            runs = [
                lambda form=form, noise=noise: sg.bifurcation(
                    sg.Gear(params, form), eps, sg.Run(noise=noise, realisations=args.realisations), **common
                )
                for form, noise in (before, after)
            ]
            for run in runs:  # compile or load, and warm
                run()
            best = [[np.inf, np.inf], [np.inf, np.inf]]
            for _ in range(args.repeats):
                for i, run in enumerate(runs):  # interleaved
                    wall, cpu = timed(run)
                    best[i] = [min(best[i][0], wall), min(best[i][1], cpu)]
            (w0, c0), (w1, c1) = best
            print(f"{label:22s} {w0:10.3f} {c0:11.3f} {w1:10.3f} {c1:11.3f} {w1 / w0:6.3f} {c1 / c0:7.3f}")
            rows.append([label, *(round(v, 3) for v in (w0, c0, w1, c1, w1 / w0, c1 / c0))])
        columns = ["run", "time-forced wall s", "CPU s", "phase form wall s", "CPU s", "ratio wall", "ratio CPU"]
        tables.append({"caption": f"bifurcation diagrams, {size}", "columns": columns, "rows": rows})


if __name__ == "__main__":
    main()
