"""Command line: ``stochgear reproduce | sensitivity | coexistence | compare | sweep | bifurcation | simulate |
lyapunov | continuation | linear-response | escape | run-up | crossings | fatigue | cache | rerun``.

Every option can also come from a TOML file (``--config run.toml``): keys are the
option names (``steps-per-period`` or ``steps_per_period``), at the top level or in
a table named after the subcommand; flags given on the command line override the
file, and ``--quick`` presets sit below both.

Exit codes: 0 done; 2 bad input (the message names the option or key and what is
allowed); 3 done, but some paths diverged (flagged in the outputs, NaN there);
130 interrupted (Ctrl-C: the outputs completed so far are kept, none half-written);
1 any other failure. ``stochgear rerun``: 0 the new run matches, 1 it differs, 2 bad
input.

Examples::

    stochgear reproduce                              # the paper's study into results/ (report.md)
    stochgear reproduce --quick --out /tmp/q         # coarse and fast
    stochgear sensitivity --out results              # which unknown of the paper moves which landmark
    stochgear coexistence --grid 200 --out results   # basins, basin fractions across eps, switching under noise
    stochgear compare --sigma 0.03 --out results/compare
    stochgear sweep --eps 0.5 0.7 201 --sigmas 0.01 0.03 0.05 --realisations 100 --out big  # rerun: resumes
    stochgear sweep --scheduler tcp://10.0.0.5:8786 --out big   # the same sweep on a Dask cluster
    stochgear bifurcation --eps 0.3 0.5 81 --initial continue-up --out sweep
    stochgear bifurcation --eps 0.5 0.7 41 --noise constant --sigma 0.04 --realisations 8 --lyapunov
    stochgear simulate --eps 0.2 --noise white --sigma 0.03 --realisations 4 --periods 50
    stochgear bifurcation --eps 0.5 0.7 41 --noise constant white@FT=0.02 --realisations 8  # two noises at once
    stochgear lyapunov --eps 0.2 0.42 0.7 --spectrum --out lle
    stochgear continuation --max-period 4 --diagram 401 --out orbits   # fold / PD / NS points located
    stochgear linear-response --eps 0.2 --noise white --sigma 0.01   # the noisy spread without Monte Carlo
    stochgear escape --eps 0.35 --noise coloured --sigma 0.05  # the least action of a switch off the quiet orbit
    stochgear run-up --span 0.30 0.55 --rates 1e-4 1e-3   # swept through the resonance: where contact loss starts
    stochgear crossings --eps 0.1 0.3 --noise white --sigma 0.1   # contact-loss rate beside Rice's
    stochgear fatigue --eps 0.2 0.5                  # damage of the mesh force: rainflow and spectral methods
    stochgear bifurcation --config run.toml --seed 3 # options from run.toml, the seed from the flag
    stochgear cache info                             # where the compiled kernels are, how many, how big, hits
    stochgear cache warm                             # compile the standard kernels once (a cluster image, CI)
    stochgear cache warm --development 3 10          # ... and the development engines of these state dimensions
    stochgear cache clear                            # remove them
    stochgear rerun results/bifurcation.nc           # run a stored result again and compare (0 match, 1 differs)
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
import time
import tomllib
from pathlib import Path

import numpy as np

from stochgear.cli.engineering import COMMANDS as ENGINEERING
from stochgear.cli.engineering import add_engineering_commands, run_engineering
from stochgear.cli.escape import add_escape_command, run_escape
from stochgear.noise.catalogue import READINGS

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_FLAGGED, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 1, 2, 3, 130, 143


class Terminated(KeyboardInterrupt):
    """SIGTERM received: the run stops as after Ctrl-C, keeping its completed outputs."""


def _terminate(signum, frame):
    raise Terminated()


# --quick presets per subcommand (below the TOML file and the flags)
QUICK = {
    "bifurcation": {"eps": [0.0, 1.0, 41], "transient": 100, "record": 40},
    "simulate": {"transient": 100, "periods": 20},
    "lyapunov": {"transient": 100, "periods": 100},
    "continuation": {"max_period": 2},
    "run-up": {"rates": [1e-3]},
    "crossings": {"eps": [0.3], "realisations": 8, "transient": 50, "periods": 100},
    "fatigue": {"eps": [0.2], "transient": 50, "periods": 100},
    "sweep": {
        "eps": [0.3, 0.7, 9],
        "sigmas": [0.03],
        "readings": ["constant", "per-cycle"],
        "realisations": 4,
        "transient": 50,
        "record": 20,
        "eps_chunk": 3,
        "realisation_chunk": 2,
    },
}


class BadInput(ValueError):
    """A bad option, TOML key or value; exit code 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are :class:`BadInput` (exit code 2), so that ``main`` reports them."""

    def error(self, message):  # argparse's own errors (bad value, invalid choice): exit 2 with the usage
        """Print the usage and ``message``, exit 2."""
        raise BadInput(f"{self.prog}: {message}")


def _study_commands(add) -> None:
    """The commands of the paper's studies: reproduce, sensitivity, coexistence, compare."""
    add("reproduce", "run the paper's study and write report.md (claim | paper | measured | agrees)", "results")
    add(
        "sensitivity",
        "each landmark of the paper's diagram against each unknown of the paper (integrator, plot, coupling, "
        "initial state, phase) and the coupling fitted to the paper (sensitivity.md, .nc, .png)",
        "results",
    )
    coex = add(
        "coexistence",
        "the coexisting attractors of the hysteresis band: basins on (x9, x10), basin fractions across eps beside "
        "the folds, mean residence on the non-impacting orbit under each reading (coexistence.md, .nc, .png)",
        "results",
    )
    coex.add_argument("--grid", type=int, default=None, help="starts per axis of a basin picture (default 100)")
    coex.add_argument("--samples", type=int, default=None, help="random starts per eps of the fractions (default 256)")
    coex.add_argument("--basin-eps", type=float, nargs="+", default=None, help="eps of the basin pictures")
    cmp_ = add("compare", "the readings of the perturbation side by side at matched intensity", "results/compare")
    cmp_.add_argument("--sigma", type=float, default=0.03, help="matched intensity sigma (default 0.03)")
    cmp_.add_argument("--tau", type=float, default=1.0, help="OU correlation time in mesh periods (default 1)")
    cmp_.add_argument(
        "--readings",
        nargs="+",
        choices=READINGS[1:],
        default=list(READINGS[1:]),
        help="readings to compare (default all four)",
    )


