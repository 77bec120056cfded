#!/usr/bin/env bash
# Sets everything up, then runs every check CI runs, in two jobs with separate build folders:
#   release:  gcc, Release: the whole project (benchmarks too, so that they keep compiling), ctest
#   sanitize: clang, asserts on (-O1 -g), ASan + UBSan (any report fails), warnings as errors,
#             the fuzz target; ctest, then a bounded libFuzzer run on the scenario loader
# Usage: bash scripts/test.sh [release|sanitize]...   (default: both)
# Environment: CATS_FUZZ_SECONDS (default 60), the fuzz run's length.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="${*:-release sanitize}"
FUZZ_SECONDS="${CATS_FUZZ_SECONDS:-60}"
NPROC="$(nproc)"

started=$SECONDS
phase_start=$SECONDS
phase() {  # phase NAME: report the previous phase's time, start timing NAME
  local now=$SECONDS
  if [ -n "${PHASE:-}" ]; then echo "test.sh: ${PHASE}: $((now - phase_start)) s"; fi
  PHASE="$1"
  phase_start=$now
  if [ -n "$PHASE" ]; then echo "test.sh: ${PHASE} ..."; fi
}

for job in $JOBS; do
  case "$job" in
    release)
      phase "release: packages and build"
      bash scripts/setup.sh build
      phase "release: ctest"
      ctest --test-dir build --output-on-failure -j"$NPROC"
      ;;
    sanitize)
      phase "sanitize: packages"
      bash scripts/setup.sh --packages-only
      phase "sanitize: build"
      cmake -S . -B build-sanitize -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
        -DCMAKE_C_FLAGS_DEBUG="-O1 -g" -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" -DCATS_SANITIZE=ON -DCATS_WERROR=ON -DCATS_BUILD_FUZZ=ON \
        -DCATS_BUILD_BENCHMARKS=OFF
      cmake --build build-sanitize -j"$NPROC"
      phase "sanitize: ctest"
      export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
      export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
      ctest --test-dir build-sanitize --output-on-failure -j"$NPROC"
      phase "sanitize: fuzz ${FUZZ_SECONDS} s"
      rm -rf build-sanitize/fuzz-corpus build-sanitize/fuzz-artifacts
      mkdir -p build-sanitize/fuzz-corpus build-sanitize/fuzz-artifacts
      build-sanitize/tests/fuzz/fuzz_scenario -dict=build-sanitize/tests/fuzz/scenario.dict \
        -max_total_time="$FUZZ_SECONDS" -timeout=20 -max_len=8192 -print_final_stats=1 \
        -artifact_prefix=build-sanitize/fuzz-artifacts/ build-sanitize/fuzz-corpus scenarios tests/fuzz/regressions
      ;;
    *)
      echo "test.sh: unknown job '$job' (expected release or sanitize)" >&2
      exit 2
      ;;
  esac
done
phase ""
echo "test.sh: all: $((SECONDS - started)) s"
