#!/usr/bin/python3
"""How servobench report scales: a report over 10^5 episodes (issue: at most about 30 s to
build, a page a browser opens). The folder is made up: a summary.json of the shape a sweep
writes (servobench.summary/3: 100 groups of 1000 episodes each, every declared metric of a
point scenario's episode, as describe --json declares them), no records (their courses are not inlined). It times the report's
build, says the page's size, and loads the page in headless Chromium (--dump-dom), timed.

    /usr/bin/python3 scripts/report_bench.py SERVOBENCH [--episodes N] [--out FILE]

scripts/measure_performance.sh runs it into results/perf/report_latest.json.
"""
import argparse
import json
import os
import random
import shutil
import subprocess
import tempfile
import time

def declared(servobench):
    """Every declaration (describe --json): the made-up episodes measure what a free-camera
    episode of the first point scenario's default law would, named as declared."""
    out = subprocess.run([servobench, "describe", "--json"], capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def made_up_summary(episodes, groups, rng, declarations):
    # a twist-law scenario with headline metrics of the loop's, and its default law
    scenario = next(s for s in declarations["scenarios"]
                    if s["command"] == "twist" and s["default_controller"] and s["headline_metrics"]
                    and not any(m.startswith("task.") for m in s["headline_metrics"]))
    name, law = scenario["name"], scenario["default_controller"]
    # every metric an episode records (the summary's group fields, such as its success rate, aside)
    group_fields = {"success_rate"}
    metrics_of = [m["name"] for m in declarations["metrics"]
                  if not m["name"].startswith("task.") and m["name"] not in group_fields]
    per_group = episodes // groups
    out_groups, out_episodes = [], []
    for g in range(groups):
        key = f"{law} gains={0.01 * (g + 1):.2f} camera=mono calibration=exact"
        converged = 0
        for i in range(per_group):
            ok = rng.random() < 0.9
            converged += ok
            metrics = {m: rng.lognormvariate(0, 1) for m in metrics_of}
            out_episodes.append({"id": f"{g * per_group + i:016x}", "group": key, "seed": 1, "converged": ok,
                                 "reason": "converged" if ok else "timeout", "metrics": metrics})
        stats = {m: {"median": 1.0, "q1": 0.5, "q3": 2.0, "n": converged} for m in metrics_of}
        out_groups.append({"key": key, "scenario": name, "controller": law,
                           "parameters": {"gains": [0.01 * (g + 1)] * 6}, "settings": {"calibration": "exact"},
                           "perturbation": {}, "episodes": per_group, "recorded": per_group, "converged": converged,
                           "success_rate": converged / per_group, "success_rate_ci95": [0.0, 1.0],
                           "reasons": {}, **stats})
    return {"schema": "servobench.summary/3",
            "metadata": {"spec_name": "made-up", "episodes": episodes, "recorded": episodes},
            "groups": out_groups, "comparisons": [], "episodes": out_episodes}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("servobench")
    parser.add_argument("--episodes", type=int, default=100000)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    work = tempfile.mkdtemp()
    try:
        folder = os.path.join(work, "sweep")
        os.makedirs(folder)
        with open(os.path.join(folder, "summary.json"), "w") as f:
            json.dump(made_up_summary(args.episodes, 100, random.Random(1), declared(args.servobench)), f)
        page = os.path.join(work, "report.html")
        start = time.perf_counter()
        subprocess.run([args.servobench, "report", folder, "--out", page], check=True, capture_output=True)
        build_s = time.perf_counter() - start
        size_mb = os.path.getsize(page) / 1e6
        browser = shutil.which("chromium")
        load_s = None
        if browser:
            start = time.perf_counter()
            loaded = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--dump-dom",
                                     "file://" + page], capture_output=True, text=True, timeout=300)
            load_s = time.perf_counter() - start
            if "episode-list" not in loaded.stdout:
                raise SystemExit("report_bench: the page's episode list did not appear in Chromium")
        result = {"episodes": args.episodes, "build_s": build_s, "page_mb": size_mb, "chromium_load_s": load_s,
                  "machine": {"cpus": os.cpu_count()}, "date": time.strftime("%Y-%m-%d")}
        print(f"report of {args.episodes} episodes: built in {build_s:.1f} s, {size_mb:.1f} MB"
              + (f", loaded in Chromium in {load_s:.1f} s" if load_s is not None else ""))
        if args.out:
            with open(args.out, "w") as f:
                json.dump(result, f, indent=1)
                f.write("\n")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