def _sweep_command(add) -> None:
    """The sweep command."""
    swp = add(
        "sweep",
        "diagrams over reading x sigma x eps x realisation in chunks, resumable "
        "(a store folder: index.json, chunks/, sweep.nc)",
        "results/sweep",
    )
    swp.add_argument("--eps", nargs=3, type=float, metavar=("START", "STOP", "COUNT"), default=[0.0, 1.0, 101])
    swp.add_argument(
        "--sigmas",
        nargs="+",
        type=float,
        default=[0.01, 0.02, 0.03, 0.04, 0.05],
        help="matched intensities (default 0.01 ... 0.05)",
    )
    swp.add_argument(
        "--readings",
        nargs="+",
        default=list(READINGS[1:]),
        help=f"readings of the perturbation ({', '.join(READINGS)}; default the four random ones), or several at "
        "once joined by '+' as READING[@TARGET][=SIGMA] ('constant+white@FT': the constant sample on eps and white "
        "noise on FT, both at each sigma)",
    )
    swp.add_argument("--tau", type=float, default=1.0, help="OU correlation time in mesh periods (default 1)")
    swp.add_argument("--realisations", type=int, default=16, help="realisations per (reading, sigma, eps)")
    swp.add_argument("--transient", type=int, default=600, help="mesh periods discarded (default 600)")
    swp.add_argument("--record", type=int, default=100, help="mesh periods recorded (default 100)")
    swp.add_argument("--steps-per-period", type=int, default=256, help="fixed steps per mesh period (default 256)")
    swp.add_argument("--model", default="helical", choices=("helical", "spur"))
    swp.add_argument("--initial", default="fixed", choices=("fixed", "continue-up", "continue-down"))
    swp.add_argument("--lyapunov", action="store_true", help="also the largest Lyapunov exponent")
    swp.add_argument("--eps-chunk", type=int, default=16, help="eps per chunk (default 16)")
    swp.add_argument("--realisation-chunk", type=int, default=32, help="realisations per chunk (default 32)")
    swp.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="a Dask scheduler (tcp://host:8786) to run the chunks on; default: here, on local cores",
    )
    swp.add_argument(
        "--workers", type=int, default=None, help="start a local Dask cluster of this many worker processes instead"
    )


