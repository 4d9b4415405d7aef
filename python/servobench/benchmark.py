"""The Python side's costs (issue 22's targets), on one machine, one process at a time:

- env.step against the C++ loop's own cycle, same scenario, perception and image size:
  the loop with the built-in point_ibvs (run, its record's mean cycle, and that less its
  law's mean time: the environment's step runs no law) and the environment carrying out
  the same twists, replayed (Python's wall time per step, the last step, which makes the
  record, left out), in rounds, pinned to one core;
- an in-process Python law's call (run(config, law=f)) against the same law over the
  subprocess protocol (external, protocol 2), per cycle;
- vector(2) against one environment, steps per second, in rounds; each round also measures
  what the machine allows: two single environments in two processes at once, pinned one a
  core (and their steps paired as a lockstep that cost nothing would pair them: each pair
  as long as its slower step), and each core's speed at a fixed pure-Python loop. (On a
  virtual machine a core can run at half speed for minutes when the host is busy,
  measured: then a lockstep of two waits for the slow one, and no vector can reach twice
  one environment.)

    servobench bench --python [--cycles N] [--rounds N] [--out FILE]
    /usr/bin/python3 -m servobench bench [--cycles N] [--rounds N] [--out FILE]    (the same)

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
    parser.add_argument("--rounds", type=int, default=5, help="rounds of each measurement but the in-process law's (default 5)")
    parser.add_argument("--out", default=None, help="write the numbers as JSON here")


_WARM_STEPS = 20   # steps before each timed window: the first ones fill caches and settle the scheduler
_CHUNK = 25        # steps of one side before the other's, when two are timed in turn
_SETTLE = 2        # untimed steps of a side before each of its chunks: the first after the other
                   # side's chunk are slower for both, an artefact of the alternation (measured:
                   # the vector's first step 1.5-1.9 ms, its second 1.1-1.3, the rest 0.94;
                   # one environment's 1.2, 1.0 and 0.88: cold caches, and workers that blocked
                   # once their spin ran out)


def _steady_episode(cycles):
    """An episode long enough that no reset falls in a timed window of `cycles` steps."""
    return {"timeout_s": 3 * (cycles + _WARM_STEPS) / 30 + 1, "converged_cycles": 1000}


def _one_environment_steps(cycles, cpu=None, ready=None):
    """Each step's seconds of one rendering environment, free_camera, zero twists (pinned
    to cpu if given; waiting at the barrier `ready` before its window if given)."""
    if cpu is not None:
        os.sched_setaffinity(0, {cpu})
    env = servobench.make("free_camera", episode=_steady_episode(cycles))
    env.reset(seed=1)
    for _ in range(_WARM_STEPS):
        env.step(np.zeros(6))
    if ready is not None:
        ready.wait()
    zero, clock, seconds = np.zeros(6), time.perf_counter, []
    last = clock()
    for _ in range(cycles):
        env.step(zero)
        now = clock()
        seconds.append(now - last)
        last = now
    env.close()
    return seconds


def _independent_worker(cycles, cpu, ready, results):
    results.put((cpu, _one_environment_steps(cycles, cpu, ready)))


def _core_seconds():
    """Each core's time for a fixed pure-Python loop (this process pinned to it in turn)."""
    cpus, seconds = sorted(os.sched_getaffinity(0)), []
    try:
        for cpu in cpus:
            os.sched_setaffinity(0, {cpu})
            start, x = time.perf_counter(), 0
            for i in range(2_000_000):
                x += i
            seconds.append(time.perf_counter() - start)
    finally:
        os.sched_setaffinity(0, set(cpus))
    return seconds


