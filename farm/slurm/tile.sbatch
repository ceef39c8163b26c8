#!/usr/bin/env bash
# Slurm job array task: renders row band $SLURM_ARRAY_TASK_ID of N with the
# filled cache, to OUTDIR/tile_$SLURM_ARRAY_TASK_ID.exr.
#   sbatch --array=1-N [options] tile.sbatch RADCACHE_BIN SCENE OUTDIR N [RENDER OPTIONS…]
# Submitted by farm/slurm/submit.sh after the fill job (afterok).
#SBATCH --job-name=radcache-tile
set -euo pipefail
bin=$1 scene=$2 outdir=$3 tiles=$4
shift 4
id=${SLURM_ARRAY_TASK_ID:?tile.sbatch must run as a job array task (--array=1-N)}
if [ -n "${SLURM_CPUS_PER_TASK:-}" ] && [ -z "${RAYON_NUM_THREADS:-}" ]; then
  export RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK
fi
out="$outdir/tile_$id.exr"
echo "tile job ${SLURM_ARRAY_JOB_ID:-?}_$id on $(hostname): band $id/$tiles -> $out"
exec "$bin" render "$scene" -o "$out" --cache-in "$outdir/cache.rcache" --tile "$id/$tiles" "$@"
