#!/usr/bin/env bash
# Quick start, command 1: install dependencies, build skelpipe, and run the default pipeline
# (pipeline/default.yaml: validate, twists, resample, foot locking, reduce, report) on the bundled
# walk fixtures/PAB_Walk/PAB_Walk_skating.glb, writing into out/.
#
# build/ is configured exactly as command 2 (scripts/test.sh) configures it, every option given
# explicitly: the two commands share one build folder in either order, neither undoes the other's
# configuration (command 2 after command 1 runs the whole optimised suite), and nothing is
# compiled twice. This command builds only the skelpipe binary.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/install-deps.sh
source scripts/build-options.sh
cmake -S . -B build "${skelpipe_optimised_options[@]}" >/dev/null
cmake --build build -j"$(nproc)" --target skelpipe
build/src/skelpipe run pipeline/default.yaml --force --report out/run-report.json
echo "out/: the cleaned clip (.glb), its poses as twists (.npz), the report (.html, with its contact"
echo "sheet .png) and the run report out/run-report.json. Open out/PAB_Walk_skating.html in a browser."
