#!/usr/bin/env bash
# Runs the whole test suite (unit, regression, CLI, contract and headless-browser tests, and the
# Python package's pytest suite against the module built in build/) with ctest, then the unit tests again with assertions and sanitizers (build-check/), then the fuzzers
# (build-fuzz/).
# Builds first if needed (scripts/setup.sh does the one-time installs).
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
jobs=$(nproc 2>/dev/null || echo 2)
if [ ! -x .venv/bin/python ]; then
  echo "test.sh: .venv is missing (the Python tests need it): run scripts/setup.sh" >&2
  exit 1
fi
# (re)configured when build/ is missing or was configured without the Python module
if [ ! -f build/CMakeCache.txt ] || ! grep -q '^SLUNG_BUILD_PYTHON:BOOL=ON$' build/CMakeCache.txt; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSLUNG_BUILD_TESTS=ON \
    -DSLUNG_BUILD_PYTHON=ON -DPython_EXECUTABLE="$PWD/.venv/bin/python"
fi
cmake --build build -j"$jobs"
scripts/make_example_maps.sh   # the map examples' files (the shipped-examples tests read them)
ctest --test-dir build --output-on-failure -j"$jobs" --timeout 900
# The unit tests again in a build with assertions on, AddressSanitizer and UBSan (-O1, NDEBUG
# undefined: SLUNG_ASSERT and Eigen's bounds checks active; any sanitizer report fails the test).
# The long regression and headless-browser tests run in the Release build above only (label
# `regression`: not built here, nor the CLI; no viewer bundle). A unity build (each target's
# sources compiled together, the two largest on their own) and the Release build's Rust archive
# keep this build short.
cmake -S . -B build-check -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g0" \
  -DSLUNG_SANITIZE=ON -DSLUNG_BUILD_TESTS=ON -DSLUNG_BUILD_REGRESSION_TESTS=OFF -DSLUNG_BUILD_VIEWER=OFF \
  -DSLUNG_BUILD_PYTHON=OFF -DCMAKE_UNITY_BUILD=ON -DSLUNG_CARGO_TARGET_DIR="$PWD/build/cargo" >/dev/null
cmake --build build-check -j"$jobs" --target slung_unit_tests
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-check --output-on-failure -j"$jobs" --timeout 900 -LE regression
# The fuzzers (libFuzzer, clang): the scenario reader and the result reader, 30 s each on the
# committed seed corpus (docs/fuzzing.md). scripts/setup.sh installs clang.
if ! command -v clang++ >/dev/null 2>&1; then
  echo "test.sh: clang++ is missing (the fuzz tests need it): run scripts/setup.sh" >&2
  exit 1
fi
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DCMAKE_CXX_COMPILER=clang++ -DSLUNG_BUILD_FUZZ=ON -DSLUNG_BUILD_TESTS=OFF -DSLUNG_BUILD_VIEWER=OFF \
  -DSLUNG_BUILD_TEAM=OFF -DSLUNG_BUILD_PYTHON=OFF >/dev/null
cmake --build build-fuzz -j"$jobs" --target fuzz_scenario fuzz_result
ctest --test-dir build-fuzz --output-on-failure -j"$jobs" -L fuzz
