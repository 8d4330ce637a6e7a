# cubispec: `make demo` runs the main job on scenes/default.toml, `make test` the tests.
# Both run `setup` first, which is fast when nothing changed.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
SCENE  ?= scenes/default.toml
OUT    ?= out
PYTEST_ARGS ?=

.PHONY: setup demo test bench lint clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

demo: setup
	$(VENV)/bin/cubispec demo $(SCENE) -o $(OUT)

test: setup
	$(PY) -m pytest $(PYTEST_ARGS)

bench: setup
	$(PY) benchmarks/bench_golden.py
	$(PY) benchmarks/bench_sim.py

lint: setup
	$(PY) -m pyflakes model hw sim flow tests benchmarks

clean:
	rm -rf $(OUT) build .pytest_cache
