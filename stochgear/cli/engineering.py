"""``stochgear run-up | crossings | fatigue``: the gear swept through its resonance, its contact-loss rate beside
Rice's, and the fatigue damage of its mesh force (:func:`stochgear.run_up`, :func:`stochgear.crossing_rate`,
:func:`stochgear.fatigue`)."""

from __future__ import annotations

COMMANDS = ("run-up", "crossings", "fatigue")


def add_engineering_commands(add, noise_options) -> None:
    """The three commands' options.

    Parameters
    ----------
    add : callable
        ``add(name, help, out)``, the CLI's subcommand maker.
    noise_options : callable
        ``noise_options(parser, default_reading, default_sigma)``, the CLI's noise options.
    """
    p = add(
        "run-up",
        "the gear's phase form swept linearly in the mesh frequency w at each rate, up and down: where contact "
        "loss starts and ends, the swing jump and the peak response (run_up.nc, run_up.png)",
        "results",
    )
    p.add_argument("--eps", type=float, default=0.2, help="the stiffness amplitude (default 0.2)")
    noise_options(p, "deterministic", 0.0)
    p.add_argument("--span", type=float, nargs=2, default=[0.30, 0.55], metavar=("START", "END"), help="w swept")
    p.add_argument("--rates", type=float, nargs="+", default=[1e-4, 1e-3], help="|dw/dt| (default 1e-4 1e-3)")
    p.add_argument("--realisations", type=int, default=1, help="noise realisations (default 1)")
    p.add_argument("--window-periods", type=float, default=2.0, help="envelope window in mesh periods (default 2)")

    p = add(
        "crossings",
        "the rate of contact loss (x9 down through b) counted in the engine, Rice's Gaussian and joint-density "
        "predictions, and the first-passage hazard (crossing_rate.nc, crossing_rates.png)",
        "results",
    )
    p.add_argument("--eps", type=float, nargs="+", default=[0.1, 0.2, 0.3, 0.4], help="eps values")
    noise_options(p, "white", 0.1)
    p.add_argument("--realisations", type=int, default=32, help="realisations per eps (default 32)")
    p.add_argument("--transient", type=int, default=100, help="mesh periods discarded (default 100)")
    p.add_argument("--periods", type=int, default=400, help="mesh periods watched (default 400)")

    p = add(
        "fatigue",
        "the fatigue damage rate of the dynamic mesh force by rainflow and Miner and by the spectral methods "
        "(narrow band, Dirlik, Tovo-Benasciutti), with Basquin's S-N curve (fatigue.nc)",
        "results",
    )
    p.add_argument("--eps", type=float, nargs="+", default=[0.2, 0.5], help="eps values")
    noise_options(p, "deterministic", 0.0)
    p.add_argument("--realisations", type=int, default=1, help="realisations per eps (default 1)")
    p.add_argument("--transient", type=int, default=100, help="mesh periods discarded (default 100)")
    p.add_argument("--periods", type=int, default=400, help="mesh periods recorded (default 400)")
    p.add_argument("--exponent", type=float, default=8.738, help="S-N slope k (default 8.738, ISO 6336-3 bending)")
    p.add_argument("--knee-cycles", type=float, default=3e6, help="cycles at the knee (default 3e6)")
    p.add_argument("--knee-amplitude", type=float, default=1.0, help="load amplitude at the knee (default 1)")


def run_engineering(args, noise, progress: bool, log, bad_input) -> int:
    """Run one of :data:`COMMANDS`.

    Parameters
    ----------
    args : argparse.Namespace
    noise : NoiseModel
        The run's noise (from ``--noise``).
    progress : bool
    log : callable
    bad_input : type
        The CLI's bad-input exception.

    Returns
    -------
    int
        The number of flagged paths (0: none).
    """
    import stochgear
    from stochgear.core.outputs import OutputFolder
    from stochgear.plotting.engineering import plot_crossing_rates, plot_run_up

    params = stochgear.GearParams()
    run = stochgear.Run(noise=noise, realisations=args.realisations, seed=args.seed, progress=progress)
    folder = OutputFolder(args.out)
    if args.command == "run-up":
        start, end = args.span
        if not all(r > 0 for r in args.rates):
            raise bad_input(f"--rates must be > 0; got {args.rates}")
        gear = stochgear.Gear(params, f"{args.model}-phase")
        profiles = [stochgear.Profile.ramp(a, b, rate=r) for r in args.rates for a, b in ((start, end), (end, start))]
        ds = stochgear.run_up(gear, [args.eps], run, profiles=profiles, window_periods=args.window_periods)
        for p in range(len(profiles)):
            up = p % 2 == 0
            value = ds.jump_value if up else ds.release_value
            log(
                f"{'run-up' if up else 'coast-down'} at r = {float(ds.rate[p]):g}: contact loss "
                f"{'starts' if up else 'ends'} at w = {float(value[p, 0, 0]):.4f}, swing jump at "
                f"w = {float(ds.swing_jump_value[p, 0, 0]):.4f}, peak {float(ds.peak[p, 0, 0, 0]):.4f} at "
                f"w = {float(ds.peak_value[p, 0, 0, 0]):.4f}"
            )
        sweeps = {f"{'up' if p % 2 == 0 else 'down'}, r = {float(ds.rate[p]):g}": (ds, p) for p in range(len(profiles))}
        folder.dataset("run_up.nc", ds)
        folder.figure("run_up.png", plot_run_up(None, sweeps))
    elif args.command == "crossings":
        averaging = stochgear.Averaging(transient=args.transient, periods=args.periods)
        gear = stochgear.Gear(params, args.model)
        ds = stochgear.crossing_rate(gear, args.eps, run, direction="down", averaging=averaging)
        for c, e in enumerate(ds.eps.values):
            counted, gaussian = float(ds.rate_mean[c, 0]), float(ds.rice_gaussian[c, 0])
            joint, hazard = float(ds.rice_joint[c, 0]), float(ds.passage_rate[c, 0])
            rice = f"Rice {gaussian:.4g} (Gaussian), {joint:.4g} (joint)"
            log(f"eps {e:g}: counted {counted:.4g}, {rice}, first-passage hazard {hazard:.4g}")
        folder.dataset("crossing_rate.nc", ds)
        folder.figure("crossing_rates.png", plot_crossing_rates({str(args.noise): ds}))
    else:
        sn = stochgear.SNCurve(args.exponent, args.knee_cycles, args.knee_amplitude)
        gear = stochgear.Gear(params, args.model)
        averaging = stochgear.Averaging(transient=args.transient, periods=args.periods)
        ds = stochgear.fatigue(gear, args.eps, run, sn=sn, averaging=averaging)
        for c, e in enumerate(ds.eps.values):
            rates = ", ".join(f"{m} {float(v):.4g}" for m, v in zip(ds.estimate.values, ds.damage_rate_mean.values[c]))
            log(f"eps {e:g}: damage per unit time: {rates}")
        folder.dataset("fatigue.nc", ds)
    log("wrote " + ", ".join(str(p) for p in folder.written))
    return int((ds.status != 0).sum())
