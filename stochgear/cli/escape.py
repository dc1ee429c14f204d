"""``stochgear escape``: the least action of a switch off the gear's quiet orbit, by :func:`stochgear.escape`."""

from __future__ import annotations


def add_escape_command(add, noise_options) -> None:
    """The escape command's options.

    Parameters
    ----------
    add : callable
        ``add(name, help, out)``, the CLI's subcommand maker.
    noise_options : callable
        ``noise_options(parser, default_reading, default_sigma)``, the CLI's noise options.
    """
    p = add(
        "escape",
        "the minimum-action escape from the quiet, non-impacting orbit to the saddle orbit under a noise: the "
        "barrier (the Arrhenius slope), the path and the noise history (escape.nc, escape.png)",
        "results",
    )
    p.add_argument("--eps", type=float, default=0.35, help="eps inside the hysteresis band (default 0.35)")
    noise_options(p, "white", 0.02)
    p.add_argument("--periods", type=int, default=24, help="the escape's horizon in mesh periods (default 24)")
    p.add_argument(
        "--steps-per-period", type=int, default=128, help="RK4 steps a mesh period of the path (default 128)"
    )
    p.add_argument(
        "--shifts", type=int, default=4, help="timings tried in the mesh period (default 4; 0: the first path)"
    )


def run_escape(args, noise, log, bad_input) -> int:
    """Run ``stochgear escape``: the orbits by continuation over the band, the escape, its files.

    Parameters
    ----------
    args : argparse.Namespace
    noise : NoiseModel
        The run's noise (from ``--noise``).
    log : callable
    bad_input : type
        The CLI's bad-input exception, raised for an eps outside the band.

    Returns
    -------
    int
        The flagged results: 1 where the path did not meet its end condition (no barrier; the residual
        logged and stored), else 0.
    """

    import stochgear
    from stochgear.analysis.orbits import bifurcation_points
    from stochgear.core.outputs import OutputFolder
    from stochgear.noise.readings import ConstantSample
    from stochgear.paper.escape_study import SPAN, orbit_pair
    from stochgear.plotting.escapes import plot_escape

    if args.model != "helical":
        raise bad_input("--model: escape follows the helical gear's quiet and saddle orbits; got " + args.model)
    params = stochgear.GearParams()
    cont = stochgear.continuation(params, SPAN, max_period=1)
    folds = bifurcation_points(cont, "fold")
    if len(folds) < 2 or not folds[0] < args.eps < folds[-1]:
        raise bad_input(f"--eps must lie between the folds {[round(f, 4) for f in folds]}, where the orbits coexist")
    quiet, saddle = orbit_pair(params, cont, args.eps)
    run = stochgear.Run(noise=noise, steps_per_period=args.steps_per_period)
    options = dict(start=quiet, periods=args.periods, shifts=args.shifts)
    if isinstance(noise, ConstantSample):
        options["fold"] = min(f for f in folds if f > args.eps)
    else:
        options["target"] = saddle
    try:
        ds = stochgear.escape(params, args.eps, run, **options)
    except ValueError as exc:
        raise bad_input(str(exc)) from None
    converged = bool(int(ds.converged))
    barrier = float(ds.barrier) if converged else float("nan")
    log(
        f"escape at eps {args.eps:g}: barrier {barrier:.5g} per sigma^2 of the reading, exponent "
        f"{float(ds.exponent):.4g} at its sigma, "
        + (f"strongest noise at phase {float(ds.escape_phase):.3f}" if "escape_phase" in ds else "exact")
        + ("" if converged else f"; NOT converged (residual {float(ds.residual):.2e}): no barrier")
    )
    folder = OutputFolder(args.out)
    folder.dataset("escape.nc", ds)
    if "path" in ds:
        folder.figure("escape.png", plot_escape({args.noise[0]: ds}))
    log("wrote " + ", ".join(str(p) for p in folder.written))
    return 0 if converged else 1
