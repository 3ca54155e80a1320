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

.PHONY: venv install install-pkg demo test bench lint clean

# The venv with the pinned requirements; redone only when the pins or setup.py change.
$(STAMP): requirements.txt requirements-dev.txt setup.py
	test -x $(PY) || $(PYTHON3) -m venv $(VENV)
	$(PY) -m pip install --disable-pip-version-check -q -r requirements-dev.txt
	$(MAKE) --no-print-directory install-pkg
	touch $@

venv: $(STAMP)

# Cheap re-install of the package itself so the venv always runs the current code.
install: venv
	$(MAKE) --no-print-directory install-pkg

# setuptools leaves build/lib (build/lib.<platform> with the compiled cycle) behind, and would
# ship modules deleted since: drop it first.
install-pkg:
	rm -rf build/lib build/lib.* build/bdist.* chariot.egg-info
	$(PY) -m pip install --disable-pip-version-check -q --no-deps --no-build-isolation .

demo: install
	$(VENV)/bin/chariot-scenario --engine pybullet --gait free --profile paper-fig9 --out out/demo
	@echo "demo output: $(CURDIR)/out/demo (summary.json, trace.csv, *.png, robot.png)"

test: install
	$(PY) -m pytest test -q

bench: install
	$(PY) bench/run.py

lint: venv
	$(VENV)/bin/ruff check $(CODE_DIRS)
	$(VENV)/bin/flake8 $(CODE_DIRS)
	$(VENV)/bin/mypy --config-file mypy.ini

clean:
	rm -rf build install log out *.egg-info .pytest_cache .mypy_cache .ruff_cache .hypothesis
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +
