#!/usr/bin/python3
"""Runs `servobench sweep` on every spec of the fuzz corpus and checks how each ends.

    /usr/bin/python3 tests/fuzz/fuzz_specs.py SERVOBENCH_EXE SCRATCH_DIR [options]

For corpus/NNN-kind.json it runs

    SERVOBENCH_EXE sweep SPEC --out SCRATCH_DIR/NNN-kind --quiet -j 1 --max-episodes 16

(two at a time, each under a timeout) and accepts only
  (a) exit 0, with SCRATCH_DIR/NNN-kind/summary.json whose metadata.recorded equals
      metadata.episodes (stderr: "sweep: warning: ..." lines, if any), or
  (b) exit 2, stderr exactly one line starting with "servobench: ", and no
      SCRATCH_DIR/NNN-kind left behind.
Anything else fails: exit 3 or 4, a signal, the timeout, a refusal of more than one line
or that left its folder, an exit 0 without a whole summary. corpus/INDEX.tsv narrows a
spec to (a) ("run") or (b) ("refuse"; plug-ins, commands, duplicate keys, nesting, bad
JSON, huge expansions ...) and may name words the refusal must contain. A spec whose
external command runs (it would touch $SERVOBENCH_FUZZ_CANARY) fails too. Prints one line
per failure, the counts of refused and ran, and last `fuzz: N passed, M failed`; exits 1
on any failure. Standard library only.
"""

import argparse
import concurrent.futures
import json
import os
import shutil
import signal
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def read_index(corpus):
    index = {}
    path = os.path.join(corpus, "INDEX.tsv")
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            for line in f:
                if line.startswith("#") or not line.strip():
                    continue
                name, kind, expect, must_say, what = line.rstrip("\n").split("\t", 4)
                index[name] = {"kind": kind, "expect": expect, "must_say": must_say, "what": what}
    return index


def show(data, limit=160):
    """bytes of stderr as one printable line."""
    text = data.decode("utf-8", "replace")
    text = repr(text)[1:-1] if any(ch in text for ch in "\r\n\t\0\x1b") else text
    return text if len(text) <= limit else text[:limit] + "..."


def signal_name(rc):
    try:
        return signal.Signals(-rc).name
    except ValueError:
        return "signal %d" % -rc


