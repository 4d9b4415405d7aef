"""The Python side's costs (issue 22's targets), on one machine, one process at a time:

- env.step against the C++ loop's own cycle, same scenario, perception and image size:
  the loop with the built-in point_ibvs (run, its record's mean cycle) and the environment
  carrying out the same twists, replayed (Python's wall time per step);
- an in-process Python law's call (run(config, law=f)) against the same law over the
  subprocess protocol (external, protocol 2), per cycle;
- vector(2) against one environment, steps per second.

    servobench bench --python [--cycles N] [--out FILE]
    /usr/bin/python3 -m servobench bench [--cycles N] [--out FILE]    (the same)

scripts/measure_performance.sh runs it into results/perf/python_latest.json.
"""
import argparse
import json
import os
import tempfile
import time

import numpy as np

import servobench


def per_cycle_ms(record):
    """The loop's mean cycle (perception, law, physics, render), from its record."""
    return record["timings"]["mean_cycle_ms"]["cycle"]


def add_arguments(parser):
    parser.add_argument("--cycles", type=int, default=300, help="steps of each measurement (default 300)")
    parser.add_argument("--out", default=None, help="write the numbers as JSON here")


def main(args):
    seconds = args.cycles / 30
    out = {}
    for perception in ("ideal", "rendered"):
        episode = {"timeout_s": seconds, "perception": perception, "converged_cycles": 1000}
        config = {"scenario": "free_camera", "episode": episode}
        builtin = servobench.run({**config, "controller": {"name": "point_ibvs"}})
        # the environment carries out the built-in law's twists, replayed: the same
        # episode, with no law of its own to time
        twists = [np.asarray(c["twist_E"]) for c in builtin["trace"]]
        env = servobench.make("free_camera", episode=episode, images=perception == "rendered")
        env.reset()
        start = time.perf_counter()
        steps, done = 0, False
        while not done:
            done = any(env.step(twists[steps])[2:4])
            steps += 1
        env_ms = 1000 * (time.perf_counter() - start) / steps
        env.close()
        loop_ms = per_cycle_ms(builtin)
        out[perception] = {"loop_ms_per_cycle": loop_ms, "env_step_ms": env_ms, "overhead": env_ms / loop_ms - 1,
                           "cycles": steps}
        print(f"{perception}: loop {loop_ms:.3f} ms/cycle, env.step {env_ms:.3f} ms "
              f"({100 * (env_ms / loop_ms - 1):+.1f}%), {steps} cycles")

    # an in-process law against the same law in another process (protocol 2)
    episode = {"timeout_s": seconds, "perception": "ideal", "converged_cycles": 1000}
    zero = servobench.run({"scenario": "free_camera", "episode": episode}, law=lambda obs: np.zeros(6))
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
        f.write("import json, sys\n"
                "hello = json.loads(sys.stdin.readline())\n"
                "print(json.dumps({'protocol': hello['protocol']}), flush=True)\n"
                "for line in sys.stdin:\n"
                "    print(json.dumps({'twist_E': [0, 0, 0, 0, 0, 0]}), flush=True)\n")
        script = f.name
    try:
        external = servobench.run({"scenario": "free_camera", "episode": episode,
                                   "controller": {"name": "external", "protocol": 2,
                                                  "command": f"/usr/bin/python3 {script}"}})
    finally:
        os.unlink(script)
    out["in_process_ms"], out["subprocess_ms"] = per_cycle_ms(zero), per_cycle_ms(external)
    print(f"a law returning zeros: in process {out['in_process_ms']:.3f} ms/cycle, "
          f"subprocess (protocol 2) {out['subprocess_ms']:.3f} ms/cycle ({external['metrics']['reason']})")

    # vector(2) against one environment: steps per second, rendered
    episode = {"timeout_s": seconds, "converged_cycles": 1000}
    one = servobench.make("free_camera", episode=episode)
    one.reset(seed=1)
    start, steps = time.perf_counter(), 0
    while steps < args.cycles:
        if any(one.step(np.zeros(6))[2:4]):
            one.reset()
        steps += 1
    single = steps / (time.perf_counter() - start)
    one.close()
    envs = servobench.vector(2, "free_camera", episode=episode)
    envs.reset(seed=1)
    start, steps = time.perf_counter(), 0
    while steps < args.cycles:
        envs.step(np.zeros((2, 6)))
        steps += 1
    double = 2 * steps / (time.perf_counter() - start)
    envs.close()
    out["vector"] = {"one_steps_per_s": single, "two_steps_per_s": double, "speedup": double / single}
    print(f"vector(2): {double:.0f} steps/s against one environment's {single:.0f}: {double / single:.2f}x")
    if args.out:
        import platform
        import subprocess

        out["machine"] = {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                          "date": time.strftime("%Y-%m-%d")}
        # the checkout's commit where it is run from one (the current folder's)
        git = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
        out["commit"] = git.stdout.strip() if git.returncode == 0 else None
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1)
            f.write("\n")
    return out
