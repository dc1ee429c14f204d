"""The Python examples of the README and of the documentation's pages run as written, and print what the page
says they print (a ``print(...)  # -> TEXT`` line)."""

import pytest

from tests.doc_blocks import blocks, run_block

# the Duffing and double-well blocks run in tests/test_duffing.py and tests/test_attractors.py, which check
# their results
NAMED = [(name, code) for name, code in blocks() if "from stochgear.models.examples" not in code]
BLOCKS = [code for _, code in NAMED]


def test_readme_has_examples():
    assert len(BLOCKS) >= 2


# blocks that compile a kernel no fast check needs, continue a branch or minimise an action (seconds) run in
# the slow set
OWN_KERNEL = ("sg.first_passage(", 'target="w"', "solvers.System(", 'compile="development"', "sg.run_up(")
OWN_KERNEL += ("sg.crossing_rate(", "sg.fatigue(")
SLOW = (*OWN_KERNEL, "sg.continuation(", "sg.escape(")


@pytest.mark.parametrize(
    "i",
    [pytest.param(i, marks=pytest.mark.slow) if any(k in block for k in SLOW) else i for i, block in enumerate(BLOCKS)],
    ids=[name for name, _ in NAMED],
)
def test_readme_example_runs(i, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run_block(BLOCKS[i], NAMED[i][0])
