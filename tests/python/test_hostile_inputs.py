"""What a shared record, spec or law may not do to a Python process (issue 33), each test one
that failed before its fix (the old behaviour in its docstring):

- run/sweep/suite refuse an external law's command unless allow_commands=True (as the CLI's
  --allow-commands);
- an environment dropped mid-episode ends its episode, and the process runs the next;
- an in-process law that sleeps or spins ends its episode as timeout, on the main thread and
  on another;
- NaN in a configuration, a (6, 1) twist, collect's and sweep's counts, a bad external label;
- the vector's workers die with their parent, leaving nothing in /dev/shm.

Run by ctest (tests/CMakeLists.txt) with the build's package on PYTHONPATH.
"""
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import servobench

IDEAL = {"scenario": "free_camera", "episode": {"perception": "ideal", "timeout_s": 1}}


def zero_law_command(tmp_path, canary):
    law = tmp_path / "zero_law.py"
    law.write_text(textwrap.dedent(f"""
        import json, pathlib, sys
        pathlib.Path({str(canary)!r}).touch()
        hello = json.loads(sys.stdin.readline())
        print(json.dumps({{"protocol": hello["protocol"]}}), flush=True)
        for line in sys.stdin:
            print(json.dumps({{"twist_E": [0, 0, 0, 0, 0, 0]}}), flush=True)
        """))
    return f"/usr/bin/python3 {law}"


def test_run_sweep_and_suite_run_a_command_only_when_allowed(tmp_path):
    """Before: servobench.run(config) ran a config's command with no allowance."""
    canary = tmp_path / "ran"
    command = zero_law_command(tmp_path, canary)
    config = {"scenario": "pliers", "controller": {"name": "external", "command": command},
              "episode": {"perception": "ideal", "timeout_s": 0.3}}
    with pytest.raises(ValueError, match="allow_commands=True"):
        servobench.run(config)
    spec = {"format": 1, "scenario": "pliers", "controllers": [{"name": "external", "gains": [0.2], "command": command}],
            "episode": {"perception": "ideal", "timeout_s": 0.3}}
    with pytest.raises(ValueError, match="allow_commands=True"):
        servobench.sweep(spec, out=tmp_path / "sweep")
    with pytest.raises(ValueError, match="allow_commands=True"):
        servobench.suite(tmp_path / "suite", [{"name": "external", "command": command}], quick=True)
    assert not canary.exists() and not (tmp_path / "sweep").exists()
    # allowed, it runs; and the allowance ends with the call
    record = servobench.run(config, allow_commands=True)
    assert canary.exists() and record["metrics"]["reason"] == "timeout"
    assert record["metadata"]["law_process"]["containment"] in ("pid_namespace", "user_pid_namespace", "process_group")
    with pytest.raises(ValueError, match="allow_commands=True"):
        servobench.run(config)
    assert servobench.sweep(spec, out=tmp_path / "sweep", allow_commands=True).summary["metadata"]["recorded"] == 1
    with pytest.raises(ValueError, match="not True or False"):
        servobench.run(config, allow_commands="yes")


def test_a_dropped_environment_ends_its_episode():
    """Before: e = make(...); e.reset(); e = make(...); e.reset() left the process unable to
    run any episode ("another environment's episode is in flight")."""
    e = servobench.make("free_camera", episode={"perception": "ideal"}, images=False)
    e.reset(seed=1)
    e = servobench.make("free_camera", episode={"perception": "ideal"}, images=False)
    e.reset(seed=1)
    e.step(np.zeros(6))
    del e
    assert servobench.run(IDEAL, law=lambda obs: np.zeros(6))["metrics"]["reason"] == "timeout"


def sleeper(obs):
    time.sleep(1e6)


def spinner(obs):
    while True:
        pass


@pytest.mark.parametrize("law", [sleeper, spinner], ids=["sleeps", "spins"])
def test_an_in_process_law_that_never_returns_ends_as_timeout(law):
    """Before: a Python law that slept for ever hung run (in-process laws had no timeout)."""
    config = {**IDEAL, "controller": {"timeout_s": 0.5}}
    start = time.monotonic()
    record = servobench.run(config, law=law)
    assert time.monotonic() - start < 5
    assert record["metrics"]["reason"] == "timeout"
    assert "took longer than its timeout_s of 0.5 s in cycle 0" in record["metrics"]["reason_detail"]
    # the process goes on: the next episode runs, and no stray timeout is raised later
    assert servobench.run(IDEAL, law=lambda obs: np.zeros(6))["metrics"]["reason"] == "timeout"
    time.sleep(0.6)


def test_a_law_on_another_thread_that_spins_ends_as_timeout():
    result = {}
    thread = threading.Thread(target=lambda: result.update(
        record=servobench.run({**IDEAL, "controller": {"timeout_s": 0.5}}, law=spinner)))
    thread.start()
    thread.join(20)
    assert not thread.is_alive()
    assert result["record"]["metrics"]["reason"] == "timeout"


