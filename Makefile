# The targets CI runs are exactly these: `make test` (what .ci/run calls) = lint + typecheck + the
# default test tier. `make run` flies the default scenario. Both set up .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup run test lint typecheck pytest test-slow bench rmnc-weights rmnc-bare-weights clean

setup: $(STAMP)

# the C sources too: an edited kernel is rebuilt by `make setup` (pip install -e runs build_ext)
$(STAMP): pyproject.toml setup.py $(wildcard controllers/*/*.c coordland/*.c coordland/*/*.c coordland/*/*.h)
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

# Re-create the shipped RMNC weights (docs/rmnc.md): fly the fuzzy teacher over dispersed flights
# (calm coordinated and not, three Monte Carlo runs with wind and Milspec turbulence), hold out
# a2's whole flights, and test on logs never trained on: unseen turbulence seeds and the in-trail
# scenario.
T := runs/teacher
rmnc-weights: setup
	rm -rf $(T) controllers/data/rmnc_default.json controllers/data/rmnc_default.png
	$(BIN)/coordland run --controller fuzzy --out $(T) --no-progress --name calm
	$(BIN)/coordland run --controller fuzzy --out $(T) --no-progress --no-coordination --name calm_nocoord
	$(BIN)/coordland mc --runs 3 --controller fuzzy --wind-max-kts 15 --turbulence 3 --seed 101 --workers 2 --out $(T)/turb_train
	$(BIN)/coordland mc --runs 1 --controller fuzzy --wind-max-kts 15 --turbulence 3 --seed 201 --out $(T)/turb_test
	$(BIN)/coordland mc three_ship_in_trail --runs 1 --controller fuzzy --wind-max-kts 15 --turbulence 3 --seed 301 --out $(T)/in_trail_test
	$(BIN)/coordland train --from $(T)/calm.mcap $(T)/calm_nocoord.mcap $(T)/turb_train/runs/*/*.mcap \
		--holdout a2 --test $(T)/turb_test/runs/*/*.mcap $(T)/in_trail_test/runs/*/*.mcap \
		--out controllers/data/rmnc_default.json

# The network of the map alone (controllers/data/fuzzy_bare.json, no augmentation), calm air:
# what `--controller rmnc --weights controllers/data/rmnc_bare.json --augmentation none` flies.
B := runs/teacher_bare
BARE := --controller fuzzy --params controllers/data/fuzzy_bare.json --augmentation none
rmnc-bare-weights: setup
	rm -rf $(B) controllers/data/rmnc_bare.json controllers/data/rmnc_bare.png
	$(BIN)/coordland run $(BARE) --out $(B) --no-progress --name calm
	$(BIN)/coordland run $(BARE) --out $(B) --no-progress --no-coordination --name calm_nocoord
	$(BIN)/coordland run three_ship_in_trail $(BARE) --out $(B) --no-progress --name in_trail
	$(BIN)/coordland train --from $(B)/calm.mcap $(B)/calm_nocoord.mcap --holdout a2 \
		--test $(B)/in_trail.mcap --teacher-params controllers/data/fuzzy_bare.json \
		--out controllers/data/rmnc_bare.json

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
