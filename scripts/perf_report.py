#!/usr/bin/python3
"""Writes what scripts/measure_performance.sh measured: OUT/<date>-<host>.json (every
benchmark's time and counters, every sweep's wall time and episodes, the machine) and
OUT/latest.md (the same as tables), so that no timing is ever typed by hand."""
import argparse
import datetime
import json
import os
import platform
import socket


def cpu_model():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bench_json")
    ap.add_argument("out")
    ap.add_argument("--sweep", nargs=3, action="append", default=[], metavar=("NAME", "SECONDS", "SUMMARY"))
    ap.add_argument("--commit", default="unknown")
    a = ap.parse_args()
    bench = json.load(open(a.bench_json))
    ctx = bench.get("context", {})
    machine = {"host": socket.gethostname(), "cpu": cpu_model(), "cpus": os.cpu_count(),
               "library_build": ctx.get("library_build_type", "")}
    rows = []
    for b in bench.get("benchmarks", []):
        if b.get("run_type") == "aggregate":
            continue
        counters = {k: v for k, v in b.items() if k not in (
            "name", "family_index", "per_family_instance_index", "run_name", "run_type", "repetitions",
            "repetition_index", "threads", "iterations", "real_time", "cpu_time", "time_unit", "label")}
        rows.append({"name": b["name"], "label": b.get("label", ""), "real_time": b["real_time"], "cpu_time": b["cpu_time"],
                     "unit": b["time_unit"], "iterations": b["iterations"], "counters": counters})
    sweeps = []
    for name, seconds, summary in a.sweep:
        s = json.load(open(summary))
        episodes = len(s.get("episodes", []))
        converged = sum(1 for e in s.get("episodes", []) if e.get("converged"))
        sweeps.append({"name": name, "wall_s": round(float(seconds), 2), "episodes": episodes,
                       "converged": converged,
                       "gl_renderer": s.get("metadata", {}).get("gl", {}).get("renderer", "")})
    when = datetime.datetime.now(datetime.timezone.utc)
    report = {"format": "servobench.perf/1", "date": when.isoformat(timespec="seconds"), "commit": a.commit,
              "machine": machine, "benchmarks": rows, "sweeps": sweeps}
    os.makedirs(a.out, exist_ok=True)
    stem = f"{when:%Y-%m-%d}-{machine['host'].split('.')[0]}"
    with open(os.path.join(a.out, stem + ".json"), "w") as f:
        json.dump(report, f, indent=1)
        f.write("\n")
    gl = next((s["gl_renderer"] for s in sweeps if s["gl_renderer"]), "")
    lines = [f"# Measured performance ({stem})", "",
             f"Written by `bash scripts/measure_performance.sh` on {report['date']}, commit {a.commit}: "
             f"{machine['cpu']}, {machine['cpus']} CPUs, GL renderer `{gl or 'unknown'}`. "
             f"Every number below is from [{stem}.json]({stem}.json); docs/performance.md says what each is.",
             "", "| sweep | wall time | episodes | converged |", "| --- | --- | --- | --- |"]
    for s in sweeps:
        lines.append(f"| {s['name']} | {s['wall_s']:.1f} s | {s['episodes']} | {s['converged']} |")
    lines += ["", "| benchmark | time | counters |", "| --- | --- | --- |"]
    for r in rows:
        counters = ", ".join(f"{k} {v:.3g}" if isinstance(v, (int, float)) else f"{k} {v}"
                             for k, v in r["counters"].items() if k not in ("label", "error_occurred"))
        label = f" ({r['label']})" if r["label"] else ""
        lines.append(f"| `{r['name']}`{label} | {r['real_time']:.3g} {r['unit']} | {counters} |")
    with open(os.path.join(a.out, "latest.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"perf: wrote {a.out}/{stem}.json and {a.out}/latest.md")


if __name__ == "__main__":
    main()
