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
and prints the ratios. Then the SDE part:
4. the gear SDE with white noise on eps (intensity 0.03), 1000 paths x 50 mesh periods
   x 256 steps: Euler-Maruyama and the default srk, in million path-steps/s, beside
   torchsde (euler, batch, BrownianInterval; a shorter run, extrapolated) and sdeint
   (itoEuler, per path, extrapolated), all on the same compiled drift;
5. end to end, a white-noise bifurcation diagram (41 eps x 8 realisations x 250
   periods) with srk at 256 steps per period against Euler-Maruyama at its stable
   step, with the accuracy of each stated as the largest x9 error after 20 periods
   on nested Brownian paths against srk at 4096 steps per period.
Then the Lyapunov part:
6. the paper diagram with the largest Lyapunov exponent (``lyapunov=True``: tangent
   over the last 100 transient periods and the recorded ones) beside the same
   diagram without it, and with the tangent over all 700 periods (``warmup=600``),
   in path-steps/s and as ratios.
Then the indicators part:
7. the cost of the streamed statistics on the integration they ride on: the same
   engine run (401 eps x 200 + 300 periods, RK4; and 1000 white-noise paths x 50
   periods, srk) with only a Poincare recorder, and with the moments of x9, x10,
   the mesh force and the two contact indicators, the x9 histogram (240 bins)
   and the (x9, x10) histogram (60 x 60), all on every 4th step (64 points per
   period, the default of ``stationary_statistics``), added; then ``stationary_statistics`` end to
   end (pilot run for the ranges and the post-processing included) beside
   ``bifurcation`` over the same periods.
Then the kernel-cache part (``--cache-only`` runs it alone):
8. in fresh processes with a new, empty kernel cache: ``import stochgear`` plus the first
   ``simulate(GearParams(), 0.2, periods=5)``, the first white-noise ``srk`` run, the first
   ``lyapunov`` and the first ``periodic_orbit`` (dopri5 with the variational columns), cold
   (compiling) and then warm (loading), wall seconds from before the import; then the rk4, em
   and srk throughput of a freshly compiled kernel (cache off) against the same kernel loaded
   from the cache, in fresh processes taken in turn.
