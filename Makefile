# brushbot — two commands for a fresh machine:
#   make paint   set up and paint the bundled example into out/astronaut/
#   make test    set up and run the test suite (what CI runs)
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup paint test lint bench clean firmware-tools svg-tools

# The robot firmware builds with avr-gcc and its tests run it in simavr. Installed with apt-get
# when we are root (CI, containers); elsewhere those tests skip with a note.
firmware-tools:
	@if ! command -v avr-gcc >/dev/null || ! command -v simavr >/dev/null \
	    || [ ! -e /usr/include/simavr/sim_avr.h ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive \
	      apt-get install -y -qq gcc-avr avr-libc simavr libsimavr-dev >/dev/null; \
	  else echo "note: gcc-avr/simavr missing (not root): firmware tests will skip"; fi; \
	fi
	@if command -v avr-gcc >/dev/null; then $(MAKE) -s -C src/brushbot/robot/firmware >/dev/null; fi

# The SVG tests render painting.svg with librsvg (a real client, as a user's viewer would), installed
# like the firmware tools; without it they skip with a note.
svg-tools:
	@if ! command -v rsvg-convert >/dev/null; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive \
	      apt-get install -y -qq librsvg2-bin >/dev/null; \
	  else echo "note: rsvg-convert missing (not root): the SVG rendering test will skip"; fi; \
	fi

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	# The CPU build of torch first, from the local wheel: otherwise pip pulls a multi-GB CUDA build.
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

paint: $(STAMP)
	$(BIN)/brushbot paint examples/astronaut.png -o out/astronaut --gif --svg

# The suite on TEST_WORKERS processes (pytest-xdist; `make test TEST_WORKERS=auto` on a bigger
# machine); the firmware tests stay on one worker, as they share one build folder and one board.
TEST_WORKERS ?= 2
test: $(STAMP) firmware-tools svg-tools
	$(BIN)/ruff check src tests benchmarks tools
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadgroup

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_render.py
	$(BIN)/python benchmarks/bench_search.py

clean:
	rm -rf out .pytest_cache
