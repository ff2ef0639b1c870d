# capermoma_bt: two commands do everything on a fresh machine.
#   make demo   set up (when missing) and run one trial with the live tree view
#   make test   set up (when missing) and run the whole test suite (the test and ray extras included)
#   make check  the code checks: ruff (lint and format), mypy, import-linter's layering contracts
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
STAMP  := $(VENV)/.capermoma-installed
PLUGIN_DIRS := $(sort $(dir $(wildcard plugins/*/pyproject.toml)))
# torch is pinned: on this kind of machine 2.13.0 is a local CPU wheel; a plain `torch` pulls a CUDA build.
TORCH  := torch==2.13.0

.PHONY: setup demo test check bench clean sysdeps

setup: $(STAMP)

# open3d's wheel needs the system library libusb-1.0 to import.
sysdeps:
	@if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then \
	  echo "installing libusb-1.0 (needed by open3d)"; \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq libusb-1.0-0 >/dev/null; \
	fi

$(STAMP): pyproject.toml $(wildcard plugins/*/pyproject.toml) | sysdeps
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q $(TORCH)
	$(PIP) install -q -e '.[test,dev,ray]' $(foreach d,$(PLUGIN_DIRS),-e $(d))
	@touch $(STAMP)

demo: setup
	$(VENV)/bin/capermoma demo

test: setup
	$(PY) -m pytest

# the checks docs/architecture.md describes; CI runs them before the tests
check: setup
	$(VENV)/bin/ruff check capermoma_bt plugins tests scripts
	$(VENV)/bin/ruff format --check capermoma_bt plugins tests scripts
	$(VENV)/bin/mypy
	$(VENV)/bin/lint-imports

bench: setup
	$(VENV)/bin/capermoma bench exp1 --workers 2

clean:
	rm -rf $(VENV) runs results
