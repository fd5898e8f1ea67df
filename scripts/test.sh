#!/usr/bin/env bash
# Quick start, command 2: install dependencies, then build and run the whole test suite twice: an
# optimised build, and one with AddressSanitizer + UndefinedBehaviorSanitizer so memory errors
# fail the run. Set SKELPIPE_SKIP_SANITIZE=1 to run only the first (a quicker local loop).
# Every CMake option is given explicitly (scripts/build-options.sh), so a build/ configured by
# command 1 (scripts/run-default.sh) is the same build; ctest fails when it finds no test.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/install-deps.sh
source scripts/build-options.sh
jobs=$(nproc)

cmake -S . -B build "${skelpipe_optimised_options[@]}" >/dev/null
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure --no-tests=error -j"$jobs"

if [[ "${SKELPIPE_SKIP_SANITIZE:-0}" != 1 ]]; then
  cmake -S . -B build-asan "${skelpipe_sanitized_options[@]}" >/dev/null
  cmake --build build-asan -j"$jobs"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 SKELPIPE_SANITIZED=1 \
    ctest --test-dir build-asan --output-on-failure --no-tests=error -j"$jobs"
fi
