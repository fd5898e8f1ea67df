#!/usr/bin/env bash
# Resamples a library of clips to 30 fps as a Slurm job array: array task I of N runs shard I/N of
# pipeline/batch-resample.yaml, so the tasks share the sorted inputs without a coordinator.
# Submit from the folder that holds pipeline/ (or set PIPELINE); paths resolve against it.
#
#   sbatch pipeline/slurm-resample.sh                                  # fixtures/ -> out/30fps/
#   sbatch --array=0-15 pipeline/slurm-resample.sh 'mocap/**/*.glb' 'out/{stem}_30fps.glb'
#   INPUT=mocap OUTPUT='out/{stem}.glb' SKELPIPE=~/bin/skelpipe sbatch pipeline/slurm-resample.sh
#
# Resubmitting skips every output that is already up to date, so a failed task can just be rerun.
#SBATCH --job-name=skelpipe-resample
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-resample-%A_%a.out
set -euo pipefail

skelpipe=${SKELPIPE:-$(command -v skelpipe || true)}
if [[ -z "$skelpipe" || ! -x "$skelpipe" ]]; then
  echo "error: skelpipe not found: put it on PATH or set SKELPIPE=/path/to/skelpipe" >&2
  exit 127
fi
input=${1:-${INPUT:-}}
output=${2:-${OUTPUT:-}}
args=(run "${PIPELINE:-pipeline/batch-resample.yaml}" -j "${SLURM_CPUS_PER_TASK:-1}"
      --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT")
[[ -n "$input" ]] && args+=(--input "$input")
[[ -n "$output" ]] && args+=(--output "$output")

echo "shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT on $(hostname -s): start $(date +%FT%T.%3N)"
status=0
"$skelpipe" "${args[@]}" || status=$?
echo "shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT: end $(date +%FT%T.%3N), exit $status"
exit "$status"
