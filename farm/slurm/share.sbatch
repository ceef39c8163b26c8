#!/usr/bin/env bash
# Slurm job array task: one share of a distributed overture pass.
#   sbatch --array=1-M [options] share.sbatch RADCACHE_BIN SCENE OUTDIR PASS M [RENDER OPTIONS…]
# Reads OUTDIR/fill_PASS.rcache, writes the part OUTDIR/fill_PASS.part_I.rcache
# (I = $SLURM_ARRAY_TASK_ID) for merge.sbatch. Submitted by farm/slurm/submit.sh.
#SBATCH --job-name=radcache-fill-share
set -euo pipefail
bin=$1 scene=$2 outdir=$3 pass=$4 shares=$5
shift 5
id=${SLURM_ARRAY_TASK_ID:?share.sbatch must run as a job array task (--array=1-M)}
if [ -n "${SLURM_CPUS_PER_TASK:-}" ] && [ -z "${RAYON_NUM_THREADS:-}" ]; then
  export RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK
fi
echo "share job ${SLURM_ARRAY_JOB_ID:-?}_$id on $(hostname): pass $pass, share $id/$shares"
exec "$bin" cache fill "$scene" --cache-in "$outdir/fill_$pass.rcache" --share "$id/$shares" \
  -o "$outdir/fill_$pass.part_$id.rcache" "$@"