def _noise_options(p, noise_default: str, sigma_default: float) -> None:
    """The model and its noises: ``--model``, ``--noise``, ``--sigma`` and ``--tau``."""
    p.add_argument("--model", default="helical", choices=("helical", "spur"))
    p.add_argument(
        "--noise",
        nargs="+",
        default=[noise_default],
        metavar="READING[@TARGET][=SIGMA]",
        help=f"reading of the perturbation ({', '.join(READINGS)}), on the target eps (default) or FT, Fe, "
        "z55, b, w (the mesh frequency: the mesh phase becomes a state), at --sigma unless =SIGMA is "
        "given; several at once on distinct targets, e.g. "
        f"'--noise constant white@FT=0.02 coloured@Fe' (default {noise_default})",
    )
    p.add_argument(
        "--sigma", type=float, default=sigma_default, help=f"noise intensity sigma (default {sigma_default})"
    )
    p.add_argument(
        "--tau",
        type=float,
        default=1.0,
        help="OU correlation time in mesh periods; white noise is matched to it (default 1)",
    )


def _engine_options(p, periods_name: str, periods_default: int) -> None:
    """The run's options of the commands that integrate the gear directly."""
    p.add_argument("--transient", type=int, default=600, help="mesh periods discarded (default 600)")
    p.add_argument(
        periods_name, type=int, default=periods_default, help=f"mesh periods recorded (default {periods_default})"
    )
    p.add_argument("--steps-per-period", type=int, default=256, help="fixed steps per mesh period (default 256)")
    p.add_argument(
        "--method",
        default=None,
        help="rk4, dopri5 (ODE readings), srk, milstein, em, heun (white noise); default per noise",
    )
    _noise_options(p, "deterministic", 0.03)
    p.add_argument("--realisations", type=int, default=1, help="realisations per eps (default 1)")


def _run_commands(add) -> None:
    """The commands that integrate the gear: bifurcation, simulate, lyapunov."""
    bif = add("bifurcation", "bifurcation diagram over eps (bifurcation.nc, bifurcation.png)", "results")
    bif.add_argument("--eps", nargs=3, type=float, metavar=("START", "STOP", "COUNT"), default=[0.0, 1.0, 401])
    bif.add_argument("--initial", default="fixed", choices=("fixed", "continue-up", "continue-down"))
    bif.add_argument("--lyapunov", action="store_true", help="also the largest Lyapunov exponent")
    _engine_options(bif, "--record", 100)

    sim = add("simulate", "time histories at one or more eps (simulate.nc, simulate.png)", "results")
    sim.add_argument("--eps", nargs="+", type=float, default=[0.2])
    sim.add_argument("--stride", type=int, default=1, help="record every stride-th step (default 1)")
    sim.add_argument("--lyapunov", action="store_true", help="also the largest Lyapunov exponent")
    _engine_options(sim, "--periods", 50)

    lya = add(
        "lyapunov", "Lyapunov exponents and the 0-1 test at one or more eps (lyapunov.nc, lyapunov.png)", "results"
    )
    lya.add_argument("--eps", nargs="+", type=float, default=[0.2, 0.42, 0.7])
    lya.add_argument("--spectrum", action="store_true", help="all ten exponents, not only the largest")
    _engine_options(lya, "--periods", 300)


