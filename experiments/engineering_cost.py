"""What the engineering analyses cost beside the runs they replace, measured in one run on the same gear paths.

* **Crossing rates** (:func:`stochgear.crossing_rate`): the crossings counted at every step, the moments and the
  joint histogram streamed, against :func:`stochgear.stationary_statistics` over the same paths and periods
  (which streams more quantities), and against :func:`stochgear.first_passage`, which finds the first crossing
  only. Printed: the wall time of each (warm kernels, the best of ``--repeats``) and the ratios.
* **Fatigue** (:func:`stochgear.fatigue`): the mesh force recorded at every step and counted by rainflow and
  three spectral methods, against :func:`stochgear.simulate` storing every state at every step over the same
  periods, and against the recording alone. Printed: the wall times and the ratios.
* **Run-up** (:func:`stochgear.run_up`): the driven phase form's sweep against a phase-form
  :func:`stochgear.simulate` of as many steps at a constant speed. Printed: M path-steps/s of each.

Every kernel is compiled (or loaded) once before the timing. Run: ``python experiments/engineering_cost.py
[--repeats 3] [--record docs/benchmarks/engineering_cost.json]`` (about two minutes here with the kernels cached).
"""

import argparse
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import recording  # noqa: E402

import stochgear as sg  # noqa: E402
from stochgear.analysis.damage import fatigue, load_history  # noqa: E402
from stochgear.core.problem import build_problem  # noqa: E402
from stochgear.noise import WhiteNoise  # noqa: E402


def best(call, repeats: int) -> tuple[float, object]:
    """The smallest wall time of ``repeats`` calls after one warm-up call, and the last result."""
    result = call()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = call()
        times.append(time.perf_counter() - t0)
    return min(times), result


def crossing_costs(repeats: int) -> list:
    eps, params = [0.2, 0.3, 0.35, 0.4], sg.GearParams()
    run = sg.Run(noise=WhiteNoise(0.1, target="eps"), realisations=32, seed=1)
    averaging = sg.Averaging(transient=100, periods=300)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        rates, _ = best(lambda: sg.crossing_rate(params, eps, run, direction="down", averaging=averaging), repeats)
        stats, _ = best(lambda: sg.stationary_statistics(params, eps, run, averaging=averaging), repeats)
        passage, _ = best(lambda: sg.first_passage(params, eps, run, periods=300, transient=100), repeats)
    paths = len(eps) * 32
    print(
        f"crossing rates ({paths} paths, 400 periods): {rates:.2f} s; stationary statistics {stats:.2f} s "
        f"(x{rates / stats:.2f}); first passage {passage:.2f} s (x{rates / passage:.2f})"
    )
    return [
        ["crossing_rate", f"{rates:.2f}", "1"],
        ["stationary_statistics", f"{stats:.2f}", f"{rates / stats:.2f}"],
        ["first_passage", f"{passage:.2f}", f"{rates / passage:.2f}"],
    ]


def fatigue_costs(repeats: int) -> list:
    params, eps = sg.GearParams(), [0.2, 0.5]
    run = sg.Run(realisations=1)
    counted, ds = best(lambda: fatigue(params, eps, run, averaging=sg.Averaging(50, 400)), repeats)
    stored, _ = best(lambda: sg.simulate(params, eps, run, periods=400, transient=50), repeats)
    problem = build_problem(params, eps, run)
    force = problem.system.quantity_index("mesh_force")
    points = 400 * problem.steps_per_period + 1
    recorded, _ = best(lambda: load_history(problem, force, 50 * problem.period, 1, points, False), repeats)
    print(
        f"fatigue (2 paths, 400 periods, every step): {counted:.2f} s, of which recording the force {recorded:.2f} s "
        f"and counting {counted - recorded:.2f} s; simulate storing every state {stored:.2f} s "
        f"(x{counted / stored:.2f})"
    )
    return [
        ["fatigue", f"{counted:.2f}", "1"],
        ["of which the force recorded in the kernel", f"{recorded:.2f}", f"{counted / recorded:.2f}"],
        ["simulate (every state stored)", f"{stored:.2f}", f"{counted / stored:.2f}"],
    ]


def run_up_costs(repeats: int) -> list:
    params = sg.GearParams()
    ramp = sg.Profile.ramp(0.30, 0.55, rate=2e-4)
    gear = sg.Gear(params, "helical-phase")
    run = sg.Run(realisations=256)
    swept, ds = best(lambda: sg.run_up(gear, [0.2], run, profiles=ramp), repeats)
    periods = int(ramp.duration / gear.driven(ramp).period)
    constant, _ = best(lambda: sg.simulate(gear, [0.2], run, periods=periods, stride=256), repeats)
    steps = 256 * ramp.duration / (gear.driven(ramp).period / 256)
    steps_constant = 256 * periods * 256
    a, b = steps / swept / 1e6, steps_constant / constant / 1e6
    print(
        f"run-up (256 paths, {ramp.duration:.0f} time units): {a:.1f} M path-steps/s; "
        f"phase-form simulate at constant speed {b:.1f} M path-steps/s (x{a / b:.2f})"
    )
    return [["run_up (driven form)", f"{a:.1f}", f"{a / b:.2f}"], ["simulate (phase form)", f"{b:.1f}", "1"]]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--record", default=None, help="write the results as a record file (JSON)")
    args = parser.parse_args(argv)
    command = "python experiments/engineering_cost.py" + (f" --repeats {args.repeats}" if args.repeats != 3 else "")
    with recording(args.record, title="The engineering analyses' cost", command=command) as tables:
        tables.append(
            {
                "caption": "crossing rates beside the analyses they extend (s, warm kernels; ratio to crossing_rate's)",
                "columns": ["analysis", "wall time (s)", "crossing_rate / this"],
                "rows": crossing_costs(args.repeats),
            }
        )
        tables.append(
            {
                "caption": "fatigue beside storing every state (s)",
                "columns": ["call", "wall time (s)", "fatigue / this"],
                "rows": fatigue_costs(args.repeats),
            }
        )
        tables.append(
            {
                "caption": "run-up's driven form beside the phase form at a constant speed",
                "columns": ["call", "M path-steps/s", "ratio"],
                "rows": run_up_costs(args.repeats),
            }
        )


if __name__ == "__main__":
    main()
