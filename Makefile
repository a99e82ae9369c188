# The targets CI runs are exactly these: `make test` (what .ci/run calls) = lint + typecheck + the
# default test tier. `make run` flies the default scenario. Both set up .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup run test lint typecheck pytest test-slow bench rmnc-weights clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

run: setup
	$(BIN)/coordland run --out runs

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: setup
	$(BIN)/mypy

pytest: setup
	$(BIN)/pytest -m "not slow" -q

test: lint typecheck pytest

test-slow: setup
	$(BIN)/pytest -m slow -q

bench: setup
	for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

# Re-create the shipped RMNC weights: fly the fuzzy teacher (coordinated and not), then train.
rmnc-weights: setup
	rm -rf runs/teacher controllers/data/rmnc_default.json controllers/data/rmnc_default.png
	$(BIN)/coordland run --controller fuzzy --out runs/teacher --no-progress
	$(BIN)/coordland run --controller fuzzy --out runs/teacher --no-coordination --name three_ship_fuzzy_nocoord --no-progress
	$(BIN)/coordland train --from runs/teacher/three_ship_fuzzy_s2.mcap runs/teacher/three_ship_fuzzy_nocoord.mcap --out controllers/data --name rmnc_default

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
