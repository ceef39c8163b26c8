#!/usr/bin/env bash
# Slurm job: merges the row bands into the full image.
#   sbatch [options] assemble.sbatch RADCACHE_BIN IMAGE PART_1 … PART_N
# The parts are listed in band order by farm/slurm/submit.sh; radcache
# assemble refuses gaps and overlaps.
#SBATCH --job-name=radcache-assemble
set -euo pipefail
bin=$1 image=$2
shift 2
echo "assemble job ${SLURM_JOB_ID:-?} on $(hostname): $image from $# parts"
exec "$bin" assemble "$image" "$@"
