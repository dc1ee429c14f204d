"""What the small-noise prediction costs against the Monte Carlo run it replaces, at the same accuracy.

    python experiments/small_noise_cost.py [--repeats 3] [--record FILE.json]

For the gear's quiet orbit at eps = 0.2 and each reading at sigma = 0.01, one prediction
(``stochgear.linear_response``, kernels warm, best of the repeats) against the Monte Carlo estimate of
the same Poincare spread to 5 % (relative standard error): 200 independent section samples, one a
realisation after 300 transient periods (a spread from ``n`` independent samples has a relative
standard error of ``1 / sqrt(2 n)``), and to 1 %: 25 times the samples, so 25 times the measured time (the
paths are independent; the cost is linear in their number). Then a branch: the prediction at 100 eps over [0.05, 0.4]
(``linear_response_along``) against 100 such Monte Carlo estimates (the one-eps time times 100: the paths
of a diagram cost the same at every eps). Prints the times and their ratios, and the predicted and measured
spreads.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from record import recording

import stochgear as sg
from stochgear.analysis.small_noise import linear_response, linear_response_along
from stochgear.noise.readings import Coloured, ConstantSample, PerCycle, WhiteNoise

EPS, SIGMA, SAMPLES, TRANSIENT = 0.2, 0.01, 200, 300


def best(run, repeats: int) -> tuple[float, object]:
    """The best wall time of ``run()`` over ``repeats`` calls, and the last result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--record", type=Path, default=None, help="also write the results as a record file (JSON)")
    args = parser.parse_args(argv)
    params = sg.GearParams()
    readings = {
        "constant": ConstantSample(SIGMA, target="eps"),
        "per-cycle": PerCycle(SIGMA, target="eps"),
        "white": WhiteNoise(SIGMA, target="eps"),
        "coloured": Coloured(SIGMA, params.period, target="eps"),
    }
    x9 = sg.bifurcation(params, [EPS], transient=TRANSIENT, record=2).poincare.values[0, 0, 0]
    command = f"python experiments/small_noise_cost.py --repeats {args.repeats}"
    with recording(args.record, title="The small-noise prediction against Monte Carlo", command=command) as tables:
        rows = []
        print(f"eps = {EPS}, sigma = {SIGMA}; Monte Carlo: {SAMPLES} realisations x {TRANSIENT} + 1 periods")
        print(
            f"{'reading':<10} {'predict s':>10} {'MC 5 % s':>9} {'ratio':>6} {'MC 1 % s':>9} {'ratio':>6} "
            f"{'spread pred':>12} {'MC':>10}"
        )
        for name, noise in readings.items():
            predict = lambda: linear_response(params, EPS, sg.Run(noise=noise))  # noqa: E731
            run = sg.Run(noise=noise, realisations=SAMPLES, seed=1)
            carlo = lambda: sg.bifurcation(params, [EPS], run, transient=TRANSIENT, record=2)  # noqa: E731
            predict(), carlo()  # kernels compiled or loaded first
            t_pred, ds = best(predict, args.repeats)
            t_mc, mc = best(carlo, args.repeats)
            measured = float(np.sqrt(np.mean((mc.poincare.values[0, :, 0] - x9) ** 2)))
            spread = float(ds.poincare_spread[0])
            fine = 25 * t_mc
            print(
                f"{name:<10} {t_pred:10.3f} {t_mc:9.2f} {t_mc / t_pred:6.1f} {fine:9.1f} {fine / t_pred:6.0f} "
                f"{spread:12.3e} {measured:10.3e}"
            )
            rows.append(
                [name, round(t_pred, 3), round(t_mc, 2), round(t_mc / t_pred, 1), round(fine, 1)]
                + [round(fine / t_pred), spread, measured]
            )
        columns = ["reading", "prediction s", "MC to 5 % s", "ratio", "MC to 1 % s", "ratio"]
        columns += ["spread predicted", "spread measured"]
        caption = f"one orbit, eps = {EPS}, sigma = {SIGMA}; Monte Carlo to 5 % ({SAMPLES} samples)"
        tables.append({"caption": caption, "columns": columns, "rows": rows})
        eps = np.linspace(0.05, 0.4, 100)
        t_branch, _ = best(lambda: linear_response_along(params, eps, sg.Run(noise=readings["white"])), 1)
        t_carlo = rows[2][2] * eps.size  # the white reading's 5 % Monte Carlo at every eps
        print(
            f"branch of {eps.size} eps (white): prediction {t_branch:.1f} s, Monte Carlo {t_carlo:.0f} s, "
            f"ratio {t_carlo / t_branch:.0f}"
        )
        tables.append(
            {
                "caption": f"a branch of {eps.size} eps, white noise",
                "columns": ["prediction s", "Monte Carlo to 5 % s (100 x one eps)", "ratio"],
                "rows": [[round(t_branch, 1), round(t_carlo, 0), round(t_carlo / t_branch, 0)]],
            }
        )


if __name__ == "__main__":
    main()
