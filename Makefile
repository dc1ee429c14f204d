# make demo : set up .venv and run the paper reproduction (results/ and a printed summary)
# make test : set up .venv and run the test suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test bench setup clean

$(BIN)/activate: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test]"
	touch $(BIN)/activate

setup: $(BIN)/activate

demo: setup
	$(BIN)/python experiments/reproduce_paper.py --out results

test: setup
	$(BIN)/python -m pytest -q

bench: setup
	$(BIN)/python experiments/benchmark.py

clean:
	rm -rf $(VENV) results
