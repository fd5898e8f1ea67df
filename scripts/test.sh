#!/usr/bin/env bash
# Quick start, command 2: install dependencies, then build and run the whole test suite twice: an
# optimised build, and one with AddressSanitizer + UndefinedBehaviorSanitizer so memory errors
# fail the run. Set SKELPIPE_SKIP_SANITIZE=1 to run only the first (a quicker local loop).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/install-deps.sh
jobs=$(nproc)

cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSKELPIPE_WERROR=ON >/dev/null
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs"

if [[ "${SKELPIPE_SKIP_SANITIZE:-0}" != 1 ]]; then
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS=-O1 -DSKELPIPE_SANITIZE=ON \
        -DSKELPIPE_WERROR=ON >/dev/null
  cmake --build build-asan -j"$jobs"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 SKELPIPE_SANITIZED=1 \
    ctest --test-dir build-asan --output-on-failure -j"$jobs"
fi
