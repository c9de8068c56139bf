# flightopt — quick start: `make demo`, then `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
TSTAMP := $(VENV)/.installed-test
# the structure checker ships beside the repository (../shared/tools); CI has the same layout
STRUCTURE ?= $(firstword $(wildcard ../shared/tools/structure.py tools/structure.py))

.PHONY: demo test test-fast check venv docs fuzz clean clean-cache
FUZZ_RUNS ?= 100000

# The packages are installed by uv (from PyPI, into the venv) when it can be had: the same versions pip picks
# (compared on this project's machine), in 6-17 s instead of pip's 42-52 s of a fresh `make demo`, their bytecode
# compiled in parallel. Without uv (or when it fails) pip installs them, as before.
INSTALL = if [ -x $(BIN)/uv ] && $(BIN)/uv pip install --quiet --compile-bytecode --python $(BIN)/python $(1); \
	then :; else $(BIN)/python -m pip install --quiet $(1); fi
# flightopt's own modules compiled to bytecode once (an editable install leaves them to each command, which with
# PYTHONDONTWRITEBYTECODE set compiles every module it imports on every run: 0.1-0.2 s of a command's start)
COMMA := ,
BYTECODE = $(BIN)/python -m compileall -q -j 2 src > /dev/null

# The venv is made without pip (ensurepip's own install of pip took 7.6 s of a fresh `make demo`, upgrading it 2.9 s):
# the interpreter's pip puts uv in it and uv adds pip (1 s), for the user's later installs. Without uv, or a pip
# that cannot install into another environment (pip < 22.3, none), ensurepip gives the venv its pip, as before.
$(BIN)/python:
	$(PYTHON) -m venv --without-pip $(VENV)
	$(PYTHON) -m pip --python $(BIN)/python install --quiet uv || echo "uv could not be installed: pip installs the packages"
	if [ -x $(BIN)/uv ] && $(BIN)/uv pip install --quiet --python $(BIN)/python pip; then :; \
	else $(BIN)/python -m ensurepip --upgrade --default-pip; fi

$(STAMP): $(BIN)/python pyproject.toml
	$(call INSTALL,-e .)
	touch $@

$(TSTAMP): $(STAMP)
	$(call INSTALL,-e '.[test$(COMMA)bada]')
	touch $@

venv: $(STAMP)

# the kernels first, on both cores (python -m flightopt._warm --jobs 2: the DP's label search compiled by a
# second process; about 20 % less wall time on a fresh clone, 2 s when they are cached), then the demo
demo: $(STAMP)
	$(BYTECODE)
	$(BIN)/python -m flightopt._warm --jobs 2
	$(BIN)/flightopt demo

# structure (no import cycles, no module over 600 lines) and lint, then every test
check: $(TSTAMP)
	@out=$$($(BIN)/python $(STRUCTURE) src flightopt); if [ -n "$$out" ]; then echo "$$out"; exit 1; fi
	$(BIN)/ruff check src tests fuzz

# the kernels are compiled once into numba's cache first (a build step: the golden commands, then the rest of
# flightopt._warm), so the test workers load them; on a fresh cache that run is the golden test's compiled run.
# The two pytest workers own a core each: their kernels (and the commands they start) run on one thread, or
# parallel kernels in both would fight over the two cores (test_simulate checks two threads give the same bytes)
test: check
	$(BYTECODE)
	$(BIN)/python tests/golden_outputs.py first-run $$(mktemp -d)
	NUMBA_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2 --dist loadfile --durations=15

# the developer loop: everything but the end-to-end runs of whole commands (marker `slow`)
test-fast: check
	$(BIN)/python -m pytest -q -n 2 --dist loadfile -m "not slow"

fuzz: $(TSTAMP)
	$(BIN)/python fuzz/run.py --runs $(FUZZ_RUNS)

docs: $(STAMP)
	$(BIN)/python -m flightopt.cli.docs > docs/cli.md

clean:
	rm -rf $(VENV) demo-out .pytest_cache

clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
