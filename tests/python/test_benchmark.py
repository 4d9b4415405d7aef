"""`servobench bench --python` runs the module's benchmark (python/servobench/benchmark.py)
and writes its numbers; bad flags exit 2 with one line. It checks that the measurements
are made and are sane, not how fast they are (speed lives in results/perf/)."""
import json
import subprocess

from test_module import SERVOBENCH


def test_bench_python_measures_every_part(tmp_path):
    out = tmp_path / "python.json"
    run = subprocess.run([SERVOBENCH, "bench", "--python", "--cycles", "20", "--rounds", "1", "--out", str(out)],
                         capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stderr
    numbers = json.loads(out.read_text())
    for perception in ("ideal", "rendered"):
        part = numbers[perception]
        assert part["cycles"] > 0 and part["loop_ms_per_cycle"] > part["loop_law_ms"] > 0 and part["env_step_ms"] > 0
        without_law = part["loop_ms_per_cycle"] - part["loop_law_ms"]
        assert abs(part["overhead"] - (part["env_step_ms"] / part["loop_ms_per_cycle"] - 1)) < 1e-12
        assert abs(part["overhead_without_law"] - (part["env_step_ms"] / without_law - 1)) < 1e-12
    assert numbers["in_process_ms"] > 0 and numbers["subprocess_ms"] > 0
    vector = numbers["vector"]
    assert vector["one_steps_per_s"] > 0 and vector["two_steps_per_s"] > 0
    assert abs(vector["speedup"] - vector["two_steps_per_s"] / vector["one_steps_per_s"]) < 1e-12
    assert len(vector["rounds"]) == 1 and len(vector["core_seconds"]) == numbers["machine"]["cpus"]
    if numbers["machine"]["cpus"] >= 2:   # the ceiling: two independent environments
        assert vector["independent_steps_per_s"] > vector["one_steps_per_s"] * 0.5
    assert numbers["machine"]["cpus"] >= 1


def test_bench_python_refuses_bad_flags():
    run = subprocess.run([SERVOBENCH, "bench", "--python", "--cycles", "0"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    assert "--cycles and --rounds must be at least 1" in run.stderr
