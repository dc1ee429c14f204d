"""The command line and the experiment scripts run end to end."""
import subprocess
import sys
from pathlib import Path

import xarray as xr

from stochgear.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_cli_bifurcation_and_simulate(tmp_path, capsys):
    out = tmp_path / "b.nc"
    assert main(["bifurcation", "--eps", "0.2", "0.3", "3", "--transient", "20", "--record", "10",
                 "--out", str(out), "--plot", str(tmp_path / "b.png")]) == 0
    assert xr.open_dataset(out).sizes["eps"] == 3 and (tmp_path / "b.png").exists()
    assert main(["simulate", "--eps", "0.2", "--periods", "5", "--transient", "5", "--out", str(tmp_path / "s.nc")]) == 0
    assert "regimes:" in capsys.readouterr().out


def test_cli_bad_input_exits_with_code_2(capsys):
    assert main(["bifurcation", "--eps", "0.2", "1.5", "3", "--transient", "2", "--record", "4"]) == 2
    assert "eps must lie in" in capsys.readouterr().err


def test_reproduce_paper_quick(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "experiments" / "reproduce_paper.py"), "--quick",
                           "--no-progress", "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "| claim | paper | measured | agrees |" in proc.stdout
    for name in ("diagram.nc", "sweep_up.nc", "sweep_down.nc", "eps_0.2.nc", "bifurcation_poincare.png",
                 "eps_0.2.png", "summary.md"):
        assert (tmp_path / name).exists(), name
