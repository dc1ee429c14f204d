"""A researcher's edit-run loop: the time to the first result of a new or edited system, both compile modes.

    python experiments/edit_run_loop.py [--jax-python PATH] [--systems lorenz duffing gear] [--record FILE]

Each measurement is a fresh process, timed from its start to its result, for three systems a user writes:

* ``lorenz``: the Lorenz block of the documentation (``rho`` per path; its noise direction for white noise
  on ``rho``), 1000 paths of 10 000 steps (``dt = 0.005``);
* ``duffing``: the forced Duffing oscillator of :mod:`stochgear.models.examples`, with a term of the user's
  own added to its drift, 1000 paths of 100 forcing periods of 100 steps;
* ``gear``: the helical gear (time-forced form) with a term of the user's own added to its drift (a
  cubic mesh-stiffness correction), 1000 paths of 100 mesh periods of 100 steps, at eps = 0.3.

For each, and for ``rk4`` and ``em`` (white noise on one parameter), in turn:

1. **new system**: a module never seen on this machine (its own kernel cache directory);
2. **second process**: the same module again;
3. **edited constant**: a number in the drift changed;
4. **edited drift**: a term added to the drift;

in the optimised mode (the default: the system's functions inlined into the engine) and in development
mode (``compile="development"``, :mod:`solvers.development`). The development engine of a state dimension
and composition is compiled once per machine; its first build is timed on its own (row "development
engine, once per machine"), before the four steps. The run time of the kernel alone (a second call in the
same process) gives each mode's throughput.

With ``--jax-python`` (a Python with ``jax``, ``jaxlib`` and ``diffrax``), the same ODE and SDE problems
of Lorenz and Duffing and the gear's ODE are run by diffrax (``Tsit5`` and ``Euler`` at the same fixed
step, ``vmap`` over the paths, ``jit``) in fresh processes: the first run (compile and run) and the run
alone. diffrax keeps no compiled code between processes here, so each of its steps costs its first run.

Prints a table per system and scheme; with ``--record FILE`` (``docs/benchmarks/edit_run_loop.json``) also
writes them as a record file for the performance page, with the date, commit and machine.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from record import recording

ROOT = Path(__file__).resolve().parents[1]

# the user's module of each system: {c} is the constant edited, {extra} the term an edit adds to the drift
LORENZ = """
import numpy as np
from numba import njit
import solvers


@njit(inline="always")
def time_terms(t, q):
    return (0.0,)


@njit(inline="always")
def drift(t, tt, q, P, X, D, j):
    sigma, beta = q[0], q[1]
    x, y, z = X[0, j], X[1, j], X[2, j]
    D[0, j] = sigma * (y - x)
    D[1, j] = x * (P[0, j] - z) - y
    D[2, j] = x * y - beta * z * {c}{extra}


@njit(inline="always")
def noise_direction(t, tt, q, P, X, G, j, k):
    G[1, j] = X[0, j]


SYSTEM = solvers.System(
    name="{name}",
    state_names=("x", "y", "z"),
    param_names=("rho",),
    constant_names=("sigma", "beta"),
    drift=drift,
    time_terms=time_terms,
    noise_direction=noise_direction,
)
N = 1000
X0 = np.ones((3, N)) + 1e-3 * np.arange(N)[None, :] / N
PARAMS = np.full((1, N), 28.0)
CONSTANTS = (10.0, 8.0 / 3.0)
DT, STEPS, NOISE_ROW, SIGMA = 0.005, 10_000, 0, 0.5
"""
LORENZ_EXTRA = " + 0.001 * x * z"

DUFFING = """
import dataclasses
import numpy as np
from numba import njit
from stochgear.models import examples


@njit(inline="always")
def drift(t, tt, q, P, X, D, j):
    examples._duffing_drift(t, tt, q, P, X, D, j)
    D[1, j] -= {c} * X[0, j] ** 5{extra}


SYSTEM = dataclasses.replace(
    examples.DUFFING, name="{name}", drift=drift, writes_every_entry=examples.DUFFING.writes_every_entry - {{"drift"}}
)
N = 1000
X0 = np.vstack([np.linspace(-1.0, 1.0, N), np.zeros(N)])
PARAMS = np.tile(np.array([0.3, -1.0, 1.0, 0.3, 1.2])[:, None], (1, N))
CONSTANTS = ()
DT, STEPS, NOISE_ROW, SIGMA = 2 * np.pi / 100, 10_000, 3, 0.02
"""
DUFFING_EXTRA = " + 0.01 * X[1, j] ** 3"

GEAR = """
import dataclasses
import numpy as np
from numba import njit
import stochgear as sg
from stochgear.models.gear import kernels


