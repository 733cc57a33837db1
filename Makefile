# skintrace: `make demo` runs the main job, `make test` runs every test.
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export FASTDDS_BUILTIN_TRANSPORTS ?= UDPv4
# Bytecode caches are written (into __pycache__/, ignored by git) even where the
# environment sets PYTHONDONTWRITEBYTECODE: without them every test process (pytest's
# rewritten test modules: ~5 s of CPU per xdist worker) and every node process
# compiles the project's modules again.
unexport PYTHONDONTWRITEBYTECODE
TOP := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
ENV := set +u; source $(TOP)/scripts/env.sh; set -u;
# the test suite on both cores, four workers (pytest-xdist; each worker its own slice
# of the test ROS domains, tests/rosgraph.py); PYTEST_ARGS= runs it in one process.
# Four workers on two cores: many graph tests wait (sim time paced in real time, node
# start-ups, discovery, the field tests' Modbus polling) and the extra workers fill
# those waits (this 2-core machine, a fresh clone with the upstream tools, same tests, one
# run each, back to back: pytest phase 528 s with -n 3, 430 s with -n 4, where vmstat
# still showed the CPUs half idle while the long paced files ran side by side; `make
# test PYTEST_ARGS='-n 3 --dist loadfile --no-loadscope-reorder'` runs the other way).
# --dist loadfile: a worker takes the next test file when it is nearly idle, a file's
# tests stay together (a module-scoped start-up happens once); --no-loadscope-reorder:
# the files in the order conftest.py sorts them (longest first, by the measured seconds
# in tests/durations.json), so that the workers end together
PYTEST_ARGS ?= -n 4 --dist loadfile --no-loadscope-reorder
# A folder with the upstream ROS 2 tools' sources and their install.sh (ros2 launch,
# launch_testing, ros2 param/topic/node): `make test UPSTREAM_ROS=DIR` installs them into
# build/upstream-ros (scripts/upstream-ros.sh) and runs the tests with them, so the
# launch_testing files and the real-CLI tests run too. Empty: the tools the environment
# has (an apt Jazzy has them; the PyPI wheels do not), and those tests say why they skip.
UPSTREAM_ROS ?=
UPSTREAM_ENV := $(if $(UPSTREAM_ROS),$(TOP)/scripts/upstream-ros.sh $(abspath $(UPSTREAM_ROS)) >/dev/null && set +u && source $(TOP)/build/upstream-ros/env.sh && set -u &&,)

.PHONY: bootstrap build test unit-test integration-test demo bench bench-container bench-faults bench-suite bench-soak bench-commission bench-field clean lock doctor

bootstrap:
	@$(TOP)/scripts/bootstrap.sh

build: bootstrap
	@$(TOP)/scripts/build.sh

# the upstream tools' install (pip, ~5 min in a clean clone) needs only the venv: it runs
# beside the colcon build, and the test waits for both
UPSTREAM_BG := $(if $(UPSTREAM_ROS),mkdir -p $(TOP)/build && { SKINTRACE_NO_OVERLAY=1 $(TOP)/scripts/upstream-ros.sh $(abspath $(UPSTREAM_ROS)) > $(TOP)/build/upstream-ros.log 2>&1 & up_pid=$$!; } &&,)
UPSTREAM_WAIT := $(if $(UPSTREAM_ROS),{ wait $$up_pid || { tail -40 $(TOP)/build/upstream-ros.log >&2; echo "upstream-ros: install failed (build/upstream-ros.log)" >&2; exit 1; }; } &&,)

# test-only system tools (mbpoll: scripts/test-tools.sh installs it as root, else says so)
test: bootstrap
	@$(TOP)/scripts/test-tools.sh
	@$(UPSTREAM_BG) $(TOP)/scripts/build.sh && $(UPSTREAM_WAIT) $(ENV) $(UPSTREAM_ENV) cd $(TOP) && SKINTRACE_REQUIRE_ROS=$${SKINTRACE_REQUIRE_ROS:-1} python -m pytest $(PYTEST_ARGS)

demo: build
	@$(ENV) cd $(TOP) && ./skintrace demo

# the default benchmark set (bench/benchlib.py SETS: under 20 minutes by the scripts'
# stored wall times), then BENCHMARKS.md rendered from every stored results file
# (bench/results/*.json); exit 1 when a script failed or missed a stated target
bench: build
	@$(ENV) cd $(TOP) && python bench/run_all.py default

# the long runs, one set each (each rewrites its results files and BENCHMARKS.md)
# many circuits in one process: memory, throughput, 1x latency of 50 circuits
bench-container: build
	@$(ENV) cd $(TOP) && python bench/run_all.py container

# the fault campaign at its full counts in every time mode, and the compound-fault sweep
bench-faults: build
	@$(ENV) cd $(TOP) && python bench/run_all.py faults

# the wall time of make test, phase by phase
bench-suite: build
	@$(ENV) cd $(TOP) && python bench/run_all.py suite

# the 7-day lockstep soak (hours)
bench-soak: build
	@$(ENV) cd $(TOP) && python bench/run_all.py soak

# commissioning through the graph on the bench plants, then measurement quality (noise
# 0 .. 0.5 K, a 0.1 K transmitter) against commissioned controllers: every bench plant
# and 20 generated ones, in-process (about 20 s a plant; bench/commission_sweep.json)
bench-commission: build
	@$(ENV) cd $(TOP) && python bench/run_all.py commission

# the field loop over Modbus TCP on loopback: sample-to-write latency against a bare
# pymodbus round trip in the same run (1000 samples at a real-time factor of 20: ~9 min)
bench-field: build
	@$(ENV) cd $(TOP) && python bench/run_all.py field

doctor: build
	@cd $(TOP) && ./skintrace doctor

clean:
	rm -rf $(TOP)/build $(TOP)/install $(TOP)/log

lock:
	@echo "regenerate requirements/lock.txt: pip install -r requirements/ros.in -r requirements/python.in -r requirements/bench.txt in a fresh venv, then pip freeze (drop the ROS egg names)"
