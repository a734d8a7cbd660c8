# armkit: `make demo` and `make test` work on a fresh clone.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
# make demo installs what armkit needs; make test adds the development tools (pytest,
# hypothesis, Pinocchio, ruff). Each reinstalls when the build files change.
RUNTIME := $(VENV)/.armkit-runtime
DEV     := $(VENV)/.armkit-dev
BUILD   := pyproject.toml setup.py src/armkit/_fastcall.c
PIP     := $(PY) -m pip install --quiet --disable-pip-version-check
# uv installs the same versions as pip in a few seconds instead of ~30 (it downloads and
# unpacks in parallel); where uv cannot be had, pip does the install.
# Byte-code is compiled at install (as pip does): where PYTHONDONTWRITEBYTECODE is set,
# nothing else would, and every process would compile sympy and matplotlib from source.
install = { ($(PIP) 'uv>=0.4,<1' >/dev/null 2>&1 \
	&& $(PY) -m uv pip install --quiet --compile-bytecode --python $(PY) $(1)) || $(PIP) $(1); } \
	&& $(PY) -m compileall -q src/armkit

.PHONY: demo test bench lint clean

$(PY):
	$(PYTHON) -m venv $(VENV)

# After an install, armkit warm compiles the kernels on every core (numba caches them): for
# make demo those the tour runs (the rest compile at their first use), for make test all.
$(RUNTIME): $(BUILD) | $(PY)
	$(call install,-e .)
	$(VENV)/bin/armkit warm --tour
	@touch $(RUNTIME)

$(DEV): $(BUILD) | $(PY)
	$(call install,-e '.[dev]')
	$(VENV)/bin/armkit warm
	@touch $(DEV) $(RUNTIME)

demo: $(RUNTIME)
	$(VENV)/bin/armkit demo

# The browser test (tests/test_view_browser.py) drives Debian's Chromium: installed here
# where it is missing and apt-get can (root); elsewhere that test fails with the command.
test: $(DEV)
	@[ -x /usr/bin/chromium ] || [ "$$(id -u)" != 0 ] || ! command -v apt-get >/dev/null \
	  || { echo "make test: installing Debian's chromium for the browser test"; \
	       apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium \
	       >/dev/null; } || echo "make test: could not install chromium (apt-get install -y chromium)"
	$(PY) -m pytest -q -n auto --dist loadgroup

bench: $(DEV)
	$(call install,-e '.[dev,bench]')
	$(PY) benchmarks/compare.py
	$(PY) benchmarks/ik.py

lint: $(DEV)
	$(PY) -m ruff check src tests benchmarks examples
	$(PY) -m ruff format --check src tests benchmarks examples

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache .hypothesis
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
