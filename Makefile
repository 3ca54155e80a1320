# Chariot: `make demo` and `make test` from a clean clone (Python 3.11 or 3.12 + PyPI).
VENV ?= .venv
PY = $(VENV)/bin/python
PYTHON3 ?= python3
STAMP = $(VENV)/.chariot-requirements.stamp
PACKAGES = $(sort $(patsubst %/__init__.py,%,$(filter-out test/%,$(wildcard */__init__.py))))
CODE_DIRS = $(PACKAGES) test launch bench setup.py

# Keep DDS on this machine (shared memory only, localhost discovery) and off other domains.
export FASTDDS_BUILTIN_TRANSPORTS ?= SHM
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_DOMAIN_ID ?= 57
# Ray (chariot-sweep --ray, its test) never reports usage to the internet.
export RAY_USAGE_STATS_ENABLED ?= 0
# make test's pytest-xdist workers (test/conftest.py gives each its own ROS domains); 0: none
TEST_WORKERS ?= 2

.PHONY: venv install install-pkg demo test bench lint clean FORCE

.DEFAULT_GOAL := venv

# The venv with the pinned requirements; redone only when the pins change.  --no-compile: pip
# byte-compiles none of their ~7,500 modules (a third of the install's time; Python compiles
# the few a run imports on first use).
$(STAMP): requirements.txt requirements-dev.txt
	test -x $(PY) || $(PYTHON3) -m venv $(VENV)
	$(PY) -m pip install --disable-pip-version-check -q --no-compile -r requirements-dev.txt
	touch $@

# The package in the venv, installed (and its control cycle compiled with mypyc) once per change
# of what setup.py installs or how: the packages, config, launch, urdf, resource, the setup
# files, mypy.ini (mypyc's options) and the pins.  PKG_LIST holds the list of those files and is
# rewritten only when the list changes, so that a deleted or an added file reinstalls too.
PKG_STAMP = $(VENV)/.chariot-package.stamp
PKG_LIST = $(VENV)/.chariot-package.files
PKG_FILES := $(sort $(shell find $(PACKAGES) config launch urdf resource -type f \
	! -name '*.pyc' 2>/dev/null) setup.py setup.cfg package.xml mypy.ini)

$(PKG_LIST): $(STAMP) FORCE
	@echo '$(PKG_FILES)' | cmp -s - $@ || echo '$(PKG_FILES)' > $@

# setuptools leaves build/lib (build/lib.<platform> with the compiled cycle) behind, and would
# ship modules deleted since: drop it first.
$(PKG_STAMP): $(STAMP) $(PKG_LIST) $(PKG_FILES)
	rm -rf build/lib build/lib.* build/bdist.* chariot.egg-info
	$(PY) -m pip install --disable-pip-version-check -q --no-deps --no-build-isolation .
	touch $@

# `make venv` (and every target that runs the package): the requirements and the package.
venv: $(PKG_STAMP)

install: $(PKG_STAMP)

# Reinstall even though nothing changed (e.g. after installing by hand with other settings).
install-pkg:
	rm -f $(PKG_STAMP)
	$(MAKE) --no-print-directory install

FORCE:

demo: install
	$(VENV)/bin/chariot-scenario --engine pybullet --gait free --profile paper-fig9 --out out/demo
	@echo "demo output: $(CURDIR)/out/demo (summary.json, trace.csv, *.png, robot.png)"
	@echo "next (README.md, \"After the demo\"):"
	@echo "  $(VENV)/bin/chariot-paper"
	@echo "  $(VENV)/bin/chariot-sweep --gait free,free_va --family joystick,reversal --runs 2 --out out/sweep"
	@echo "  $(VENV)/bin/chariot-run gait sim      # the gait and sim nodes on ROS 2 (PyPI); Ctrl-C ends"
	@echo "  ros2 launch chariot sim.launch.py rviz:=true      # on a ROS 2 Jazzy install"
	@echo "  make test"

test: install
	$(PY) -m pytest test -q -n $(TEST_WORKERS) --dist loadscope

bench: install
	$(PY) bench/run.py

lint: $(STAMP)
	$(VENV)/bin/ruff check $(CODE_DIRS)
	$(VENV)/bin/flake8 $(CODE_DIRS)
	$(VENV)/bin/mypy --config-file mypy.ini

clean:
	rm -rf build install log out *.egg-info .pytest_cache .mypy_cache .ruff_cache .hypothesis
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +
