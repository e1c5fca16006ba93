# neurowalk: the two README commands are `make run` (main job) and `make test` (full test suite).
# Both install missing Debian packages first (`make deps`), configure and build.
BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
DEB_PACKAGES := build-essential cmake pkg-config libode-dev libeigen3-dev libnlopt-cxx-dev \
  libsuitesparse-dev libgtest-dev libbenchmark-dev libcli11-dev libtomlplusplus-dev \
  nlohmann-json3-dev libfmt-dev libboost-dev libpagmo-dev gnuplot-nox python3 \
  libjs-three chromium libopenmpi-dev openmpi-bin
NW := $(BUILD)/neurowalk

.PHONY: all deps configure build test run bench check-long clean

all: build

deps:
	@bash scripts/install-deps.sh $(DEB_PACKAGES)

# Order-only on deps so that `make -j` never configures before the packages are installed.
$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

configure: $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900 -LE long

# Heavy scenario checks that do not belong in the default suite.
check-long: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L long

# The main job: see README.md.
run: build
	bash scripts/main-job.sh $(NW)

bench: build
	$(NW) bench --json
	@if [ -x $(BUILD)/nw_bench ]; then $(BUILD)/nw_bench --benchmark_format=json; fi

clean:
	rm -rf $(BUILD)
