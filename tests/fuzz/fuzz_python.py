#!/usr/bin/python3
"""The fuzz test of the Python entry points and of the report's inputs (issue 33): what a
shared record, spec or folder holds reaches servobench.run, make, sweep, suite, collect and
vector, and `servobench report`; each must either work or refuse in one line, and nothing
may crash the process, hang it, run a command it was not allowed, or leave output behind.

    /usr/bin/python3 tests/fuzz/fuzz_python.py SERVOBENCH SCRATCH [--only KIND] [--seed N]

The cases are made here, from a fixed seed (the same every run), in kinds:
- `run`: an ideal free-camera configuration with each field replaced by a value of another
  type, a non-finite or huge or negative number, a string of odd characters, a deep
  nesting, an unknown key; configurations naming an external command (never allowed here);
  configurations that are not dicts;
- `env`: make() with such parameters, and step() with actions of the wrong shape, type,
  or finiteness;
- `sweep`: every spec of tests/fuzz/corpus/ that parses as JSON and that the command line
  refuses (INDEX.tsv), as a dict to servobench.sweep (allow_commands and allow_plugins
  left False);
- `collect`, `vector`, `suite`: their arguments mutated;
- `report`: a real sweep folder's summary.json and scorecard.json mutated (each value's
  type swapped, each key removed, non-finite literals, deep nesting, truncation, invalid
  UTF-8) and each made into a page by `servobench report`'s script.
A Python case passes when it returns, or raises ValueError, TypeError or RuntimeError with
a message of one line, leaving no output folder where it refused; a report case when it
exits 0 with a page, or 2 with one stderr line and no page and no *.partial file. A case
that kills the interpreter (a signal), runs past its timeout, prints a traceback, exits 4,
or runs an external command (it touches $SERVOBENCH_FUZZ_CANARY) fails. The cases run in
batches, each in a child interpreter; a batch that dies is resumed after the case that
killed it. Prints a line per failure, the counts per kind, and `fuzz-python: N passed,
M failed`; exits 1 on any failure.
"""
import argparse
import copy
import json
import os
import random
import shutil
import selectors
import subprocess
import sys
import threading

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
ODD = ["", " ", "\0", "\n\n", "é🤖", "\ud800", "x" * 5000, "../../etc/passwd", "$(touch /tmp/x)", "NaN", "1e309",
       "</script><script>alert(1)</script>"]
ODD_NUMBERS = [float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 2 ** 63, -(2 ** 63), 2 ** 64, -1, 0, 1e-320]
BASE = {"scenario": "free_camera", "controller": {"name": "point_ibvs", "gains": [0.2] * 6},
        "episode": {"perception": "ideal", "timeout_s": 0.5}, "scenario_params": {"start": {"sampled": True}},
        "seed": 3}