@njit(inline="always")
def drift(t, tt, q, P, X, D, j):
    kernels.helical_drift(t, tt, q, P, X, D, j)
    u = kernels.backlash(X[8, j], P[kernels.P_B, j])
    D[9, j] -= {c} * u * u * u{extra}


SYSTEM = dataclasses.replace(
    sg.HELICAL.system, name="{name}", drift=drift,
    writes_every_entry=sg.HELICAL.system.writes_every_entry - {{"drift"}},
)
N = 1000
_p = sg.GearParams()
X0 = np.tile(sg.HELICAL.equilibrium(_p)[:, None], (1, N))
PARAMS = sg.HELICAL.parameters(_p, np.full(N, 0.3))
CONSTANTS = sg.HELICAL.constants(_p)
DT, STEPS, NOISE_ROW, SIGMA = _p.period / 100, 10_000, 0, 0.03
"""
GEAR_EXTRA = " - 0.01 * X[9, j] * abs(X[9, j])"

TEMPLATES = {
    "lorenz": (LORENZ, LORENZ_EXTRA, ("0.0", "1.0", "1.02")),
    "duffing": (DUFFING, DUFFING_EXTRA, ("0.0", "0.01", "0.02")),
    "gear": (GEAR, GEAR_EXTRA, ("0.0", "0.001", "0.002")),
}

# what the child process runs: import the user's module, solve once (the first result), solve again (the run)
CHILD = """
import importlib.util, json, sys, time
start = time.perf_counter()
import numpy as np
import solvers
spec = importlib.util.spec_from_file_location("user_model", sys.argv[1])
m = importlib.util.module_from_spec(spec)
spec.loader.exec_module(m)
method, mode = sys.argv[2], sys.argv[3]
imported = time.perf_counter()
noise = None
if method == "em":
    noise = solvers.WhiteNoiseParam(param=m.NOISE_ROW, sigma=np.full(m.N, m.SIGMA), realisation=np.arange(m.N), seed=1)
def run():
    return solvers.solve(m.SYSTEM, m.X0, m.PARAMS, m.CONSTANTS, t_span=(0.0, m.STEPS * m.DT), method=method,
                         dt=m.DT, noise=noise, options=solvers.Options(compile=mode))
sol = run()
first = time.perf_counter()
sol = run()
again = time.perf_counter()
print(json.dumps({"import": imported - start, "first": first - start, "run": again - first,
                  "path_steps": m.N * m.STEPS, "ok": int((sol.status == 0).sum()),
                  "mean_final": [float(v) for v in sol.final_state.mean(axis=1)]}))
