"""The white-noise schemes on the gear: throughput per step, the steps a period each needs to be stable, and
so the cost of a simulated mesh period.

    python experiments/white_noise_schemes.py [--paths 512] [--periods 8] [--repeats 8] [--record FILE.json]

The gear (eps = 0.3) under Ito white noise on ``eps`` (sigma 0.03), for ``em``, ``milstein`` and ``srk``
(``heun`` integrates Stratonovich SDEs). Each scheme's least stable steps per mesh period comes from its
drift tableau's linear stability limit at the gear's stiffest state (:func:`solvers.max_stable_step`, the
rule the gear's model applies before a run); every scheme is timed at 2048 steps per period, where all are
stable (a diverged path costs less than a live one, so a rate measured beyond the limit is not the
scheme's). Prints the throughput (M path-steps per CPU-second: the process's CPU time over both threads,
best of the repeats, the schemes interleaved) and its ratio to ``em``'s, and the CPU time of one mesh period
of one path at the scheme's least stable step and at the gear's default 256 steps per period (where that
is stable).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from record import recording

import solvers
import stochgear as sg
from stochgear.models.gear.forms import HELICAL

SCHEMES = ("em", "milstein", "srk")  # the Ito schemes (heun integrates Stratonovich SDEs)
TIMED_STEPS = 2048  # steps per period where every scheme is stable
DEFAULT_STEPS = 256


def least_steps(method: str, params: sg.GearParams, eps: float) -> int:
    """The fewest steps per mesh period inside the stability limit of ``method``'s drift tableau."""
    tableau = solvers.METHOD_TABLE[method].tableau
    return math.ceil(params.period / solvers.max_stable_step(tableau, HELICAL.stiffest_eigenvalues(params, eps)))


def main() -> None:  # numpydoc ignore=GL08
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--paths", type=int, default=512)
    parser.add_argument("--periods", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=8)
    parser.add_argument("--record", type=Path, default=None, help="also write the results as a record file (JSON)")
    args = parser.parse_args()
    p, eps, n = sg.GearParams(), 0.3, args.paths
    T = p.period
    x0 = np.tile(HELICAL.equilibrium(p)[:, None], (1, n))
    P, q = HELICAL.parameters(p, np.full(n, eps)), HELICAL.constants(p)
    noise = solvers.WhiteNoiseParam(param=0, sigma=np.full(n, 0.03), realisation=np.arange(n), seed=1)
    steps = args.periods * TIMED_STEPS

    def run(method):  # numpydoc ignore=GL08
        return solvers.solve(
            HELICAL.system, x0, P, q, t_span=(0.0, args.periods * T), method=method, dt=T / TIMED_STEPS, noise=noise
        )

    for method in SCHEMES:  # compile (or load) first, and check that every path stays
        assert np.all(run(method).status == 0), method
    best = dict.fromkeys(SCHEMES, math.inf)
    for _ in range(args.repeats):
        for method in SCHEMES:
            c0 = time.process_time()
            run(method)
            best[method] = min(best[method], time.process_time() - c0)
    rate = {m: n * steps / best[m] / 1e6 for m in SCHEMES}  # CPU time of both threads: path-steps per CPU-second
    rows = []
    for m in SCHEMES:
        least = least_steps(m, p, eps)
        at_least = least / rate[m]  # microseconds of CPU per path and period
        at_default = DEFAULT_STEPS / rate[m] if least <= DEFAULT_STEPS else None
        rows.append(
            [
                m,
                round(rate[m], 1),
                round(rate[m] / rate["em"], 3),
                least,
                round(at_least, 2),
                "refused" if at_default is None else round(at_default, 2),
            ]
        )
    columns = [
        "scheme",
        "M path-steps per CPU-s",
        "ratio to em",
        "least stable steps per period",
        "CPU-us per path-period at the least",
        "CPU-us per path-period at 256",
    ]
    title = "The white-noise schemes on the gear: per step, and per simulated period at a stable step"
    command = f"python experiments/white_noise_schemes.py --paths {n} --periods {args.periods} --repeats {args.repeats}"
    with recording(args.record, title=title, command=command) as tables:
        print("| " + " | ".join(columns) + " |")
        for row in rows:
            print("| " + " | ".join(str(v) for v in row) + " |")
        tables.append(
            {"caption": f"The gear at eps = {eps}, white noise on eps (sigma 0.03)", "columns": columns, "rows": rows}
        )


if __name__ == "__main__":
    main()
