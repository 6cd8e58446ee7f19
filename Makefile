# ilcrig — the two commands are `make demo` and `make test`; each runs `make setup`.
#   make          build build/rigtarget and build/rigsim (and the C tests)
#   make setup    install apt packages, .venv and the vcan VM image (idempotent)
#   make test     every suite: ctest (CMocka, Eigen reference, ARM checks),
#                 pytest tests/host, and pytest tests/hil under hil/with-vcan
#   make demo     the main job on the virtual rig
#   make bench    benchmarks that print figures (no pass/fail)
SHELL := /bin/bash
PY    := .venv/bin/python
BUILD := build
HIL_TIMEOUT_S ?= 2400

.PHONY: all build setup setup-then-build setup-rest test test-c test-host test-hil demo bench clean

all: build

setup:
	@scripts/setup.sh

build:
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
	@MAKEFLAGS= cmake --build $(BUILD) -j2

# `make setup`, then `make build`, with the build beside the venv and VM image
# steps (it needs only the apt packages; the venv is mostly download): the
# output of each is held and printed whole when it ends.
setup-then-build:
	@rm -f .setup-failed
	@scripts/setup.sh apt
	@$(MAKE) --no-print-directory -j2 --output-sync=target setup-rest build || \
	  { cat .setup-failed 2>/dev/null || echo "make: the build failed (its output is above)"; exit 1; } >&2

setup-rest:
	@scripts/setup.sh venv vm

test: setup-then-build
	@scripts/run-tests

test-c: build
	@cd $(BUILD) && ctest --output-on-failure

test-host:
	@$(PY) -m pytest tests/host

test-hil: build
	@hil/with-vcan --timeout $(HIL_TIMEOUT_S) $(PY) -m pytest tests/hil

demo: setup-then-build
	@scripts/demo

bench: setup build
	@scripts/bench

clean:
	rm -rf $(BUILD)
