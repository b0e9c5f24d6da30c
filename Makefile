# ppfbench: every target that runs code first makes sure the environment exists (`setup`).
VENV ?= .venv
PY := $(VENV)/bin/python
PYTHON ?= python3
TORCH_CPU := torch==2.13.0

.PHONY: setup system-deps test lint format bench reproduce clean

setup: system-deps $(VENV)/.installed

# open3d needs libusb at import time; install it when missing and when we may (root).
system-deps:
	@if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing libusb-1.0-0 (needed by open3d)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libusb-1.0-0; \
	  else \
	    echo "warning: libusb-1.0-0 is missing and we are not root; open3d will not import" >&2; \
	  fi; \
	fi

$(VENV)/.installed: pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@$(PY) -c "import torch" 2>/dev/null || $(PY) -m pip install -q $(TORCH_CPU)
	$(PY) -m pip install -q -e '.[dev]'
	@touch $@

# Two pytest workers (pytest-xdist): both cores of the 2-core machines this targets; tests of
# one xdist_group (those sharing fixed paths) run on one worker.
test: setup
	$(VENV)/bin/pytest -n 2 --dist loadgroup

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: setup
	$(VENV)/bin/ruff check --fix .
	$(VENV)/bin/ruff format .

bench: setup
	$(VENV)/bin/ppfbench bench

reproduce: setup
	$(VENV)/bin/ppfbench reproduce --profile quick

clean:
	rm -rf $(VENV) build *.egg-info
