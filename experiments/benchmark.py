"""Throughput of the gear RK4 kernel and wall time of the paper diagram, beside scipy's solve_ivp.

    python experiments/benchmark.py [--quick]

Measures, in one process:
1. the paper diagram (401 eps, 600 transient + 100 recorded mesh periods, 256 RK4
   steps per period, Poincare and maxima recorders): cold (first call, compilation
   included) and warm (best of repeats);
2. the bare RK4 kernel throughput in million path-steps per second (512 paths,
   no recorders, best of repeats);
3. the reference: scipy.integrate.solve_ivp RK45 (rtol 1e-6, atol 1e-9; the
   drift is the same compiled function) on a few eps over the same 700 periods,
   extrapolated linearly to 401 eps;
and prints the ratios.
"""
import argparse
import time

import numba
import numpy as np

import solvers
import stochgear as sg
from stochgear.models import HELICAL


def best_of(repeats, fn):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer eps and repeats (a smoke run)")
    args = parser.parse_args()
    params = sg.GearParams()
    T = params.period
    spp = 256
    n_eps, transient, record = (41, 60, 10) if args.quick else (401, 600, 100)
    repeats = 1 if args.quick else 3
    eps = np.linspace(0.0, 1.0, n_eps)
    path_steps = n_eps * (transient + record) * spp
    print(f"threads: {numba.get_num_threads()}; diagram: {n_eps} eps x {transient}+{record} periods x {spp} steps "
          f"= {path_steps / 1e6:.1f} M path-steps")

    t0 = time.perf_counter()
    sg.bifurcation(params, eps, transient=transient, record=record, steps_per_period=spp)
    cold = time.perf_counter() - t0
    warm, warm_median = best_of(repeats, lambda: sg.bifurcation(params, eps, transient=transient, record=record,
                                                               steps_per_period=spp))
    print(f"diagram cold (compile included): {cold:.2f} s")
    print(f"diagram warm: best {warm:.2f} s, median {warm_median:.2f} s "
          f"= {path_steps / warm / 1e6:.1f} M path-steps/s with recorders")

    n_paths, periods = 512, (10 if args.quick else 100)
    x0 = np.tile(HELICAL.equilibrium(params)[:, None], (1, n_paths))
    P = HELICAL.parameters(params, np.linspace(0.0, 1.0, n_paths))
    q = HELICAL.constants(params)
    kernel_run = lambda: solvers.solve(HELICAL.system, x0, P, q, t_span=(0.0, periods * T), dt=T / spp)  # noqa: E731
    kernel_run()
    k_best, k_median = best_of(repeats + 2, kernel_run)
    rate = n_paths * periods * spp / k_best / 1e6
    print(f"RK4 kernel: {rate:.1f} M path-steps/s (best), {n_paths * periods * spp / k_median / 1e6:.1f} (median); "
          f"{n_paths} paths x {periods * spp} steps")

    base_eps = [0.2, 0.5, 0.8] if not args.quick else [0.5]
    t0 = time.perf_counter()
    for e in base_eps:
        res = solvers.solve_ivp_path(HELICAL.system, HELICAL.equilibrium(params), HELICAL.parameters(params, [e])[:, 0],
                                     q, (0.0, (transient + record) * T), t_eval=(transient + np.arange(record)) * T,
                                     method="RK45", rtol=1e-6, atol=1e-9)
        assert res.success
    base = time.perf_counter() - t0
    base_diagram = base / len(base_eps) * n_eps
    base_rate = len(base_eps) * (transient + record) * spp / base / 1e6
    print(f"solve_ivp RK45: {base:.2f} s for {len(base_eps)} eps -> {base_diagram:.0f} s for the diagram "
          f"(extrapolated); {base_rate:.3f} M RK4-equivalent path-steps/s")
    print(f"ratio diagram solve_ivp / stochgear warm: {base_diagram / warm:.0f}x (goal >= 300x)")
    print(f"ratio diagram solve_ivp / stochgear cold: {base_diagram / cold:.0f}x")
    print(f"ratio kernel rate / solve_ivp rate: {rate / base_rate:.0f}x; kernel goal >= 60 M path-steps/s: "
          f"{'met' if rate >= 60 else 'not met'}")


if __name__ == "__main__":
    main()