"""

import argparse
import sys
import time
from pathlib import Path

import numba
import numpy as np
from engine_ab import GEAR_BATCH
from record import recording

import solvers
import stochgear as sg
from solvers import random as rnd
from stochgear.models.gear.forms import HELICAL
from stochgear.noise.readings import WhiteNoise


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
    parser.add_argument("--cache-only", action="store_true", help="only the kernel-cache part (8.)")
    parser.add_argument("--record", type=Path, default=None, help="also write the results as a record file (JSON)")
    args = parser.parse_args()
    flags = " ".join(f for f, on in (("--quick", args.quick), ("--cache-only", args.cache_only)) if on)
    title = "The engine's benchmark" + (" (quick)" if args.quick else "")
    with recording(args.record, title=title, command=f"python experiments/benchmark.py {flags}".strip()) as tables:
        _run(args)
        rows = [[key, value] for key, value in SUMMARY.items()]
        if rows:
            tables.append({"caption": "The headline figures", "columns": ["measure", "value"], "rows": rows})


# the headline figures of a run, for its record file
SUMMARY: dict = {}


def _run(args):
    if args.cache_only:
        cache_benchmark(quick=args.quick)
        return
    params = sg.GearParams()
    T = params.period
    spp = 256
    n_eps, transient, record = (41, 60, 10) if args.quick else (401, 600, 100)
    repeats = 1 if args.quick else 3
    sde_repeats = 1 if args.quick else 7  # short runs on a shared machine: best of more
    eps = np.linspace(0.0, 1.0, n_eps)
    path_steps = n_eps * (transient + record) * spp
    print(
        f"threads: {numba.get_num_threads()}; diagram: {n_eps} eps x {transient}+{record} periods x {spp} steps "
        f"= {path_steps / 1e6:.1f} M path-steps"
    )

    t0 = time.perf_counter()
    sg.bifurcation(params, eps, transient=transient, record=record, run=sg.Run(steps_per_period=spp))
    cold = time.perf_counter() - t0
    warm, warm_median = best_of(
        repeats,
        lambda: sg.bifurcation(params, eps, transient=transient, record=record, run=sg.Run(steps_per_period=spp)),
    )
    print(f"diagram cold (compile included): {cold:.2f} s")
    print(
        f"diagram warm: best {warm:.2f} s, median {warm_median:.2f} s "
        f"= {path_steps / warm / 1e6:.1f} M path-steps/s with recorders"
    )

    n_paths, periods = 512, (10 if args.quick else 100)
    x0 = np.tile(HELICAL.equilibrium(params)[:, None], (1, n_paths))
    P = HELICAL.parameters(params, np.linspace(0.0, 1.0, n_paths))
    q = HELICAL.constants(params)
    kernel_run = lambda: solvers.solve(HELICAL.system, x0, P, q, t_span=(0.0, periods * T), dt=T / spp)  # noqa: E731
    kernel_run()
    k_best, k_median = best_of(repeats + 2, kernel_run)
    rate = n_paths * periods * spp / k_best / 1e6
    print(
        f"RK4 kernel: {rate:.1f} M path-steps/s (best), {n_paths * periods * spp / k_median / 1e6:.1f} (median); "
        f"{n_paths} paths x {periods * spp} steps"
    )

    base_eps = [0.2, 0.5, 0.8] if not args.quick else [0.5]
    t0 = time.perf_counter()
    for e in base_eps:
        res = solvers.solve_ivp_path(
            HELICAL.system,
            HELICAL.equilibrium(params),
            HELICAL.parameters(params, [e])[:, 0],
            q,
            (0.0, (transient + record) * T),
            t_eval=(transient + np.arange(record)) * T,
            method="RK45",
            rtol=1e-6,
            atol=1e-9,
        )
        assert res.success
    base = time.perf_counter() - t0
    base_diagram = base / len(base_eps) * n_eps
    base_rate = len(base_eps) * (transient + record) * spp / base / 1e6
    print(
        f"solve_ivp RK45: {base:.2f} s for {len(base_eps)} eps -> {base_diagram:.0f} s for the diagram "
        f"(extrapolated); {base_rate:.3f} M RK4-equivalent path-steps/s"
    )
    print(f"ratio diagram solve_ivp / stochgear warm: {base_diagram / warm:.0f}x (goal >= 300x)")
    SUMMARY.update(
        {
            "diagram warm, best (s)": round(warm, 3),
            "diagram cold, compile included (s)": round(cold, 2),
            "RK4 kernel (M path-steps/s)": round(rate, 1),
            "solve_ivp RK45 for the diagram, extrapolated (s)": round(base_diagram, 0),
            "diagram: solve_ivp / stochgear, warm": round(base_diagram / warm, 0),
        }
    )
    print(f"ratio diagram solve_ivp / stochgear cold: {base_diagram / cold:.0f}x")
    print(
        f"ratio kernel rate / solve_ivp rate: {rate / base_rate:.0f}x; kernel goal >= 60 M path-steps/s: "
        f"{'met' if rate >= 60 else 'not met'}"
    )
    sde_benchmark(params, quick=args.quick, repeats=sde_repeats)
    lyapunov_benchmark(params, eps, transient, record, spp, repeats, path_steps)
    indicators_benchmark(params, eps, spp, sde_repeats, quick=args.quick)
    cache_benchmark(quick=args.quick)


# a fresh process: the first call of one kind, timed from before ``import stochgear`` (the kernel cache from the
# environment, STOCHGEAR_CACHE_DIR); prints JSON with the import and call times and the cache counters
FIRST_CALL = """
import json, sys, time
t0 = time.perf_counter()
import stochgear as sg
t1 = time.perf_counter()
kind = sys.argv[1]
p = sg.GearParams()
if kind == "simulate":
    sg.simulate(p, 0.2, periods=5)
elif kind == "srk":
    sg.simulate(p, 0.2, periods=5, noise=sg.noise.WhiteNoise(0.03, target="eps"), method="srk")
elif kind == "lyapunov":
    sg.lyapunov(p, [0.2], transient=2, periods=20)
else:
    sg.periodic_orbit(p, 0.2, transient=5)
