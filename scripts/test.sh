#!/usr/bin/env bash
# Runs the whole test suite (unit, regression, CLI and headless-browser tests) with ctest, then the
# unit tests again with assertions enabled (build-check/).
# Builds first if needed (scripts/setup.sh does the one-time installs).
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
jobs=$(nproc 2>/dev/null || echo 2)
if [ ! -f build/CMakeCache.txt ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSLUNG_BUILD_TESTS=ON
fi
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs" --timeout 900
# The unit tests again in a build with assertions on (NDEBUG undefined, -O2; SLUNG_ASSERT and
# Eigen's bounds checks active). The long regression and headless-browser tests run in the Release
# build above only (label `regression`; no viewer bundle here).
if [ ! -f build-check/CMakeCache.txt ]; then
  cmake -S . -B build-check -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 \
    -DSLUNG_BUILD_TESTS=ON -DSLUNG_BUILD_VIEWER=OFF
fi
cmake --build build-check -j"$jobs"
ctest --test-dir build-check --output-on-failure -j"$jobs" --timeout 900 -LE regression
