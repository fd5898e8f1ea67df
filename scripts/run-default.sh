#!/usr/bin/env bash
# Quick start, command 1: install dependencies, build skelpipe, and run the default pipeline
# (pipeline/default.yaml) on the bundled fixture, writing into out/.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSKELPIPE_BUILD_TESTS=OFF >/dev/null
cmake --build build -j"$(nproc)" --target skelpipe
build/src/skelpipe inspect fixtures/two_bone_arm.gltf
build/src/skelpipe run pipeline/default.yaml --force --report out/default-report.json