"""


def _child(python: str, module: Path, method: str, mode: str, cache: Path) -> dict:
    """One fresh process: its measurements and its wall time from start to exit."""
    env = dict(os.environ, STOCHGEAR_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    start = time.perf_counter()
    done = subprocess.run(
        [python, "-c", CHILD, str(module), method, mode], env=env, capture_output=True, text=True, check=False
    )
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"the child failed:\n{done.stderr[-3000:]}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    result["wall"] = wall
    return result


def _module(directory: Path, system: str, name: str, constant: str, edited: bool) -> Path:
    template, extra, _ = TEMPLATES[system]
    path = directory / f"{name}.py"
    path.write_text(template.format(name=name, c=constant, extra=extra if edited else ""))
    return path


def measure_stochgear(python: str, system: str, method: str, mode: str, workdir: Path) -> list[dict]:
    """The four steps of the loop (and, in development mode, the engine's build first) for one system,
    scheme and mode, in a kernel cache of their own."""
    cache = workdir / f"cache-{system}-{method}-{mode}"
    cache.mkdir()
    constants = TEMPLATES[system][2]
    rows = []
    if mode == "development":  # the stand-in's kernel of this dimension: compiled once per machine
        warm = _module(workdir, system, f"{system}_{method}_warm", constants[0], False)
        rows.append({"step": "development engine, once per machine", **_child(python, warm, method, mode, cache)})
    name = f"{system}_{method}_{mode}"
    steps = (
        ("new system", constants[1], False),
        ("second process", constants[1], False),
        ("edited constant", constants[2], False),
        ("edited drift", constants[2], True),
    )
    for label, constant, edited in steps:
        module = _module(workdir, system, name, constant, edited)
        rows.append({"step": label, **_child(python, module, method, mode, cache)})
    for row in rows:
        row.update(system=system, method=method, mode=mode)
    return rows


# diffrax: the same problems, one fresh process each; prints the first run (compile + run) and the run alone
JAX_CHILD = r"""
import json, sys, time
start = time.perf_counter()
import jax, jax.numpy as jnp
import diffrax as dfx
jax.config.update("jax_enable_x64", True)
system, method, spec = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
N, steps = 1000, 10_000
if system == "lorenz":
    dt = 0.005
    def f(t, y, rho):
        x, yy, z = y
        return jnp.stack([10.0 * (yy - x), x * (rho - z) - yy, x * yy - 8.0 / 3.0 * z])
    def g(t, y, rho):
        return jnp.stack([0.0, 0.5 * y[0], 0.0])
    y0 = jnp.ones((N, 3)) + 1e-3 * jnp.arange(N)[:, None] / N
    args = jnp.full(N, 28.0)
elif system == "duffing":
    dt = 2 * jnp.pi / 100
    def f(t, y, gamma):
        x, v = y
        return jnp.stack([v / 1.2, (gamma * jnp.cos(t) - 0.3 * v + x - x ** 3) / 1.2])
    def g(t, y, gamma):
        return jnp.stack([0.0, 0.02 * jnp.cos(t) / 1.2])
    y0 = jnp.stack([jnp.linspace(-1.0, 1.0, N), jnp.zeros(N)], axis=1)
    args = jnp.full(N, 0.3)
else:  # the helical gear, time-forced (spec: its constants and parameters, by name)
    c, p = spec["constants"], spec["params"]
    dt = spec["period"] / 100
    def dead(u, b):
        return jnp.maximum(u - b, 0.0) + jnp.minimum(u + b, 0.0)
    def f(t, x, eps):
        w = c["w"]
        k55 = 1.0 - eps * jnp.cos(w * t)
        fx = dead(x[8], p["b"])
        tb = c["tan_beta"]
        a2 = -2 * c["z11"] * x[1] - 2 * c["z15"] * x[9] - c["k11"] * x[0] - c["coupling_pinion"] * k55 * fx - c["Fb1"]
        a4 = -2 * c["z22"] * x[3] - 2 * c["z25"] * tb * x[9] - c["k22"] * x[2] - c["coupling_pinion"] * k55 * tb * fx
        a6 = -2 * c["z33"] * x[5] + 2 * c["z35"] * x[9] - c["k33"] * x[4] + c["coupling_gear"] * k55 * fx + c["Fb2"]
        a8 = -2 * c["z44"] * x[7] + 2 * c["z45"] * tb * x[9] - c["k44"] * x[6] - c["coupling_gear"] * k55 * tb * fx
        a10 = (a2 - a6 - 2 * p["z55"] * x[9] - k55 * fx + p["FT"]
               + p["Fe"] * w ** 2 * jnp.sin(w * t + c["phi_h"]))
        return jnp.stack([x[1], a2, x[3], a4, x[5], a6, x[7], a8, x[9], a10])
    def g(t, x, eps):
        return jnp.zeros(10)
    y0 = jnp.tile(jnp.asarray(spec["x0"]), (N, 1))
    args = jnp.full(N, 0.3)
t1 = steps * dt
def one(y, a, key):
    adjoint = dfx.RecursiveCheckpointAdjoint()
    if method == "rk4":
        terms, solver = dfx.ODETerm(f), dfx.Tsit5()
    else:
        bm = dfx.UnsafeBrownianPath(shape=(), key=key)  # fixed steps: no tree needed
        terms = dfx.MultiTerm(dfx.ODETerm(f), dfx.ControlTerm(lambda t, y, a: g(t, y, a), bm))
        solver, adjoint = dfx.Euler(), dfx.ForwardMode()  # no gradients here: nothing to checkpoint
    sol = dfx.diffeqsolve(terms, solver, 0.0, t1, dt, y, args=a, saveat=dfx.SaveAt(t1=True),
                          stepsize_controller=dfx.ConstantStepSize(), max_steps=steps + 1, adjoint=adjoint)
    return sol.ys[-1]
keys = jax.random.split(jax.random.PRNGKey(0), N)
run = jax.jit(jax.vmap(one))
imported = time.perf_counter()
out = run(y0, args, keys).block_until_ready()
first = time.perf_counter()
out = run(y0, args, keys).block_until_ready()
again = time.perf_counter()
print(json.dumps({"import": imported - start, "first": first - start, "run": again - first,
                  "path_steps": N * steps, "ok": int(jnp.isfinite(out).all(axis=1).sum()),
                  "mean_final": [float(v) for v in out.mean(axis=0)]}))
"""


def _gear_spec() -> dict:
    """The gear's constants, parameters and equilibrium by name, for the diffrax process."""
    import stochgear as sg
    from stochgear.models.gear.kernels import HELICAL_CONSTANTS, PARAM_NAMES

    p = sg.GearParams()
    P = sg.HELICAL.parameters(p, [0.3])[:, 0]
    return {
        "constants": dict(zip(HELICAL_CONSTANTS, sg.HELICAL.constants(p))),
        "params": dict(zip(PARAM_NAMES, map(float, P))),
        "period": p.period,
        "x0": [float(v) for v in sg.HELICAL.equilibrium(p)],
    }


def measure_diffrax(python: str, system: str, method: str) -> list[dict]:
    """diffrax's first run and run alone in two fresh processes (a new system, and the same again)."""
    spec = json.dumps(_gear_spec() if system == "gear" else {})
    rows = []
    for label in ("new system", "second process"):
        start = time.perf_counter()
        done = subprocess.run(
            [python, "-c", JAX_CHILD, system, method, spec],
            capture_output=True,
            text=True,
            check=False,
            env=dict(os.environ, JAX_PLATFORMS="cpu"),
        )
        wall = time.perf_counter() - start
        if done.returncode != 0:
            raise RuntimeError(f"the diffrax child failed:\n{done.stderr[-3000:]}")
        result = json.loads(done.stdout.strip().splitlines()[-1])
        rows.append({"step": label, "system": system, "method": method, "mode": "diffrax", "wall": wall, **result})
    return rows


COLUMNS = [
    "system",
    "scheme",
    "mode",
    "step",
    "first result (s)",
    "of it, import (s)",
    "run alone (s)",
    "M path-steps/s",
]


def _row(r: dict) -> list:
    rate = r["path_steps"] / r["run"] / 1e6
    return [
        r["system"],
        r["method"],
        r["mode"],
        r["step"],
        round(r["first"], 2),
        round(r["import"], 2),
        round(r["run"], 3),
        round(rate, 1),
    ]


def _table(rows: list[dict]) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    return "\n".join(lines + ["| " + " | ".join(str(v) for v in _row(r)) + " |" for r in rows])


def tables(rows: list[dict]) -> list[dict]:
    """The record's tables: every measurement, and the first results side by side."""
    side = {}
    for r in rows:
        side.setdefault((r["system"], r["method"], r["step"]), {})[r["mode"]] = round(r["first"], 2)
    steps = ("new system", "second process", "edited constant", "edited drift")
    summary = [
        [system, method, step, *(marks.get(mode, "") for mode in ("optimised", "development", "diffrax"))]
        for (system, method, step), marks in side.items()
        if step in steps
    ]
    return [
        {
            "caption": "Time to the first result of a fresh process (s), by mode",
            "columns": ["system", "scheme", "step", "optimised", "development", "diffrax"],
            "rows": summary,
        },
        {"caption": "Every measurement", "columns": COLUMNS, "rows": [_row(r) for r in rows]},
    ]


def main() -> None:  # numpydoc ignore=GL08
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jax-python", help="a Python with jax, jaxlib and diffrax")
    parser.add_argument("--systems", nargs="+", default=list(TEMPLATES), choices=list(TEMPLATES))
    parser.add_argument("--methods", nargs="+", default=["rk4", "em"], choices=["rk4", "em"])
    parser.add_argument("--record", type=Path, default=None, help="also write the results as a record file (JSON)")
    args = parser.parse_args()
    flags = ["--systems", *args.systems, "--methods", *args.methods]
    flags += ["--jax-python", "PY"] if args.jax_python else []
    command = "python experiments/edit_run_loop.py " + " ".join(flags)
    title = "The edit-run loop: first results of a new and an edited system"
    with recording(args.record, title=title, command=command) as out:
        rows = []
        with tempfile.TemporaryDirectory() as tmp:
            workdir = Path(tmp)
            for system in args.systems:
                for method in args.methods:
                    for mode in ("optimised", "development"):
                        rows += measure_stochgear(sys.executable, system, method, mode, workdir)
                    if args.jax_python and not (system == "gear" and method == "em"):
                        rows += measure_diffrax(args.jax_python, system, method)
                    print(_table([r for r in rows if r["system"] == system and r["method"] == method]), flush=True)
        out += tables(rows)


if __name__ == "__main__":
    main()
