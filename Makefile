# Two commands on a fresh machine: `make run` (the main job) and `make test` (the whole suite).
# Both create .venv if it is missing and install the pinned versions (CPU torch first).

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.navbench-installed

.PHONY: install run map paper power services test test-fast lint bench docs clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -c constraints.txt torch==2.13.0
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -c constraints.txt -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

run: install
	$(BIN)/navbench train examples/quick.yaml
	$(BIN)/navbench evaluate latest --episodes 200 --obstacles 0,6,12 --out runs/quick-evaluation
	$(BIN)/navbench demo --obstacles 150 --out runs/demo.png

# SAC on a real floor plan (the goods depot, or MAP=path/to/map.yaml), evaluated per map.
map: install
	$(BIN)/navbench train examples/maps/depot-quick.yaml $(if $(MAP),--map $(MAP))
	$(BIN)/navbench evaluate latest --out runs/map-evaluation

# The whole reproduction behind examples/paper/ (train, sweep, evaluate, report): ~2 hours on
# 2 cores. examples/paper/reproduce.sh lists the exact commands.
paper: install
	bash examples/paper/reproduce.sh

# The powered answer behind examples/paper/power/ (four campaigns, ten seeds, comparisons):
# ~12 hours on 2 cores, safe to stop and run again (examples/paper/power.sh).
power: install
	bash examples/paper/power.sh

# PostgreSQL for the many-machine tests and Chromium for the site's test (Debian's packages;
# without them those tests are skipped, and fail under CI).
services:
	bash .ci/services

test: install
	$(BIN)/python -m pytest -q

# The suite without the learning tests, the ones that start real servers and the ones that
# score the committed policies again.
test-fast: install
	$(BIN)/python -m pytest -q -m "not learning and not servers and not results and not exhaustive"

lint: install
	$(BIN)/ruff check navbench tests examples docs/hooks.py
	$(BIN)/ruff format --check navbench tests examples docs/hooks.py

bench: install
	$(BIN)/navbench bench env
	$(BIN)/navbench bench train

# The documentation site (docs/, mkdocs.yml) into runs/site/, strict: a broken link or
# reference, or a page left out of the navigation, fails the build.
docs: install
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
