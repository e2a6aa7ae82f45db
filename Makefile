# The two set-up commands of the README:
#   make all    install what is missing, then run the whole pipeline (snakemake target `all`)
#   make test   install what is missing, then run the test suite
# Both are idempotent: the Python environment is rebuilt only when requirements.lock,
# requirements-test.lock or pyproject.toml change, and LIGGGHTS is installed from Debian only when `liggghts` is absent.

VENV   := .venv
BIN    := $(VENV)/bin
# stage commands find the venv's python first
export PATH := $(CURDIR)/$(BIN):$(PATH)
STAMP  := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
CORES  ?= $(shell nproc)
SUDO   := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
PYTHON ?= python3

.PHONY: all test test-nojit install liggghts continuum clean-results

all: install
	$(BIN)/snakemake --profile profiles/local --cores $(CORES) all

test: install $(TEST_STAMP)
	$(BIN)/pytest -m "not slow"

# The kernels' unit tests with numba's JIT off (common.jit.njit honours NUMBA_DISABLE_JIT): the
# kernels run as plain Python, so a debugger or a coverage tool sees inside them. Only unit tests
# that stay fast without compilation (a scene run would take minutes).
KERNEL_TESTS := tests/continuum/test_advection.py tests/continuum/test_flowing_fraction.py \
	tests/continuum/test_viscosity.py tests/continuum/test_geometry_grid.py \
	tests/continuum/test_momentum_transport.py tests/continuum/test_stress_at_rest.py \
	tests/coefficients/test_coefficients_numerics.py
test-nojit: install $(TEST_STAMP)
	NUMBA_DISABLE_JIT=1 $(BIN)/pytest -m "not slow" $(KERNEL_TESTS)

continuum: install
	$(BIN)/snakemake --profile profiles/local --cores $(CORES) continuum

install: $(STAMP) liggghts

$(STAMP): requirements.lock pyproject.toml
	[ -x $(BIN)/python ] || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --disable-pip-version-check -r requirements.lock
	# the stages are importable from the checkout (no build step): a .pth file points at it
	$(BIN)/python -c 'import os, site; open(os.path.join(site.getsitepackages()[0], "coreflow.pth"), "w").write(os.getcwd() + "\n")'
	touch $@

# the test runner and the tests' independent oracles (pyproject's `test` extra)
$(TEST_STAMP): requirements-test.lock $(STAMP)
	$(BIN)/pip install --quiet --disable-pip-version-check -r requirements-test.lock
	touch $@

liggghts:
	@command -v liggghts >/dev/null 2>&1 || { \
	  $(SUDO) apt-get update && \
	  $(SUDO) apt-get install -y --no-install-recommends liggghts; }

clean-results:
	rm -rf results/continuum results/figures results/dem results/coefficients
