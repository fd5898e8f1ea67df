#!/usr/bin/env bash
# Issue 3's batch benchmark: the 200 clips of ../shared/bench/gen_stress.py --only batch (30 joints,
# 5 s at 30 fps each) through load -> resample (30 fps) -> write with -j 2, whole process, median
# of RUNS runs. Prints clips per second. Usage: bench/batch_resample.sh [SKELPIPE_BIN] [RUNS]
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=${1:-$here/build/src/skelpipe}
runs=${2:-5}
data=${SKELPIPE_BENCH_DATA:-$here/bench-data}
if [[ ! -d "$data/batch" ]]; then
  /usr/bin/python3 "$here/../shared/bench/gen_stress.py" --out "$data" --only batch >/dev/null
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
times=()
for ((i = 0; i < runs; i++)); do
  start=$(date +%s.%N)
  "$bin" run "$here/pipeline/batch-resample.yaml" --input "$data/batch/*.glb" \
      --output "$out/{stem}_30fps.glb" -j 2 --force -q
  end=$(date +%s.%N)
  times+=("$(echo "$end - $start" | bc)")
done
clips=$(ls "$data"/batch/*.glb | wc -l)
median=$(printf '%s\n' "${times[@]}" | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
echo "batch: $clips clips, median of $runs runs: ${median} s = $(echo "scale=1; $clips / $median" | bc) clips/s (-j 2)"
