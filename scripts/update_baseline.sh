#!/usr/bin/env bash
# Re-records results/baseline/summary.json and results/baseline_pauli/summary.json after a
# deliberate change of behaviour. Commit the new summaries with a message that says what
# changed and why. Both sweeps run before either summary is written, so that every record
# names the same clean build.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
servobench=${BUILD_DIR:-$root/build}/bench/servobench
if [ -n "$(git -C "$root" status --porcelain --untracked-files=no)" ]; then
  echo "update_baseline: the tree has uncommitted changes; commit first (records name their build)" >&2
  exit 2
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for baseline in baseline baseline_pauli; do
  "$servobench" sweep "$root/results/$baseline/spec.json" --out "$work/$baseline" --force
done
for baseline in baseline baseline_pauli; do
  cp "$work/$baseline/summary.json" "$root/results/$baseline/summary.json"
  echo "wrote $root/results/$baseline/summary.json"
done
