# Two commands do all the set-up: `make run` (the main job) and `make test` (the test suite).
# Both create or refresh the project venv in .venv/ from the pinned requirement files; a second call
# reinstalls nothing unless a requirement file or setup.py changed.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# ROS interface packages built here (interfaces/), rebuilt when a definition, the toolchain or the venv changes
INTERFACES := $(shell find interfaces -type f -not -name '*.pyc' 2>/dev/null)
INTERFACES_STAMP := $(VENV)/.interfaces
# numba's kernels compiled into their caches once, so the first node to start does not wait for the compiler
KERNELS := $(wildcard aerostat_ros/model/*.py aerostat_ros/sensors/*.py aerostat_ros/sim/*.py aerostat_ros/estimation/*.py \
                      aerostat_ros/gym/*.py)
KERNELS_STAMP := $(VENV)/.kernels

export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_LOG_DIR ?= $(CURDIR)/log/ros

.PHONY: venv run lint test test-unit test-integration test-one-core test-loaded fuzz bench docs figures clean

venv: $(KERNELS_STAMP)

$(STAMP): requirements.txt requirements-dev.txt requirements-nodeps.txt setup.py setup.cfg package.xml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -r requirements-dev.txt
	$(BIN)/python -m pip install --quiet --no-deps -r requirements-nodeps.txt
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

$(INTERFACES_STAMP): $(STAMP) requirements-interfaces.txt $(INTERFACES)
	$(BIN)/python -m pip install --quiet -r requirements-interfaces.txt
	bash interfaces/build.sh $(VENV)
	touch $(INTERFACES_STAMP)

$(KERNELS_STAMP): $(INTERFACES_STAMP) $(KERNELS)
	$(BIN)/python -m aerostat_ros.cli.compile_kernels
	touch $(KERNELS_STAMP)

run: $(KERNELS_STAMP)
	$(BIN)/aerostat_baseline
	$(BIN)/aerostat-bringup

# ruff first (ruff.toml: line length, unused imports, blind excepts without a reason), then the suite
lint: $(STAMP)
	$(BIN)/ruff check --quiet .

test: lint $(KERNELS_STAMP)
	$(BIN)/python -m pytest -q test

# the edit loop: the quick in-process tests (no nodes, no clients, none of the slow ones)
test-unit: $(KERNELS_STAMP)
	$(BIN)/python -m pytest -q -m "unit and not slow" test

test-integration: $(KERNELS_STAMP)
	$(BIN)/python -m pytest -q -m integration test

# The integration tier on a slow machine: pinned to one core, and beside two busy processes the session starts
# and stops (docs/testing.md, "On any machine")
test-one-core: $(KERNELS_STAMP)
	taskset -c 0 $(BIN)/python -m pytest -q -m integration test

test-loaded: $(KERNELS_STAMP)
	$(BIN)/python -m pytest -q -m integration --cpu-hog 2 test

# The fuzz harness with ten times the examples of `make test` (and a fresh random seed each run).
fuzz: $(KERNELS_STAMP)
	FUZZ_SCALE=10 $(BIN)/python -m pytest -q test/test_fuzz.py test/test_fuzz_nodes.py

bench: $(KERNELS_STAMP)
	$(BIN)/python benchmarks/bench_model.py
	$(BIN)/python benchmarks/bench_sim_node.py
	$(BIN)/python benchmarks/bench_allocation.py
	$(BIN)/python benchmarks/bench_study.py
	$(BIN)/python benchmarks/bench_turbulence.py
	$(BIN)/python benchmarks/bench_control.py
	$(BIN)/python benchmarks/bench_bridge.py
	$(BIN)/python benchmarks/bench_mission.py
	$(BIN)/python benchmarks/bench_lockstep.py
	$(BIN)/python benchmarks/bench_fleet.py
	$(BIN)/python benchmarks/bench_view.py
	$(BIN)/python benchmarks/bench_sensors.py
	$(BIN)/python benchmarks/bench_energy.py
	$(BIN)/python benchmarks/bench_estimator.py
	$(BIN)/python benchmarks/bench_sim_interfaces.py
	$(BIN)/python benchmarks/bench_stack_pace.py
	$(BIN)/python benchmarks/bench_gym.py

# docs/ros_interface.md from the contract and the parameter tables (test_parameters checks it is current)
docs: $(KERNELS_STAMP)
	$(BIN)/python -m aerostat_ros.cli.interface_docs

clean:
	rm -rf $(VENV) build install log *.egg-info

# The paper's figures, regenerated into docs/figures (README "Reproducing the paper" shows them).
FIGURES := docs/figures
figures: $(INTERFACES_STAMP)
	for c in zero-input zero-state coupling sling mass; do $(BIN)/aerostat-study responses --case $$c --out $(FIGURES) --no-progress || exit 1; done
	$(BIN)/aerostat-study envelope --points 50 --out $(FIGURES) --no-progress
	$(BIN)/aerostat-study modes --out $(FIGURES) --no-progress
	$(BIN)/aerostat-study gust --out $(FIGURES) --no-progress
	$(BIN)/aerostat-study turbulence --seeds 200 --out $(FIGURES) --no-progress
	$(BIN)/aerostat-study closed-loop --points 20 --out $(FIGURES) --no-progress
	$(BIN)/python -m aerostat_ros.view.render $(FIGURES)/scene.png
	$(BIN)/aerostat-study rl-eval --baselines --regime all --out $(FIGURES) --no-progress