def test_a_slow_law_that_returns_is_a_timeout_too():
    def slow(obs):
        time.sleep(0.3)
        return np.zeros(6)

    record = servobench.run({**IDEAL, "controller": {"timeout_s": 0.1}}, law=slow)
    assert record["metrics"]["reason"] == "timeout" and "cycle 0" in record["metrics"]["reason_detail"]
    with pytest.raises(ValueError, match="timeout_s"):
        servobench.run({**IDEAL, "controller": {"timeout_s": 0}}, law=slow)


def test_nan_in_a_configuration_is_a_value_error_naming_its_path():
    """Before: RuntimeError with the JSON parser's raw text."""
    with pytest.raises(ValueError, match=r"^\$\.episode\.timeout_s: nan is not a finite number$"):
        servobench.run({"scenario": "free_camera", "episode": {"timeout_s": float("nan")}})
    with pytest.raises(ValueError, match=r"\$\.controllers\[0\]\.gains\[1\]: inf"):
        servobench.sweep({"format": 1, "controllers": [{"name": "blob2d", "gains": [0.1, float("inf")]}]},
                         out="/nonexistent/never")
    nested = 1
    for _ in range(150):
        nested = [nested]
    with pytest.raises(ValueError, match="nested deeper than 100"):
        servobench.run({"scenario": "free_camera", "x": nested})


def test_a_twist_of_shape_6_by_1_is_a_controller_error():
    """Before: reason error (an index error escaped the law)."""
    record = servobench.run(IDEAL, law=lambda obs: np.zeros((6, 1)))
    assert record["metrics"]["reason"] == "controller_error"
    assert "has shape (6, 1), not (6,)" in record["metrics"]["reason_detail"]


@pytest.mark.parametrize("kwargs", [{"episodes": -1}, {"episodes": 0}, {"shard_size": 0}, {"shard_size": -1},
                                    {"episodes": 1.5}, {"seed": -1}, {"depth": "yes"}])
def test_collect_refuses_what_the_command_line_refuses(tmp_path, kwargs):
    """Before: collect(episodes=-1) and shard_size 0 or -1 were accepted."""
    with pytest.raises(ValueError, match="collect: "):
        servobench.collect(tmp_path / "data", **kwargs)
    assert not (tmp_path / "data").exists()


def test_sweep_refuses_a_bad_job_count(tmp_path):
    for jobs in (-1, 1.5, "2", True):
        with pytest.raises(ValueError, match="jobs"):
            servobench.sweep(None, out=tmp_path / "s", jobs=jobs)


def test_a_bad_external_label_is_named_as_the_label():
    """Before: reported under $.controllers[0].command."""
    spec = {"format": 1, "scenario": "pliers", "episode": {"perception": "ideal"},
            "controllers": [{"name": "external", "gains": [0.2], "command": "/bin/true", "label": "bad label!"}]}
    with pytest.raises(ValueError, match=r"\$\.controllers\[0\]\.label: "):
        servobench.sweep(spec, out="/nonexistent/never", allow_commands=True)
    cli = subprocess.run([os.environ["SERVOBENCH_EXECUTABLE"], "sweep", "/dev/stdin", "--out", "/nonexistent/never",
                          "--allow-commands"], input=json.dumps(spec), capture_output=True, text=True)
    assert cli.returncode == 2 and "$.controllers[0].label: " in cli.stderr, cli.stderr


VECTOR_PARENT = """
import os, sys, numpy as np, servobench
if __name__ == "__main__":
    v = servobench.vector(2, "free_camera", episode={"perception": "ideal"}, images=False)
    v.reset(seed=1)
    v.step(np.zeros((2, 6)))
    print(" ".join(str(p.pid) for p in v._processes), flush=True)
    os.kill(os.getpid(), 9)
"""


def alive(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            return "\nState:\tZ" not in f.read()
    except FileNotFoundError:
        return False


def test_the_vectors_workers_die_with_their_parent(tmp_path):
    """Before: killing the vector's parent left its workers running for ever, and their shared
    memory in /dev/shm."""
    before = set(os.listdir("/dev/shm"))
    script = tmp_path / "parent.py"
    script.write_text(VECTOR_PARENT)
    run = subprocess.run(["/usr/bin/python3", str(script)], capture_output=True, text=True, timeout=120)
    assert run.returncode == -signal.SIGKILL, run.stderr
    workers = [int(p) for p in run.stdout.split()]
    assert len(workers) == 2
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and (any(alive(p) for p in workers) or set(os.listdir("/dev/shm")) - before):
        time.sleep(0.1)
    assert not any(alive(p) for p in workers), "a worker outlived its parent"
    assert not set(os.listdir("/dev/shm")) - before, f"left in /dev/shm: {set(os.listdir('/dev/shm')) - before}"
