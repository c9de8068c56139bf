# flightopt — quick start: `make demo`, then `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
TSTAMP := $(VENV)/.installed-test

.PHONY: demo test venv docs fuzz clean clean-cache
FUZZ_RUNS ?= 100000

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(TSTAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,bada]'
	touch $@

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/flightopt demo

test: $(TSTAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile

fuzz: $(TSTAMP)
	$(BIN)/python fuzz/run.py --runs $(FUZZ_RUNS)

docs: $(STAMP)
	$(BIN)/python -m flightopt.cli.docs > docs/cli.md

clean:
	rm -rf $(VENV) demo-out .pytest_cache

clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
