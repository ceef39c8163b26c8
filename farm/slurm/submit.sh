#!/usr/bin/env bash
# Renders a scene on a Slurm cluster: one job fills the radiance cache, a job
# array renders N row bands with it, one job assembles the bands.
#
#   farm/slurm/submit.sh SCENE OUTDIR --tiles N [--fill-shares M]
#                        [--wait [--timeout SECONDS]] [--sbatch-args "ARGS"]
#                        [-- RENDER OPTIONS…]
#   farm/slurm/submit.sh SCENE OUTDIR --frames A..B [--wait …] [-- RENDER OPTIONS…]
#
# Writes OUTDIR/cache.rcache, OUTDIR/tile_I.exr (I = 1..N), OUTDIR/image.exr and
# the jobs' logs in OUTDIR/logs/. OUTDIR and SCENE must be on a file system that
# every compute node sees at the same path; so must the radcache binary:
# $RADCACHE_BIN, else `radcache` on PATH, else this repository's
# target/release/radcache. See farm/slurm/README.md.
set -euo pipefail

usage() {
  cat <<'EOF'
usage: farm/slurm/submit.sh SCENE OUTDIR --tiles N [options] [-- RENDER OPTIONS…]

Submits three chained Slurm jobs (each starts only if the one before succeeded):
  fill      radcache cache fill SCENE -o OUTDIR/cache.rcache RENDER OPTIONS
  tiles     job array 1-N: radcache render SCENE -o OUTDIR/tile_I.exr
              --cache-in OUTDIR/cache.rcache --tile I/N RENDER OPTIONS
  assemble  radcache assemble OUTDIR/image.exr OUTDIR/tile_1.exr … OUTDIR/tile_N.exr

With --fill-shares M (M >= 2) the fill is distributed: an init job (band pilot,
`cache fill --passes 0`), then per overture pass a job array of M shares
(`cache fill --share I/M`) and a `cache merge` job, then a finishing
`cache fill --cache-in`: the same cache file as one fill job, byte for byte.
options:
  --tiles N             number of row bands (tile jobs), N >= 1 (required)
  --fill-shares M       distribute each overture pass over M jobs (default 1: one fill job)
  --wait                block until the assemble job has ended; exit non-zero and
                        print the log of every failed job if one failed
  --timeout SECONDS     bound of --wait (default 1800); the jobs are left queued
  --sbatch-args "ARGS"  extra sbatch options for every job, split on spaces
                        (e.g. "--partition=render --account=proj --time=1:00:00");
                        SBATCH_PARTITION, SBATCH_ACCOUNT, … work as well
  --frames A..B         an animation instead: a job array A-B, task F renders frame F
                        whole (`radcache render --frames F..F`) to OUTDIR/frame_####.exr;
                        no --tiles, no shared cache (each frame fills its own)
  -h, --help            this text

RENDER OPTIONS are passed unchanged to all three radcache commands, e.g.
  -- --integrator radiance-cache --width 64 --spp 4 --seed 0
The radcache binary: $RADCACHE_BIN, else radcache on PATH, else
target/release/radcache of this repository; it must be visible to every node.
EOF
}

die() {
  echo "submit.sh: $*" >&2
  exit 1
}

# ---------------------------------------------------------------- arguments
# Only bash builtins up to the sbatch check, so that it works with any PATH.
scene="" outdir="" tiles="" frames="" wait_for_end=0 timeout=1800 shares=1
sbatch_extra=()
render_opts=()
positional=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h | --help)
      usage
      exit 0
      ;;
    --tiles)
      [ $# -ge 2 ] || die "--tiles needs a value"
      tiles=$2
      shift 2
      ;;
    --tiles=*)
      tiles=${1#--tiles=}
      shift
      ;;
    --fill-shares)
      [ $# -ge 2 ] || die "--fill-shares needs a value"
      shares=$2
      shift 2
      ;;
    --fill-shares=*)
      shares=${1#--fill-shares=}
      shift
      ;;
    --frames)
      [ $# -ge 2 ] || die "--frames needs a value"
      frames=$2
      shift 2
      ;;
    --frames=*)
      frames=${1#--frames=}
      shift
      ;;
    --wait)
      wait_for_end=1
      shift
      ;;
    --timeout)
      [ $# -ge 2 ] || die "--timeout needs a value"
      timeout=$2
      shift 2
      ;;
    --timeout=*)
      timeout=${1#--timeout=}
      shift
      ;;
    --sbatch-args)
      [ $# -ge 2 ] || die "--sbatch-args needs a value"
      read -r -a more <<<"$2"
      sbatch_extra+=("${more[@]}")
      shift 2
      ;;
    --)
      shift
      render_opts=("$@")
      break
      ;;
    -*)
      die "unknown option $1 (render options go after --; see --help)"
      ;;
    *)
      positional+=("$1")
      shift
      ;;
  esac
