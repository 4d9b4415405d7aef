#!/usr/bin/env bash
# Measures servobench's speed on this machine and writes the numbers into results/perf/:
# the stage and whole-cycle benchmarks (servobench bench), the CI baseline sweep and the
# default sweep (wall time at -j 1 and -j N), and the Python module's costs
# (servobench bench --python: results/perf/python_latest.json), and the report's scaling
# (scripts/report_bench.py: results/perf/report_latest.json). docs/performance.md says what each one is;
# the numbers live only in the files this writes, never in prose.
#   bash scripts/measure_performance.sh [BUILD_DIR] [OUT_DIR]
# Run it on an idle machine (nothing else building or sweeping): a busy core shows up as
# a slower cycle. It writes OUT_DIR/<date>-<host>.json and OUT_DIR/latest.md.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$root/build}
out=${2:-$root/results/perf}
servobench="$build/bench/servobench"
[ -x "$servobench" ] || { echo "measure_performance: no $servobench (build first)" >&2; exit 2; }
mkdir -p "$out"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
jobs=$(nproc)

"$servobench" bench --benchmark_filter=-Summary --benchmark_format=json --benchmark_out="$scratch/bench.json" \
  --benchmark_out_format=json >/dev/null

sweep_seconds() {   # SPEC OUT -j N: the wall time of a fresh sweep, in seconds
  local start end ms
  start=$(date +%s%N)
  "$servobench" sweep "$1" --out "$2" -j "$3" --quiet >/dev/null 2>&1
  end=$(date +%s%N)
  ms=$(( (end - start) / 1000000 ))
  printf '%d.%03d\n' $((ms / 1000)) $((ms % 1000))
}
"$servobench" default-spec > "$scratch/default.json"
baseline_j=$(sweep_seconds "$root/results/baseline/spec.json" "$scratch/baseline" "$jobs")
default_1=$(sweep_seconds "$scratch/default.json" "$scratch/default1" 1)
default_j=$(sweep_seconds "$scratch/default.json" "$scratch/defaultj" "$jobs")

# the report over 10^5 (made-up) episodes: its build, its size, its load in Chromium
/usr/bin/python3 "$root/scripts/report_bench.py" "$servobench" --out "$out/report_latest.json" >/dev/null

# the Python side (python/, where it was built): env.step, in-process laws, vector(2)
if [ -d "$build/python/servobench" ]; then
  PYTHONPATH="$build/python" "$servobench" bench --python --out "$out/python_latest.json" >/dev/null
fi

/usr/bin/python3 "$root/scripts/perf_report.py" "$scratch/bench.json" "$out" \
  --sweep "baseline sweep (results/baseline/spec.json) -j $jobs" "$baseline_j" "$scratch/baseline/summary.json" \
  --sweep "default sweep -j 1" "$default_1" "$scratch/default1/summary.json" \
  --sweep "default sweep -j $jobs" "$default_j" "$scratch/defaultj/summary.json" \
  --commit "$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"