def _continuation_command(add) -> None:
    """The continuation command."""
    con = add(
        "continuation",
        "periodic orbits continued in eps, their Floquet multipliers and the located fold, "
        "period-doubling and Neimark-Sacker points (continuation.nc, .png, .md)",
        "results",
    )
    con.add_argument("--eps-range", nargs=2, type=float, metavar=("LOW", "HIGH"), default=[0.0, 1.0])
    con.add_argument(
        "--max-period", type=int, default=4, help="continue the period-doubled branches up to this period (default 4)"
    )
    con.add_argument("--model", default="helical", choices=("helical", "spur"))
    con.add_argument("--ds-max", type=float, default=0.05, help="largest arclength step (default 0.05)")
    con.add_argument(
        "--diagram",
        type=int,
        default=0,
        metavar="COUNT",
        help="also a brute-force diagram on COUNT eps, drawn beneath the branches (default 0: none)",
    )


def _small_noise_command(add) -> None:
    """The linear-response command."""
    lin = add(
        "linear-response",
        "the small-noise covariance of the gear's period-1 orbit under a noise, without Monte Carlo: at one eps "
        "(linear_response.nc), or along the branch over several (linear_response_along.nc)",
        "results",
    )
    lin.add_argument("--eps", nargs="+", type=float, default=[0.2], help="one eps, or the branch's (default 0.2)")
    _noise_options(lin, "constant", 0.01)
    lin.add_argument("--points", type=int, default=64, help="grid points a mesh period (default 64)")


def _linear_response(args, log) -> int:
    """``stochgear linear-response``: one orbit or a branch; logs each reading's spread and contact sigma."""
    import stochgear
    from stochgear.analysis.small_noise import linear_response, linear_response_along
    from stochgear.core.outputs import OutputFolder

    params = stochgear.GearParams()
    gear, run = stochgear.Gear(params, model=args.model), stochgear.Run(noise=_noise(args, params))
    if len(args.eps) == 1:
        ds, name = linear_response(gear, args.eps[0], run, points=args.points), "linear_response"
        for i, reading in enumerate(ds.reading.values[:-1]):
            contact = f", contact loss from sigma {float(ds.contact_sigma[i]):.4g}" if "contact_sigma" in ds else ""
            log(f"{reading}: Poincare spread {float(ds.poincare_spread[i]):.4g}{contact}")
    else:
        ds = linear_response_along(gear, args.eps, run, points=args.points)
        name = "linear_response_along"
        for e, spread, top in zip(ds.eps.values, ds.poincare_spread.values[:, 0], ds.largest_multiplier.values):
            log(f"eps {float(e):g}: Poincare spread {spread:.4g}, largest multiplier {top:.4f}")
    folder = OutputFolder(args.out)
    folder.dataset(f"{name}.nc", ds)
    log("wrote " + ", ".join(str(p) for p in folder.written))
    return 0


