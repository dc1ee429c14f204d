"""What the safety checks cost, each against the work it guards, measured in one run.

* **Kernel cache**: loading a warm entry now reads its files whole, checks their owner and permissions, and
  verifies their SHA-256 before unpickling. Printed: the hashing time of every entry the gear's first
  result loads, against the total load time of that result in a fresh process (``STATS["load_seconds"]``),
  and against that process's wall time.
* **Sweep store**: a resume reads every chunk file whole and checks it against its digest. Printed: the time
  of :meth:`SweepStore.done` on a finished store, against the time the chunks took to compute.
* **User systems**: the first use of a ``Model`` checks its derivatives against central differences through
  bounds-checked copies of its functions. Printed: the check's time (with those compiles) for the Duffing
  oscillator, against the first analysis's wall time in the same fresh state (the kernel compile included).

Run: ``python experiments/safety_cost.py`` (about two minutes here; ``--quick`` for a smaller sweep).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FIRST_RESULT = """
import json, time
t0 = time.perf_counter()
import stochgear as sg
from solvers import cache_files, kernel_cache
checking = [0.0, 0]
_unframe = cache_files.unframe
def unframe(raw):  # the digest check of every file a load reads, timed
    t = time.perf_counter()
    out = _unframe(raw)
    checking[0] += time.perf_counter() - t
    checking[1] += len(raw)
    return out
cache_files.unframe = unframe
sg.simulate(sg.GearParams(), 0.2, periods=5, progress=False)
print(json.dumps({"wall": time.perf_counter() - t0, "load": kernel_cache.STATS["load_seconds"],
                  "hits": kernel_cache.STATS["hits"], "check": checking[0], "bytes": checking[1]}))
"""

SYSTEM_CHECK = """
import json, time
import numpy as np
t0 = time.perf_counter()
from solvers.system_check import check_system
from stochgear.models.examples import duffing
model = duffing()
x = np.column_stack([model.x0, model.x0 + 0.1])
check_system(model.system, x, model.params, model.constants)
checked = time.perf_counter() - t0
import stochgear as sg
t1 = time.perf_counter()
sg.lyapunov(sg.Model(model.system, params=model.params, constants=model.constants, period=model.period,
                     x0=model.x0, check=False), periods=20, progress=False)
print(json.dumps({"check": checked, "analysis": time.perf_counter() - t1}))
"""


def _fresh(code: str, cache: str) -> dict:
    env = dict(os.environ, STOCHGEAR_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def kernel_cache_cost() -> None:
    from solvers import kernel_cache

    cache = str(kernel_cache.cache_directory())
    _fresh(FIRST_RESULT, cache)  # warm
    runs = sorted((_fresh(FIRST_RESULT, cache) for _ in range(5)), key=lambda r: r["wall"])
    mid = runs[2]
    print(
        f"kernel cache: {mid['hits']} entries loaded ({mid['bytes'] / 2**20:.2f} MiB); checking their digests "
        f"{mid['check'] * 1e3:.2f} ms of the loads' {mid['load'] * 1e3:.1f} ms "
        f"(ratio {mid['check'] / mid['load']:.3f}) "
        f"and of the first result's {mid['wall']:.2f} s (ratio {mid['check'] / mid['wall']:.4f}); the median of 5 "
        "fresh processes"
    )


def store_cost(quick: bool) -> None:
    import numpy as np

    from stochgear.runs.store import SweepStore
    from stochgear.runs.sweep import SweepConfig, run_sweep

    config = SweepConfig(
        eps=np.linspace(0.3, 0.6, 8 if quick else 24),
        sigmas=(0.02,),
        readings=("constant", "per-cycle"),
        realisations=4,
        transient=50,
        record=32,
        eps_chunk=2,
        seed=1,
    )
    with tempfile.TemporaryDirectory() as folder:
        t = time.perf_counter()
        run_sweep(config, Path(folder) / "store")
        computed = time.perf_counter() - t
        store = SweepStore(Path(folder) / "store", config)
        t = time.perf_counter()
        found = store.done()
        checking = time.perf_counter() - t
    print(
        f"sweep store: checking {len(found)} chunks on resume {checking:.2f} s, the sweep {computed:.1f} s "
        f"(ratio {checking / computed:.3f})"
    )


def system_check_cost() -> None:
    from solvers import kernel_cache

    got = _fresh(SYSTEM_CHECK, str(kernel_cache.cache_directory()))
    print(
        f"user system: the first-use check of the Duffing oscillator {got['check']:.2f} s, its first analysis "
        f"{got['analysis']:.2f} s (ratio {got['check'] / got['analysis']:.2f}); once per system and machine"
    )


def main(argv=None) -> None:
    """Print the three costs.

    Parameters
    ----------
    argv : list of str or None
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a smaller sweep")
    args = parser.parse_args(argv)
    kernel_cache_cost()
    store_cost(args.quick)
    system_check_cost()


if __name__ == "__main__":
    main()