done
[ ${#positional[@]} -eq 2 ] || die "expected SCENE and OUTDIR, got ${#positional[@]} arguments (see --help)"
scene=${positional[0]}
outdir=${positional[1]}
if [ -n "$frames" ]; then
  [[ $frames =~ ^([0-9]+)\.\.([0-9]+)$ ]] || die "--frames must be FIRST..LAST, got '$frames'"
  first_frame=$((10#${BASH_REMATCH[1]}))
  last_frame=$((10#${BASH_REMATCH[2]}))
  [ "$first_frame" -le "$last_frame" ] || die "--frames $frames: FIRST must be <= LAST"
  [ -z "$tiles" ] || die "--frames renders whole frames, one job each: leave out --tiles"
  [ "$shares" -eq 1 ] || die "--frames renders whole frames: leave out --fill-shares"
else
  [ -n "$tiles" ] || die "--tiles N is required"
  [[ $tiles =~ ^[1-9][0-9]*$ ]] || die "--tiles must be an integer >= 1, got '$tiles'"
fi
[[ $shares =~ ^[1-9][0-9]*$ ]] || die "--fill-shares must be an integer >= 1, got '$shares'"
[[ $timeout =~ ^[1-9][0-9]*$ ]] || die "--timeout must be a positive number of seconds, got '$timeout'"
for opt in ${render_opts[@]+"${render_opts[@]}"}; do
  case "$opt" in
    -o | --output | --output=* | --cache-in | --cache-in=* | --tile | --tile=* | --share | --share=* | --passes | --passes=* | --frames | --frames=* | --time | --time=*)
      die "render option $opt is set by submit.sh itself; leave it out"
      ;;
  esac
done

if ! command -v sbatch >/dev/null 2>&1; then
  echo "submit.sh: Slurm is not installed (sbatch not found on PATH); install it, or run farm/slurm/start-local-cluster.sh for a local test cluster" >&2
  exit 1
fi

# ---------------------------------------------------------------- paths
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)

[ -f "$scene" ] || die "scene file $scene not found"
scene=$(realpath "$scene")
mkdir -p "$outdir/logs" 2>/dev/null || die "cannot create $outdir/logs"
[ -w "$outdir" ] || die "$outdir is not writable"
outdir=$(realpath "$outdir")
logs=$outdir/logs

if [ -n "${RADCACHE_BIN:-}" ]; then
  bin=$RADCACHE_BIN
elif bin=$(command -v radcache); then
  :
else
  bin=$repo/target/release/radcache
fi
if [ ! -f "$bin" ] || [ ! -x "$bin" ]; then
  die "radcache binary $bin not found or not executable (set RADCACHE_BIN, or cargo build --release)"
fi
bin=$(realpath "$bin")

# Outputs of an earlier run in OUTDIR must not pass for this run's.
rm -f "$outdir/cache.rcache" "$outdir/image.exr" "$outdir"/fill_*.rcache
parts=()
for ((i = 1; i <= ${tiles:-0}; i++)); do
  parts+=("$outdir/tile_$i.exr")
done
rm -f ${parts[@]+"${parts[@]}"} "$outdir"/frame_*.exr

# ---------------------------------------------------------------- submit
submitted=()
# sbatch --parsable prints "JOBID" or "JOBID;CLUSTER".
submit() {
  local out
  if ! out=$(sbatch --parsable ${sbatch_extra[@]+"${sbatch_extra[@]}"} "$@"); then
    if [ ${#submitted[@]} -gt 0 ]; then
      echo "submit.sh: sbatch failed; cancelling jobs ${submitted[*]}" >&2
      scancel "${submitted[@]}" || true
    fi
    exit 1
  fi
  job=${out%%;*}
  submitted+=("$job")
}

common=(--chdir="$outdir")
if [ -n "$frames" ]; then
  submit "${common[@]}" --job-name=radcache-frame --output="$logs/frame-%A_%a.out" \
    --array="$first_frame-$last_frame" \
    "$here/frame.sbatch" "$bin" "$scene" "$outdir" ${render_opts[@]+"${render_opts[@]}"}
  final_job=$job
  echo "frame jobs:   $final_job (array $first_frame-$last_frame)"
  echo "logs:         $logs/"
  echo "frames:       $outdir/frame_####.exr"
else
  # The overture's pass count: settings::DEFAULT_CACHE_OVERTURE_SPACINGS. Were
  # it larger, the finishing fill would run the passes left itself (same bytes).
  overture_passes=4
  dep=(--kill-on-invalid-dep=yes)
  if [ "$shares" -le 1 ]; then
    submit "${common[@]}" --job-name=radcache-fill --output="$logs/fill-%j.out" \
      "$here/fill.sbatch" "$bin" "$scene" "$outdir/cache.rcache" ${render_opts[@]+"${render_opts[@]}"}
  else
    submit "${common[@]}" --job-name=radcache-fill-init --output="$logs/fill-init-%j.out" \
      "$here/fill.sbatch" "$bin" "$scene" "$outdir/fill_0.rcache" --passes 0 ${render_opts[@]+"${render_opts[@]}"}
    for ((k = 0; k < overture_passes; k++)); do
      submit "${common[@]}" --job-name="radcache-fill-pass$k" --output="$logs/fill-pass$k-%A_%a.out" \
        --array="1-$shares" --dependency="afterok:$job" "${dep[@]}" \
        "$here/share.sbatch" "$bin" "$scene" "$outdir" "$k" "$shares" ${render_opts[@]+"${render_opts[@]}"}
      pieces=()
      for ((i = 1; i <= shares; i++)); do
        pieces+=("$outdir/fill_$k.part_$i.rcache")
      done
      submit "${common[@]}" --job-name="radcache-fill-merge$k" --output="$logs/fill-merge$k-%j.out" \
        --dependency="afterok:$job" "${dep[@]}" \
        "$here/merge.sbatch" "$bin" "$outdir/fill_$k.rcache" "$outdir/fill_$((k + 1)).rcache" "${pieces[@]}"
    done
    submit "${common[@]}" --job-name=radcache-fill --output="$logs/fill-%j.out" \
      --dependency="afterok:$job" "${dep[@]}" \
      "$here/fill.sbatch" "$bin" "$scene" "$outdir/cache.rcache" \
      --cache-in "$outdir/fill_$overture_passes.rcache" ${render_opts[@]+"${render_opts[@]}"}
  fi
  fill_job=$job
  # --kill-on-invalid-dep: a job whose dependency failed is cancelled, not left pending.
  submit "${common[@]}" --job-name=radcache-tile --output="$logs/tile-%A_%a.out" \
    --array="1-$tiles" --dependency="afterok:$fill_job" --kill-on-invalid-dep=yes \
    "$here/tile.sbatch" "$bin" "$scene" "$outdir" "$tiles" ${render_opts[@]+"${render_opts[@]}"}
  tile_job=$job
  submit "${common[@]}" --job-name=radcache-assemble --output="$logs/assemble-%j.out" \
    --dependency="afterok:$tile_job" --kill-on-invalid-dep=yes \
    "$here/assemble.sbatch" "$bin" "$outdir/image.exr" "${parts[@]}"
  final_job=$job
  echo "fill job:     $fill_job"
  echo "tile jobs:    $tile_job (array 1-$tiles)"
  echo "assemble job: $final_job"
  echo "logs:         $logs/"
  echo "image:        $outdir/image.exr"
fi

[ "$wait_for_end" = 1 ] || exit 0

# ---------------------------------------------------------------- --wait
# Prints "TASK STATE" lines of job $1 (TASK "-" for a job that is no array
# task; a pending array's TASK is its range, e.g. "1-3"); nothing if Slurm no
# longer knows the job. scontrol knows finished jobs for MinJobAge seconds;
# after that sacct, where accounting is enabled.
job_states() {
  local out line state task
  if out=$(scontrol show job -o "$1" 2>/dev/null) && [ -n "$out" ]; then
    while IFS= read -r line; do
      [[ $line =~ JobState=([A-Z_]+) ]] || continue
      state=${BASH_REMATCH[1]}
      task=-
      if [[ $line =~ ArrayTaskId=([^ ]+) ]]; then
        task=${BASH_REMATCH[1]}
      fi
      echo "$task $state"
    done <<<"$out"
  elif out=$(sacct -n -X -P -j "$1" -o JobID,State 2>/dev/null) && [ -n "$out" ]; then
    while IFS='|' read -r task state; do
      case "$task" in
        *_*) task=${task#*_} ;;
        *) task=- ;;
      esac
      echo "$task ${state%% *}"
    done <<<"$out"
  fi
}

log_of() { # JOB TASK: the log file whose name ends in -JOB.out or -JOB_TASK.out
  local suffix=$1 f
  [ "$2" = - ] || suffix=${1}_$2
  for f in "$logs"/*-"$suffix".out; do
    [ -f "$f" ] && echo "$f" && return
  done
  echo "$logs/none-$suffix.out"
}

deadline=$(($(date +%s) + timeout))
unknown=0
echo "waiting for job $final_job (at most $timeout s)…"
while :; do
  failed=()
  final_state=""
  for j in "${submitted[@]}"; do
    while read -r task state; do
      case "$state" in
        FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE | PREEMPTED)
          failed+=("$j $task $state")
          ;;
      esac
      # The last job's state; an array is done when every task is.
      if [ "$j" = "$final_job" ]; then
        if [ -z "$final_state" ] || [ "$state" != COMPLETED ]; then
          final_state=$state
        fi
      fi
    done < <(job_states "$j")
  done
  if [ ${#failed[@]} -gt 0 ]; then
    echo "submit.sh: jobs failed:" >&2
    for f in "${failed[@]}"; do
      read -r j task state <<<"$f"
      log=$(log_of "$j" "$task")
      if [ "$task" = - ]; then name=$j; else name=${j}_$task; fi
      if [ -f "$log" ]; then
        echo "  job $name: $state (log $log)" >&2
      else
        # e.g. cancelled by --kill-on-invalid-dep: it never ran.
        echo "  job $name: $state (no log: it never ran)" >&2
      fi
    done
    for f in "${failed[@]}"; do
      read -r j task state <<<"$f"
      log=$(log_of "$j" "$task")
      if [ -f "$log" ]; then
        echo "----- $log -----" >&2
        cat "$log" >&2
      fi
    done
    remaining=()
    for j in "${submitted[@]}"; do
      if squeue -h -j "$j" -o %i 2>/dev/null | grep -q .; then remaining+=("$j"); fi
    done
    if [ ${#remaining[@]} -gt 0 ]; then
      echo "submit.sh: cancelling the jobs still queued or running: ${remaining[*]}" >&2
      scancel "${remaining[@]}" || true
    fi
    exit 1
  fi
  case "$final_state" in
    COMPLETED)
      if [ -n "$frames" ]; then
        echo "done: $outdir/frame_*.exr"
        exit 0
      fi
      [ -f "$outdir/image.exr" ] || die "job $final_job completed but $outdir/image.exr is missing"
      echo "done: $outdir/image.exr"
      exit 0
      ;;
    "")
      unknown=$((unknown + 1))
      [ "$unknown" -lt 5 ] || die "Slurm no longer knows job $final_job (no accounting?); see $logs/"
      ;;
    *) unknown=0 ;;
  esac
  if [ "$(date +%s)" -ge "$deadline" ]; then
    echo "submit.sh: timed out after $timeout s; job $final_job is $final_state; the jobs stay queued (scancel ${submitted[*]} to stop them)" >&2
    exit 1
  fi
  sleep 2
done
