# aquaevo: `make run` runs the experiment, `make test` runs the whole suite and builds the docs;
# both set up first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.aquaevo-setup
DOCS_STAMP := $(VENV)/.aquaevo-docs
NATIVE := $(wildcard src/aquaevo/*/*.c src/aquaevo/*/*.h)

.PHONY: setup run test lint bench wheel clean docs picture

setup: $(STAMP)

# (Re)installs when the venv is missing or the build inputs changed; the editable install
# compiles the native plugins against the pinned mujoco wheel (no build isolation, so the build
# uses exactly the mujoco that runs it).
$(STAMP): pyproject.toml setup.py constraints.txt $(NATIVE)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt setuptools wheel mujoco numpy
	$(BIN)/python -m pip install --quiet -c constraints.txt --no-build-isolation -e '.[test,dev,ray]'
	$(BIN)/python -c "import aquaevo; print('aquaevo', aquaevo.__version__, 'plugins', *aquaevo.load_plugins())"
	@# the replay page's tests drive Debian's chromium; install it when missing and root
	@command -v chromium >/dev/null 2>&1 || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null \
	  && (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) \
	  >/dev/null 2>&1 || echo "note: chromium not installed; the browser tests will be skipped"; }
	touch $@

# the paper's full experiment (seed 0) in a new directory under runs/ each time, then its replay
# and report
run: setup
	$(BIN)/aquaevo validate
	@out=runs/$$(date +%Y%m%d-%H%M%S)-seed0; \
	  $(BIN)/aquaevo evolve --seed 0 --out $$out && \
	  $(BIN)/aquaevo replay $$out && \
	  $(BIN)/aquaevo report $$out && \
	  echo "open $$out/report.html (and $$out/replay.html) in a browser"

# the docs extra's packages (pyproject.toml), pinned, beside the package (not reinstalling it)
$(DOCS_STAMP): $(STAMP) pyproject.toml constraints.txt
	$(BIN)/python -c "import tomllib; print(*tomllib.load(open('pyproject.toml', 'rb'))\
	  ['project']['optional-dependencies']['docs'], sep='\n')" > $(VENV)/docs-requirements.txt
	$(BIN)/python -m pip install --quiet -c constraints.txt -r $(VENV)/docs-requirements.txt
	touch $@

# the site into docs/_build/html, read afresh (-E) with warnings as errors: a broken link or
# reference, an undocumented config key or a notebook cell that raises fails it (docs/README.md)
docs: $(DOCS_STAMP)
	$(BIN)/sphinx-build -E -W --keep-going -n -q -c docs -b html . docs/_build/html
	@echo "docs: open docs/_build/html/index.html"

# docs/_static/swimmer.gif from a committed evolved run (docs/_ext/make_picture.py)
picture: setup
	$(BIN)/python docs/_ext/make_picture.py

# the suite in two passes (pyproject.toml, markers): all but Ray's tests on two workers, then
# Ray's alone; and the docs
test: setup docs
	$(BIN)/ruff check src tests benchmarks studies
	$(BIN)/python -m pytest -n 2 -m "not ray"
	$(BIN)/python -m pytest -m ray

bench: setup
	$(BIN)/python benchmarks/water_cost.py

wheel: setup
	$(BIN)/python -m pip wheel --no-deps --no-build-isolation -w dist .

clean:
	rm -rf $(VENV) build dist src/*.egg-info src/aquaevo/*/_*.so