def paths(value, prefix=()):
    """Every path into a JSON-like value (dict keys, list indices)."""
    yield prefix
    if isinstance(value, dict):
        for k, v in value.items():
            yield from paths(v, prefix + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from paths(v, prefix + (i,))


def replaced(value, path, new):
    out = copy.deepcopy(value)
    if not path:
        return new
    target = out
    for p in path[:-1]:
        target = target[p]
    target[path[-1]] = new
    return out


def removed(value, path):
    out = copy.deepcopy(value)
    target = out
    for p in path[:-1]:
        target = target[p]
    del target[path[-1]]
    return out


def deep(n, leaf=1):
    v = leaf
    for _ in range(n):
        v = [v]
    return v


def mutations(base, rng, limit):
    """Mutated copies of base: (description, value)."""
    out = []
    for path in list(paths(base)):
        here = "$" + "".join(f"[{p!r}]" for p in path)
        for new in [None, True, "x", [], {}, rng.choice(ODD_NUMBERS), rng.choice(ODD_NUMBERS), rng.choice(ODD),
                    deep(rng.choice([50, 900]))]:
            out.append((f"{here} = {new!r:.40}", replaced(base, path, new)))
        if path:
            out.append((f"{here} removed", removed(base, path)))
            if isinstance(path[-1], str):
                parent = copy.deepcopy(base)
                target = parent
                for p in path[:-1]:
                    target = target[p]
                target[rng.choice(ODD) or "k"] = 1
                out.append((f"an odd key beside {here}", parent))
    rng.shuffle(out)
    return out[:limit]


# --- the child: runs a batch of Python cases, saying which it starts and how each ends --------

CHILD = r'''
import json, os, sys, traceback
# the driver reads this process's messages on what was its stdout; whatever else writes to
# stdout (a sweep's table) goes where its stderr goes
protocol = os.fdopen(os.dup(1), "w")
os.dup2(2, 1)
import numpy as np
import servobench

def say(message):
    protocol.write(json.dumps(message) + "\n")
    protocol.flush()

def ended(kind, outcome, detail=""):
    say({"end": kind, "outcome": outcome, "detail": detail[:300]})

for line in sys.stdin:
    case = json.loads(line)
    say({"start": case["n"]})
    kind, args = case["kind"], case["args"]
    out = args.get("out")
    try:
        if kind == "run":
            servobench.run(args["config"])
        elif kind == "env":
            e = servobench.make(**args["make"])
            e.reset(seed=1)
            for action in args["actions"]:
                if not e._running:   # its episode ended (a huge twist diverges): the next one
                    e.reset(seed=2)
                try:
                    e.step(np.asarray(action) if action is not None and not isinstance(action, str) else action)
                except ValueError as x:
                    if "\n" in str(x):
                        raise RuntimeError("a ValueError of several lines: " + repr(str(x)))
            e.close()
        elif kind == "sweep":
            servobench.sweep(args["spec"], out=out, jobs=1)
        elif kind == "collect":
            servobench.collect(out, **args["kwargs"])
        elif kind == "vector":
            v = servobench.vector(*args["args"], **args["kwargs"])
            v.close()
        elif kind == "suite":
            servobench.suite(out, args["controllers"], quick=True, jobs=1, suite=args.get("suite", "servobench-v1"))
        ended(kind, "failed" if args.get("must_refuse") else "returned",
              "ran, and the command line refuses it" if args.get("must_refuse") else "")
    except (ValueError, TypeError, RuntimeError) as x:
        message = f"{type(x).__name__}: {x}"
        if "\n" in str(x):
            ended(kind, "failed", "a message of several lines: " + repr(message))
        elif out and os.path.lexists(out) and case.get("refusal_leaves_nothing", True):
            ended(kind, "failed", f"refused ({message}) but left {out}")
        else:
            ended(kind, "refused", message)
    except BaseException as x:
        ended(kind, "failed", "".join(traceback.format_exception_only(type(x), x)).strip())
'''


def python_cases(rng, scratch, corpus, limit):
    cases = []
    for what, config in mutations(BASE, rng, limit):
        cases.append(("run", what, {"config": config}))
    canary = os.environ["SERVOBENCH_FUZZ_CANARY"]
    for command in (f"touch {canary}", f"/bin/sh -c 'touch {canary}'", ""):
        cases.append(("run", f"an external command {command!r}", {"config": {
            "scenario": "pliers", "controller": {"name": "external", "command": command},
            "episode": {"perception": "ideal"}}}))
    for config in (None, [], "free_camera", 3, [BASE]):
        cases.append(("run", f"the configuration {config!r:.30}", {"config": config}))
    make_base = {"scenario": "free_camera", "episode": {"perception": "ideal", "timeout_s": 0.3}, "images": False}
    actions = [[0] * 6, [float("nan")] * 6, [[0] * 6], [0] * 5, "x", None, [[0], [0]], [1e308] * 6, ["a"] * 6]
    cases.append(("env", "the environment as it is, stepped with every action", {"make": make_base,
                                                                                "actions": actions}))
    for what, params in mutations(make_base, rng, limit // 3):
        cases.append(("env", what, {"make": params if isinstance(params, dict) else {"scenario": params},
                                    "actions": actions}))
    index = os.path.join(corpus, "INDEX.tsv")
    for line in open(index, encoding="utf-8"):
        if line.startswith("#") or not line.strip():
            continue
        name, kind, expect, _, what = line.rstrip("\n").split("\t", 4)
        if expect != "refuse" or kind in ("huge",):
            continue
        # the file, as the command line reads it, and what Python makes of it as a dict
        # (None is the default spec there, and duplicate keys are merged: not a refusal)
        n = len(cases)
        path = os.path.join(corpus, name)
        cases.append(("sweep", f"{name} ({what})", {"spec": path, "out": os.path.join(scratch, f"sweep-{n}"),
                                                     "must_refuse": True}))
        try:
            with open(path, encoding="utf-8") as f:
                spec = json.load(f)
        except (ValueError, UnicodeDecodeError, RecursionError):
            continue
        if spec is not None and kind != "dupkey":
            n = len(cases)
            cases.append(("sweep", f"{name} ({what}) as a dict", {"spec": spec, "out": os.path.join(scratch, f"sweep-{n}"),
                                                                   "must_refuse": True}))
    collect_base = {"scenario": "free_camera", "episodes": 1, "shard_size": 4, "seed": 1, "depth": False,
                    "episode": {"timeout_s": 0.2}}
    for what, kwargs in mutations(collect_base, rng, 40):
        if isinstance(kwargs, dict):
            n = len(cases)
            cases.append(("collect", what, {"kwargs": kwargs, "out": os.path.join(scratch, f"collect-{n}")}))
    for args, kwargs in (((0, "free_camera"), {}), ((-1, "free_camera"), {}), (("2", "free_camera"), {}),
                         ((1, "no_such"), {}), ((1, "free_camera"), {"spin_s": float("nan")}),
                         ((1, "free_camera"), {"spin_s": "x"}), ((1, "free_camera"), {"depth": "deep"})):
        cases.append(("vector", f"vector{args} {kwargs}", {"args": list(args), "kwargs": kwargs}))
    for controllers in ([], [None], [{"name": "no_such_law"}], ["external"], [{"name": "external", "command": "true"}],
                        [{"name": "point_ibvs", "gains": "x"}], [3]):
        n = len(cases)
        cases.append(("suite", f"suite controllers {controllers!r:.40}",
                      {"controllers": controllers, "out": os.path.join(scratch, f"suite-{n}")}))
    n = len(cases)
    cases.append(("suite", "an unknown suite", {"controllers": ["pbvs"], "suite": "no-such-suite",
                                                 "out": os.path.join(scratch, f"suite-{n}")}))
    return cases


def run_python(cases, timeout, env):
    """Each case's (outcome, detail), in batches in child interpreters."""
    results, at = {}, 0
    while at < len(cases):
        batch = "".join(json.dumps({"n": i, "kind": k, "args": a}) + "\n" for i, (k, _, a) in enumerate(cases)
                        if i >= at)
        errors = open(os.path.join(env["FUZZ_SCRATCH"], f"child-{at}.err"), "w+")
        child = subprocess.Popen(["/usr/bin/python3", "-c", CHILD], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                 stderr=errors, text=True, env=env, cwd=env["FUZZ_SCRATCH"],
                                 start_new_session=True)
        def feed(stream=child.stdin, text=batch):   # beside the reading: either pipe may fill
            try:
                stream.write(text)
                stream.close()
            except (BrokenPipeError, OSError):
                pass

        feeder = threading.Thread(target=feed, daemon=True)
        feeder.start()
        current = None
        selector = selectors.DefaultSelector()
        selector.register(child.stdout, selectors.EVENT_READ)
        while True:
            ready = selector.select(timeout)
            if not ready:   # the case in flight is stuck
                os.killpg(child.pid, 9)
                child.wait()
                results[current] = ("failed", f"no result in {timeout} s")
                break
            line = child.stdout.readline()
            if not line:
                child.wait()
                if current is not None and current not in results:
                    errors.seek(0)
                    results[current] = ("failed", f"the interpreter died (exit {child.returncode}): "
                                                  f"{errors.read()[-300:]!r}")
                break
            message = json.loads(line)
            if "start" in message:
                current = message["start"]
            else:
                results[current] = (message["outcome"], message["detail"])
        selector.close()
        errors.close()
        feeder.join(5)
        try:
            os.killpg(child.pid, 9)
        except ProcessLookupError:
            pass
        at = (max(results) if results else at) + 1
        if current is None:
            break
    return results


# --- the report's inputs --------------------------------------------------------------------

def make_report_folder(servobench, scratch):
    """A small real folder with a summary and a (made-up, valid) scorecard."""
    folder = os.path.join(scratch, "report-base")
    spec = os.path.join(scratch, "report-spec.json")
    with open(spec, "w") as f:
        json.dump({"format": 1, "name": "fuzz", "scenario": "free_camera",
                   "controllers": [{"name": "point_ibvs", "gains": [0.1, 0.3]}],
                   "start": {"sampled": {"count": 2}}, "episode": {"timeout_s": 2, "perception": "ideal"}}, f)
    subprocess.run([servobench, "sweep", spec, "--out", folder, "--quiet"], check=True)
    rate = {"k": 1, "n": 2, "rate": 0.5, "ci95": [0.1, 0.9]}
    card = {"suite": {"name": "s", "form": "quick", "hash": "0123"},
            "laws": {"pbvs": {"score": {"value": 0.5, "ci95": [0.1, 0.9], "cells": 1}, "by_third": {"low": rate},
                              "cells": [{"task": "t", "condition": "none", "success": rate,
                                         "pose_success_loose": rate, "pose_success_strict": None,
                                         "time_to_converge_s": None}],
                              "by_condition": {"none": rate}}},
            "probability_of_improvement": []}
    with open(os.path.join(folder, "scorecard.json"), "w") as f:
        json.dump(card, f)
    return folder


def report_cases(folder, rng, limit):
    cases = []
    for name in ("summary.json", "scorecard.json"):
        with open(os.path.join(folder, name)) as f:
            document = json.load(f)
        for what, mutated in mutations(document, rng, limit):
            cases.append((f"{name}: {what}", name, json.dumps(mutated, allow_nan=True).encode("utf-8", "replace")))
        text = json.dumps(document).encode()
        cases += [(f"{name}: truncated", name, text[:len(text) // 2]), (f"{name}: empty", name, b""),
                  (f"{name}: invalid UTF-8", name, text[:40] + b"\xff\xfe" + text[40:]),
                  (f"{name}: NaN literal", name, text.replace(b"0.5", b"NaN", 1)),
                  (f"{name}: deep", name, b"[" * 100000 + b"]" * 100000)]
    return cases


def run_report(case, folder, scratch, n):
    what, name, data = case
    work = os.path.join(scratch, f"report-{n}")
    shutil.copytree(folder, work, ignore=shutil.ignore_patterns("episodes"))
    with open(os.path.join(work, name), "wb") as f:
        f.write(data)
    page = os.path.join(work, "page.html")
    try:
        run = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "scripts", "report.py"), work, "--out", page],
                             capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        return "failed", "no result in 60 s"
    lines = run.stderr.strip().splitlines()
    partial = [p for p in os.listdir(work) if p.endswith(".partial")]
    if "Traceback" in run.stderr or run.returncode not in (0, 2):
        return "failed", f"exit {run.returncode}: {run.stderr[-300:]!r}"
    if run.returncode == 2 and (len(lines) != 1 or os.path.exists(page) or partial):
        return "failed", f"refused in {len(lines)} lines, page {os.path.exists(page)}, partial {partial}"
    if run.returncode == 0 and not os.path.exists(page):
        return "failed", "exit 0 without a page"
    shutil.rmtree(work)
    return ("ran" if run.returncode == 0 else "refused"), ""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("servobench")
    parser.add_argument("scratch")
    parser.add_argument("--seed", type=int, default=33)
    parser.add_argument("--only", choices=["python", "report"], default=None)
    parser.add_argument("--timeout", type=int, default=60, help="seconds a case may take (default 60)")
    parser.add_argument("--limit", type=int, default=160, help="mutations per mutated document (default 160)")
    args = parser.parse_args()
    scratch = os.path.abspath(args.scratch)
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    canary = os.path.join(scratch, "canary")
    env = dict(os.environ, SERVOBENCH_FUZZ_CANARY=canary, FUZZ_SCRATCH=scratch)
    os.environ["SERVOBENCH_FUZZ_CANARY"] = canary
    rng = random.Random(args.seed)
    failed, counts = [], {}

    if args.only in (None, "python"):
        cases = python_cases(rng, scratch, os.path.join(HERE, "corpus"), args.limit)
        results = run_python(cases, args.timeout, env)
        for i, (kind, what, _) in enumerate(cases):
            outcome, detail = results.get(i, ("failed", "never run (an earlier case stopped the batch)"))
            if outcome != "failed" and os.path.exists(canary):
                outcome, detail = "failed", "an external command ran (the canary exists)"
                os.remove(canary)
            counts.setdefault(kind, {}).setdefault(outcome, 0)
            counts[kind][outcome] += 1
            if outcome == "failed":
                failed.append(f"{kind} {what}: {detail}")

    if args.only in (None, "report"):
        folder = make_report_folder(args.servobench, scratch)
        for n, case in enumerate(report_cases(folder, rng, args.limit // 2)):
            outcome, detail = run_report(case, folder, scratch, n)
            counts.setdefault("report", {}).setdefault(outcome, 0)
            counts["report"][outcome] += 1
            if outcome == "failed":
                failed.append(f"report {case[0]}: {detail}")

    for f in failed:
        print("FAIL " + f[:400])
    for kind, c in sorted(counts.items()):
        print(f"fuzz-python: {kind}: " + ", ".join(f"{v} {k}" for k, v in sorted(c.items())))
    total = sum(sum(c.values()) for c in counts.values())
    print(f"fuzz-python: {total - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
