# kinesym — `make demo` runs the main job, `make test` checks the layer contract (`lint-imports`,
# pyproject's [tool.importlinter]) and runs the tests, `make bench` the benchmarks.
# Each target creates .venv if missing, installs system packages when root and absent,
# and installs kinesym with its [dev] extra; all of it is skipped when already done.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.kinesym-installed
APT_PACKAGES := libusb-1.0-0 chromium
DEMO_ARGS ?=

.PHONY: demo test bench setup system-deps lint clean

demo: setup
	$(BIN)/kinesym demo $(DEMO_ARGS)

test: setup
	$(BIN)/lint-imports
	$(BIN)/python -m pytest

bench: setup
	@for script in benchmarks/*_bench.py; do echo "# $$script" >&2; $(BIN)/python $$script || exit 1; done

lint: setup
	$(BIN)/ruff check src tests benchmarks

setup: system-deps $(STAMP)

system-deps:
	@missing=""; for pkg in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$pkg 2>/dev/null | grep -q "ok installed" || missing="$$missing $$pkg"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = "0" ] && command -v apt-get >/dev/null; then \
	    echo "installing system packages:$$missing"; \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing) >/dev/null; \
	  else \
	    echo "please install these system packages:$$missing (sudo apt-get install$$missing)" >&2; \
	  fi; \
	fi

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q -e ".[dev]"
	@touch $(STAMP)

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info .pytest_cache .import_linter_cache kinesym-demo