t2 = time.perf_counter()
from solvers import kernel_cache
print(json.dumps({"import": t1 - t0, "call": t2 - t1, "total": t2 - t0, **kernel_cache.STATS}))
"""

# a fresh process: throughput of the gear's rk4, em and srk kernels (compiled or loaded first, not timed)
THROUGHPUT_TIMED = """
rates = {}
for method in ("rk4", "em", "srk"):
    kw = dict(noise=noise) if method != "rk4" else {}
    run = lambda: solvers.solve(HELICAL.system, x0, P, q, t_span=(0.0, periods * T), method=method, dt=T / spp, **kw)
    run()
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    rates[method] = n * periods * spp / min(times) / 1e6
print(json.dumps(rates))
"""
THROUGHPUT = GEAR_BATCH.format(periods=100) + THROUGHPUT_TIMED


def _child(script: str, cache, *args) -> dict:
    import json
    import os
    import subprocess

    env = dict(os.environ, STOCHGEAR_CACHE_DIR=str(cache))
    out = subprocess.run([sys.executable, "-c", script, *args], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


WARM_RUNS = 5  # fresh processes per warm first call (the median is printed)


def cache_benchmark(*, quick: bool):
    """The disk kernel cache: first results in fresh processes, cold against warm, and the kernels' speed."""
    import tempfile

    print("\nKernel cache: a fresh process, import stochgear + the first call (a new, empty cache, then warm)")
    with tempfile.TemporaryDirectory() as cache:
        print(f"warm: the median of {WARM_RUNS} fresh processes")
        print(f"{'first call':<44}{'cold s':>8}{'warm s':>8}{'of it import':>14}{'loaded':>8}")
        for kind, label in (
            ("simulate", "simulate(GearParams(), 0.2, periods=5)"),
            ("srk", "white-noise srk simulate"),
            ("lyapunov", "lyapunov (rk4 + tangent)"),
            ("periodic_orbit", "periodic_orbit (dopri5 + variational)"),
        ):
            cold = _child(FIRST_CALL, cache, kind)
            warm = sorted((_child(FIRST_CALL, cache, kind) for _ in range(WARM_RUNS)), key=lambda r: r["total"])
            median = warm[WARM_RUNS // 2]
            print(
                f"{label:<44}{cold['total']:>8.2f}{median['total']:>8.2f}{median['import']:>14.2f}{median['hits']:>8d}"
            )
            assert all(run["misses"] == 0 for run in warm), warm
        kernel_speed_benchmark(cache, rounds=1 if quick else 3)


def kernel_speed_benchmark(cache, *, rounds: int):
    """rk4, em and srk throughput: freshly compiled kernels (cache off) against the same loaded from ``cache``."""
    print(
        f"\nkernel throughput (M path-steps/s, 512 paths x 100 periods, best of 5), freshly compiled (cache off) "
        f"against loaded from the cache, {rounds} interleaved round(s) of fresh processes:"
    )
    fresh, cached = [], []
    _child(THROUGHPUT, cache)  # store the three kernels
    for _ in range(rounds):
        fresh.append(_child(THROUGHPUT, "off"))
        cached.append(_child(THROUGHPUT, cache))
    for method in ("rk4", "em", "srk"):
        f = max(r[method] for r in fresh)
        c = max(r[method] for r in cached)
        print(f"  {method:<5} fresh {f:7.1f}  cached {c:7.1f}  cached / fresh {c / f:5.3f}")


def indicators_benchmark(params, eps, spp, repeats, *, quick: bool):
    from stochgear.analysis.indicators import stationary_statistics

    T = params.period
    q = HELICAL.constants(params)
    system = HELICAL.system
    x9, x10, force, drive, back = (
        system.quantity_index(n) for n in ("x9", "x10", "mesh_force", "drive_contact", "back_contact")
    )
    transient, periods = (20, 30) if quick else (200, 300)

    def recorders(n, start):  # as stationary_statistics sets them up: densities on 64 points per period
        lo9, hi9 = np.full(n, 0.7), np.full(n, 1.4)
        return [
            solvers.Moments((x9, x10, force, drive, back), start, 10, spp // 64),
            solvers.Histogram((x9,), (lo9,), (hi9,), (240,), start, spp // 64),
            solvers.Histogram((x9, x10), (lo9, np.full(n, -0.5)), (hi9, np.full(n, 0.5)), (60, 60), start, spp // 64),
        ]

    n_white = 100 if quick else 1000
    cases = {
        "RK4": dict(P=HELICAL.parameters(params, eps), engine={}, method="rk4", periods=(transient, periods)),
        "srk, white noise": dict(
            P=HELICAL.parameters(params, np.full(n_white, 0.2)),
            engine=dict(noise=solvers.WhiteNoiseParam(0, np.full(n_white, 0.03), np.arange(n_white), 1)),
            method="srk",
            periods=(0, 50),
        ),
    }
    print(f"\nIndicators (moments of 5 quantities, 2 histograms): best of {repeats}")
    for name, c in cases.items():
        n = c["P"].shape[1]
        tr, per = c["periods"]
        x0 = np.tile(HELICAL.equilibrium(params)[:, None], (1, n))
        run = dict(
            t_span=(0.0, (tr + per) * T),
            method=c["method"],
            dt=T / spp,
            record=[solvers.Samples(tr * T, T, per)],
            **c["engine"],
        )
        st_run = dict(run, record=run["record"] + recorders(n, tr * T))
        for _ in range(2):  # compile, then measure interleaved
            plain = best_of(1, lambda: solvers.solve(system, x0, c["P"], q, **run))[0]
            stats = best_of(1, lambda: solvers.solve(system, x0, c["P"], q, **st_run))[0]
        best = [plain, stats]
        for _ in range(repeats):
            best[0] = min(best[0], best_of(1, lambda: solvers.solve(system, x0, c["P"], q, **run))[0])
            best[1] = min(best[1], best_of(1, lambda: solvers.solve(system, x0, c["P"], q, **st_run))[0])
        ratio = best[1] / best[0]
        print(
            f"{name} ({n} paths x {tr + per} periods): plain {best[0]:.2f} s, with the indicators {best[1]:.2f} s: "
            f"{100 * (ratio - 1):+.0f}% (goal <= 30%: {'met' if ratio <= 1.3 else 'not met'})"
        )
    run = sg.Run(steps_per_period=spp)
    stationary_statistics(params, eps[:2], averaging=sg.Averaging(transient=2, periods=10))  # compile
    averaging = sg.Averaging(transient=transient, periods=periods)
    best = [np.inf, np.inf]
    for _ in range(repeats):
        best[0] = min(
            best[0], best_of(1, lambda: sg.bifurcation(params, eps, run, transient=transient, record=periods))[0]
        )
        best[1] = min(best[1], best_of(1, lambda: stationary_statistics(params, eps, run, averaging=averaging))[0])
    print(
        f"end to end, {eps.size} eps: bifurcation {best[0]:.2f} s, stationary_statistics {best[1]:.2f} s "
        f"({best[1] / best[0]:.2f}x; pilot run for the ranges and post-processing included)"
    )


def lyapunov_benchmark(params, eps, transient, record, spp, repeats, path_steps):
    kw = dict(run=sg.Run(steps_per_period=spp), transient=transient, record=record)
    runs = {
        "plain diagram": lambda: sg.bifurcation(params, eps, **kw),
        "diagram + LLE (default warm-up)": lambda: sg.bifurcation(params, eps, lyapunov=True, **kw),
        "LLE, tangent over all periods": lambda: sg.lyapunov(
            params,
            eps,
            zero_one=False,
            run=sg.Run(steps_per_period=spp),
            averaging=sg.Averaging(transient=transient, periods=record, warmup=transient),
        ),
    }
    sg.bifurcation(params, eps[:2], transient=2, record=2, lyapunov=True)  # compile
    sg.lyapunov(params, eps[:2], zero_one=False, averaging=sg.Averaging(transient=2, periods=2))
    best = {}
    for _ in range(repeats):  # interleaved, so that a busy moment hits every variant alike
        for name, fn in runs.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best.get(name, np.inf), time.perf_counter() - t0)
    print(f"\nLyapunov: {eps.size} eps x {transient}+{record} periods x {spp} steps")
    for name, sec in best.items():
        print(
            f"{name}: {sec:.2f} s = {path_steps / sec / 1e6:.1f} M path-steps/s, "
            f"{sec / best['plain diagram']:.2f}x the plain diagram"
        )
    ratio = best["diagram + LLE (default warm-up)"] / best["plain diagram"]
    print(
        f"goal LLE <= 2x the plain integration: {'met' if ratio <= 2 else 'not met'} ({ratio:.2f}x); "
        f"with the tangent over all {transient + record} periods "
        f"{best['LLE, tangent over all periods'] / best['plain diagram']:.2f}x"
    )


def sde_benchmark(params, *, quick: bool, repeats: int):
    T = params.period
    q = HELICAL.constants(params)
    n, periods, spp = (200, 5, 256) if quick else (1000, 50, 256)
    x0 = np.tile(HELICAL.equilibrium(params)[:, None], (1, n))
    P = HELICAL.parameters(params, np.full(n, 0.3))
    noise = solvers.WhiteNoiseParam(param=0, sigma=np.full(n, 0.03), realisation=np.arange(n), seed=1)
    work = n * periods * spp
    print(f"\nSDE: white noise on eps, {n} paths x {periods} periods x {spp} steps = {work / 1e6:.1f} M path-steps")
    rates = {}
    for method in ("em", "srk"):
        run = lambda: solvers.solve(
            HELICAL.system,
            x0,
            P,
            q,
            t_span=(0.0, periods * T),
            method=method,  # noqa: E731
            dt=T / spp,
            noise=noise,
        )
        run()
        best, median = best_of(repeats, run)
        rates[method] = work / best / 1e6
        print(
            f"{method}: {rates[method]:.1f} M path-steps/s (best of {repeats}; median {work / median / 1e6:.1f})"
            + (" (at 256 steps/period Euler-Maruyama is unstable for this model; speed only)" if method == "em" else "")
        )
    try:
        from solvers.reference import sdeint_path, torchsde_paths
    except ImportError:
        print("torchsde / sdeint not installed: no reference timings")
        return
    t_periods = 1 if quick else 2
    t0 = time.perf_counter()
    torchsde_paths(
        HELICAL.system,
        x0,
        P,
        q,
        param=0,
        sigma=0.03,
        ts=np.array([0.0, t_periods * T]),
        dt=T / spp,
        method="euler",
        brownian=0,
    )
    torch_rate = n * t_periods * spp / (time.perf_counter() - t0) / 1e6
    t0 = time.perf_counter()
    sdeint_path(
        HELICAL.system,
        x0[:, 0],
        P[:, 0],
        q,
        param=0,
        sigma=0.03,
        tspan=np.arange(spp + 1) * T / spp,
        method="itoEuler",
        generator=np.random.default_rng(0),
    )
    sdeint_rate = spp / (time.perf_counter() - t0) / 1e6
    print(
        f"torchsde euler (batch of {n}, {t_periods} periods, extrapolated): {torch_rate:.3f} M path-steps/s "
        f"-> em is {rates['em'] / torch_rate:.0f}x faster (goal >= 50x)"
    )
    print(
        f"sdeint itoEuler (one path, 1 period, extrapolated): {sdeint_rate:.4f} M path-steps/s "
        f"-> em is {rates['em'] / sdeint_rate:.0f}x faster (goal >= 500x)"
    )
    print(
        f"goals: em >= 100 M path-steps/s: {'met' if rates['em'] >= 100 else 'not met'}; "
        f"srk >= 50: {'met' if rates['srk'] >= 50 else 'not met'}"
    )

    # accuracy on nested Brownian paths: x9 after 20 periods against srk at 4096 steps per period
    m, acc_periods, fine = 50, (5 if quick else 20), 4096
    xa = np.tile(HELICAL.equilibrium(params)[:, None], (1, m))
    Pa = HELICAL.parameters(params, np.full(m, 0.2))
    dW = rnd.wiener_increments(np.uint64(3), np.arange(m), acc_periods * fine, T / fine)

    def nested(method, steps):
        inc = dW.reshape(-1, fine // steps, m).sum(axis=1)
        nz = solvers.WhiteNoiseParam(param=0, sigma=np.full(m, 0.03), realisation=np.arange(m), seed=3, increments=inc)
        return solvers.solve(
            HELICAL.system, xa, Pa, q, t_span=(0.0, acc_periods * T), method=method, dt=T / steps, noise=nz
        ).final_state[8]

    ref = nested("srk", fine)
    em_steps = 2048  # the smallest power of two above Euler-Maruyama's stability limit (1347) for this model
    err = {"srk": np.abs(nested("srk", 256) - ref).max(), "em": np.abs(nested("em", em_steps) - ref).max()}
    eps = np.linspace(0.0, 1.0, 41)
    kw = dict(transient=200 if not quick else 20, record=50 if not quick else 10)
    noisy = sg.Run(noise=WhiteNoise(0.03, target="eps"), realisations=8, seed=1)
    cost = {}
    for method, steps in (("srk", 256), ("em", em_steps)):
        run = noisy.replace(method=method, steps_per_period=steps)
        sg.bifurcation(params, eps[:2], run, transient=1, record=2)
        t0 = time.perf_counter()
        sg.bifurcation(params, eps, run, **kw)
        cost[method] = time.perf_counter() - t0
    print(
        f"white-noise diagram ({eps.size} eps x 8 realisations x {kw['transient'] + kw['record']} periods): "
        f"srk at 256 steps/period {cost['srk']:.2f} s (x9 error {err['srk']:.1e}); "
        f"em at {em_steps} {cost['em']:.2f} s (x9 error {err['em']:.1e}); "
        f"srk is {cost['em'] / cost['srk']:.1f}x cheaper and {err['em'] / err['srk']:.1f}x more accurate"
    )


if __name__ == "__main__":
    main()