def _parser() -> tuple[argparse.ArgumentParser, dict]:
    parser = Parser(prog="stochgear", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    subs = {}

    def add(name, help_, out):
        p = sub.add_parser(
            name,
            help=help_,
            description=f"{help_}.\n\nExamples:{__doc__.split('Examples::')[1]}",
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        p.add_argument("--config", metavar="FILE", help="TOML file with any of these options")
        p.add_argument("--out", metavar="DIR", default=out, help=f"output folder (default {out})")
        p.add_argument("--seed", type=int, default=0, help="seed of the counter-based noise streams (default 0)")
        p.add_argument("--quick", action="store_true", help="coarse grid and short runs")
        p.add_argument("--no-progress", action="store_true", help="no progress bars")
        subs[name] = p
        return p

    _study_commands(add)
    _sweep_command(add)
    _run_commands(add)
    _continuation_command(add)
    _small_noise_command(add)
    add_escape_command(add, _noise_options)
    add_engineering_commands(add, _noise_options)
    return parser, subs


def _options(sub: argparse.ArgumentParser) -> dict:
    """``{dest: action}`` of a subcommand's options (without help and config)."""
    return {a.dest: a for a in sub._actions if a.option_strings and a.dest not in ("help", "config")}


def _allowed(opts) -> str:
    return ", ".join(sorted(d.replace("_", "-") for d in opts))


def _convert(action, key: str, value, source: str):
    """A TOML value for ``action``, converted and checked as the flag would be."""
    where = f"{source}: key {key!r}"
    if isinstance(action, argparse._StoreTrueAction):
        if not isinstance(value, bool):
            raise BadInput(f"{where} must be true or false; got {value!r}")
        return value
    if action.nargs is not None:
        if not isinstance(value, list):
            value = [value]
        if isinstance(action.nargs, int) and len(value) != action.nargs:
            raise BadInput(f"{where} must be a list of {action.nargs} values; got {value!r}")
        if action.nargs == "+" and not value:
            raise BadInput(f"{where} must be a non-empty list")
        return [_scalar(action, where, v) for v in value]
    return _scalar(action, where, value)


def _scalar(action, where, value):
    kind = action.type or str
    if kind is int and not (isinstance(value, int) and not isinstance(value, bool)):
        raise BadInput(f"{where} must be an integer; got {value!r}")
    if kind is float and (isinstance(value, bool) or not isinstance(value, (int, float))):
        raise BadInput(f"{where} must be a number; got {value!r}")
    if kind is str and not isinstance(value, str):
        raise BadInput(f"{where} must be a string; got {value!r}")
    value = kind(value)
    if action.choices is not None and value not in action.choices:
        raise BadInput(f"{where} must be one of {', '.join(map(str, action.choices))}; got {value!r}")
    return value


def _read_config(path: str, command: str, opts: dict, commands) -> dict:
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise BadInput(f"--config: no such file {path!r}") from None
    except tomllib.TOMLDecodeError as exc:
        raise BadInput(f"--config {path}: not valid TOML: {exc}") from None
    values = {k: v for k, v in data.items() if not (k in commands and isinstance(v, dict))}
    values.update(data.get(command, {}) if isinstance(data.get(command), dict) else {})
    out = {}
    for key, value in values.items():
        dest = key.replace("-", "_")
        if dest not in opts:
            raise BadInput(f"{path}: unknown key {key!r} for 'stochgear {command}'; allowed keys: {_allowed(opts)}")
        out[dest] = _convert(opts[dest], key, value, path)
    return out


def parse(argv) -> argparse.Namespace:
    """The command line's settings: flags over the TOML file over the ``--quick`` presets over the defaults.

    Parameters
    ----------
    argv : list of str or None
        Default ``sys.argv[1:]``.

    Returns
    -------
    argparse.Namespace
    """
    parser, subs = _parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv):
        parser.parse_args(argv)  # prints the help and exits 0
    args, extra = parser.parse_known_args(argv)
    opts = _options(subs[args.command])
    if extra:
        raise BadInput(
            f"unknown option {extra[0]!r} for 'stochgear {args.command}'; allowed options: "
            + ", ".join(f"--{d}" for d in _allowed(opts).split(", "))
        )
    explicit = _explicit(subs[args.command], argv[argv.index(args.command) + 1 :])
    config = _read_config(args.config, args.command, opts, subs) if args.config else {}
    quick = explicit.get("quick", config.get("quick", False))
    layers = [QUICK.get(args.command, {}) if quick else {}, config, explicit]
    for layer in layers:
        for dest, value in layer.items():
            setattr(args, dest, value)
    return args


def _explicit(sub, argv) -> dict:
    """The options given on the command line (parsed again with no defaults)."""
    quiet = Parser(prog=sub.prog, add_help=False, argument_default=argparse.SUPPRESS)
    for a in sub._actions:
        if a.option_strings and a.dest != "help":
            kw = dict(dest=a.dest)
            if isinstance(a, argparse._StoreTrueAction):
                kw["action"] = "store_true"
            else:
                kw.update(type=a.type, nargs=a.nargs, choices=a.choices)
            quiet.add_argument(*a.option_strings, default=argparse.SUPPRESS, **kw)
    return vars(quiet.parse_args(argv))


def _noise(args, params):
    """The noise model of ``--noise`` (a list of them for several specs ``READING[@TARGET][=SIGMA]``)."""
    from stochgear.noise.catalogue import from_spec

    try:
        return from_spec("+".join(args.noise), args.sigma, args.tau * params.period, target="eps")
    except ValueError as exc:
        raise BadInput(f"--noise: {exc}") from None


def _eps_grid(values) -> np.ndarray:
    from solvers.checks import check_memory

    start, stop, count = values
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise BadInput(f"--eps START and STOP must be finite numbers; got {start}, {stop}")
    if not math.isfinite(count) or count != int(count) or count < 1:
        raise BadInput(f"--eps COUNT must be a positive integer; got {count}")
    try:
        check_memory({"the eps grid": int(count)})
    except ValueError as exc:
        raise BadInput(f"--eps COUNT {int(count)} is too large: {exc}") from None
    return np.linspace(start, stop, int(count))


def _run(args, log) -> int:
    """Run one subcommand; returns the number of flagged (diverged) paths."""
    import stochgear
    from stochgear import plotting as figures
    from stochgear.core.outputs import OutputFolder, writable_folder
    from stochgear.core.status import status_counts, status_summary

    writable_folder(args.out, "--out", create=False)  # before any work: a run never ends on what it cannot write
    progress = not args.no_progress
    if args.command == "reproduce":
        from stochgear.paper.reproduction import reproduce

        return reproduce(args.out, quick=args.quick, seed=args.seed, progress=progress, log=log)["flagged"]
    if args.command == "sensitivity":
        from stochgear.paper import sensitivity, sensitivity_report

        cfg = sensitivity.QUICK if args.quick else sensitivity.FULL
        result = sensitivity_report.sensitivity_study(OutputFolder(args.out), cfg, log=log)
        log(result.report)
        return 0
    if args.command == "coexistence":
        return _coexistence(args, log)
    if args.command == "compare":
        from stochgear.paper.comparison import QUICK_COMPARE, CompareConfig, compare_readings

        base = QUICK_COMPARE if args.quick else CompareConfig()
        cfg = CompareConfig(
            **{**base.__dict__, "sigma": args.sigma, "tau_periods": args.tau, "readings": tuple(args.readings)}
        )
        return compare_readings(args.out, config=cfg, seed=args.seed, progress=progress, log=log)["flagged"]

    if args.command == "sweep":
        return _sweep(args, progress, log)
    if args.command == "continuation":
        return _continuation(args, progress, log)
    if args.command == "linear-response":
        return _linear_response(args, log)
    if args.command == "escape":
        return run_escape(args, _noise(args, stochgear.GearParams()), log, BadInput)
    if args.command in ENGINEERING:
        return run_engineering(args, _noise(args, stochgear.GearParams()), progress, log, BadInput)
    params = stochgear.GearParams()
    gear = stochgear.Gear(params, model=args.model)
    run = stochgear.Run(
        noise=_noise(args, params),
        realisations=args.realisations,
        seed=args.seed,
        method=args.method,
        steps_per_period=args.steps_per_period,
        progress=progress,
    )
    if args.command == "bifurcation":
        ds = stochgear.bifurcation(
            gear,
            _eps_grid(args.eps),
            run,
            transient=args.transient,
            record=args.record,
            initial=args.initial,
            lyapunov=args.lyapunov,
        )
        fig = figures.plot_bifurcation_lle(ds) if args.lyapunov else figures.plot_bifurcation(ds)
        labels, counts = np.unique(ds.periodicity.values, return_counts=True)
        log("regimes: " + ", ".join(f"{lab}: {n}" for lab, n in zip(labels, counts)))
    elif args.command == "simulate":
        ds = stochgear.simulate(
            gear,
            args.eps,
            run,
            periods=args.periods,
            transient=args.transient,
            stride=args.stride,
            lyapunov=args.lyapunov,
        )
        fig = figures.plot_overview(ds, args.eps[0], title=f"eps = {args.eps[0]:g}, {' + '.join(args.noise)}")
    else:
        averaging = stochgear.Averaging(transient=args.transient, periods=args.periods)
        ds = stochgear.lyapunov(gear, args.eps, run, averaging=averaging, spectrum=args.spectrum)
        fig = figures.plot_lle(ds.rename({"case": "eps"}) if "case" in ds.dims else ds)
        for e, lle, k in zip(ds.eps.values, ds.lle_mean.values, ds.zero_one_K.values.mean(axis=-1)):
            log(f"eps {float(e):g}: LLE {float(lle):.5f}, 0-1 K {float(k):.2f}")
    folder = OutputFolder(args.out)
    folder.dataset(f"{args.command}.nc", ds)
    folder.figure(f"{args.command}.png", fig)
    log("wrote " + ", ".join(str(p) for p in folder.written))
    counts = status_counts(ds.status)
    log(status_summary(counts))
    return sum(n for name, n in counts.items() if name != "ok")


def _sweep(args, progress, log) -> int:
    from stochgear.core.status import status_summary
    from stochgear.runs.sweep import SweepConfig, local_cluster, run_sweep

    # the sweep command's options carry SweepConfig's field names; --eps is a grid, --tau in mesh periods
    given = ("sigmas", "readings", "realisations", "transient", "record", "steps_per_period", "lyapunov")
    given += ("initial", "model", "seed", "eps_chunk", "realisation_chunk")
    config = SweepConfig(eps=_eps_grid(args.eps), tau_periods=args.tau, **{name: getattr(args, name) for name in given})
    if args.scheduler is not None and args.workers is not None:
        raise BadInput("give --scheduler or --workers, not both")
    client = None
    if args.scheduler is not None:
        client = _connect(args.scheduler)
    elif args.workers is not None:
        client = local_cluster(args.workers)
    try:
        run = run_sweep(config, args.out, client=client, progress=progress, log=log if not progress else None)
    finally:
        if client is not None:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
    log(f"chunks: {len(run.computed)} computed, {len(run.reused)} reused from the store")
    log(status_summary(run.status_counts))
    log(f"wrote {args.out}/sweep.nc")
    return run.flagged


def _continuation(args, progress, log) -> int:
    import stochgear
    from solvers.periodic import ArcSteps
    from stochgear import plotting as figures
    from stochgear.analysis.orbits import ContinuationStartError, continuation
    from stochgear.core.outputs import OutputFolder
    from stochgear.paper.landmarks import located_points_report

    if args.diagram < 0:
        raise BadInput(f"--diagram must be a count >= 0; got {args.diagram}")
    params = stochgear.GearParams()
    try:
        cont = continuation(
            stochgear.Gear(params, model=args.model),
            tuple(args.eps_range),
            max_period=args.max_period,
            steps=ArcSteps(ds_max=args.ds_max),
        )
    except ContinuationStartError as exc:  # no period-1 orbit found at the start (the attractor there is another)
        raise BadInput(
            f"--eps-range: no period-1 orbit to start from at eps = {args.eps_range[0]} ({exc}); "
            "start where the motion is period-1, e.g. 0"
        ) from None
    diagram = None
    if args.diagram > 0:
        diagram = stochgear.bifurcation(
            stochgear.Gear(params, model=args.model),
            np.linspace(*args.eps_range, args.diagram),
            run=stochgear.Run(progress=progress),
        )
    text = located_points_report(cont, diagram)
    folder = OutputFolder(args.out)
    folder.dataset("continuation.nc", cont)
    folder.figure("continuation.png", figures.plot_continuation(cont, diagram=diagram))
    folder.text("continuation.md", text + "\n")
    log(text)
    log(
        f"{cont.sizes['point']} points on {cont.sizes['branch']} branches, {cont.sizes['bifurcation']} bifurcations, "
        f"{cont.attrs['map_evaluations']} map evaluations"
    )
    log("wrote " + ", ".join(str(p) for p in folder.written))
    return 0


def _connect(address: str):
    try:
        from distributed import Client
    except ImportError:
        raise BadInput("--scheduler needs dask.distributed (pip install 'dask[distributed]')") from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise BadInput(f"--scheduler: no Dask scheduler answered at {address!r} ({exc})") from None


def _coexistence(args, log) -> int:
    """``stochgear coexistence``: the study with the sizes given."""
    import dataclasses

    from stochgear.core.outputs import OutputFolder
    from stochgear.paper import coexistence

    cfg = coexistence.QUICK if args.quick else coexistence.FULL
    changes = {"seed": args.seed}
    for name, value in (("grid", args.grid), ("samples", args.samples)):
        if value is not None:
            if value < 2:
                raise ValueError(f"--{name} must be an integer >= 2; got {value}")
            changes[name] = value
    if args.basin_eps is not None:
        if not all(0.0 <= e <= 1.0 for e in args.basin_eps):
            raise ValueError(f"--basin-eps must lie in [0, 1]; got {args.basin_eps}")
        changes["basin_eps"] = tuple(args.basin_eps)
    result = coexistence.coexistence_study(OutputFolder(args.out), dataclasses.replace(cfg, **changes), log=log)
    log(result.report)
    return 0


def main(argv=None) -> int:
    """Run the ``stochgear`` command line on ``argv``.

    Parameters as :func:`parse`.

    Returns
    -------
    int
        The exit code: 0, 2 (bad input), 3 (paths diverged), 130 (interrupted), 143 (SIGTERM) or 1 (an
        output that could not be written, or another failure).
    """
    t0 = time.perf_counter()
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] in (["cache"], ["rerun"]):
        from stochgear.cli import tools

        return (tools.cache_command if argv[0] == "cache" else tools.rerun_command)(argv[1:])
    try:
        args = parse(argv)
    except BadInput as exc:
        print(f"stochgear: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    log = print
    from stochgear.core.outputs import OutputWriteError

    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None  # a scheduler's kill: as Ctrl-C
    try:
        flagged = _run(args, log)
    except OutputWriteError as exc:
        print(f"stochgear: error: {exc.strerror}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt as stop:
        kept = (
            sorted(p.name for p in Path(args.out).glob("*") if not p.name.startswith("."))
            if Path(args.out).is_dir()
            else []
        )
        how = "terminated (SIGTERM)" if isinstance(stop, Terminated) else "interrupted"
        print(
            f"\nstochgear: {how} after {time.perf_counter() - t0:.1f} s; completed outputs kept in "
            f"{args.out}: {', '.join(kept) or 'none'}",
            file=sys.stderr,
        )
        return EXIT_TERMINATED if isinstance(stop, Terminated) else EXIT_INTERRUPTED
    except ValueError as exc:  # the library's bad-input errors name the argument
        print(f"stochgear: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
    print(
        f"stochgear {args.command}: done in {time.perf_counter() - t0:.1f} s; outputs in {args.out}/; "
        f"flagged paths: {flagged}"
    )
    return EXIT_FLAGGED if flagged else EXIT_OK
