"""The engine of this tree against an earlier commit's: kernel throughput and the diagram with the LLE, interleaved.

    python experiments/engine_ab.py --before REV [--rounds 4]

For a change to the engine: checks ``REV`` out in a temporary git worktree and
runs the same measurement, in fresh processes taken in turn, in the worktree
(before) and in this tree (after), each with its own kernel cache (so the
kernels are compiled, or loaded, not timed). Prints per round the throughput
of the gear's rk4, em and srk kernels and of rk4 with one tangent vector
(M path-steps/s, 512 paths x 60 periods, best of 5), and the wall time of a
64-eps diagram with the LLE (best of 3); then the best of all rounds and the
ratio after / before. The rates are given twice: by the wall clock, and by the
process's CPU time (both threads), which does not count the time the machine
gives to other work and so varies less on a shared machine. Both trees must give the same results too:
``--compare`` also requires the final states of each kernel's run to be the
same bits in both.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

# the gear batch both benchmarks time: 512 paths at eps = 0.3, white noise on eps (sigma 0.03), `periods`
# forcing periods of 256 steps; self-contained, so that it runs in any tree of the A/B comparison
GEAR_BATCH = """
import json, sys, time
import numpy as np
import solvers
import stochgear as sg
HELICAL = sg.HELICAL  # the same name in every tree
p = sg.GearParams()
T = p.period
n, periods, spp = 512, {periods}, 256
x0 = np.tile(HELICAL.equilibrium(p)[:, None], (1, n))
P = HELICAL.parameters(p, np.full(n, 0.3))
q = HELICAL.constants(p)
noise = solvers.WhiteNoiseParam(param=0, sigma=np.full(n, 0.03), realisation=np.arange(n), seed=1)
"""

TIMED = """
tangent = solvers.Tangent(vectors=1, interval=T, start=0.0, count=periods - 1)
out, bits = {}, {}
# the recorders' keyword of this tree's solve: record=[...] since 0.2, tangent= before
tangent_kw = {"record": [tangent]} if hasattr(solvers, "Options") else {"tangent": tangent}
for label, method, kw in (("rk4", "rk4", {}), ("em", "em", {"noise": noise}), ("srk", "srk", {"noise": noise}),
                          ("rk4 + tangent", "rk4", tangent_kw)):
    times, cpus = [], []
    for _ in range(5):
        t0, c0 = time.perf_counter(), time.process_time()
        sol = solvers.solve(HELICAL.system, x0, P, q, t_span=(0.0, periods * T), method=method, dt=T / spp, **kw)
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    bits[label] = sol.final_state.tobytes().hex()
    out[label] = n * periods * spp / min(times) / 1e6
    out[label + " cpu"] = n * periods * spp / min(cpus) / 1e6
eps = np.linspace(0.2, 0.9, 64)
sg.bifurcation(p, eps[:2], transient=10, record=10, lyapunov=True)
times = []
for _ in range(3):
    t0 = time.perf_counter()
    sg.bifurcation(p, eps, transient=200, record=50, lyapunov=True)
    times.append(time.perf_counter() - t0)
out["diagram + LLE s"] = min(times)
print(json.dumps({"rates": out, "bits": bits}))
"""
MEASURE = GEAR_BATCH.format(periods=60) + TIMED

RATES = ("rk4", "em", "srk", "rk4 + tangent")


def _measure(tree: Path, cache: Path) -> dict:
    env = dict(os.environ, STOCHGEAR_CACHE_DIR=str(cache), PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, "-c", MEASURE], cwd=tree, env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--before", required=True, help="the commit (or branch, tag) to compare against")
    parser.add_argument("--rounds", type=int, default=4, help="interleaved rounds of fresh processes (default 4)")
    parser.add_argument("--compare", action="store_true", help="also require the same bits from both trees")
    parser.add_argument(
        "--caches", type=Path, default=None, help="keep the two kernel caches in DIR/before and DIR/after (reruns load)"
    )
    parser.add_argument("--record", type=Path, default=None, help="also write the table as a record file (JSON)")
    args = parser.parse_args(argv)
    if args.rounds < 1:
        parser.error("--rounds must be >= 1")
    with tempfile.TemporaryDirectory() as tmp:
        worktree = Path(tmp) / "before"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(worktree), args.before], check=True)
        try:
            trees = {"before": worktree, "after": ROOT}
            caches = {name: (args.caches or Path(tmp)) / name for name in trees}
            for name in trees:  # compile (or load) every kernel once, untimed
                _measure(trees[name], caches[name])
            runs = {name: [] for name in trees}
            for r in range(args.rounds):
                for name in trees:
                    result = _measure(trees[name], caches[name])
                    runs[name].append(result)
                    rates = ", ".join(f"{k} {v:.1f}" for k, v in result["rates"].items() if k in RATES)
                    print(
                        f"round {r + 1} {name:<6}: {rates} M path-steps/s; "
                        f"diagram + LLE {result['rates']['diagram + LLE s']:.3f} s"
                    )
            print(
                f"\nbest of {args.rounds} rounds, after / before (> 1: faster; for the diagram, before / after), "
                "and the median of the rounds' ratios:"
            )
            rows = []
            for key in (*RATES, *(f"{k} cpu" for k in RATES), "diagram + LLE s"):
                b = np.array([run["rates"][key] for run in runs["before"]])
                a = np.array([run["rates"][key] for run in runs["after"]])
                if key.endswith(" s"):  # a time: smaller is faster
                    best_b, best_a, ratio, rounds = b.min(), a.min(), b.min() / a.min(), b / a
                else:
                    best_b, best_a, ratio, rounds = b.max(), a.max(), a.max() / b.max(), a / b
                print(
                    f"  {key:<20} before {best_b:7.3f}  after {best_a:7.3f}  ratio {ratio:.3f}  "
                    f"median of rounds {np.median(rounds):.3f}"
                )
                rows.append([key, round(best_b, 3), round(best_a, 3), round(ratio, 3), round(np.median(rounds), 3)])
            same = runs["before"][0]["bits"] == runs["after"][0]["bits"]
            print(f"\nsame bits from both trees (the final states of each kernel's run): {same}")
            if args.record is not None:
                from record import write_record

                caption = (
                    f"this tree against {args.before}: best of {args.rounds} rounds (M path-steps/s; the diagram "
                    f"with the LLE in seconds); ratio > 1: faster; same bits from both trees: {same}"
                )
                columns = ["measure", "before", "after", "ratio", "median of rounds"]
                write_record(
                    args.record,
                    title="The engine against an earlier commit",
                    command=f"python experiments/engine_ab.py --before {args.before} --rounds {args.rounds}",
                    tables=[{"caption": caption, "columns": columns, "rows": rows}],
                )
                print(f"record written to {args.record}")
            if args.compare and not same:
                raise SystemExit("the two trees give different results")
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(worktree)], check=False)


if __name__ == "__main__":
    main()
