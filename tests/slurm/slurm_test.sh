#!/usr/bin/env bash
# `servobench slurm` on a real single-node Slurm (started here by start_slurm.sh, as root):
#   1. a sweep through a 3-task job array and its summary job equals the same sweep run
#      locally, episode by episode;
#   2. an array task cancelled mid-run (scancel) leaves only whole records, and the rerun
#      submits only the shards with missing episodes and completes exactly those.
# Where Slurm cannot start, it says why in one line and fails: it never passes silently.
#   bash tests/slurm/slurm_test.sh SERVOBENCH SCRATCH_DIR
set -euo pipefail
servobench=$(realpath "$1")
work=$(realpath -m "$2")
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
py=/usr/bin/python3
fail() { echo "slurm_test: $*" >&2; exit 1; }

rm -rf "$work"
mkdir -p "$work"
conf=$(bash "$here/start_slurm.sh" "$work/cluster") || fail "Slurm did not start (see the line above)"
export "${conf?}"
trap 'bash "$here/start_slurm.sh" --stop "$work/cluster" >/dev/null 2>&1 || true' EXIT

# 12 rendered pliers episodes of about half a second each
cat > "$work/spec.json" <<'EOF'
{"format": 1, "name": "slurm-test",
 "controllers": [{"name": "blob2d", "gains": [0.2, 0.3, 0.4]}],
 "calibration": ["exact", "coarse"],
 "start": {"poses": [{"rotation_deg": 20}, {"rotation_deg": 10, "axis": [0, 0, 1]}]},
 "episode": {"timeout_s": 3}}
EOF

# waits (bounded) until the queue is empty: every task and the summary job have ended
wait_queue() {
  for _ in $(seq 1 600); do
    [[ -z "$(squeue -h 2>/dev/null)" ]] && return 0
    sleep 0.5
  done
  fail "jobs still queued after 300 s: $(squeue -h | head -3)"
}

# the outcome of every episode of a summary, as JSON lines sorted by id
outcomes() {
  "$py" - "$1" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
for e in sorted(s["episodes"], key=lambda e: e["id"]):
    print(json.dumps({k: e[k] for k in ("id", "converged", "reason", "metrics")}, sort_keys=True))
EOF
}

"$servobench" sweep "$work/spec.json" --out "$work/local" -j 2 --quiet
[[ $(outcomes "$work/local/summary.json" | wc -l) == 12 ]] || fail "the local sweep did not record 12 episodes"

# 1. the array's sweep equals the local one
# submitted by the two commands the dry run prints, on the scripts it wrote
"$servobench" slurm "$work/spec.json" --out "$work/array" --tasks 3 --dry-run > "$work/dry.txt"
grep -q -- '--array=0,1,2' "$work/dry.txt" || fail "--dry-run does not print the array"
[[ -f "$work/array/spec.json" && -f "$work/array/slurm/array.sbatch" ]] || fail "--dry-run did not write what it prints"
tail -n 1 "$work/dry.txt" | grep -q '^jid=$(sbatch --parsable ' || fail "--dry-run prints no submit command"
bash -c "$(tail -n 1 "$work/dry.txt")" | tee "$work/submit1.txt" || fail "the dry run's submit command failed"
wait_queue
[[ -f "$work/array/summary.json" ]] || fail "the summary job wrote no summary: $(cat "$work"/array/slurm/logs/summary-*.out)"
[[ $(ls "$work/array/records") == $'shard-0-of-3.jsonl\nshard-1-of-3.jsonl\nshard-2-of-3.jsonl' ]] ||
  fail "records: $(ls "$work/array/records")"
diff <(outcomes "$work/local/summary.json") <(outcomes "$work/array/summary.json") >/dev/null ||
  fail "the array's episodes differ from the local sweep's"
"$servobench" compare "$work/local/summary.json" "$work/array/summary.json" >/dev/null ||
  fail "compare finds a regression between the local and the array's summary"
echo "slurm_test: a 3-task array equals the local sweep (12 episodes)"

# 2. cancel task 0 of 2 after its first record, then rerun
"$servobench" slurm "$work/spec.json" --out "$work/cancel" --tasks 2 --max-concurrent 1 | tee "$work/submit2.txt"
array_job=$(sed -n 's/^slurm: submitted job array \([0-9]*\) .*/\1/p' "$work/submit2.txt")
[[ -n "$array_job" ]] || fail "no job id in: $(cat "$work/submit2.txt")"
records0="$work/cancel/records/shard-0-of-2.jsonl"
for _ in $(seq 1 600); do
  [[ -f "$records0" && $(wc -l < "$records0") -ge 1 ]] && break
  sleep 0.1
done
[[ -f "$records0" ]] || fail "task 0 wrote no record in 60 s"
scancel "${array_job}_0"
wait_queue
before=$(cat "$work"/cancel/records/*.jsonl | wc -l)
(( before < 12 )) || fail "task 0 ended before it was cancelled (12 records): cancel sooner"
# only whole records: every newline-terminated line parses
"$py" - "$work"/cancel/records/*.jsonl <<'EOF' || fail "a corrupt record after the cancel"
import json, sys
for path in sys.argv[1:]:
    text = open(path).read()
    for line in text.split("\n")[:-1]:
        json.loads(line)
EOF
# which shards miss episodes: an episode's index (its position in the local summary) mod 2
expected=$("$py" - "$work/local/summary.json" "$work/cancel/records" <<'EOF'
import json, os, sys
local = json.load(open(sys.argv[1]))["episodes"]
have = set()
for name in os.listdir(sys.argv[2]):
    for line in open(os.path.join(sys.argv[2], name)).read().split("\n")[:-1]:
        have.add(json.loads(line)["id"])
print(",".join(sorted({str(i % 2) for i, e in enumerate(local) if e["id"] not in have})))
EOF
)
"$servobench" slurm "$work/spec.json" --out "$work/cancel" | tee "$work/submit3.txt"
grep -q "(shards $expected of 2: $((12 - before)) episodes without a record)" "$work/submit3.txt" ||
  fail "the rerun should submit shards $expected for $((12 - before)) episodes: $(cat "$work/submit3.txt")"
wait_queue
after=$(cat "$work"/cancel/records/*.jsonl | wc -l)
[[ $after == 12 ]] || fail "after the rerun $after whole records, not 12 (one per episode)"
diff <(outcomes "$work/local/summary.json") <(outcomes "$work/cancel/summary.json") >/dev/null ||
  fail "the rerun's episodes differ from the local sweep's"
"$servobench" slurm "$work/spec.json" --out "$work/cancel" | grep -q "nothing to submit" ||
  fail "a third run found episodes to submit"
echo "slurm_test: a task cancelled after $before records; the rerun ran shard(s) $expected, the $((12 - before)) missing episodes, once each"
