# cubispec: `make demo` runs the main job on scenes/default.toml, `make test` the tests.
# Both run `setup` first, which is fast when nothing changed.
#
# `setup` installs exactly requirements.lock (every distribution, pinned with ==,
# pip and setuptools included) into a new .venv, then cubispec itself without
# touching the pins. `lock` re-resolves the lock to the newest releases that
# pyproject.toml allows, regenerates every generated doc with them and shows
# what moved. `docs` regenerates the generated docs with the installed tools.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
LOCK   := requirements.lock
STAMP  := $(VENV)/.installed
SCENE  ?= scenes/default.toml
OUT    ?= out
PYTEST_ARGS ?=
# The suite runs over this many pytest-xdist workers, a test file per worker at a
# time (module fixtures are built once); 0 runs it in this process.
TEST_WORKERS ?= 2
LOCK_VENV := build/lock-venv

.PHONY: setup system demo test bench bench-proof bench-formal bench-fronts bench-synth bench-netlist lint docs lock clean

setup: $(STAMP)

# A new lock means a new venv: nothing of the old resolution may stay behind.
$(STAMP): pyproject.toml $(LOCK)
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --no-deps -r $(LOCK)
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	$(PY) -m pip check
	@touch $(STAMP)

# Debian tools the tests run besides the venv's, as command:package: Icarus
# Verilog runs the written testbench (docs/integration.md); Chromium, driven by
# its chromedriver through selenium, opens the report page
# (tests/report/test_page.py). Installed only when missing.
DEBIAN_TOOLS := iverilog:iverilog chromium:chromium chromedriver:chromium-driver
system:
	@missing=""; for t in $(DEBIAN_TOOLS); do command -v $${t%%:*} >/dev/null || missing="$$missing $${t#*:}"; done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing Debian packages:$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	  else echo "make: the tests need the Debian packages$$missing; install them, or run as root with apt-get" >&2; exit 1; fi; \
	fi

demo: setup
	$(VENV)/bin/cubispec demo $(SCENE) -o $(OUT)

test: setup system
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile --durations=15 $(PYTEST_ARGS)

# The golden model against float64 numpy; the simulators against cocotb; the
# default scene's unit: its harness alone beside the depth-1 unit's, and its
# exhaustive proof end to end against its harness alone (per CPU-second too).
bench: setup
	$(PY) benchmarks/bench_golden.py
	$(PY) benchmarks/bench_sim.py

# The streamed exhaustive proof at 20 to 28 input bits: peak memory, rate on
# 1 and 2 workers, the harness alone against the proof end to end at 16, 20
# and 24 bits, the 32-bit projection from a 30-bit two-material proof, the
# width search's time at 20 and 24 bits (about 15 minutes).
bench-proof: setup
	$(PY) benchmarks/bench_proof.py --widths 20,24

# The formal proof over a matrix of units (every structure and depth, three
# solvers): seconds per check (docs/formal.md; about 15 minutes, measured before
# the two segmented units joined the matrix).
bench-formal: setup
	$(PY) benchmarks/bench_formal.py

# The unit's Fmax on every scene of the matrix (scenes/default.toml and
# scenes/matrix/), every timed unit with MULT18X18D primitives (--dsp ecp5),
# against the bare multiplier, two workers, cached (about 15 minutes cold);
# exit 1 when a scene is below 0.95x. TARGET=FAMILY-DEVICE measures another target
# (`cubispec targets` lists them; another family's --dsp becomes inferred).
TARGET ?=
bench-synth: setup
	$(PY) benchmarks/bench_synth.py --jobs 2 --dsp ecp5 $(if $(TARGET),--target $(TARGET))

# Every unit of the synthesis matrix proven bit-exact after synthesis on
# TARGET (default ECP5; Yosys alone, no placement; cached), then faults planted
# in each timed family's netlist of a small unit (a LUT's table, a carry-in,
# a DSP operand's bits), each of which the proof must catch (minutes).
bench-netlist: setup
	$(PY) benchmarks/bench_netlist.py $(if $(TARGET),--target $(TARGET))
	$(PY) benchmarks/bench_faults.py

# The report's run-time fronts, three runs in a row per scene: the same or not,
# and how near each run came to changing one (minutes).
bench-fronts: setup
	$(PY) benchmarks/bench_fronts.py scenes/default.toml scenes/one-material.toml scenes/shifted.toml

lint: setup
	$(PY) -m pyflakes model tools hw sim analysis report cli tests benchmarks

# Every generated doc, from its generator, with the installed tools (synthesis is cached).
docs: setup
	$(PY) -m cubispec.report.docs --scene $(SCENE)

# The newest releases pyproject.toml allows, resolved in a scratch venv; then
# the docs regenerated with them, and the diff of the lock and of the docs.
lock:
	rm -rf $(LOCK_VENV)
	$(PYTHON) -m venv $(LOCK_VENV)
	$(LOCK_VENV)/bin/python -m pip install --quiet --upgrade pip setuptools
	$(LOCK_VENV)/bin/python -m pip install --quiet '.[dev]'
	{ echo "# The exact environment of 'make setup' (pip install --no-deps -r $(LOCK))."; \
	  echo "# Written by 'make lock' on $$(date -u +%Y-%m-%d) with $$($(LOCK_VENV)/bin/python -V); do not edit by hand."; \
	  $(LOCK_VENV)/bin/python -m pip freeze --all --exclude cubispec; } > $(LOCK).new
	mv $(LOCK).new $(LOCK)
	rm -rf $(LOCK_VENV)
	$(MAKE) docs
	git --no-pager diff --stat -- $(LOCK) docs
	git --no-pager diff --word-diff=plain --unified=0 -- $(LOCK) docs

clean:
	rm -rf $(OUT) build .pytest_cache
