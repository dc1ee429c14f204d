"""Strong scaling of a chunked sweep on 1 and 2 local Dask workers, and a projection of the full study.

The same sweep (a fixed number of chunks) runs on a LocalCluster of 1 worker
process and of 2, one thread each, and here in this process on every core.
The kernel is prepared here first (compiled into the disk kernel cache, or
loaded from it when an earlier run left it there); each worker then loads it
from the same cache (its load time is reported apart). Then the cost of one
path-period of each reading is measured on one thread, and the wall time of
the full comparison study (1000 eps x 1000 realisations x 4 readings x 5
sigmas, 600 + 100 mesh periods) on N workers sharing one cache is projected
from it:

    T(N) = compile + load + sum_readings paths_r * periods * c_r / (N * E),

with ``compile`` the kernels compiled once (one per noise kind) and ``load``
the time a worker takes to load them (the workers load side by side),

``c_r`` the measured cost per path-period on one worker thread and ``E``
the parallel efficiency measured at 2 workers (``T1 / (2 T2)``), taken as
constant: the chunks are independent, and with about 10^4 chunks of a few
seconds each the scheduler's per-task overhead (milliseconds) is negligible.

    python experiments/scaling.py            # about 6 minutes
    python experiments/scaling.py --quick    # smaller sweep, the constant-sample reading's cost only
    python experiments/scaling.py --record docs/benchmarks/scaling.json
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numba
import numpy as np
from record import recording

from solvers import kernel_cache
from stochgear.runs.sweep import SweepConfig, chunk_cost, compute_chunk, local_cluster, run_sweep

FULL_STUDY = dict(eps=1000, realisations=1000, readings=4, sigmas=5, periods=600 + 100)


def _tiny(config: SweepConfig) -> SweepConfig:
    """One short path of the same kernel variant: what compiling it takes."""
    return dataclasses.replace(config, eps=config.eps[:1], realisations=1, transient=1, record=2)


def _warm(client, config: SweepConfig) -> float:
    """Prepare the kernel on every worker (one tiny chunk each: a load from the shared cache); the wall time."""
    tiny = _tiny(config)
    t = time.perf_counter()
    workers = list(client.scheduler_info()["workers"])
    futures = [client.submit(compute_chunk, tiny, tiny.chunks()[0], workers=[w], pure=False) for w in workers]
    client.gather(futures)
    return time.perf_counter() - t


def _on_cluster(config: SweepConfig, workers: int) -> dict:
    with local_cluster(workers) as client:
        load_s = _warm(client, config)
        t = time.perf_counter()
        run = run_sweep(config, client=client)
        wall = time.perf_counter() - t
        client.cluster.close()
    return {"wall": wall, "load": load_s, "dataset": run.dataset}


def _cost_per_path_period(name: str, sigma: float, quick: bool) -> float:
    """Seconds per path-period of one reading on one engine thread (kernel compiled first, not timed)."""
    eps = np.linspace(0.3, 0.7, 4)
    cfg = SweepConfig(
        eps=eps,
        sigmas=(sigma,),
        readings=(name,),
        realisations=16 if quick else 32,
        transient=20 if quick else 60,
        record=20,
        eps_chunk=4,
        realisation_chunk=64,
    )
    warm = _tiny(cfg)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        run_sweep(warm)
        run = run_sweep(cfg)
    finally:
        numba.set_num_threads(threads)
    return chunk_cost(run, cfg)["seconds_per_path_period"]


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--record", type=Path, default=None, help="also write the results as a record file (JSON)")
    args = ap.parse_args(argv)
    command = "python experiments/scaling.py" + (" --quick" if args.quick else "")
    with recording(args.record, title="Strong scaling of a sweep", command=command) as tables:
        result = _measure(args.quick)
        tables += _tables(result)
    return result


def _tables(result: dict) -> list[dict]:
    """The record's tables: the sweep's wall times, the cost per path-period, the projection."""
    walls = [
        ["1 Dask worker (1 thread)", round(result["one"], 2), 1.0],
        ["2 Dask workers (1 thread each)", round(result["two"], 2), round(result["speedup"], 2)],
        ["this process, every core", round(result["here"], 2), round(result["one"] / result["here"], 2)],
    ]
    costs = [[r, round(c * 1e6, 1)] for r, c in result["costs"].items()]
    projection = [[n, round(h, 1), round(h / 24, 2)] for n, h in result["projection_hours"].items()]
    return [
        {"caption": "the same sweep on 1 and 2 workers", "columns": ["run", "wall s", "speed-up"], "rows": walls},
        {"caption": "cost per path-period on one thread", "columns": ["reading", "us"], "rows": costs},
        {"caption": "projection of the full study", "columns": ["workers", "hours", "days"], "rows": projection},
    ]


def _measure(quick: bool) -> dict:
    """The measurements and the projection (module docstring), printed as they come."""
    config = SweepConfig(
        eps=np.linspace(0.3, 0.7, 16 if quick else 32),
        sigmas=(0.03,),
        readings=("constant",),
        realisations=8 if quick else 32,
        transient=60 if quick else 400,
        record=40 if quick else 100,
        eps_chunk=4,
        realisation_chunk=8 if quick else 16,
    )
    n_chunks = len(config.chunks())
    print(
        f"sweep: {config.path_count} paths in {n_chunks} chunks of {config.eps_chunk * config.realisation_chunk} "
        f"paths, {config.transient + config.record} mesh periods each, constant-sample reading"
    )

    misses = kernel_cache.STATS["misses"]
    t = time.perf_counter()
    run_sweep(_tiny(config))  # compile here first (or load, if an earlier run left the kernel in the cache)
    prepare_s = time.perf_counter() - t
    compiled = kernel_cache.STATS["misses"] > misses
    print(
        f"kernel {'compiled' if compiled else 'loaded from the cache'} here in {prepare_s:.1f} s "
        f"({kernel_cache.cache_directory()})"
    )
    t = time.perf_counter()
    here = run_sweep(config)
    t_here = time.perf_counter() - t
    one = _on_cluster(config, 1)
    two = _on_cluster(config, 2)
    same = one["dataset"].identical(here.dataset) and two["dataset"].identical(here.dataset)
    speedup = one["wall"] / two["wall"]
    efficiency = speedup / 2
    per_chunk = one["wall"] / n_chunks
    print(f"\n{'run':<34}{'wall s':>9}{'load s':>9}{'ratio to 1 worker':>19}")
    print(f"{'1 Dask worker (1 thread)':<34}{one['wall']:>9.2f}{one['load']:>9.1f}{1.0:>19.2f}")
    print(f"{'2 Dask workers (1 thread each)':<34}{two['wall']:>9.2f}{two['load']:>9.1f}{speedup:>19.2f}")
    print(
        f"{'this process, ' + str(numba.get_num_threads()) + ' engine threads':<34}{t_here:>9.2f}{'':>9}"
        f"{one['wall'] / t_here:>19.2f}"
    )
    print(
        f"speed-up 1 -> 2 workers {speedup:.2f}x, parallel efficiency {efficiency:.2f}; "
        f"{per_chunk:.2f} s per chunk on one worker; results bitwise identical: {same}"
    )
    if speedup < 1.2:
        print(
            f"note: {per_chunk:.2f} s per chunk is too little work to resolve the speed-up on this machine "
            "(task overhead and other load dominate); the projection below uses the efficiency as measured"
        )

    sigma = 0.03
    readings = ("constant",) if quick else ("constant", "per-cycle", "coloured", "white")
    costs = {r: _cost_per_path_period(r, sigma, quick) for r in readings}
    print("\ncost per path-period on one thread (kernel compiled first):")
    for r, c in costs.items():
        print(f"  {r:<10} {c * 1e6:8.1f} us")
    mean_cost = float(
        np.mean([costs.get(r, costs["constant"]) for r in ("constant", "per-cycle", "coloured", "white")])
    )
    paths_per_reading = FULL_STUDY["eps"] * FULL_STUDY["realisations"] * FULL_STUDY["sigmas"]
    work = paths_per_reading * FULL_STUDY["periods"] * mean_cost * FULL_STUDY["readings"]
    # one kernel per noise kind (piecewise, OU, white): compiled once into the shared cache, loaded by each worker
    kinds = 1 if quick else 3
    recorded = kernel_cache.typical_compile_seconds("kernels._fixed_step_kernel.locals.run_chunk")
    compile_s = (prepare_s if compiled or recorded is None else recorded) * kinds  # when loaded: as it compiled
    setup_s = compile_s + max(one["load"], two["load"]) * kinds
    print(
        f"\nprojection of the full study ({FULL_STUDY['eps']} eps x {FULL_STUDY['realisations']} realisations x "
        f"{FULL_STUDY['readings']} readings x {FULL_STUDY['sigmas']} sigmas, {FULL_STUDY['periods']} periods; "
        f"{work / 3600:.0f} worker-hours of integration" + (", the constant cost for every reading)" if quick else ")")
    )
    print(f"{'workers':>8}{'hours':>10}{'days':>8}")
    projection = {}
    for n in (1, 2, 16, 64, 256, 1024):
        eff = 1.0 if n == 1 else efficiency
        hours = (setup_s + work / (n * eff)) / 3600
        projection[n] = hours
        print(f"{n:>8}{hours:>10.1f}{hours / 24:>8.2f}")
    return {
        "one": one["wall"],
        "two": two["wall"],
        "here": t_here,
        "speedup": speedup,
        "costs": costs,
        "efficiency": efficiency,
        "compile_s": compile_s,
        "setup_s": setup_s,
        "work_s": work,
        "projection_hours": projection,
        "identical": same,
    }


if __name__ == "__main__":
    main()
