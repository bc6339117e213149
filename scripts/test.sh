#!/usr/bin/env bash
# Runs the whole test suite (unit, regression, CLI and headless-browser tests) with ctest.
# Builds first if needed (scripts/setup.sh does the one-time installs).
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
jobs=$(nproc 2>/dev/null || echo 2)
if [ ! -f build/CMakeCache.txt ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSLUNG_BUILD_TESTS=ON
fi
cmake --build build -j"$jobs"
cd build
ctest --output-on-failure -j"$jobs" --timeout 900
