#!/usr/bin/env bash
# Slurm job: merges the parts of one distributed overture pass.
#   sbatch [options] merge.sbatch RADCACHE_BIN BASE OUT PART_1 … PART_M
# Submitted by farm/slurm/submit.sh after the pass's share array (afterok).
#SBATCH --job-name=radcache-fill-merge
set -euo pipefail
bin=$1 base=$2 out=$3
shift 3
echo "merge job ${SLURM_JOB_ID:-?} on $(hostname): $base + $# parts -> $out"
exec "$bin" cache merge "$base" "$@" -o "$out"
