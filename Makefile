# Two commands set everything up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow test-all bench figures clean constraints docs chromium

# constraints.txt pins every installed package to the versions the test suite last passed with
# (regenerate with `make constraints` after a deliberate upgrade, then run `make test-all`).
$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test]"
	touch $(STAMP)

## chromium: Debian's chromium and chromium-driver, which the explorer's browser tests drive (never a downloaded build)
CHROMIUM := /usr/bin/chromium
chromium:
	@if [ -x $(CHROMIUM) ]; then exit 0; fi; \
	if ! command -v apt-get >/dev/null 2>&1; then \
		echo "error: $(CHROMIUM) is missing and this machine has no apt-get: install Chromium and ChromeDriver" \
		     "(Debian packages chromium, chromium-driver) by hand; the explorer's browser tests need $(CHROMIUM)" >&2; \
		exit 1; fi; \
	SUDO=; if [ "$$(id -u)" != 0 ]; then SUDO=sudo; fi; \
	echo "installing Debian's chromium and chromium-driver (apt-get; the explorer's browser tests drive it)"; \
	if ! { $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q chromium chromium-driver; }; then \
		echo "error: apt-get could not install chromium and chromium-driver (run as root, or with sudo, on Debian);" \
		     "the explorer's browser tests need $(CHROMIUM)" >&2; \
		exit 1; fi; \
	test -x $(CHROMIUM) || { echo "error: apt-get installed chromium but $(CHROMIUM) is still missing" >&2; exit 1; }

## constraints: record the versions installed in .venv as the tested set
constraints: $(STAMP)
	$(PY) -m pip freeze --exclude-editable | grep -v '^herringbone' > constraints.txt

## demo: create .venv, install, run every study of the paper on the built-in configuration, write its report
demo: $(STAMP)
	@echo "demo 1/3: gear geometry and ISO 6336 stiffness of the paper's pair (a few seconds)"
	$(VENV)/bin/herringbone stiffness paper
	@echo "demo 2/3: one simulation of the paper's configuration (about a minute the first time, most of it compiling the kernel, which is then cached)"
	$(VENV)/bin/herringbone simulate paper -o out/demo
	@echo "demo 3/3: every study of the paper, Figs. 9-24 (several minutes on 2 cores; it prints its own estimate, then a progress line every 10 s)"
	$(VENV)/bin/herringbone study paper -o out/paper
	@echo "report: out/paper/report.html"

## test: create .venv if needed, install, run the fast test suite (< 15 min on 2 cores) in TEST_WORKERS processes
## (pytest-xdist, one test file per process at a time: the cold compiles of the kernels run side by side)
TEST_WORKERS ?= 2
XDIST := -n $(TEST_WORKERS) --dist loadfile
test: $(STAMP) chromium
	HERRINGBONE_VALIDATION=out/validation/checks.json $(PY) -m pytest -q --durations=15 $(XDIST)

## test-slow: the long checks only
test-slow: $(STAMP)
	$(PY) -m pytest -q -m slow $(XDIST)

test-all: $(STAMP) chromium
	$(PY) -m pytest -q -m "slow or not slow" $(XDIST)

## bench: benchmarks (print inputs, machine and ratios; never asserted)
bench: $(STAMP)
	cd benchmarks && ../$(PY) bench_rk4.py && ../$(PY) bench_train.py && ../$(PY) bench_bifurcation.py && ../$(PY) bench_resonance.py && ../$(PY) bench_map.py && ../$(PY) bench_yardstick.py && ../$(PY) bench_study.py && ../$(PY) bench_study_parts.py
	cd benchmarks && ../$(PY) bench_speed_sweep.py && ../$(PY) bench_continuation.py --reproduction && ../$(PY) bench_basins.py && ../$(PY) bench_lyapunov_spectrum.py && ../$(PY) bench_lyapunov_loop.py && ../$(PY) bench_run_up.py && ../$(PY) bench_threads.py && ../$(PY) bench_specialise.py && NUMBA_NUM_THREADS=1 ../$(PY) bench_linear_variants.py

## figures: regenerate the figures shown in README.md and docs/
figures: $(STAMP)
	$(VENV)/bin/herringbone simulate paper -o out/figures
	$(VENV)/bin/herringbone study paper -o out/paper
	mkdir -p docs/figures
	cp out/figures/mesh_response.png docs/figures/mesh_response.png
	cp out/paper/figures/bifurcation_line1_reproduction.png docs/figures/bifurcation_line1_reproduction.png
	cp out/paper/figures/response_line1_w1p55.png docs/figures/response_line1_w1p55.png
	cp out/paper/figures/gear_hb_branch.png docs/figures/gear_hb_branch.png
	cp out/paper/figures/resonance_cross_validation.png docs/figures/resonance_cross_validation.png

## docs: build the documentation site (docs/_build/html) with warnings as errors, running the gallery
$(VENV)/.docs-installed: $(STAMP)
	$(PY) -m pip install --quiet -c constraints.txt -e ".[docs]"
	touch $@

docs: $(VENV)/.docs-installed
	MPLBACKEND=Agg $(PY) -m sphinx -W --keep-going -b html docs docs/_build/html

clean:
	rm -rf $(VENV) out .pytest_cache docs/_build docs/auto_examples docs/api/generated docs/sg_execution_times.rst
