#!/usr/bin/env bash
# Installs the Debian 12 packages cats needs (as root, or through sudo) and builds it (Release, gcc:
# library, command, tests, examples and benchmarks).
# Usage: bash scripts/setup.sh [BUILD_DIR | --packages-only]
# clang and libclang-rt-14-dev (libFuzzer, ASan and UBSan runtimes) are for the sanitizer and fuzz
# job of scripts/test.sh; python3-scipy, linux-perf, valgrind and time for bench/ (vs-scipy, targets.sh);
# gcc-arm-none-eabi for the Cortex-M/R compile of cats_embedded (tests/embedded, bench/embedded.sh).
# pybind11-dev, python3-dev, python3-pandas and python3-pytest for the Python module and its tests
# (CATS_BUILD_PYTHON, docs/python.md), python3-matplotlib for examples/python.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${1:-build}"

PACKAGES=(build-essential cmake pkg-config
          libeigen3-dev libboost-dev libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
          libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox libsundials-dev libnlopt-cxx-dev
          clang libclang-rt-14-dev libminizip-dev libxml2-dev
          python3-numpy python3-scipy linux-perf valgrind time gcc-arm-none-eabi
          pybind11-dev python3-dev python3-pandas python3-pytest python3-matplotlib
          libmatio-dev libhdf5-dev python3-h5py)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi

if [ "$BUILD_DIR" = "--packages-only" ]; then exit 0; fi
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DCATS_BUILD_PYTHON=ON
cmake --build "$BUILD_DIR" -j"$(nproc)"
