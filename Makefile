# The whole set-up on a fresh machine: `make demo` and `make test`.
PY      ?= python3
VENV    ?= .venv
PYTHON  := $(VENV)/bin/python
STAMP   := $(VENV)/.installed
SOURCES := $(shell git ls-files 2>/dev/null | grep -E '\.(py|yaml|xml|cfg)$$')

.PHONY: install demo lint test test-fast bench clean

$(PYTHON):
	$(PY) -m venv $(VENV)
	$(PYTHON) -m pip install --quiet --upgrade pip

# reinstall the package (not its dependencies) whenever a source file changes
$(STAMP): $(PYTHON) setup.py $(SOURCES)
	$(PYTHON) -m pip install --quiet '.[test]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(PYTHON) -m evtol_wind_planner.nodes.demo

# pyflakes-level checks (unused imports and names, syntax) first: cheap, and they catch dead code
lint: $(STAMP)
	$(VENV)/bin/ruff check --select F,E9 evtol_wind_planner msg_adapters test benchmarks launch

test: lint
	cd test && ../$(PYTHON) -m pytest -q -ra $(PYTEST_ARGS) ..

test-fast: $(STAMP)
	cd test && ../$(PYTHON) -m pytest -q -m "not slow" $(PYTEST_ARGS) ..

bench: $(STAMP)
	$(PYTHON) benchmarks/bench_plan.py

clean:
	rm -rf $(VENV) build *.egg-info
