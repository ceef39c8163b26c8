#!/usr/bin/env bash
# Slurm job: fills the radiance cache once and writes it to CACHE.
#   sbatch [options] fill.sbatch RADCACHE_BIN SCENE CACHE [RENDER OPTIONS…]
# Submitted by farm/slurm/submit.sh, which sets the job name, log file and
# working directory; the render options must be the tile jobs' options.
#SBATCH --job-name=radcache-fill
set -euo pipefail
bin=$1 scene=$2 cache=$3
shift 3
# Threads: the CPUs Slurm gave the job when it was asked for some
# (--cpus-per-task); the image does not depend on the thread count.
if [ -n "${SLURM_CPUS_PER_TASK:-}" ] && [ -z "${RAYON_NUM_THREADS:-}" ]; then
  export RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK
fi
echo "fill job ${SLURM_JOB_ID:-?} on $(hostname): $bin cache fill $scene -o $cache $*"
exec "$bin" cache fill "$scene" -o "$cache" "$@"
