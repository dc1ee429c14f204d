# make demo : set up .venv and run the paper reproduction (results/ and a printed summary)
# make test : set up .venv (with the reference solvers) and run the test suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test bench setup setup-test clean

$(VENV)/.base: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e .
	touch $@

# torch is pinned to the CPU build before torchsde asks for any torch
$(VENV)/.test: $(VENV)/.base
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e ".[test]"
	touch $@

setup: $(VENV)/.base

setup-test: $(VENV)/.test

demo: setup
	$(BIN)/python experiments/reproduce_paper.py --out results

test: setup-test
	$(BIN)/python -m pytest -q

bench: setup-test
	$(BIN)/python experiments/benchmark.py

clean:
	rm -rf $(VENV) results
