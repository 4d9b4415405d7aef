#!/usr/bin/env bash
# Reproduces Pauli et al.'s experiments into results/figures/pauli/: Fig. 4 (the detected
# hand tip's course towards the image centre, both cameras, two planes each), and one run
# of each other scenario (inspection and insertion of both pegs, the hole chosen by
# inspection), each drawn as the course of its measurements per servo phase; then the
# sweep results/specs/pauli_peg_in_hole.json (both pegs, several start poses and head
# settings) summarised in results/figures/pauli/peg_in_hole.md, and the sweep
# results/specs/pauli_optical_axis.json (the three TCP laws at three servo factors from
# sampled starts) in results/figures/pauli/optical_axis_laws.md.
# Run after a build: bash scripts/reproduce_pauli.sh [--out DIR]   (about 12 minutes on 2 cores)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
servobench=${BUILD_DIR:-$root/build}/bench/servobench
out=$root/results/figures/pauli   # --out DIR writes elsewhere (the committed figures stay as they are)
while [ $# -gt 0 ]; do
  case $1 in
    --out) [ $# -ge 2 ] || { echo "reproduce_pauli: --out needs a folder" >&2; exit 2; }; out=$2; shift 2 ;;
    --out=*) out=${1#--out=}; shift ;;
    -h|--help) echo "usage: bash $0 [--out DIR]"; exit 0 ;;
    *) echo "reproduce_pauli: unknown argument '$1' (usage: bash $0 [--out DIR])" >&2; exit 2 ;;
  esac
done
runs=$(mktemp -d)
trap 'rm -rf "$runs"' EXIT
mkdir -p "$out"

"$servobench" run --scenario optical_axis --out "$runs/optical_axis.json"
"$servobench" run --scenario inspection --peg cylinder --out "$runs/inspection_cylinder.json"
"$servobench" run --scenario inspection --peg cuboid --out "$runs/inspection_cuboid.json"
"$servobench" run --scenario peg_in_hole --peg cylinder --out "$runs/peg_in_hole_cylinder.json"
"$servobench" run --scenario peg_in_hole --peg cuboid --out "$runs/peg_in_hole_cuboid.json"
"$servobench" figures "$runs"/*.json --out "$runs/figures" >/dev/null
cp "$runs/figures/optical_axis_fig4.png" "$out/fig4_hand_tip_course.png"
for name in optical_axis inspection_cylinder inspection_cuboid peg_in_hole_cylinder peg_in_hole_cuboid; do
  cp "$runs/figures/$name.png" "$out/$name.png"
done

"$servobench" sweep "$root/results/specs/pauli_peg_in_hole.json" --out "$runs/sweep" --quiet
/usr/bin/python3 - "$runs/sweep" > "$out/peg_in_hole.md" <<'PY'
import glob, json, os, sys
sweep = sys.argv[1]
print("# Peg in hole: both pegs, sampled start poses, several head settings\n")
print("Made by `bash scripts/reproduce_pauli.sh` (spec `results/specs/pauli_peg_in_hole.json`):")
print("inspection chooses the hole, then the peg is aligned over it and inserted.\n")
print("| peg | head (pan, tilt, zoom) | seed | reason | chosen hole | lateral mm | yaw deg | depth mm | peak N | cycles | ms per cycle |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
rows = []
for path in glob.glob(os.path.join(sweep, "episodes", "*.json")):
    r = json.load(open(path))
    c, m = r["config"]["scenario_params"], r["metrics"]
    t = m.get("task", {})
    ms = sum(r["timings"]["mean_cycle_ms"][k] for k in ("render", "perception", "control", "physics"))
    rows.append((c["peg"], c["head"]["pan_rad"], c["head"]["tilt_rad"], c["head"]["zoom"], c["start"]["seed"],
                 m["reason"], t.get("chosen_hole", "-"), t.get("lateral_misalignment_mm", float("nan")),
                 t.get("yaw_misalignment_deg", float("nan")), t.get("insert_depth_mm", float("nan")),
                 t.get("insert_peak_force_n", float("nan")), m["iterations"], ms))
for p, pan, tilt, zoom, seed, reason, hole, lat, yaw, depth, force, k, ms in sorted(rows):
    print(f"| {p} | {pan:g}, {tilt:g}, {zoom:g} | {seed} | {reason} | {hole} | {lat:.2f} | {yaw:.2f} | "
          f"{depth:.1f} | {force:.1f} | {k} | {ms:.0f} |")
ok = sum(1 for r in rows if r[5] == "converged")
print(f"\n{ok} of {len(rows)} episodes inserted their peg into the right hole.")
PY
"$servobench" sweep "$root/results/specs/pauli_optical_axis.json" --out "$runs/laws" --quiet
/usr/bin/python3 - "$runs/laws/summary.json" > "$out/optical_axis_laws.md" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print("# Optical axis: the three TCP laws at three servo factors\n")
print("Made by `bash scripts/reproduce_pauli.sh` (spec `results/specs/pauli_optical_axis.json`):")
print("both cameras' axes from 3 sampled starts per law and factor; medians over converged episodes.\n")
print("| law | s | converged | cycles (4 planes) | axis error left ° | axis error right ° | camera centre off the line mm |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for g in s["groups"]:
    t = g.get("task", {})
    med = lambda k: t[k]["median"] if k in t and t[k]["median"] is not None else float("nan")
    print(f"| {g['controller']} | {g['parameters']['servo_factor']:g} | {g['converged']}/{g['recorded']} | "
          f"{g.get('iterations', {}).get('median') or float('nan'):.0f} | "
          f"{med('axis_angle_deg_left'):.3f} | {med('axis_angle_deg_right'):.3f} | {med('axis_distance_mm'):.2f} |")
PY
echo "wrote $out"
