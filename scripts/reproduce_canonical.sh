#!/usr/bin/env bash
# The four canonical tasks of Gans, Corke & Hutchinson ("Performance tests for visual
# servo control systems", IJRR 2003) with every classic law, into results/figures/canonical/:
# the sweep results/specs/canonical.json (rendered images; ideal and non-ideal conditions)
# summarised per task and law in table.md, the camera's retreat against the rotation about
# the optical axis, and the image trajectories and target depth of one run per law for
# three of the tasks.
# Run after a build: bash scripts/reproduce_canonical.sh [--out DIR]   (about 4 minutes on 2 cores)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
servobench=${BUILD_DIR:-$root/build}/bench/servobench
out=$root/results/figures/canonical   # --out DIR writes elsewhere (the committed figures stay as they are)
while [ $# -gt 0 ]; do
  case $1 in
    --out) [ $# -ge 2 ] || { echo "reproduce_canonical: --out needs a folder" >&2; exit 2; }; out=$2; shift 2 ;;
    --out=*) out=${1#--out=}; shift ;;
    -h|--help) echo "usage: bash $0 [--out DIR]"; exit 0 ;;
    *) echo "reproduce_canonical: unknown argument '$1' (usage: bash $0 [--out DIR])" >&2; exit 2 ;;
  esac
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$out" "$work/runs"

start=$(date +%s)
"$servobench" sweep "$root/results/specs/canonical.json" --out "$work/sweep" --quiet
for task in optical_axis_rotation=150 perpendicular_rotation=60 general=1; do
  name=${task/=/_}
  for law in "point_ibvs --interaction current" "point_ibvs --interaction desired" pbvs partitioned; do
    set -- $law
    label=$1${3:+_$3}
    "$servobench" run --scenario free_camera --controller $law --canonical "$task" \
      --timeout 20 --param episode.converged_px=1.0 --out "$work/runs/${label}__${name}.json" >/dev/null
  done
done
/usr/bin/python3 "$root/scripts/canonical_figures.py" "$work/sweep" "$work/runs" "$out"
echo "wrote $out ($(( $(date +%s) - start )) s)"
