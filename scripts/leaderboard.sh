#!/usr/bin/env bash
# results/leaderboard/: every built-in law on servobench-v1's quick form, and the classic
# baselines and the papers' laws on its full form, each with its scorecard, its report
# (and a screenshot of it) and its cost in core-hours on this machine.
#   bash scripts/leaderboard.sh [--work DIR] [--out DIR] [--reuse-other-builds]
# The sweep folders live in --work (default build/leaderboard): run the script again to
# resume either form after an interruption (a suite folder resumes as any sweep's), or
# make the full form in parts (servobench slurm, or --shard) and merge them there first.
# moments_ibvs is not on it: no v1 task has the irregular dots it needs (docs/suite.md).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
servobench=${BUILD_DIR:-$root/build}/bench/servobench
work=$root/build/leaderboard
out=$root/results/leaderboard
reuse=()   # --reuse-other-builds: resume onto records an earlier build wrote (say so in the notes)
while [ $# -gt 0 ]; do
  case $1 in
    --work) [ $# -ge 2 ] || { echo "leaderboard: --work needs a folder" >&2; exit 2; }; work=$2; shift 2 ;;
    --out) [ $# -ge 2 ] || { echo "leaderboard: --out needs a folder" >&2; exit 2; }; out=$2; shift 2 ;;
    --reuse-other-builds) reuse=(--reuse-other-builds); shift ;;
    *) echo "leaderboard: unknown argument '$1' (usage: bash $0 [--work DIR] [--out DIR] [--reuse-other-builds])" >&2
       exit 2 ;;
  esac
done
mkdir -p "$work" "$out"
quick_laws=(point_ibvs pbvs partitioned blob2d blob3d feature_ibvs photometric projection_jacobian broyden
            initial_jacobian)
full_laws=(point_ibvs pbvs partitioned blob2d blob3d projection_jacobian broyden initial_jacobian)

run_form() {   # FORM LAW...: the suite's form into WORK/FORM, its scorecard, report and cost into OUT/FORM
  local form=$1; shift
  local flags=() law
  [[ $form == quick ]] && flags+=(--quick)
  for law in "$@"; do flags+=(--controller "$law"); done
  local start end
  start=$(date +%s)
  "$servobench" suite run "${flags[@]}" "${reuse[@]}" --out "$work/$form" -j "$(nproc)" --quiet \
    2>"$work/$form.not_applicable" \
    >"$work/$form.scorecard.txt"
  end=$(date +%s)
  mkdir -p "$out/$form"
  "$servobench" suite score "$work/$form" >"$out/$form/scorecard.txt"
  cp "$work/$form/scorecard.json" "$work/$form/spec.json" "$out/$form/"
  cp "$work/$form.not_applicable" "$out/$form/not_applicable.txt"
  "$servobench" report "$work/$form" --out "$out/$form/report.html" >/dev/null
  chromium --headless --no-sandbox --disable-gpu --window-size=1280,2400 --screenshot="$out/$form/report.png" \
    "file://$out/$form/report.html" >/dev/null 2>&1 || echo "leaderboard: no screenshot (no chromium)" >&2
  # the cost: every episode's wall time (what one core spent on it), per law and in all
  /usr/bin/python3 - "$work/$form" "$((end - start))" "$(nproc)" >"$out/$form/cost.json" <<'PY'
import glob, json, os, platform, sys
folder, wall, cores = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
per_law, total, n = {}, 0.0, 0
for path in glob.glob(os.path.join(folder, "episodes", "*.json")):
    with open(path) as f:
        record = json.load(f)
    seconds = record.get("timings", {}).get("wall_time_s", 0.0)
    law = record["config"]["controller"]["name"]
    per_law[law] = per_law.get(law, 0.0) + seconds
    total += seconds
    n += 1
print(json.dumps({"episodes": n, "core_hours": total / 3600, "core_hours_per_law": {k: v / 3600 for k, v in
                  sorted(per_law.items())}, "wall_s_this_run": wall, "cores": cores,
                  "machine": platform.processor() or platform.machine(),
                  "note": "episode wall times summed (a resumed run's wall_s_this_run counts only what it ran)"},
                 indent=1))
PY
  echo "leaderboard: $form form in $out/$form ($((end - start)) s this run)"
}

run_form full "${full_laws[@]}"
run_form quick "${quick_laws[@]}"
