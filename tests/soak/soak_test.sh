#!/usr/bin/env bash
# Soak test of external controllers: one sweep of 22 pliers episodes (ideal perception) and a
# rendered free-camera one (a protocol-2 law on images)
# whose laws misbehave in every way tests/soak/README.md lists, then checks that each
# episode ends as it should, that the sweep ends in bounded time, and that nothing the
# controllers started outlives it (by the markers in their command lines and by
# SERVOBENCH_CONTROLLER_TOKEN in their environment). Prints every failed check and last
# `soak: N passed, M failed`; exits 1 on any failure. Leftovers are killed at the end.
#   bash tests/soak/soak_test.sh SERVOBENCH SCRATCH_DIR
set -uo pipefail
[[ $# == 2 ]] || { echo "usage: soak_test.sh SERVOBENCH SCRATCH_DIR" >&2; exit 2; }
exe=$(realpath "$1")
work=$(realpath -m "$2")
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
py=/usr/bin/python3
controller_timeout_s=1     # the timeout_s of each external entry that must fail...
converge_timeout_s=4       # ...and of those that must converge: numpy's import alone takes 0.5-0.7 s on a loaded 2-core machine
[[ -x $exe ]] || { echo "soak: no executable $exe" >&2; echo "soak: 0 passed, 1 failed"; exit 1; }

# this run's marker: every controller gets MARKER<2 digits> as an argument and sleeps that
# many seconds (about 400), so the process table shows what is ours
run=$(printf '%07d' $(( ($$ * 7919 + RANDOM * 3 + SECONDS) % 10000000 )))
marker="400.$run"
cleanup() { "$py" "$here/leftovers.py" kill "$run" "$marker" $$ >/dev/null 2>&1 || true; }
trap cleanup EXIT

passed=0 failed=0
check() {   # check OK DESCRIPTION: counts it, prints it when it failed
  if [[ $1 == 1 ]]; then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: $2"; fi
}

rm -rf "$work"
mkdir -p "$work"

# label | command (@M@: the entry's marker, @H@: this folder, @R@: the source tree) |
# expected reason | fragments of reason_detail, one of which must be there ("|"-separated)
cat > "$work/entries.txt" <<'ENTRIES'
blob2d	-	converged	
python_blob2d	/usr/bin/python3 @R@/examples/python_controller/blob2d.py @M@	converged	
fdcheck	/usr/bin/python3 @H@/fdcheck.py @M@	converged	
logging_burst	/usr/bin/python3 @H@/logging.py @M@ 240 204800	converged	
logging_steady	/usr/bin/python3 @H@/logging.py @M@ 4000	converged	
forking_plain	/bin/sh @H@/forking.sh @M@ plain	converged	
forking_detached	/bin/sh @H@/forking.sh @M@ detached	converged	
daemon_keep_working	/bin/sh @H@/daemon.sh @M@ keep working	converged	
daemon_close_working	/bin/sh @H@/daemon.sh @M@ close working	converged	
daemon_keep_stuck	/bin/sh @H@/daemon.sh @M@ keep stuck	controller_error	no cycle reply within
daemon_close_stuck	/bin/sh @H@/daemon.sh @M@ close stuck	controller_error	no cycle reply within
daemon_envi_working	/bin/sh @H@/daemon.sh @M@ envi working	converged	
daemon_envi_stuck	/bin/sh @H@/daemon.sh @M@ envi stuck	controller_error	no cycle reply within
frames_shm_sealed	/usr/bin/python3 @H@/shm_truncating.py @M@ sealed	controller_error	exited with status 8 (its stderr: shm: refused
stuck_one	/bin/sh @H@/stuck.sh @M@ one	controller_error	no cycle reply within
stuck_tree	/bin/sh @H@/stuck.sh @M@ tree	controller_error	no cycle reply within
stuck_handshake	/bin/sh @H@/stuck_handshake.sh @M@ read	controller_error	no handshake reply within
flooding_endless	/usr/bin/python3 @H@/flooding.py @M@ endless	controller_error	longer than
flooding_long	/usr/bin/python3 @H@/flooding.py @M@ long	controller_error	longer than
exiting_handshake	/bin/sh @H@/exiting.sh @M@ handshake	controller_error	exited with status 3|the process is gone
exiting_cycle	/bin/sh @H@/exiting.sh @M@ cycle	controller_error	exited with status 3 (its stderr: exiting: bye)
exiting_cycles	/bin/sh @H@/exiting.sh @M@ cycles	controller_error	exited with status 4
exiting_background	/bin/sh @H@/exiting.sh @M@ background	controller_error	exited with status 5|no cycle reply within
ENTRIES

# the spec, and the wall-time bound: a failing law costs at most its timeout and the kill
# (timeout_s + 2 s, with Python's start), a converging one (24 cycles) a few seconds (6 s
# allowed), two workers share them, plus 15 s for the workers' start and the summary
bound=$("$py" - "$work" "$marker" "$here" "$root" "$controller_timeout_s" "$converge_timeout_s" <<'PY'
import json, math, sys
work, marker, here, root = sys.argv[1:5]
timeout, converge_timeout = float(sys.argv[5]), float(sys.argv[6])
controllers, frames, cost = [], [], 0.0
for i, line in enumerate(open(f"{work}/entries.txt")):
    label, command, reason, _ = line.rstrip("\n").split("\t")
    if command == "-":
        controllers.append({"name": "blob2d", "gains": [0.2]})
    else:
        command = command.replace("@M@", f"{marker}{i:02d}").replace("@H@", here).replace("@R@", root)
        entry = {"name": "external", "gains": [0.2], "command": command,
                 "timeout_s": converge_timeout if reason == "converged" else timeout}
        if label.startswith("frames_"):   # a protocol-2 law on images: the free camera, rendered
            frames.append({**entry, "protocol": 2, "images": True, "timeout_s": converge_timeout})
        else:
            controllers.append(entry)
    cost += 6 if reason == "converged" or label.startswith("frames_") else timeout + 2
spec = {"format": 1, "name": "soak", "controllers": controllers,
        "parts": [{"name": "pliers", "scenario": "pliers", "calibration": ["exact"],
                   "start": {"poses": [{"rotation_deg": 20}]}, "episode": {"perception": "ideal", "timeout_s": 20}},
                  {"name": "frames", "scenario": "free_camera", "controllers": frames,
                   "episode": {"perception": "rendered", "timeout_s": 5}}]}
json.dump(spec, open(f"{work}/spec.json", "w"), indent=1)
print(min(90, 15 + math.ceil(cost / 2)))
PY
)
entries=$(wc -l < "$work/entries.txt")

# servobench starts with only fds 0-2 open (whatever ran this test may pass more), so a
# descriptor a controller finds open beyond them leaked from servobench
t0=$(date +%s.%N)
SERVOBENCH_SOAK_RUN=$run SERVOBENCH_SOAK_DIR=$work "$py" -c \
  'import os, sys; os.closerange(3, 1 << 16); os.execv(sys.argv[1], sys.argv[1:])' \
  /usr/bin/timeout -k 5 300 "$exe" sweep "$work/spec.json" --out "$work/out" -j 2 --quiet --allow-commands \
  </dev/null >"$work/sweep.log" 2>&1
rc=$?
t1=$(date +%s.%N)
wall=$("$py" -c "print(f'{$t1 - $t0:.1f}')")
check "$([[ $rc == 0 ]] && echo 1)" "the sweep exited with status $rc, not 0$([[ $rc == 124 || $rc == 137 ]] && echo ' (killed by timeout 300)'): $(tail -c 300 "$work/sweep.log" | tr '\n' ' ')"
check "$("$py" -c "print(int($t1 - $t0 <= $bound))")" "the sweep took $wall s, over its bound of $bound s"

# the records: the count, each episode's reason and detail, the end against the last record
"$py" - "$work" "$marker" "$entries" "$t1" "$controller_timeout_s" > "$work/checks.txt" <<'PY'
import glob, json, os, sys
work, marker, entries, t_end, timeout = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
out = f"{work}/out"
def check(ok, what):
    print(("1" if ok else "0") + "\t" + what)
try:
    meta = json.load(open(f"{out}/summary.json"))["metadata"]
    check(meta["recorded"] == meta["episodes"] == entries,
          f"summary.json: metadata.recorded {meta['recorded']}, metadata.episodes {meta['episodes']}, entries {entries}")
except Exception as e:
    check(False, f"summary.json: not read ({e})")
records, mtimes = {}, []
for path in glob.glob(f"{out}/episodes/*.json"):
    try:
        r = json.load(open(path))
    except Exception:
        continue
    mtimes.append(os.stat(path).st_mtime)
    c = r.get("config", {}).get("controller", {})
    key = c.get("name") if not c.get("command") else next(
        (f"{i:02d}" for i in range(entries) if f"{marker}{i:02d}" in c["command"]), c["command"])
    records[key] = r.get("metrics", {})
for i, line in enumerate(open(f"{work}/entries.txt")):
    label, command, reason, fragments = line.rstrip("\n").split("\t")
    m = records.get("blob2d" if command == "-" else f"{i:02d}")
    if m is None:
        check(False, f"{label}: no record")
        continue
    got, detail = m.get("reason", "?"), m.get("reason_detail", "")
    ok = got == reason and (not fragments or any(f in detail for f in fragments.split("|")))
    check(ok, f"{label}: reason {got} (want {reason}" + (f", detail with '{fragments}'" if fragments else "") +
              f"): {detail[:240]}")
if mtimes:
    late = t_end - max(mtimes)
    check(late <= timeout + 2, f"the sweep ended {late:.1f} s after its last record, over timeout_s + 1 s (+1 s slack)")
PY
while IFS=$'\t' read -r ok what; do check "$ok" "$what"; done < "$work/checks.txt"

# every wrapped controller saw SERVOBENCH_CONTROLLER_TOKEN, each its own (a script that
# execs another wrapper, daemon.sh stuck, writes its line twice, with the same token)
started=$(awk '{print $2}' "$work/tokens" 2>/dev/null | sort -u | wc -l)
empty=$(awk 'NF < 3 {print $2}' "$work/tokens" 2>/dev/null | sort -u | wc -l)
distinct=$(awk 'NF == 3 {print $2, $3}' "$work/tokens" 2>/dev/null | sort -u | awk '{print $2}' | sort -u | wc -l)
pairs=$(awk 'NF == 3 {print $2, $3}' "$work/tokens" 2>/dev/null | sort -u | wc -l)
check "$([[ $started -gt 0 && $empty == 0 && $distinct == "$started" && $pairs == "$started" ]] && echo 1)" \
  "SERVOBENCH_CONTROLLER_TOKEN: of $started controllers started, $empty had none; $distinct distinct tokens"

# nothing left: after a second's grace, no process with the marker, none with a token of
# this run's controllers, no servobench process of this run
sleep 1
"$py" "$here/leftovers.py" list "$run" "$marker" $$ > "$work/leftovers.txt"
for kind in marker token sweep; do
  n=$(grep -c "^$kind " "$work/leftovers.txt")
  what=$(case $kind in marker) echo "with the marker $marker in its command line";;
         token) echo "with SERVOBENCH_CONTROLLER_TOKEN in its environment";;
         sweep) echo "of this run's servobench";; esac)
  check "$([[ $n == 0 ]] && echo 1)" "$n processes $what remain: $(grep "^$kind " "$work/leftovers.txt" | cut -d' ' -f2- | head -5 | tr '\n' ';')"
done
foreign=$(grep -c '^foreign ' "$work/leftovers.txt")
[[ $foreign == 0 ]] || echo "note: $foreign processes with SERVOBENCH_CONTROLLER_TOKEN not of this run (not counted)"

cleanup
echo "soak: $passed passed, $failed failed"
[[ $failed == 0 ]]
