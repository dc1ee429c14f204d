"""Every row of docs/hostile_inputs.md: the input gets the error and the message the table gives."""

import re
import shlex
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import stochgear
import stochgear.noise
import stochgear.runs.sweep
from stochgear.cli import EXIT_BAD_INPUT, main

TABLE = Path(__file__).resolve().parents[1] / "docs" / "hostile_inputs.md"
ERRORS = {"ValueError": ValueError, "TypeError": TypeError}
ROW = re.compile(r"^\| (API|CLI|TOML) \| `(.+)` \| (\w+(?: 2)?) \| `(.+)` \|$")


def _rows():
    rows = [ROW.match(line).groups() for line in TABLE.read_text().splitlines() if ROW.match(line)]
    assert len(rows) >= 60
    return rows


def _namespace() -> dict:
    ns = {"np": np, "xr": xr, "P": stochgear.GearParams()}
    for module in (stochgear, stochgear.noise, stochgear.runs.sweep):
        ns.update({k: getattr(module, k) for k in dir(module) if not k.startswith("_")})
    return ns


@pytest.mark.parametrize("where, given, error, message", _rows(), ids=lambda v: v[:60] if isinstance(v, str) else v)
def test_the_documented_error(where, given, error, message, tmp_path, capsys):
    if where == "API":
        with warnings.catch_warnings(), pytest.raises(ERRORS[error]) as info:
            warnings.simplefilter("ignore", stochgear.models.gear.checks.NegativeStiffnessWarning)
            eval(given, _namespace())
        assert message in str(info.value)
        return
    assert error == "exit 2"
    if where == "CLI":
        argv = shlex.split(given)
    else:
        command, text = given.split(": ", 1)
        path = tmp_path / "run.toml"
        path.write_text(text.replace("⏎", "\n") + "\n")
        argv = [command, "--config", str(path)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", stochgear.models.gear.checks.NegativeStiffnessWarning)
        assert main([*argv, "--out", str(tmp_path / "out"), "--no-progress"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert message in err, err
    assert not (tmp_path / "out").exists()  # refused before any work
