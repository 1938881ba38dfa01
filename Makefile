# The two commands of the README's quick start.  Each one sets up .venv itself,
# and refreshes it whenever pyproject.toml changes.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= report/build

.PHONY: report test lint benchmark clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

## report: build the design-audit report with the embedded defaults into $(OUT)
report: $(STAMP)
	$(BIN)/adaptive-audit case-study --out $(OUT)

## test: lint, then the whole test suite
test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

## benchmark: speed figures for the README (on demand, a few minutes)
benchmark: $(STAMP)
	$(BIN)/python benchmarks/bench_simulate.py

clean:
	rm -rf $(OUT) .pytest_cache .hypothesis
