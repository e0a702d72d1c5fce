# The two commands of the README: `make demo` and `make test`. Each creates .venv if missing.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
DEMO_OUT ?= demo-out

.PHONY: demo test bench examples lint clean

$(BIN)/calib: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(BIN)/calib

demo: $(BIN)/calib  ## fit the bundled example sessions and write their reports
	$(BIN)/calib demo --out $(DEMO_OUT)

test: $(BIN)/calib  ## run the whole test suite
	$(BIN)/python -m pytest

bench: $(BIN)/calib  ## print the benchmark figures (quick mode)
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b --quick || exit 1; done

examples: $(BIN)/calib  ## regenerate examples/ from known parameters
	$(BIN)/python examples/make_examples.py

lint: $(BIN)/calib
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) $(DEMO_OUT) .pytest_cache
