"""The README's Python examples run as written."""

import re
from pathlib import Path

import pytest

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()
# the Duffing block runs in tests/test_duffing.py, which checks its results
BLOCKS = [
    b for b in re.findall(r"```python\n(.*?)```", README, flags=re.S) if "from stochgear.models.examples" not in b
]


def test_readme_has_examples():
    assert len(BLOCKS) >= 2


# blocks that compile a kernel no fast check needs run in the slow set
OWN_KERNEL = ("sg.first_passage(", 'target="w"', "solvers.System(")


@pytest.mark.parametrize(
    "i",
    [
        pytest.param(i, marks=pytest.mark.slow) if any(k in block for k in OWN_KERNEL) else i
        for i, block in enumerate(BLOCKS)
    ],
)
def test_readme_example_runs(i, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(BLOCKS[i], f"README block {i}", "exec"), {})