def run_one(args, spec, info):
    """(ok, outcome, message): outcome 'refused', 'ran' or 'failed'."""
    stem = os.path.basename(spec)[:-5]
    out = os.path.join(args.scratch, stem)
    canary = os.path.join(args.scratch, stem + ".canary")
    for stale in (out, canary):
        if os.path.isdir(stale):
            shutil.rmtree(stale)
        elif os.path.lexists(stale):
            os.remove(stale)
    cmd = [args.exe, "sweep", spec, "--out", out, "--quiet", "-j", "1"]
    if args.max_episodes:
        cmd += ["--max-episodes", str(args.max_episodes)]
    env = dict(os.environ, SERVOBENCH_FUZZ_CANARY=canary)
    if args.mem_limit_mb:
        # a cap on each run's address space, so that a runaway expansion ends in bad_alloc
        # (exit 4: a failure) rather than in the machine's OOM killer
        cmd = ["/bin/sh", "-c", 'ulimit -v %d && exec "$0" "$@"' % (args.mem_limit_mb * 1024)] + cmd
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=env, cwd=args.scratch, start_new_session=True)
    timed_out = False
    try:
        _, err = proc.communicate(timeout=args.timeout)
    except subprocess.TimeoutExpired:
        timed_out = True
        os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
    # the sweep's workers, should any outlive it: in its own session, so only ours
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    rc = proc.returncode
    expect = info.get("expect", "any")
    lines = err.splitlines()
    problems = []

    def outcome_of():
        if timed_out:
            return "failed", "no result in %d s (killed)" % args.timeout
        if rc < 0:
            return "failed", "killed by %s%s" % (signal_name(rc), (": " + show(lines[-1])) if lines else "")
        if rc == 0:
            summary_path = os.path.join(out, "summary.json")
            try:
                with open(summary_path, encoding="utf-8") as f:
                    meta = json.load(f)["metadata"]
                recorded, episodes = meta["recorded"], meta["episodes"]
            except (OSError, ValueError, KeyError, TypeError) as e:
                return "failed", "exit 0 without a whole summary.json (%s)" % show(str(e).encode())
            if recorded != episodes:
                return "failed", "exit 0 with %s of %s episodes recorded" % (recorded, episodes)
            others = [l for l in lines if not l.startswith(b"sweep: warning:")]
            if others:
                problems.append("note: exit 0 with stderr %s" % show(others[0]))
            return "ran", ""
        if rc == 2:
            if len(lines) != 1 or not err.endswith(b"\n"):
                return "failed", "refused with %d stderr lines: %s" % (len(lines), show(err, 300))
            if not lines[0].startswith(b"servobench: "):
                return "failed", "refused with a line not starting 'servobench: ': %s" % show(lines[0])
            if os.path.lexists(out):
                return "failed", "refused but left %s behind: %s" % (out, show(lines[0]))
            return "refused", ""
        return "failed", "exit %d: %s" % (rc, show(lines[-1]) if lines else "(no stderr)")

    outcome, message = outcome_of()
    if outcome != "failed" and os.path.lexists(canary):
        outcome, message = "failed", "its external command ran (%s exists)" % canary
    if outcome == "ran" and expect == "refuse":
        outcome, message = "failed", "ran (exit 0), expected a refusal"
    if outcome == "refused" and expect == "run":
        outcome, message = "failed", "refused, expected to run: %s" % show(lines[0])
    if outcome == "refused" and info.get("must_say") and info["must_say"].encode() not in lines[0]:
        outcome, message = "failed", "refused without saying %r: %s" % (info["must_say"], show(lines[0]))
    if outcome != "failed" and not args.keep:
        shutil.rmtree(out, ignore_errors=True)
    if args.verbose and outcome != "failed":
        problems.append("%s: %s" % (outcome, show(lines[-1]) if lines else ""))
    return outcome, message, problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("exe", help="the servobench executable")
    parser.add_argument("scratch", help="a folder for the sweeps' output (made if missing)")
    parser.add_argument("--corpus", default=os.path.join(HERE, "corpus"), help="default: %(default)s")
    parser.add_argument("-j", "--jobs", type=int, default=2, help="specs run at once (default 2)")
    parser.add_argument("--timeout", type=int, default=120, help="seconds per spec (default 120)")
    parser.add_argument("--max-episodes", type=int, default=16, help="passed to sweep (default 16)")
    parser.add_argument("--no-max-episodes", action="store_true",
                        help="for a servobench without --max-episodes: leave the flag out and skip kind huge")
    parser.add_argument("--skip-kind", action="append", default=[], help="leave out the specs of this kind")
    parser.add_argument("--only", action="append", default=[], help="run only files whose name contains this")
    parser.add_argument("--mem-limit-mb", type=int, default=4096, help="address-space cap per run (0: none)")
    parser.add_argument("--keep", action="store_true", help="keep the output folders of passing specs too")
    parser.add_argument("-v", "--verbose", action="store_true", help="a line for every spec, passing or not")
    args = parser.parse_args()
    args.exe = os.path.abspath(args.exe)
    args.scratch = os.path.abspath(args.scratch)
    args.corpus = os.path.abspath(args.corpus)
    if not os.access(args.exe, os.X_OK):
        print("fuzz: %s is not an executable" % args.exe)
        print("fuzz: 0 passed, 1 failed")
        return 1
    if args.no_max_episodes:
        args.max_episodes = 0
        args.skip_kind.append("huge")
    else:
        helped = subprocess.run([args.exe, "sweep", "--help"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, timeout=60)
        if b"--max-episodes" not in helped.stdout:
            print("fuzz: %s sweep has no --max-episodes (--no-max-episodes runs without it, skipping kind huge)"
                  % args.exe)
            print("fuzz: 0 passed, 1 failed")
            return 1
    os.makedirs(args.scratch, exist_ok=True)
    index = read_index(args.corpus)
    specs, skipped = [], 0
    for name in sorted(os.listdir(args.corpus)):
        if not name.endswith(".json"):
            continue
        info = index.get(name, {"kind": name[4:-5], "expect": "any", "must_say": "", "what": ""})
        if info["kind"] in args.skip_kind or args.only and not any(o in name for o in args.only):
            skipped += 1
            continue
        specs.append((os.path.join(args.corpus, name), info))
    if not specs:
        print("fuzz: no specs in %s" % args.corpus)
        print("fuzz: 0 passed, 1 failed")
        return 1

    results = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = {pool.submit(run_one, args, spec, info): (spec, info) for spec, info in specs}
        for future in concurrent.futures.as_completed(futures):
            spec, info = futures[future]
            try:
                results[spec] = future.result()
            except Exception as e:   # the driver's own trouble counts against the spec
                results[spec] = ("failed", "the driver failed: %r" % e, [])

    counts = {"refused": 0, "ran": 0, "failed": 0}
    for spec, info in specs:
        outcome, message, problems = results[spec]
        counts[outcome] += 1
        name = os.path.basename(spec)
        what = " (%s)" % info["what"] if info.get("what") else ""
        for p in problems:
            print("%s%s: %s" % (name, what, p))
        if outcome == "failed":
            print("FAIL %s%s: %s" % (name, what, message))
    passed = counts["refused"] + counts["ran"]
    print("fuzz: %d refused (exit 2), %d ran (exit 0), %d skipped" % (counts["refused"], counts["ran"], skipped))
    print("fuzz: %d passed, %d failed" % (passed, counts["failed"]))
    return 1 if counts["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
