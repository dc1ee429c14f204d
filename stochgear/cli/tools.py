"""The command line's tools that run on a stored thing rather than a study: ``stochgear cache`` (the disk
cache of compiled kernels) and ``stochgear rerun`` (a stored result run again from its manifest)."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from stochgear.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, BadInput, Parser


def cache_command(argv: list, log=print) -> int:
    """``stochgear cache info | clear | warm | verify [--fix]``: the disk cache of compiled kernels.

    Parameters
    ----------
    argv : list of str
        The words after ``cache``.
    log : callable
        Receives the output lines.

    Returns
    -------
    int
        The exit code; for ``verify``, 1 when a damaged or untrusted file was found (removed with ``--fix``).
    """
    from solvers import cache_verify, kernel_cache

    parser = Parser(
        prog="stochgear cache",
        description="the disk cache of compiled kernels "
        f"(${kernel_cache.CACHE_DIR_ENV}, default ~/.cache/stochgear/kernels)",
    )
    parser.add_argument("action", choices=("info", "clear", "warm", "verify"))
    parser.add_argument("--fix", action="store_true", help="verify: remove the damaged and untrusted files found")
    parser.add_argument(
        "--development",
        nargs="+",
        type=int,
        default=(),
        metavar="DIM",
        help="warm: also build the development engines (compile='development') of these state dimensions",
    )
    try:
        args = parser.parse_args(argv)
        if any(d < 1 for d in args.development):
            raise BadInput(f"--development takes state dimensions >= 1; got {list(args.development)}")
        directory = kernel_cache.cache_directory()
        limit = kernel_cache.max_bytes()
    except (BadInput, ValueError) as exc:
        print(f"stochgear: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if directory is None:
        log(f"the kernel cache is off ({kernel_cache.CACHE_DIR_ENV}=off): every process compiles its kernels")
        return EXIT_OK
    if args.action == "info":
        found = kernel_cache.entries(directory)
        size = sum(e.size for e in found)
        log(f"location: {directory}")
        log(
            f"entries: {len(found)}; size {size / 2**20:.1f} MiB of {limit / 2**20:.0f} MiB; "
            f"hits {sum(e.hits for e in found)}"
        )
        for e in found:
            took = f", compiled in {e.compile_seconds:.1f} s" if e.compile_seconds is not None else ""
            what = f" ({e.description})" if e.description else ""
            log(
                f"  {e.name}{what}: {e.size / 2**20:.1f} MiB, {e.hits} hits{took}, last used "
                f"{time.strftime('%Y-%m-%d %H:%M', time.localtime(e.last_used))}"
            )
    elif args.action == "verify":
        faults = cache_verify.verify(directory, fix=args.fix)
        for f in faults:
            log(f"  {f.file}: {f.what}" + (" (removed)" if args.fix else ""))
        log(
            f"{len(faults)} damaged or untrusted file{'s' if len(faults) != 1 else ''} in {directory}"
            + ("" if args.fix or not faults else "; `stochgear cache verify --fix` removes them")
        )
        return EXIT_FAILED if faults else EXIT_OK
    elif args.action == "clear":
        log(f"removed {kernel_cache.clear(directory)} entries from {directory}")
    else:
        from stochgear.runs.warmup import warm_cache

        t0 = time.perf_counter()
        done = warm_cache(log, development=args.development)
        log(
            f"warm: {done['compiled']} kernels compiled, {done['loaded']} loaded, in "
            f"{time.perf_counter() - t0:.1f} s; cache {directory}"
        )
    return EXIT_OK


def rerun_command(argv: list, log=print) -> int:
    """``stochgear rerun FILE``: run a stored result again from its manifest and compare.

    Parameters as :func:`cache_command`, ``argv`` the words after ``rerun``.

    Returns
    -------
    int
        0: the new run matches (bitwise, or by the comparison's rules); 1: it differs (the report says
        where); 2: bad input (no such file, no manifest, a newer stochgear, a system that cannot be
        imported, a digest that does not match the stored arrays).
    """
    from stochgear.runs.regression import MODES, Rules, rerun, rerun_store

    parser = Parser(
        prog="stochgear rerun",
        description="run a stored result (NetCDF) again from its manifest and compare: bitwise, else path by "
        "path where the response is periodic and by its statistics where it is not",
    )
    parser.add_argument(
        "file", metavar="FILE", help="a result file (NetCDF) written by an analysis, or a sweep store's folder"
    )
    parser.add_argument("--mode", default="auto", choices=MODES, help="auto (default), pathwise or bitwise")
    parser.add_argument("--rtol", type=float, default=1e-9, help="relative tolerance path by path (default 1e-9)")
    parser.add_argument("--atol", type=float, default=1e-12, help="absolute tolerance path by path (default 1e-12)")
    parser.add_argument("--alpha", type=float, default=1e-3, help="level of the distribution tests (default 1e-3)")
    parser.add_argument("--z", type=float, default=4.0, help="standard errors an estimate may move (default 4)")
    parser.add_argument("--save", metavar="FILE", help="also write the new result to FILE")
    try:
        args = parser.parse_args(argv)
        rules = Rules(mode=args.mode, rtol=args.rtol, atol=args.atol, alpha=args.alpha, z=args.z)
        if Path(args.file).is_dir():
            if args.save:
                raise BadInput("--save writes one result; FILE is a sweep store (its chunks are rerun one by one)")
            outcomes = rerun_store(args.file, rules=rules)
        else:
            outcomes = {args.file: rerun(args.file, rules=rules)}
    except (BadInput, ValueError) as exc:
        print(f"stochgear: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for name, outcome in outcomes.items():
        log(f"{name}: {outcome}")
    if len(outcomes) > 1:
        log(f"{sum(o.ok for o in outcomes.values())} of {len(outcomes)} chunks match")
    if args.save:  # one result (refused for a store above)
        outcomes[args.file].result.to_netcdf(args.save)
        log(f"wrote {args.save}")
    return EXIT_OK if all(o.ok for o in outcomes.values()) else EXIT_FAILED
