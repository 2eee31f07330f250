# aquaevo: `make run` runs the experiment, `make test` runs the whole suite; both set up first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.aquaevo-setup
NATIVE := $(wildcard src/aquaevo/*/*.c src/aquaevo/*/*.h)

.PHONY: setup run test lint bench wheel clean

setup: $(STAMP)

# (Re)installs when the venv is missing or the build inputs changed; the editable install
# compiles the native plugins against the pinned mujoco wheel (no build isolation, so the build
# uses exactly the mujoco that runs it).
$(STAMP): pyproject.toml setup.py constraints.txt $(NATIVE)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt setuptools wheel mujoco numpy
	$(BIN)/python -m pip install --quiet -c constraints.txt --no-build-isolation -e '.[test,dev]'
	$(BIN)/python -c "import aquaevo; print('aquaevo', aquaevo.__version__, 'plugin', aquaevo.plugin_library_path())"
	touch $@

# the paper's full experiment (seed 0) in a new directory under runs/ each time
run: setup
	$(BIN)/aquaevo validate
	$(BIN)/aquaevo evolve --seed 0

test: setup
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest

bench: setup
	$(BIN)/python benchmarks/water_cost.py

wheel: setup
	$(BIN)/python -m pip wheel --no-deps --no-build-isolation -w dist .

clean:
	rm -rf $(VENV) build dist src/*.egg-info src/aquaevo/*/_*.so
