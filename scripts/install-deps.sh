#!/usr/bin/env bash
# Installs everything skelpipe needs to build, test and benchmark on Debian 12, as root.
# Idempotent: packages already present are skipped, so a second run costs a dpkg query.
#   scripts/install-deps.sh          build + test dependencies
#   scripts/install-deps.sh --bench  also the peer tools the benchmarks compare against
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libtinygltf-dev nlohmann-json3-dev libstb-dev
  libglm-dev libeigen3-dev libzip-dev libopenmesh-dev libyaml-cpp-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-numpy python3-scipy python3-yaml
  chromium
  slurm-wlm munge
)
# chromium: tests/cli/test_report.py opens the report pages headless (console, network, screenshot).
# slurm-wlm munge: tests/cluster/test_slurm.py starts its own one-node Slurm (daemons in a temporary
# folder) and runs pipeline/slurm-resample.sh on it; python3-yaml reads pipeline/k8s-resample-job.yaml.
# Node.js runs the reference tools (Khronos glTF-Validator, three.js). A machine that already has
# node and npm (e.g. from another repository) keeps them: Debian's npm conflicts with those builds.
command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)
if [[ "${1:-}" == "--bench" ]]; then
  packages+=(gltfpack time bc)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""
  [[ $(id -u) -eq 0 ]] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# npm references, pinned by package-lock.json; `npm ci` is skipped when the tree is already there.
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
npm_dirs=("$here/tests/tools")
[[ "${1:-}" == "--bench" ]] && npm_dirs+=("$here/bench/tools")
for d in "${npm_dirs[@]}"; do
  if [[ ! -f "$d/node_modules/.package-lock.json" || "$d/package-lock.json" -nt "$d/node_modules/.package-lock.json" ]]; then
    (cd "$d" && npm ci --no-audit --no-fund --loglevel=error)
  fi
done
