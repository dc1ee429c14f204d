"""Development mode (solvers.development): a system's functions called through pointers from an engine compiled
once per dimension. Checked against scipy's solve_ivp, against Euler-Maruyama written out in numpy with the same
increments, and against the optimised kernel; an edited drift must not compile the engine again."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from numba import njit

import solvers
import stochgear as sg
from solvers import development
from stochgear.core.problem import build_problem
from stochgear.models import examples

PARAMS = np.array([0.3, -1.0, 1.0, 0.3, 1.2])  # the double-well Duffing oscillator, period 1 at gamma 0.3
DEVELOPMENT = solvers.Options(compile="development")


def _duffing_batch(n: int):
    x0 = np.vstack([np.linspace(-1.0, 1.0, n), np.linspace(0.2, -0.2, n)])
    return x0, np.tile(PARAMS[:, None], (1, n))


def _with_drift(drift, name: str) -> solvers.System:
    return dataclasses.replace(examples.DUFFING, name=name, drift=drift, writes_every_entry=frozenset())


@pytest.mark.slow
def test_development_rk4_matches_solve_ivp_and_the_optimised_kernel():
    x0, P = _duffing_batch(4)
    T = 2 * np.pi
    kw = dict(t_span=(0.0, 5 * T), method="rk4", dt=T / 1000)
    dev = solvers.solve(examples.DUFFING, x0, P, (), options=DEVELOPMENT, **kw)
    opt = solvers.solve(examples.DUFFING, x0, P, (), **kw)
    assert np.all(dev.status == 0)
    np.testing.assert_allclose(dev.final_state, opt.final_state, rtol=1e-12, atol=1e-12)
    for j in range(4):
        ref = solvers.solve_ivp_path(examples.DUFFING, x0[:, j], P[:, j], (), (0.0, 5 * T), method="DOP853")
        np.testing.assert_allclose(dev.final_state[:, j], ref.y[:, -1], rtol=1e-7, atol=1e-8)


@pytest.mark.slow
def test_development_em_is_euler_maruyama_written_out_with_the_same_increments():
    n, steps = 3, 400
    x0, P = _duffing_batch(n)
    dt, sigma = 2 * np.pi / 100, 0.05
    dW = np.random.default_rng(3).normal(0.0, np.sqrt(dt), (steps, n))
    noise = solvers.WhiteNoiseParam(examples.D_GAMMA, np.full(n, sigma), np.arange(n), 0, increments=dW)
    sol = solvers.solve(
        examples.DUFFING, x0, P, (), t_span=(0.0, steps * dt), method="em", dt=dt, noise=noise, options=DEVELOPMENT
    )
    # x' = v / w, v' = (gamma cos t - delta v - alpha x - beta x^3) / w; the noise on gamma enters v' as cos(t) / w
    delta, alpha, beta, gamma, w = PARAMS
    x, v = x0[0].copy(), x0[1].copy()
    for i in range(steps):
        t = i * dt
        ax, av = v / w, (gamma * np.cos(t) - delta * v - alpha * x - beta * x**3) / w
        x, v = x + dt * ax, v + dt * av + sigma * np.cos(t) / w * dW[i]
    np.testing.assert_allclose(sol.final_state, np.vstack([x, v]), rtol=1e-11, atol=1e-12)


@pytest.mark.slow
def test_an_edited_drift_compiles_its_callable_and_not_the_engine():
    x0, P = _duffing_batch(2)
    T = 2 * np.pi
    kw = dict(t_span=(0.0, 2 * T), method="rk4", dt=T / 1000, options=DEVELOPMENT)
    results, kernels = [], []
    for c in (0.0, 0.05):  # the researcher's edit: a quintic term with a new constant, a new function each time

        @njit(inline="always")
        def drift(t, tt, q, P, X, D, j, c=c):
            examples._duffing_drift(t, tt, q, P, X, D, j)
            D[1, j] -= c * X[0, j] ** 5

        system = _with_drift(drift, "duffing, edited")
        results.append(solvers.solve(system, x0, P, (), **kw).final_state)
        stand_in = development.stand_in_for(system)
        # the kernel solve builds for it (the same call, so the same cached composition)
        kernel = solvers.kernels._fixed_step_kernel(stand_in, solvers.tableau.RK4, "rk", False, 0, (), False, False)
        kernels.append(kernel.dispatcher)
        for j in range(2):
            ref = solvers.solve_ivp_path(system, x0[:, j], P[:, j], (), (0.0, 2 * T), method="DOP853")
            np.testing.assert_allclose(results[-1][:, j], ref.y[:, -1], rtol=1e-7, atol=1e-8)
    assert kernels[0] is kernels[1] and len(kernels[1].signatures) == 1  # one engine, compiled once
    assert not np.allclose(results[0], results[1])  # and the edit took effect


def test_compile_modes_are_checked_where_they_enter(monkeypatch):
    with pytest.raises(ValueError, match="compile must be one of"):
        sg.Run(compile="fast")
    x0, P = _duffing_batch(1)
    with pytest.raises(ValueError, match="compile must be one of"):
        solvers.solve(examples.DUFFING, x0, P, (), t_span=(0.0, 1.0), dt=0.1, options=solvers.Options(compile="x"))
    monkeypatch.setenv(development.COMPILE_VARIABLE, "quick")
    with pytest.raises(ValueError, match="STOCHGEAR_COMPILE must be one of"):
        sg.Run()
    monkeypatch.setenv(development.COMPILE_VARIABLE, "development")
    assert sg.Run().compile == "development"


def test_the_manifest_records_a_mode_other_than_the_optimised_one():
    default = json.loads(build_problem(examples.duffing(), [0.3], parameter="gamma").manifest("test"))
    assert "compile" not in default["inputs"]
    run = sg.Run(compile="development")
    recorded = json.loads(build_problem(examples.duffing(), [0.3], run, parameter="gamma").manifest("test"))
    assert recorded["inputs"]["compile"] == "development"


class _Kernel:
    def __init__(self, notice):
        self.notice = notice

    def compile_notice(self):
        return self.notice


def test_auto_takes_development_mode_while_a_systems_functions_keep_changing(monkeypatch, tmp_path):
    monkeypatch.setenv("STOCHGEAR_CACHE_DIR", str(tmp_path))

    def edited(c):
        @njit(inline="always")
        def drift(t, tt, q, P, X, D, j):
            examples._duffing_drift(t, tt, q, P, X, D, j)
            D[1, j] -= c * X[0, j]

        return _with_drift(drift, "duffing, auto")

    first, second = edited(0.1), edited(0.2)
    assert development.system_fingerprint(first) != development.system_fingerprint(second)
    not_compiled = _Kernel("compiling ...")
    development.note_system(first)
    assert development.choose("auto", first, not_compiled) == "optimised"  # nothing else seen yet
    development.note_system(second)
    assert development.choose("auto", second, not_compiled) == "development"
    assert development.choose("auto", second, _Kernel(None)) == "optimised"  # compiled already: the fast run
    assert development.choose("optimised", second, not_compiled) == "optimised"


def test_cache_warm_refuses_a_dimension_below_one(capsys):
    from stochgear.cli import EXIT_BAD_INPUT
    from stochgear.cli.tools import cache_command

    assert cache_command(["warm", "--development", "3", "0"]) == EXIT_BAD_INPUT
    assert "--development takes state dimensions >= 1" in capsys.readouterr().err
