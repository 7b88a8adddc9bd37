# Two commands on a fresh machine:
#   make demo   -- builds .venv, installs drillvib, runs the paper preset (fully coupled,
#                  8 rad/s: stick-slip, whirl and wall impacts), writes out/demo.nc and
#                  out/demo.png, prints a summary
#   make test   -- builds .venv with the test tools and runs the test suite but the slow tests
#                  (under 60 s on a 2-core machine; the list is SLOW in tests/conftest.py)
# and
#   make test-all -- the whole suite, slow tests included (what .ci/run runs)

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-all lint bench docs docs-check clean clean-kernels

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/drillvib run --preset paper --model coupled --omega 8 --duration 20 \
		--output out/demo.nc --plot out/demo.png

# one process: two pytest-xdist workers were not reliably faster on 2 shared cores
# (79 vs 97 s, then 118 vs 92 s wall; issue 9)
test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

# every tier, slow included: what .ci/run runs
test-all: $(STAMP)
	$(BIN)/python -m pytest -q

# what .ci/run runs before the tests: the lint rules and the format (ruff format --check fails on
# any file that `ruff format` would change; run `$(BIN)/ruff format src tests benchmarks` to fix it)
lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_integrators.py --duration 100 --repeats 3
	$(BIN)/python benchmarks/bench_bha_linear.py --repeats 5
	$(BIN)/python benchmarks/bench_sweep.py --speeds 20

# the sections of docs/ written from runs (drillvib.paper.generated): rerun every section whose inputs
# (its commands, the code they reach) changed since it was written; a few minutes on 2 cores.
# docs-check lists the stale ones (tests/test_generated_docs.py fails on them).  NAMES=... for some only
docs: $(STAMP)
	$(BIN)/python -m drillvib.paper.generated $(NAMES)

docs-check: $(STAMP)
	$(BIN)/python -m drillvib.paper.generated --check

# A plain wipe of Numba's cache of the compiled kernels; never needed for correctness: the cache folder
# is named by the hash of the kernels' sources (src/drillvib/model/kernel_cache.py), so an edit of any
# file the compiled code depends on starts a new folder.  Deletes every folder of old keys too, and the
# *.nbi/*.nbc files that Numba kept beside the sources before this scheme.
clean-kernels:
	rm -rf src/drillvib/__pycache__/kernels-* "$${XDG_CACHE_HOME:-$$HOME/.cache}"/drillvib/kernels-*
	find src tests -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-kernels
	rm -rf $(VENV) out .pytest_cache
