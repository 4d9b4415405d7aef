#!/usr/bin/env bash
# Reproduces Cervera et al.'s Fig. 6 (2D) and Fig. 7 (3D) into results/figures/cervera/:
# the paper's gains (λ = 0.1; Λ = diag(0.025 x3, 0.0025 x3)) from the 45° start, with exact
# calibration and with the coarse preset (seed 1), plus both controllers over coarse seeds
# 1–8, and blob2d with its line angles in radians (coarse_seeds.md).
# Run after a build: bash scripts/reproduce_cervera.sh [--out DIR]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
servobench=${BUILD_DIR:-$root/build}/bench/servobench
out=$root/results/figures/cervera   # --out DIR writes elsewhere (the committed figures stay as they are)
while [ $# -gt 0 ]; do
  case $1 in
    --out) [ $# -ge 2 ] || { echo "reproduce_cervera: --out needs a folder" >&2; exit 2; }; out=$2; shift 2 ;;
    --out=*) out=${1#--out=}; shift ;;
    -h|--help) echo "usage: bash $0 [--out DIR]"; exit 0 ;;
    *) echo "reproduce_cervera: unknown argument '$1' (usage: bash $0 [--out DIR])" >&2; exit 2 ;;
  esac
done
runs=$(mktemp -d)
trap 'rm -rf "$runs"' EXIT
mkdir -p "$out"

gain2d="--gain 0.1"
gain3d="--gains 0.025,0.025,0.025,0.0025,0.0025,0.0025"
"$servobench" run --controller blob2d $gain2d --calibration exact --out "$runs/blob2d_exact.json"
"$servobench" run --controller blob3d $gain3d --calibration exact --out "$runs/blob3d_exact.json"
"$servobench" run --controller blob2d $gain2d --calibration coarse --seed 1 --out "$runs/blob2d_coarse_seed1.json"
"$servobench" run --controller blob3d $gain3d --calibration coarse --seed 1 --out "$runs/blob3d_coarse_seed1.json"
"$servobench" figures "$runs/blob2d_exact.json" "$runs/blob3d_exact.json" --out "$runs/exact"
"$servobench" figures "$runs/blob2d_coarse_seed1.json" "$runs/blob3d_coarse_seed1.json" --out "$runs/coarse"
cp "$runs/exact/blob2d_exact.png" "$out/fig6_blob2d_exact.png"
cp "$runs/exact/blob3d_exact.png" "$out/fig7_blob3d_exact.png"
cp "$runs/exact/comparison.png" "$out/trajectories_exact.png"
cp "$runs/coarse/blob2d_coarse_seed1.png" "$out/fig6_blob2d_coarse_seed1.png"
cp "$runs/coarse/blob3d_coarse_seed1.png" "$out/fig7_blob3d_coarse_seed1.png"
cp "$runs/coarse/comparison.png" "$out/trajectories_coarse_seed1.png"

for seed in 1 2 3 4 5 6 7 8; do
  "$servobench" run --controller blob2d $gain2d --calibration coarse --seed "$seed" --out "$runs/s2d_$seed.json" >/dev/null
  "$servobench" run --controller blob3d $gain3d --calibration coarse --seed "$seed" --out "$runs/s3d_$seed.json" >/dev/null
  "$servobench" run --controller blob2d $gain2d --angle-unit rad --calibration coarse --seed "$seed" \
    --out "$runs/s2r_$seed.json" >/dev/null
done
/usr/bin/python3 - "$runs" > "$out/coarse_seeds.md" <<'PY'
import json, sys
runs = sys.argv[1]
print("# Paper gains, 45° start, coarse calibration, seeds 1–8\n")
print("Made by `bash scripts/reproduce_cervera.sh`.\n")
print("| controller | seed | reason | cycles | final px | final deg | pose mm | pose deg | straightness | max deviation |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for name, tag in (("blob2d", "s2d"), ("blob3d", "s3d"), ("blob2d, θ in rad", "s2r")):
    for seed in range(1, 9):
        m = {k: float("nan") for k in ("final_feature_error_px", "final_feature_error_deg", "final_position_error_mm",
                                       "final_rotation_error_deg", "image_straightness", "image_max_deviation")}
        m.update(json.load(open(f"{runs}/{tag}_{seed}.json"))["metrics"])   # absent: not measured
        print(f"| {name} | {seed} | {m['reason']} | {m['iterations']} | {m['final_feature_error_px']:.2f} | "
              f"{m['final_feature_error_deg']:.2f} | {m['final_position_error_mm']:.1f} | "
              f"{m['final_rotation_error_deg']:.2f} | {m['image_straightness']:.3f} | {m['image_max_deviation']:.3f} |")
PY
echo "wrote $out"
