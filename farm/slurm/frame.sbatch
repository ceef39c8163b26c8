#!/usr/bin/env bash
# Slurm job array task: renders frame $SLURM_ARRAY_TASK_ID of an animation,
# whole, to OUTDIR/frame_####.exr (the frame number zero-padded to 4 digits).
#   sbatch --array=A-B [options] frame.sbatch RADCACHE_BIN SCENE OUTDIR [RENDER OPTIONS…]
# Submitted by farm/slurm/submit.sh --frames A..B.
#SBATCH --job-name=radcache-frame
set -euo pipefail
bin=$1 scene=$2 outdir=$3
shift 3
frame=${SLURM_ARRAY_TASK_ID:?frame.sbatch must run as a job array task (--array=A-B)}
if [ -n "${SLURM_CPUS_PER_TASK:-}" ] && [ -z "${RAYON_NUM_THREADS:-}" ]; then
  export RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK
fi
echo "frame job ${SLURM_ARRAY_JOB_ID:-?}_$frame on $(hostname): frame $frame"
exec "$bin" render "$scene" --frames "$frame..$frame" -o "$outdir/frame_####.exr" "$@"
