#!/usr/bin/env bash
# Installs the Debian 12 packages cats needs (as root, or through sudo) and builds it (Release, gcc:
# library, command, tests, examples and benchmarks).
# Usage: bash scripts/setup.sh [BUILD_DIR | --packages-only]
# clang and libclang-rt-14-dev (libFuzzer, ASan and UBSan runtimes) are for the sanitizer and fuzz
# job of scripts/test.sh; python3-scipy, linux-perf, valgrind and time for bench/ (vs-scipy, targets.sh);
# gcc-arm-none-eabi for the Cortex-M/R compile of cats_embedded (tests/embedded, bench/embedded.sh).
# pybind11-dev, python3-dev, python3-pandas and python3-pytest for the Python module and its tests
# (CATS_BUILD_PYTHON, docs/python.md), python3-matplotlib for examples/python. slurm-wlm and munge
# for the single-node Slurm of tests/slurm (docs/slurm.md).
# libcpp-httplib-dev for cats serve, chromium for its browser test; nodejs and npm (when no node
# and npm are installed) for `npm ci` in web/: uPlot, which the build embeds into cats-serve, and
# playwright-core, which drives chromium (its own browser download is skipped) (docs/serve.md).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${1:-build}"

PACKAGES=(build-essential cmake pkg-config
          libeigen3-dev libboost-dev libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
          libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox libsundials-dev libnlopt-cxx-dev
          clang libclang-rt-14-dev libminizip-dev libxml2-dev libmodbus-dev
          python3-numpy python3-scipy linux-perf valgrind time gcc-arm-none-eabi
          pybind11-dev python3-dev python3-pandas python3-pytest python3-matplotlib
          libcpp-httplib-dev chromium slurm-wlm munge
          libmatio-dev libhdf5-dev python3-h5py)
# Debian's nodejs and npm, unless a node and npm are already there (e.g. a nodejs package that
# bundles npm, which Debian's npm would conflict with).
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then PACKAGES+=(nodejs npm); fi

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

# web/node_modules from the committed lockfile only; no browser download.
# (web/node_modules/.cats-lock: the lockfile it was installed from, so that a rerun skips it.)
if ! cmp -s web/package-lock.json web/node_modules/.cats-lock 2>/dev/null; then
  (cd web && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error &&
   cp package-lock.json node_modules/.cats-lock)
fi

if [ "$BUILD_DIR" = "--packages-only" ]; then exit 0; fi
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DCATS_BUILD_PYTHON=ON
cmake --build "$BUILD_DIR" -j"$(nproc)"
