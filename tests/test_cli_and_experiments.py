"""The command line and the experiment scripts run end to end; every output opens with xarray."""

import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import stochgear as sg
from stochgear.cli import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OK, main
from stochgear.noise.readings import ConstantSample

ROOT = Path(__file__).resolve().parents[1]


def _open_all(folder: Path) -> dict:
    """Every NetCDF file of a folder, opened (and loaded) with xarray; no partial file is left."""
    assert not list(folder.glob(".*.partial"))
    out = {}
    for path in sorted(folder.glob("*.nc")):
        with xr.open_dataset(path) as ds:
            out[path.name] = ds.load()
    return out


def _manifest_inputs(ds) -> dict:
    return json.loads(ds.attrs["manifest"])["inputs"]


def test_bifurcation_simulate_lyapunov_subcommands_match_the_library(tmp_path, capsys):
    out = tmp_path / "cli"
    assert (
        main(
            [
                "bifurcation",
                "--quick",
                "--eps",
                "0.2",
                "0.7",
                "3",
                "--noise",
                "constant",
                "--sigma",
                "0.02",
                "--realisations",
                "2",
                "--seed",
                "4",
                "--lyapunov",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == EXIT_OK
    )
    assert main(["simulate", "--quick", "--eps", "0.2", "--out", str(out), "--no-progress"]) == EXIT_OK
    assert main(["lyapunov", "--quick", "--eps", "0.2", "0.7", "--out", str(out), "--no-progress"]) == EXIT_OK
    text = capsys.readouterr().out
    assert "regimes:" in text and "flagged paths: 0" in text
    assert "6 paths: 6 ok" in text and "1 path: 1 ok" in text  # the status counts: bifurcation, simulate
    files = _open_all(out)
    assert set(files) == {"bifurcation.nc", "simulate.nc", "lyapunov.nc"}
    assert all((out / f"{k}.png").stat().st_size > 10_000 for k in ("bifurcation", "simulate", "lyapunov"))
    # the CLI's diagram is the library's for the same inputs (quick preset: 100 + 40 periods)
    ref = sg.bifurcation(
        sg.GearParams(),
        np.linspace(0.2, 0.7, 3),
        transient=100,
        record=40,
        lyapunov=True,
        run=sg.Run(noise=ConstantSample(0.02, target="eps"), realisations=2, seed=4),
    )
    np.testing.assert_array_equal(files["bifurcation.nc"].poincare.values, ref.poincare.values)
    np.testing.assert_array_equal(files["bifurcation.nc"].noise_draws.values, ref.noise_draws.values)
    lle = files["lyapunov.nc"].lle.values[:, 0]
    assert lle[0] < 0 < lle[1]  # period-1 at 0.2, chaotic at 0.7
    assert files["simulate.nc"].x.sizes["time"] == 20 * 256 + 1


def test_toml_config_flags_override_and_tables(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text(
        "transient = 30\nseed = 5\n[bifurcation]\nrecord = 12\neps = [0.2, 0.3, 2]\n[simulate]\nperiods = 3\n"
    )
    out = tmp_path / "o"
    assert main(["bifurcation", "--config", str(cfg), "--seed", "9", "--out", str(out), "--no-progress"]) == EXIT_OK
    inputs = _manifest_inputs(xr.open_dataset(out / "bifurcation.nc"))
    assert inputs["transient"] == 30 and inputs["record"] == 12 and inputs["seed"] == 9  # the flag wins
    assert inputs["eps"] == [0.2, 0.3]
    assert main(["simulate", "--config", str(cfg), "--out", str(out), "--no-progress"]) == EXIT_OK
    inputs = _manifest_inputs(xr.open_dataset(out / "simulate.nc"))
    assert inputs["periods"] == 3 and inputs["transient"] == 30 and inputs["seed"] == 5


@pytest.mark.parametrize(
    "toml, message",
    [
        ("transiant = 3\n", "unknown key 'transiant' for 'stochgear bifurcation'; allowed keys: eps, initial"),
        ("record = 'many'\n", "key 'record' must be an integer"),
        ("eps = [0.1, 0.2]\n", "key 'eps' must be a list of 3 values"),
        (
            "noise = 'pink'\n",
            "--noise: reading must be one of deterministic, constant, per-cycle, coloured, white; got 'pink'",
        ),
        ("lyapunov = 1\n", "key 'lyapunov' must be true or false"),
        ("transient = \n", "not valid TOML"),
    ],
)
def test_bad_toml_exits_2_naming_the_key(tmp_path, capsys, toml, message):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(toml)
    assert main(["bifurcation", "--config", str(cfg), "--out", str(tmp_path)]) == EXIT_BAD_INPUT
    assert message in capsys.readouterr().err
    assert not list(tmp_path.glob("*.nc"))  # refused before any work


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["bifurcation", "--bogus", "3"],
            "unknown option '--bogus' for 'stochgear bifurcation'; allowed options: --eps",
        ),
        (["bifurcation", "--noise", "pink"], "--noise: reading must be one of deterministic, constant"),
        (["bifurcation", "--noise", "white@FT=x"], "=SIGMA must be a number; got 'x'"),
        (["bifurcation", "--noise", "white", "constant"], "two noise models on one target"),
        (["bifurcation", "--noise", "constant", "white@torque"], "noise target must be one of the parameters"),
        (["simulate", "--periods", "x"], "argument --periods: invalid int value: 'x'"),
        (["bifurcation", "--eps", "0.2", "1.5", "3"], "eps must lie in"),
        (["lyapunov", "--sigma", "-1", "--noise", "white"], "sigma must be finite and >= 0"),
        (["compare", "--readings", "red"], "invalid choice: 'red'"),
        (["flip"], "invalid choice: 'flip'"),
        (["bifurcation", "--config", "/no/such.toml"], "no such file"),
    ],
)
def test_bad_flags_exit_2_naming_the_option(capsys, argv, message):
    assert main(argv) == EXIT_BAD_INPUT
    assert message in capsys.readouterr().err


