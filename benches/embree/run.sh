#!/usr/bin/env bash
# Embree 3 on the rays of `radcache bench` (a measuring tool, not a dependency).
# Usage: benches/embree/run.sh [SCENE]   — needs Debian's libembree-dev and a release build.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cc -O3 -o "$work/embree_rays" "$here/embree_rays.c" -lembree3
"$root/target/release/radcache" bench ${1:+"$1"} --dump-rays "$work" --json
"$work/embree_rays" "$work"
