# exostack: two entry points, `make demo` and `make test` (see README.md).
# Every rclpy process started from here keeps DDS discovery on this machine.
SHELL := /bin/bash
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
# NumPy's kernels as every exostack process has them (exo_core/numerics.py; a unit test keeps
# this value equal to NUMPY_DISABLED_FEATURES there), for the unit tests' processes.
export NPY_DISABLE_CPU_FEATURES ?= X86_V4 AVX512_ICL AVX512_SPR
# A domain of this invocation's own (1..100), so that two runs on one machine never meet.
ifeq ($(origin ROS_DOMAIN_ID),undefined)
ROS_DOMAIN_ID := $(shell echo $$(( $$$$ % 100 + 1 )))
endif
export ROS_DOMAIN_ID
ROOT := $(abspath .)
VENV := $(ROOT)/.venv
PY := $(VENV)/bin/python
WS := $(ROOT)/ros_ws
# What the build installs: the packages' tests (src/<pkg>/test) are not installed, so editing
# them rebuilds nothing.
SRC_FILES := $(shell find $(WS)/src $(ROOT)/examples -type f -not -name '*.pyc' \
  -not -path '*/__pycache__/*' -not -path '$(WS)/src/*/test/*' 2>/dev/null)
PKGS := exo_core exo_plant exo_controllers exo_bag exo_scoring exo_sim exo_tuner exo_bringup

.PHONY: all env build demo test lint unit integration bench clean

all: demo

env: $(VENV)/.stamp

$(VENV)/.stamp: requirements.lock scripts/find_python.sh
	@PY312=$$(scripts/find_python.sh) || exit 1; \
	if [ ! -x $(PY) ]; then echo "creating $(VENV) with $$PY312"; "$$PY312" -m venv $(VENV) || exit 1; fi
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.lock
	@touch $@

build: $(WS)/install/.stamp

$(WS)/install/.stamp: $(VENV)/.stamp $(SRC_FILES)
	cd $(WS) && PATH=$(VENV)/bin:$$PATH $(VENV)/bin/colcon --log-base log build \
	  --base-paths src ../examples --build-base build --install-base install \
	  --event-handlers console_cohesion- status- summary+ >/dev/null
	@touch $@
	@# numba checks a cached function against its own file only, not against the kernels it
	@# calls from other files: after a change to one, a caller's cache would run the old code
	@# (or crash on its old layout). A build therefore starts the caches afresh.
	@find $(WS)/install \( -name '*.nbi' -o -name '*.nbc' \) -delete
	@# ssp4's and walker9's plant steps are compiled by numba on first use and cached beside
	@# them: do it here, once per build, so that the first `exo sim` does not sit 3-35 s silent.
	@./exo sim --duration 0.002 --json >/dev/null
	@./exo sim --model walker9 --duration 0.002 --json >/dev/null

demo: build
	./exo run --bag bags/demo.mcap
	./exo score bags/demo.mcap

lint: env
	$(VENV)/bin/ruff check ros_ws/src tests examples
	$(VENV)/bin/ruff format --check ros_ws/src tests examples
	$(VENV)/bin/mypy

# Each package's unit tests (ros_ws/src/<pkg>/test) through colcon test, from fresh results only.
# colcon test exits 0 when tests fail; colcon test-result exits 1 on any failure or error.
# --python-testing pytest: a package without extras_require test (or without tests) is run by
# pytest too, not by colcon's unittest fallback, which fails when it finds no tests.
unit: build
	cd $(WS) && $(VENV)/bin/colcon test-result --test-result-base build --delete-yes >/dev/null
	cd $(WS) && PATH=$(VENV)/bin:$$PATH $(VENV)/bin/colcon --log-base log test \
	  --base-paths src --build-base build --install-base install --python-testing pytest \
	  --event-handlers console_cohesion+ status- summary+
	cd $(WS) && $(VENV)/bin/colcon test-result --test-result-base build --verbose

# The tests that spin nodes, start the graph's processes or cross packages (tests/).
integration: build
	./exo pytest -q tests

test: build lint unit integration

bench: build
	./exo bench

clean:
	rm -rf $(WS)/build $(WS)/install $(WS)/log
