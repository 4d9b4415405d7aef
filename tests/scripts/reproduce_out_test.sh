#!/usr/bin/env bash
# The reproduce scripts take --out and write there, leaving the committed figures as they
# are; a bad argument is one line and exit 2.
#   bash tests/scripts/reproduce_out_test.sh BUILD_DIR SCRATCH
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=$1
scratch=$2
rm -rf "$scratch"
mkdir -p "$scratch"
fail() { echo "reproduce_out_test: $*" >&2; exit 1; }

for script in "$root"/scripts/reproduce_*.sh; do
  name=$(basename "$script")
  set +e
  bash "$script" --bogus >"$scratch/out" 2>"$scratch/err"
  code=$?
  set -e
  [[ $code == 2 ]] || fail "$name --bogus exited $code, not 2"
  [[ $(wc -l <"$scratch/err") == 1 ]] || fail "$name --bogus said more than one line: $(cat "$scratch/err")"
done

committed=$(cd "$root" && git status --porcelain -- results/figures/cervera 2>/dev/null || true)
BUILD_DIR=$build bash "$root/scripts/reproduce_cervera.sh" --out "$scratch/cervera" >/dev/null
for f in fig6_blob2d_exact.png fig7_blob3d_exact.png coarse_seeds.md; do
  [[ -s "$scratch/cervera/$f" ]] || fail "reproduce_cervera.sh --out wrote no $f"
done
[[ $(cd "$root" && git status --porcelain -- results/figures/cervera 2>/dev/null || true) == "$committed" ]] ||
  fail "reproduce_cervera.sh --out changed the committed results/figures/cervera"
echo "reproduce_out_test: every script refuses a bad argument; reproduce_cervera.sh --out writes there only"
