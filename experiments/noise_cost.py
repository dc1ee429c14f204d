"""What each added noise costs per path-step: the gear under one, two and three white noises, and with an
OU parameter beside them.

    python experiments/noise_cost.py [--paths 512] [--periods 40] [--repeats 5] [--record FILE.json]

Runs the gear (eps = 0.3, 256 steps per mesh period for srk, 1536 for em,
which is unstable below about 1347) under white noise on ``eps``, then on
``eps`` and ``FT``, then on ``eps``, ``FT`` and ``Fe``, and the same with an
OU ``z55`` added, for ``em`` and ``srk``. Every configuration runs in the same
compiled kernel (the noises are kernel arguments), so nothing is compiled
between them. Prints the throughput (M path-steps/s, best of the repeats, by
the wall clock and by the process's CPU time) and the added cost of each
configuration over the scalar one in nanoseconds per path-step (CPU time,
both threads).

For the scalar throughput against the engine before the noises became
arguments: ``python experiments/engine_ab.py --before REV``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from record import recording

import solvers
import stochgear as sg
from stochgear.models.gear.forms import HELICAL

ROWS = {name: HELICAL.system.param_names.index(name) for name in ("eps", "FT", "Fe", "z55")}
CONFIGS = (
    ("eps", ("eps",), ()),
    ("eps + FT", ("eps", "FT"), ()),
    ("eps + FT + Fe", ("eps", "FT", "Fe"), ()),
    ("eps + OU z55", ("eps",), ("z55",)),
    ("eps + FT + Fe + OU z55", ("eps", "FT", "Fe"), ("z55",)),
)
SIGMA = {"eps": 0.03, "FT": 0.02, "Fe": 0.02, "z55": 0.005}


def _noises(white: tuple, ou: tuple, n: int, T: float) -> list:
    real = np.arange(n)
    out = [solvers.WhiteNoiseParam(ROWS[k], np.full(n, SIGMA[k]), real, 1) for k in white]
    return out + [solvers.OUParam(ROWS[k], np.full(n, SIGMA[k]), 2 * T, real, 1) for k in ou]


def measure(method: str, n: int, periods: int, repeats: int) -> list[tuple[str, float, float]]:
    """``(configuration, wall rate, CPU rate)`` in M path-steps/s for ``method``, best of ``repeats``."""
    p = sg.GearParams()
    T = p.period
    spp = 1536 if method == "em" else 256
    x0 = np.tile(HELICAL.equilibrium(p)[:, None], (1, n))
    P, q = HELICAL.parameters(p, np.full(n, 0.3)), HELICAL.constants(p)
    rows = []
    for label, white, ou in CONFIGS:
        noise = _noises(white, ou, n, T)
        solvers.solve(HELICAL.system, x0, P, q, t_span=(0.0, T), method=method, dt=T / spp, noise=noise)  # warm
        walls, cpus = [], []
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            solvers.solve(HELICAL.system, x0, P, q, t_span=(0.0, periods * T), method=method, dt=T / spp, noise=noise)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        steps = n * periods * spp
        rows.append((label, steps / min(walls) / 1e6, steps / min(cpus) / 1e6))
    return rows


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--paths", type=int, default=512)
    parser.add_argument("--periods", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--record", type=Path, default=None, help="also write the results as a record file (JSON)")
    args = parser.parse_args(argv)
    if min(args.paths, args.periods, args.repeats) < 1:
        parser.error("--paths, --periods and --repeats must be >= 1")
    command = f"python experiments/noise_cost.py --paths {args.paths} --periods {args.periods} --repeats {args.repeats}"
    with recording(args.record, title="What each added noise costs", command=command) as tables:
        for method in ("em", "srk"):
            rows = measure(method, args.paths, args.periods, args.repeats)
            base = rows[0][2]
            print(f"\n{method}: M path-steps/s (wall, CPU), the CPU cost per path-step added to white noise on eps")
            table = []
            for label, wall, cpu in rows:
                extra = (1e3 / cpu - 1e3 / base) if label != rows[0][0] else 0.0
                print(f"  {label:<24} wall {wall:7.1f}  cpu {cpu:7.1f}  +{extra:6.1f} ns per path-step")
                table.append([label, round(wall, 1), round(cpu, 1), round(extra, 1)])
            columns = ["noises", "M path-steps/s (wall)", "M path-steps/s (CPU)", "added ns per path-step (CPU)"]
            caption = f"{method}, {args.paths} paths x {args.periods} periods"
            tables.append({"caption": caption, "columns": columns, "rows": table})


if __name__ == "__main__":
    main()