def test_several_noises_from_the_command_line_and_toml(tmp_path):
    from stochgear import cli
    from stochgear.noise.catalogue import reading
    from stochgear.noise.combined import Combined

    params = sg.GearParams()
    args = cli.parse(["bifurcation", "--noise", "constant", "white@FT=0.02", "--sigma", "0.04", "--tau", "2"])
    noise = cli._noise(args, params)
    expected = (
        reading("constant", 0.04, 2 * params.period, target="eps"),
        reading("white", 0.02, 2 * params.period, target="FT"),
    )
    assert isinstance(noise, Combined) and noise.models == expected
    cfg = tmp_path / "run.toml"
    cfg.write_text('noise = ["constant", "coloured@Fe=0.05"]\n')
    noise = cli._noise(cli.parse(["bifurcation", "--config", str(cfg)]), params)
    assert noise.target == ("eps", "Fe") and noise.models[1].sigma == 0.05


def test_help_has_examples(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bifurcation", "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert "Examples" in text and "--config" in text and "stochgear reproduce --quick" in text


def test_reproduce_quick_report_covers_every_claim(tmp_path, capsys):
    out = tmp_path / "results"
    rc = main(["reproduce", "--quick", "--out", str(out), "--no-progress"])
    assert rc == EXIT_OK
    files = _open_all(out)
    for name in (
        "diagram.nc",
        "sweep_up.nc",
        "sweep_down.nc",
        "eps_0.2.nc",
        "eps_0.2_sigma0.03.nc",
        "diagram_sigma0.01.nc",
        "diagram_sigma0.05.nc",
        "readings_onset.nc",
        "readings_eps_0.2_per-cycle.nc",
    ):
        assert name in files, name
    for png in (
        "bifurcation_lle.png",
        "bifurcation_sweeps.png",
        "eps_0.2.png",
        "sigma_diagrams.png",
        "critical_eps.png",
    ):
        assert (out / png).stat().st_size > 20_000, png
    report = (out / "report.md").read_text()
    table = [line for line in report.splitlines() if line.startswith("| ") and line.count("|") == 5]
    # every claim of the paper (docs/paper.md, "What the paper reproduction shows") has a row with a verdict
    for claim in (
        "period-1 motion from eps = 0 up to",
        "jump of the period-1 response",
        "quasi-periodic band starts",
        "quasi-periodic band ends",
        "first period doubling",
        "onset of irregular",
        "nearest to 0.74",
        "persistent chaos",
        "coexisting attractors",
        "eps = 0.2, deterministic: largest Lyapunov",
        "eps = 0.2 with the random amplitude",
        "smearing grows",
        "cascade obscured",
        "moved earlier, sigma = 0.03: the earliest",
        "moved earlier, sigma = 0.03: the median",
    ):
        rows = [line for line in table if claim in line]
        assert rows, claim
        assert rows[0].rstrip(" |").endswith(("yes", "no")), rows[0]
    # the measured figures are those of the files: the LLE at eps = 0.2 and the deterministic onset
    det = files["diagram.nc"]
    lle = float(det.lle.sel(eps=0.2).values[0])
    assert f"{lle:.5f} +-" in report
    crit = sg.critical_eps(det)
    assert f"deterministic {float(crit.critical_eps):.4f}" in report
    # the noisy eps = 0.2 realisations: every LLE + 2 s.e. below zero, as the report's verdict says
    noisy = files["eps_0.2_sigma0.03.nc"]
    verdict = "yes" if np.all(noisy.lle.values + 2 * noisy.lle_stderr.values < 0) else "no"
    assert [line for line in table if "eps = 0.2 with the random amplitude" in line][0].rstrip(" |").endswith(verdict)
    assert "## Our findings" in report and "per-cycle resampling" in report
    assert "Where we disagree" in report


@pytest.mark.slow  # the readings' tangent kernels of its own (the compare experiment's check runs in make test)
def test_compare_quick(tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", "--quick", "--out", str(out), "--no-progress"]) == EXIT_OK
    files = _open_all(out)
    for reading in ("constant", "per-cycle", "coloured", "white"):
        assert f"diagram_{reading}.nc" in files and f"statistics_{reading}.nc" in files
    onset = files["onset.nc"]
    assert list(onset.reading.values) == ["constant", "per-cycle", "coloured", "white"]
    sweep = files["tau_sweep.nc"]
    assert sweep.tau_periods.size == 2 and np.isfinite(sweep.deterministic_critical_eps)
    text = (out / "compare.md").read_text()
    assert "| claim | paper | measured | agrees |" in text and "tau = 10 T" in text
    for png in ("diagrams.png", "critical_eps.png", "lle_distributions.png", "tau_sweep.png"):
        assert (out / png).stat().st_size > 20_000


def _load_script(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "experiments" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_critical_eps_experiment_quick(tmp_path):
    _load_script("critical_eps").main(["--quick", "--out", str(tmp_path)])
    ds = xr.open_dataset(tmp_path / "critical_eps.nc")
    assert ds.critical_eps.sizes == {"reading": 2, "sigma": 2}
    assert (tmp_path / "critical_eps.png").exists() and "| reading |" in (tmp_path / "critical_eps.md").read_text()


@pytest.mark.slow  # the gear's white-noise and coloured kernels with a tangent: no other fast test needs them
def test_compare_noise_experiment_quick(tmp_path):
    _load_script("compare_noise").main(["--quick", "--no-progress", "--out", str(tmp_path)])
    assert "onset.nc" in _open_all(tmp_path) and (tmp_path / "compare.md").exists()


@pytest.mark.slow  # the gear's OU kernel with a tangent: no fast test needs it
def test_combined_noise_experiment_quick(tmp_path):
    _load_script("combined_noise").main(["--quick", "--no-progress", "--out", str(tmp_path)])
    ds = xr.open_dataset(tmp_path / "combined.nc")
    assert list(ds.perturbation.values) == ["deterministic", "stiffness", "torque", "both"]
    # matched: the torque's sd is the RMS over a mesh period of the force change of the stiffness draw
    assert ds.sigma_torque == pytest.approx(ds.sigma * sg.GearParams().FT / np.sqrt(2.0))
    # the paper's gear, whichever the noise: period-1 without contact loss at eps = 0.3 (below the jump), the
    # teeth apart part of the time at 0.5 and 0.6 (above it)
    share, loss = ds.complex_share, ds.contact_loss
    assert np.all(share.sel(eps=0.3) == 0) and np.all(loss.sel(eps=0.3) == 0)
    assert np.all(loss.sel(eps=[0.5, 0.6]) > 0.01)
    assert (tmp_path / "combined.png").exists() and "| both |" in (tmp_path / "combined.md").read_text()


@pytest.mark.slow  # the phase form's kernels of each reading, with a tangent
def test_mesh_frequency_experiment_quick(tmp_path):
    _load_script("mesh_frequency").main(["--quick", "--no-progress", "--out", str(tmp_path)])
    ds = xr.open_dataset(tmp_path / "mesh_frequency.nc")
    assert list(ds.perturbation.values) == [
        "deterministic",
        "per-run frequency",
        "per-cycle",
        "speed fluctuation (OU)",
        "phase modulation (white)",
    ]
    assert ds.sigma_w == pytest.approx(0.01 * sg.GearParams().w)
    # a 1 % speed fluctuation leaves the regimes of a short run where they are: period-1 without contact
    # loss at eps = 0.3 (below the jump), the teeth apart part of the time at 0.6 (above it)
    assert np.all(ds.complex_share.sel(eps=0.3) == 0) and np.all(ds.contact_loss.sel(eps=0.3) == 0)
    assert np.all(ds.contact_loss.sel(eps=0.6) > 0.01)
    assert (tmp_path / "mesh_frequency.png").exists()
    assert "| phase modulation (white) |" in (tmp_path / "mesh_frequency.md").read_text()


def test_reproduce_paper_experiment_hands_its_arguments_to_the_study(tmp_path, capsys, monkeypatch):
    # the study itself runs in test_reproduce_quick_report_covers_every_claim (`stochgear reproduce --quick`,
    # the same function); here the script's own part: its arguments and its closing line
    script, calls = _load_script("reproduce_paper"), []
    monkeypatch.setattr(script, "reproduce", lambda out, **kw: calls.append((out, kw)))
    script.main(["--quick", "--no-progress", "--seed", "3", "--out", str(tmp_path)])
    assert calls == [(str(tmp_path), {"quick": True, "seed": 3, "progress": False})]
    assert "study finished in" in capsys.readouterr().out


def test_cli_interrupted_keeps_completed_outputs(tmp_path):
    """Ctrl-C (SIGINT) after the first outputs: exit 130, what was written opens, nothing half-written."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "stochgear.cli", "reproduce", "--quick", "--no-progress", "--out", str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        # as from a terminal: a shell's background job would start it with SIGINT ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 900
    while not (tmp_path / "diagram.nc").exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.2)
    assert proc.poll() is None, proc.communicate()
    # Ctrl-C, and again while it has not taken (as a user would): a loaded CI machine once saw a lone SIGINT
    # sent just after the first output have no effect
    for _ in range(20):
        proc.send_signal(signal.SIGINT)
        try:
            out, err = proc.communicate(timeout=5)
            break
        except subprocess.TimeoutExpired:
            continue
    else:
        out, err = proc.communicate(timeout=600)
    assert proc.returncode == EXIT_INTERRUPTED, (proc.returncode, out[-3000:], err[-3000:])
    assert "completed outputs kept" in err and "diagram.nc" in err
    files = _open_all(tmp_path)
    assert "diagram.nc" in files and files["diagram.nc"].lle.notnull().all()
    assert not (tmp_path / "report.md").exists()


def test_readme_toml_example_is_accepted(tmp_path):
    from stochgear.cli import parse
    from tests.doc_blocks import blocks

    block = blocks("toml")[0][1]
    cfg = tmp_path / "run.toml"
    cfg.write_text(block)
    args = parse(["bifurcation", "--config", str(cfg), "--seed", "9"])
    assert (args.transient, args.seed, args.eps, args.noise, args.lyapunov) == (
        300,
        9,
        [0.5, 0.7, 81.0],
        ["constant"],
        True,
    )


def test_continuation_subcommand(tmp_path, capsys):
    out = tmp_path / "orbits"
    assert (
        main(
            [
                "continuation",
                "--eps-range",
                "0",
                "0.45",
                "--max-period",
                "1",
                "--diagram",
                "7",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == EXIT_OK
    )
    files = _open_all(out)
    cont = files["continuation.nc"]
    # along the branch: the non-impact orbit ends in a fold at 0.4204, the impact orbit is born in a fold at
    # 0.2679 and turns quasi-periodic at 0.3564; it leaves the range at 0.45
    assert list(cont.bifurcation_kind.values) == ["fold", "fold", "neimark-sacker"]
    assert np.allclose(cont.bifurcation_eps.values, [0.4204, 0.2679, 0.3564], atol=1e-3)
    text = (out / "continuation.md").read_text()
    assert f"{float(cont.bifurcation_eps.values[0]):.6f}" in text and "continuation.png" in capsys.readouterr().out
    assert main(["continuation", "--diagram", "-1", "--out", str(tmp_path / "bad")]) == EXIT_BAD_INPUT
    assert not (tmp_path / "bad").exists()


def test_continuation_without_a_period1_start_exits_2(tmp_path, capsys, monkeypatch):
    import stochgear.analysis.orbits
    from stochgear.analysis.orbits import ContinuationStartError

    def no_orbit(*args, **kwargs):
        raise ContinuationStartError("continuation could not start: Newton on the period-1 map did not converge")

    monkeypatch.setattr(stochgear.analysis.orbits, "continuation", no_orbit)
    assert main(["continuation", "--eps-range", "0.9", "1", "--out", str(tmp_path / "o")]) == EXIT_BAD_INPUT
    assert "--eps-range: no period-1 orbit to start from at eps = 0.9" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow  # a branch of the gear's orbits
def test_linear_response_subcommand(tmp_path, capsys):
    """One eps: the Dataset of linear_response and each reading's spread printed; several: the branch."""
    assert main(["linear-response", "--eps", "0.2", "--noise", "constant", "--out", str(tmp_path)]) == EXIT_OK
    ds = xr.open_dataset(tmp_path / "linear_response.nc")
    direct = sg.linear_response(sg.GearParams(), 0.2, sg.Run(noise=ConstantSample(0.01, target="eps")), points=64)
    np.testing.assert_array_equal(ds.poincare_spread.values, direct.poincare_spread.values)
    assert f"Poincare spread {float(direct.poincare_spread[0]):.4g}" in capsys.readouterr().out
    assert main(["linear-response", "--eps", "0.1", "0.2", "--out", str(tmp_path)]) == EXIT_OK
    assert xr.open_dataset(tmp_path / "linear_response_along.nc").sizes["eps"] == 2
    assert main(["linear-response", "--noise", "deterministic", "--out", str(tmp_path)]) == EXIT_BAD_INPUT
    assert "run.noise is needed" in capsys.readouterr().err


@pytest.mark.slow  # the gear's orbits by continuation, and a controlled path
def test_escape_subcommand(tmp_path, capsys):
    """The constant sample's exact barrier past the fold; white noise's path as sg.escape finds it, with its
    figure; an eps outside the hysteresis band refused."""
    from stochgear.noise.readings import WhiteNoise
    from stochgear.paper.escape_study import SPAN, orbit_pair

    out = str(tmp_path)
    assert main(["escape", "--noise", "constant", "--sigma", "0.05", "--out", out]) == EXIT_OK
    ds = xr.open_dataset(tmp_path / "escape.nc")
    cont = sg.continuation(sg.GearParams(), SPAN, max_period=1)
    folds = cont.bifurcation_eps.values[cont.bifurcation_kind.values == "fold"]
    assert float(ds.eta_star) == pytest.approx(folds[folds > 0.35].min() - 0.35)
    assert f"barrier {float(ds.barrier):.5g}" in capsys.readouterr().out
    args = ["escape", "--noise", "white", "--periods", "16", "--shifts", "0", "--out", out]
    assert main(args) == EXIT_OK
    quiet, saddle = orbit_pair(sg.GearParams(), cont, 0.35)
    run = sg.Run(noise=WhiteNoise.matched(0.02, sg.GearParams().period, target="eps"), steps_per_period=128)
    direct = sg.escape(sg.GearParams(), 0.35, run, start=quiet, target=saddle, periods=16, shifts=0)
    assert float(xr.open_dataset(tmp_path / "escape.nc").barrier) == float(direct.barrier)
    assert (tmp_path / "escape.png").stat().st_size > 0
    assert main(["escape", "--eps", "0.6", "--out", out]) == EXIT_BAD_INPUT
    assert "--eps must lie between the folds" in capsys.readouterr().err
