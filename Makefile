# make demo : set up .venv and run the paper reproduction (results/ and a printed summary)
# make test : set up .venv (with the reference solvers) and run the test suite
# make docs : build the documentation site into docs/_build/html
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test test-slow docs bench setup setup-test clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# --no-compile, then the bytecode of what stochgear imports (python -m stochgear.runs.warmup, about 10 s): not
# every module of every package at install (a minute less here), and not again in every process where
# PYTHONDONTWRITEBYTECODE is set (which reads bytecode but never writes it)
$(VENV)/.base: pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet --no-compile -e ".[fatigue]"
	$(BIN)/python -m stochgear.runs.warmup
	touch $@

# one resolve for the package, the test tools and torch, pinned to the CPU build in the same request so that
# torchsde's requirement cannot pull another torch
$(VENV)/.test: pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet --no-compile torch==2.13.0 -e ".[test,docs,fatigue]"
	$(BIN)/python -m stochgear.runs.warmup
	touch $@

setup: $(VENV)/.base

setup-test: $(VENV)/.test

demo: setup
	$(BIN)/python experiments/reproduce_paper.py --out results

# one pytest worker per core (compilation runs on one core; the workers share the kernel cache), whole files
# to a worker so that a file's module fixtures run once
# `make test` checks the style first (ruff lint and format, and numpydoc's docstring checks, configured in
# pyproject.toml), and leaves out the checks
# marked slow (those that compile many kernels of their own, or new ones on
# purpose in every run); `make test-slow` runs them; CI runs both
test: setup-test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/numpydoc lint $$(find stochgear solvers -name "*.py")
	$(BIN)/python -m pytest -q -n auto --dist loadfile -m "not slow"

test-slow: setup-test
	$(BIN)/python -m pytest -q -n auto --dist loadfile -m slow

# the documentation site into docs/_build/html (the gallery's examples run); tests/test_docs.py builds it in the
# slow set with warnings as errors
docs: setup-test
	$(BIN)/sphinx-build -q -b html $(SPHINXOPTS) docs docs/_build/html

bench: setup-test
	$(BIN)/python experiments/benchmark.py

clean:
	rm -rf $(VENV) results