def measure_step(perception, seconds, rounds):
    """env.step against the loop's cycle ("overhead"), and against the loop's cycle without
    its law ("overhead_without_law": the environment's step carries out a given action, so
    the caller's law is not in it), in rounds, each a loop episode and the environment
    replaying its twists; this process pinned to its fastest core meanwhile, so that the
    two sides of a round run on the same core. The median round's numbers (by overhead)."""
    cpus = sorted(os.sched_getaffinity(0))
    core_seconds = _core_seconds()
    fastest = cpus[min(range(len(cpus)), key=lambda i: core_seconds[i])]
    episode = {"timeout_s": seconds, "perception": perception, "converged_cycles": 1000}
    config = {"scenario": "free_camera", "episode": episode}
    rows = []
    os.sched_setaffinity(0, {fastest})
    try:
        for _ in range(rounds):
            builtin = servobench.run({**config, "controller": {"name": "point_ibvs"}})
            # the environment carries out the built-in law's twists, replayed: the same
            # episode, with no law of its own to time
            twists = [np.asarray(c["twist_E"]) for c in builtin["trace"]]
            env = servobench.make("free_camera", episode=episode, images=perception == "rendered")
            env.reset()
            # every step but the last, which ends the episode and makes its record (JSON
            # written and read: no cycle of the loop's does that)
            start = time.perf_counter()
            for twist in twists[:-1]:
                env.step(twist)
            env_ms = 1000 * (time.perf_counter() - start) / (len(twists) - 1)
            if not any(env.step(twists[-1])[2:4]):
                raise RuntimeError("the replayed episode did not end with the loop's")
            steps = len(twists)
            env.close()
            mean = builtin["timings"]["mean_cycle_ms"]
            loop_ms, law_ms = mean["cycle"], mean["control"]
            rows.append({"loop_ms_per_cycle": loop_ms, "loop_law_ms": law_ms, "env_step_ms": env_ms,
                         "overhead": env_ms / loop_ms - 1, "overhead_without_law": env_ms / (loop_ms - law_ms) - 1,
                         "cycles": steps})
    finally:
        os.sched_setaffinity(0, set(cpus))
    median = sorted(rows, key=lambda r: r["overhead"])[len(rows) // 2]
    print(f"{perception}: loop {median['loop_ms_per_cycle']:.4f} ms/cycle of which its law {median['loop_law_ms']:.4f}, "
          f"env.step {median['env_step_ms']:.4f} ms: {100 * median['overhead']:+.1f}% over the loop's cycle, "
          f"{100 * median['overhead_without_law']:+.1f}% over it without its law (rounds "
          + ", ".join(f"{100 * r['overhead']:+.1f}%" for r in rows) + f"), {median['cycles']} cycles", flush=True)
    return {**median, "cpu": fastest, "rounds": rows}


def _settled_chunk_seconds(step, steps):
    """The seconds of `steps` calls of step(), after _SETTLE untimed ones."""
    for _ in range(_SETTLE):
        step()
    start = time.perf_counter()
    for _ in range(steps):
        step()
    return time.perf_counter() - start


def measure_vector(cycles, rounds):
    """vector(2) against one environment, rendered, steady state (no reset in a window), in
    rounds; the median round (by speedup) and every round. In a round the two are timed in
    alternate chunks of _CHUNK steps, so that both see the machine as it is then (this VM's
    cores change speed from one second to the next), each chunk after _SETTLE untimed steps."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    cpus = sorted(os.sched_getaffinity(0))
    rows = []
    for _ in range(rounds):
        core_seconds = _core_seconds()
        envs = servobench.vector(2, "free_camera", episode=_steady_episode(cycles))
        one = servobench.make("free_camera", episode=_steady_episode(cycles))
        envs.reset(seed=1)
        one.reset(seed=1)
        zero, zeros = np.zeros(6), np.zeros((2, 6))
        for _ in range(_WARM_STEPS):
            envs.step(zeros)
            one.step(zero)
        one_s = two_s = 0.0
        for chunk in range(0, cycles, _CHUNK):
            steps = min(_CHUNK, cycles - chunk)
            one_s += _settled_chunk_seconds(lambda: one.step(zero), steps)
            two_s += _settled_chunk_seconds(lambda: envs.step(zeros), steps)
        one.close()
        envs.close()
        single, double = cycles / one_s, 2 * cycles / two_s
        # the machine's own ceiling: two environments that never wait for each other
        # and, from the same steps, a lockstep that cost nothing: the k-th steps of the two
        # paired, each pair as long as its slower step (what waiting for the slower costs)
        independent = lockstep = None
        if len(cpus) >= 2:
            ready, results = context.Barrier(2), context.Queue()
            workers = [context.Process(target=_independent_worker, args=(cycles, cpu, ready, results))
                       for cpu in cpus[:2]]
            for worker in workers:
                worker.start()
            steps = [results.get(timeout=300)[1] for _ in workers]
            for worker in workers:
                worker.join()
            independent = sum(cycles / sum(s) for s in steps)
            lockstep = 2 * cycles / sum(max(a, b) for a, b in zip(*steps))
        row = {"one_steps_per_s": single, "two_steps_per_s": double, "speedup": double / single,
               "independent_steps_per_s": independent, "free_lockstep_steps_per_s": lockstep,
               "independent_speedup": None if independent is None else independent / single,
               "free_lockstep_speedup": None if lockstep is None else lockstep / single,
               "core_seconds": core_seconds}
        rows.append(row)
        print(f"vector(2): {double:.0f} steps/s against one environment's {single:.0f}: {double / single:.2f}x; "
              + (f"two independent environments {independent / single:.2f}x, paired in a free lockstep "
                 f"{lockstep / single:.2f}x; " if independent else "")
              + "cores " + ", ".join(f"{t:.3f}" for t in core_seconds) + " s a loop", flush=True)
    median = sorted(rows, key=lambda r: r["speedup"])[len(rows) // 2]
    return {**median, "rounds": rows}


def main(args):
    seconds = args.cycles / 30
    # an ideal cycle is a twentieth of a rendered one: ten times the cycles, so that its
    # window is not a few milliseconds of a machine whose cores change speed
    out = {"ideal": measure_step("ideal", 10 * seconds, args.rounds),
           "rendered": measure_step("rendered", seconds, args.rounds)}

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
                                                  "command": f"/usr/bin/python3 {script}"}},
                                  allow_commands=True)   # the benchmark's own law, written just above
    finally:
        os.unlink(script)
    out["in_process_ms"], out["subprocess_ms"] = per_cycle_ms(zero), per_cycle_ms(external)
    print(f"a law returning zeros: in process {out['in_process_ms']:.3f} ms/cycle, "
          f"subprocess (protocol 2) {out['subprocess_ms']:.3f} ms/cycle ({external['metrics']['reason']})")

    out["vector"] = measure_vector(args.cycles, args.rounds)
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
