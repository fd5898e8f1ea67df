#!/usr/bin/env bash
# Quick start, command 1: install dependencies, build skelpipe, run the default job on the bundled
# fixture and write the result into out/.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSKELPIPE_BUILD_TESTS=OFF >/dev/null
cmake --build build -j"$(nproc)" --target skelpipe
mkdir -p out
build/src/skelpipe inspect fixtures/two_bone_arm.gltf
build/src/skelpipe copy fixtures/two_bone_arm.gltf out/two_bone_arm.glb
