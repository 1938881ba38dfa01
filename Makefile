# The two commands of the README's quick start.  Each one sets up .venv itself,
# and refreshes it whenever pyproject.toml changes.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
OUT    ?= report/build
# Optional dependency groups installed into .venv; CI adds "ports" (see .ci/run).
EXTRAS ?= test
# pytest-xdist workers for `make test`: one per core
TEST_WORKERS ?= auto
comma  := ,
# One stamp per set of extras, so changing EXTRAS (or pyproject.toml) reinstalls.
STAMP  := $(VENV)/.installed-$(subst $(comma),-,$(EXTRAS))

.PHONY: report test notebooks lab kit lint benchmark clean

# The instructor's material (hidden checks) is a package of its own, outside the
# wheel students install; the project's environment has both.
$(STAMP): pyproject.toml instructor/pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[$(EXTRAS)]" -e ./instructor
	touch $(STAMP)

## report: build the design-audit report (HTML and PDF) into $(OUT); CONFIG=file.toml for a variant
report: $(STAMP)
	$(BIN)/adaptive-audit report --out $(OUT) $(if $(CONFIG),--config $(CONFIG),)

## test: lint, then the whole test suite on every core (TEST_WORKERS=0 for one process)
test: $(STAMP)
	$(BIN)/ruff check src instructor tests benchmarks tools
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder

## notebooks: rebuild and execute the notebooks from notebooks/ (NAMES="a b" for some)
notebooks: $(STAMP)
	$(BIN)/python tools/build_notebooks.py $(NAMES)

## lab: JupyterLab on a scratch copy of the lessons (LAB_DIR; IP, PORT, NO_BROWSER=1)
LAB_DIR ?= build/lab
lab: $(STAMP)
	$(BIN)/python -m pip install --quiet "jupyterlab>=4,<5" "ipywidgets>=8,<9"
	mkdir -p $(LAB_DIR)
	cp -n lessons/*.ipynb $(LAB_DIR)/
	$(BIN)/python -m jupyter lab --notebook-dir=$(LAB_DIR) \
	  $(if $(IP),--ip=$(IP),) $(if $(PORT),--port=$(PORT),) \
	  $(if $(NO_BROWSER),--no-browser,) $(if $(filter 0,$(shell id -u)),--allow-root,)

## kit: the student kit (wheel, lessons, exercise notebooks, STUDENT.md) as one zip
kit: $(STAMP)
	$(BIN)/python tools/build_student_kit.py --out build/student-kit.zip

lint: $(STAMP)
	$(BIN)/ruff check src instructor tests benchmarks tools

## benchmark: speed figures for the README (on demand, a few minutes)
benchmark: $(STAMP)
	$(BIN)/python benchmarks/bench_simulate.py
	$(BIN)/python benchmarks/bench_report.py
	$(BIN)/python benchmarks/bench_grade.py
	$(BIN)/python benchmarks/bench_cluster.py
	$(BIN)/python benchmarks/bench_audit.py

clean:
	rm -rf $(OUT) .pytest_cache .hypothesis
