"""Measured stochastic indicators of the gear: the impact regime at the paper's eps = 0.2, stationary
densities, and the P/D diagram of a user system (the critical eps against sigma is
``experiments/critical_eps.py``).

    python experiments/stochastic_indicators.py [--quick] [--out docs]

1. At eps = 0.2, deterministic and with the paper's sigma = 0.03: contact fractions,
   impact regime, dynamic load factor, RMS DTE, LLE.
2. Densities of x9 at a few eps, deterministic beside sigma = 0.03 (constant sample).
3. The P/D diagram of the additive-noise pitchfork dx = (a x - x^3) dt + 0.15 dW, a user system:
   a P-bifurcation at a = 0 and no D-bifurcation.
Writes ``densities.png``, ``pitchfork_pd.png`` and ``indicators.md`` into ``--out``.
"""

import argparse
import time
from pathlib import Path

import numpy as np
from numba import njit

import solvers
import stochgear as sg
from stochgear import plotting as figures
from stochgear.analysis.indicators import stationary_statistics
from stochgear.noise.readings import ConstantSample, WhiteNoise
from stochgear.plotting.style import panels


@njit(inline="always")
def _no_time_terms(t, q):
    return (0.0,)


@njit(inline="always")
def _pitchfork_drift(t, tt, q, P, X, D, j):
    x = X[0, j]
    D[0, j] = P[0, j] * x - x * x * x + P[1, j]  # a x - x^3 + c; white noise on c


@njit(inline="always")
def _pitchfork_jacobian(t, tt, q, P, X, J, j):
    J[0, 0, j] = P[0, j] - 3.0 * X[0, j] * X[0, j]


@njit(inline="always")
def _unit_direction(t, tt, q, P, X, G, j, k):
    G[0, j] = 1.0


@njit(inline="always")
def _zero_jvp(t, tt, q, P, X, V, out, j, k):
    out[0, j] = 0.0


PITCHFORK = solvers.System(
    name="pitchfork",
    state_names=("x",),
    param_names=("a", "c"),
    constant_names=(),
    drift=_pitchfork_drift,
    time_terms=_no_time_terms,
    jacobian=_pitchfork_jacobian,
    noise_direction=_unit_direction,
    noise_direction_jvp=_zero_jvp,
)


def pitchfork(out: Path, quick: bool) -> list[str]:
    """P/D diagram of the additive-noise pitchfork over a in [-0.5, 0.5]."""
    a = np.round(np.arange(-0.5, 0.51, 0.1), 10)
    ds = stationary_statistics(
        sg.Model(PITCHFORK, x0=[0.0], params=np.stack([a, 0 * a], 1), constants=(), period=1.0),
        lyapunov=True,
        run=sg.Run(noise=WhiteNoise(0.15, target=1), realisations=8, seed=1, method="em", steps_per_period=50),
        averaging=sg.Averaging(transient=50, periods=500 if quick else 2000),
        density=sg.Density(range=(-2, 2), bins=400),
    )
    figures.plot_pd_bifurcation(ds, parameter=a, title="additive pitchfork dx = (a x - x^3) dt + 0.15 dW").savefig(
        out / "pitchfork_pd.png", dpi=120
    )
    p = [float(np.interp(c[0], np.arange(a.size), a)) for c in sg.p_bifurcations(ds)]
    return [
        "",
        "## Additive pitchfork (P- without D-bifurcation)",
        f"modes over a = {[float(v) for v in a]}: {[int(k) for k in ds.modes.values]}; P-bifurcation at a = {p}; "
        f"D-bifurcations: {sg.d_bifurcations(ds)}; largest upper end of the LLE interval "
        f"{float(ds.lle_ci_high.max()):.3f}",
    ]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="coarser grid, fewer realisations (about a minute)")
    parser.add_argument("--out", default="docs", help="folder for the figures and the table")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = sg.GearParams()
    R, transient, periods = (6, 100, 100) if args.quick else (16, 200, 200)
    lines = ["# Stochastic indicators of the gear (measured by experiments/stochastic_indicators.py)", ""]
    t_all = time.perf_counter()
    lines += [
        "## Gear indicators at eps = 0.2",
        "",
        "| case | contact loss | regime | min x9 | dynamic load factor | RMS DTE | LLE |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, noise, r in (
        ("deterministic", None, 1),
        ("constant sample sigma 0.03", ConstantSample(0.03, target="eps"), R),
    ):
        ds = stationary_statistics(
            params,
            [0.2],
            lyapunov=True,
            run=sg.Run(noise=noise, realisations=r, seed=7),
            averaging=sg.Averaging(transient=transient, periods=periods),
        )
        regimes = sorted(set(ds.impact_regime.values.ravel()))
        lines.append(
            f"| {label} | {float(ds.contact_loss_fraction.max()):.3g} (max) | {', '.join(regimes)} | "
            f"{float(ds.minimum.sel(quantity='x9').min()):.4f} | "
            f"{float(ds.dynamic_load_factor.mean()):.3f} | {float(ds.rms_dte.mean()):.4g} | "
            f"{float(ds.lle_mean[0]):.4g} [{float(ds.lle_ci_low[0]):.3g}, {float(ds.lle_ci_high[0]):.3g}] |"
        )
    lines.append(f"\n(b = {params.b}: contact is lost only where x9 < b.)")

    dens_eps = [0.2, 0.4, 0.7]
    title = "stationary density of x9 (kernel estimate; histogram as steps)"
    with panels(1, 2, title=title, figsize=(11, 4.2)) as (fig, axes):
        for ax, (label, noise, r) in zip(
            axes[0],
            (("deterministic", None, 1), ("constant sample, sigma = 0.03", ConstantSample(0.03, target="eps"), R)),
        ):
            ds = stationary_statistics(
                params,
                dens_eps,
                run=sg.Run(noise=noise, realisations=r, seed=7),
                averaging=sg.Averaging(transient=transient, periods=periods),
            )
            figures.plot_density(ds, ax=ax)
            ax.set_title(label)
            lines.append(f"- densities, {label}: modes at eps {dens_eps}: {[int(k) for k in ds.modes.values]}")
    fig.savefig(out / "densities.png", dpi=120)
    lines += pitchfork(out, args.quick)
    lines.append(f"\nTotal time {time.perf_counter() - t_all:.0f} s.")
    (out / "indicators.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
