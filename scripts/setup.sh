#!/usr/bin/env bash
# One-command set-up on a fresh Debian machine: installs the dependencies (Debian packages; the
# Rust toolchain and Node.js are expected from the machine, see README), creates the Python virtual
# environment .venv/ with the pinned tools of python/requirements.txt (PyPI), configures and builds
# slung in build/ (with the Python module, docs/python.md), and runs `slung demo` (the seed's gap
# scenario) which writes slung-demo/.
#   scripts/setup.sh            # everything
#   SLUNG_SKIP_DEMO=1 scripts/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
pkgs=(build-essential cmake ninja-build pkg-config libeigen3-dev libyaml-cpp-dev libcli11-dev libfmt-dev
      nlohmann-json3-dev libgtest-dev libbenchmark-dev liboctomap-dev libnanoflann-dev)
missing=()
for p in "${pkgs[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
# The viewer's browser tests use Debian's Chromium (optional for building).
if [ "${SLUNG_WITH_BROWSER:-1}" = 1 ] && ! command -v chromium >/dev/null 2>&1; then missing+=(chromium); fi
if ! command -v npm >/dev/null 2>&1; then missing+=(nodejs npm); fi
# The fuzz tests (scripts/test.sh) use clang's libFuzzer.
if ! command -v clang++ >/dev/null 2>&1; then missing+=(clang); fi
if ! command -v cargo >/dev/null 2>&1 && [ ! -x "$HOME/.cargo/bin/cargo" ]; then missing+=(cargo); fi
# The Python package (docs/python.md): a Python 3.9+ with venv and its C headers (Debian splits
# them into python3-venv and python3-dev). SLUNG_PYTHON picks another interpreter.
py="${SLUNG_PYTHON:-python3}"
py_ok() {
  "$py" -c 'import sys, os, sysconfig, venv, ensurepip
assert sys.version_info >= (3, 9)
assert os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h"))' >/dev/null 2>&1
}
if ! py_ok; then missing+=(python3 python3-venv python3-dev); fi
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi
export PATH="$HOME/.cargo/bin:$PATH"
if ! py_ok; then
  echo "setup: $py has no venv module or no C headers (Python.h); set SLUNG_PYTHON to a Python >= 3.9 that has" >&2
  exit 1
fi
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv (Python tools: python/requirements.txt)"
  "$py" -m venv .venv
fi
.venv/bin/python -m pip install -q --disable-pip-version-check -r python/requirements.txt

jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSLUNG_BUILD_TESTS=ON \
  -DSLUNG_BUILD_PYTHON=ON -DPython_EXECUTABLE="$PWD/.venv/bin/python"
cmake --build build -j"$jobs"
scripts/make_example_maps.sh   # the map examples' files (generated, not committed)

if [ "${SLUNG_SKIP_DEMO:-0}" != 1 ]; then
  ./build/bin/slung demo --dir slung-demo
fi
