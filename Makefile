# Thin wrapper over CMake. Quick start: `make demo` and `make test`.
#   make demo   builds the pztsim program (and the Python module, when pybind11 is
#               installed), runs paper_table1 and draws it
#   make test   builds everything (the test suites too) and runs ctest
# Reliability (docs/reliability.md):
#   make test-sanitize   the whole suite under ASan + UBSan (build-sanitize/)
#   make test-tsan       the study engine's tests under ThreadSanitizer (build-tsan/)
#   make lint            clang-format and clang-tidy over the production code
#   make coverage        line coverage of the suite, per folder (build-coverage/)
#   make fuzz            builds the libFuzzer targets with clang in build-fuzz and runs each
#                        for FUZZ_SECONDS (default 60); fails on any crash, leak, timeout or OOM
# Speed (docs/performance.md):
#   make bench           the Google Benchmark suite, merged into results/bench.json
#   make compare         pztsim against SciPy, Octave and the hand-written floor: the ratios
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
PZTSIM := $(BUILD_DIR)/cli/pztsim

.PHONY: all deps configure build pztsim demo test test-sanitize test-tsan lint coverage fuzz bench compare clean

all: build

deps:
	@bash tools/install-deps.sh

# A new build directory is made for Ninja when it is installed: Ninja compiles the
# objects of the libraries in parallel, where Make finishes each library before the
# next one starts. An existing build directory keeps its generator.
GENERATOR ?= $(if $(wildcard $(BUILD_DIR)/CMakeCache.txt),,$(if $(shell command -v ninja 2>/dev/null),-G Ninja))

configure: deps
	@cmake -S . -B $(BUILD_DIR) $(GENERATOR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_ARGS) >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# The program alone: the libraries it links and cli/, none of the tests.
pztsim: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS) --target pztsim

# The program and, when the build has it (pybind11 found: PZTSIM_PYTHON, docs/python.md),
# the Python module in $(BUILD_DIR)/python, in one build.
demo: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS) --target pztsim \
	  $$(grep -qs '^PZTSIM_PYTHON:BOOL=ON' $(BUILD_DIR)/CMakeCache.txt && echo pztsim_python)
	@mkdir -p results
	$(PZTSIM) run scenarios/examples/paper_table1.yaml -o results/paper_table1.h5
	$(PZTSIM) plot results/paper_table1.h5 -o results/paper_table1.png

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# Presets (CMakePresets.json) fix the flags of the instrumented builds.
test-sanitize: deps
	@cmake --preset sanitize >/dev/null
	@cmake --build --preset sanitize -j $(JOBS)
	@ctest --preset sanitize -j $(JOBS)

# The threads of a study (scenarios/montecarlo.cpp) under ThreadSanitizer: the
# libraries and test_scenarios only, and of its tests those of the engine.
test-tsan: deps
	@cmake --preset tsan >/dev/null
	@cmake --build --preset tsan -j $(JOBS)
	@ctest --preset tsan -j $(JOBS)

lint:
	@bash tools/install-deps.sh lint
	@cmake --preset lint >/dev/null
	@bash tools/lint.sh build-lint

coverage:
	@bash tools/install-deps.sh coverage
	@cmake --preset coverage >/dev/null
	@cmake --build --preset coverage -j $(JOBS)
	@find build-coverage -name '*.gcda' -delete
	@ctest --preset coverage -j $(JOBS) >build-coverage/ctest.log || { tail -n 40 build-coverage/ctest.log; exit 1; }
	@tail -n 3 build-coverage/ctest.log
	@python3 tools/coverage.py build-coverage

# Each Google Benchmark executable also writes its JSON (results/bench_<name>.json),
# merged into results/bench.json with the machine's description.
bench: deps
	@cmake -S . -B $(BUILD_DIR) $(GENERATOR) -DCMAKE_BUILD_TYPE=Release -DPZTSIM_BUILD_BENCH=ON >/dev/null
	@cmake --build $(BUILD_DIR) -j $(JOBS)
	@mkdir -p results
	@for b in $(BUILD_DIR)/bench/bench_*; do \
	  $$b --benchmark_out=results/$$(basename $$b).json --benchmark_out_format=json || exit 1; done
	@/usr/bin/python3 bench/merge_results.py results/bench.json $$(for b in $(BUILD_DIR)/bench/bench_*; do \
	  echo results/$$(basename $$b).json; done)
	@/usr/bin/python3 bench/study_throughput.py $(BUILD_DIR)/cli/pztsim

# pztsim side by side with its peers (bench/compare.py, docs/performance.md): the SciPy
# and Octave peers of bench/peers/ (Octave from the bench group of install-deps.sh) and
# the hand-written floor, run alternately; prints the ratios, writes results/compare.json.
COMPARE_ROUNDS ?= 5
compare: deps
	@bash tools/install-deps.sh bench
	@cmake -S . -B $(BUILD_DIR) $(GENERATOR) -DCMAKE_BUILD_TYPE=Release -DPZTSIM_BUILD_BENCH=ON >/dev/null
	@cmake --build $(BUILD_DIR) -j $(JOBS) --target pztsim floor_paper_table1 bench_paper_table1 bench_hifi_step
	@/usr/bin/python3 bench/compare.py $(BUILD_DIR) --rounds $(COMPARE_ROUNDS)

# The fuzz build: clang with libFuzzer, ASan and UBSan, the libraries the targets
# link and the targets only (tests/fuzz/). Crash inputs are kept under FUZZ_DIR.
FUZZ_DIR ?= build-fuzz
FUZZ_SECONDS ?= 60
fuzz:
	@bash tools/install-deps.sh fuzz
	@cmake -S . -B $(FUZZ_DIR) $(if $(wildcard $(FUZZ_DIR)/CMakeCache.txt),,$(if $(shell command -v ninja 2>/dev/null),-G Ninja)) \
	  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
	  -DPZTSIM_BUILD_FUZZ=ON -DPZTSIM_BUILD_TESTS=OFF $(CMAKE_ARGS) >/dev/null
	@cmake --build $(FUZZ_DIR) -j $(JOBS) --target fuzz_targets
	@bash tools/run-fuzz.sh $(FUZZ_DIR) $(FUZZ_SECONDS)

clean:
	rm -rf $(BUILD_DIR) build-sanitize build-tsan build-coverage build-lint build-fuzz
