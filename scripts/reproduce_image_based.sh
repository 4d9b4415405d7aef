#!/usr/bin/env bash
# The image-based laws (feature_ibvs with orb, akaze and sift; photometric; moments_ibvs on
# points and on regions, of the irregular 0.25 m dots) on the textured poster, and
# point_ibvs on the dots (free_camera) as the reference, into
# results/figures/image_based/ (or OUT): the canonical tasks and sampled starts of
# results/specs/image_based_*.json, each ideal and under image perturbation (read noise
# 2 DN, defocus σ 1 px), summarised by scripts/image_based_figures.py (success by the
# initial rotation's thirds with Wilson intervals, the canonical tasks per law).
# Run after a build: bash scripts/reproduce_image_based.sh [--out DIR]   (about 4 minutes on 2 cores)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
servobench=${BUILD_DIR:-$root/build}/bench/servobench
out=$root/results/figures/image_based   # --out DIR writes elsewhere (the committed figures stay as they are)
while [ $# -gt 0 ]; do
  case $1 in
    --out) [ $# -ge 2 ] || { echo "reproduce_image_based: --out needs a folder" >&2; exit 2; }; out=$2; shift 2 ;;
    --out=*) out=${1#--out=}; shift ;;
    -h|--help) echo "usage: bash $0 [--out DIR]"; exit 0 ;;
    *) echo "reproduce_image_based: unknown argument '$1' (usage: bash $0 [--out DIR])" >&2; exit 2 ;;
  esac
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"
start=$(date +%s)
sweeps=()
for spec in image_based_poster_canonical image_based_poster_sampled image_based_moments_canonical \
    image_based_moments_sampled image_based_dots_canonical image_based_dots_sampled; do
  "$servobench" sweep "$root/results/specs/$spec.json" --out "$work/$spec" --quiet
  sweeps+=("$work/$spec")
done
"$servobench" describe --json > "$work/declarations.json"
/usr/bin/python3 "$root/scripts/image_based_figures.py" "$out" "$work/declarations.json" "${sweeps[@]}"
echo "wrote $out ($(( $(date +%s) - start )) s)"
