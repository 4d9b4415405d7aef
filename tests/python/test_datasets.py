"""servobench.collect (python/servobench/datasets.py) and the learned-law example: the
shards hold what the manifest says; the pose errors rebuilt from a record's trace agree
with the loop's own final pose error (computed in C++ from the world, not the trace); the
command line refuses bad input with exit 2; the example's learned law closes the loop."""
import json
import pathlib
import subprocess
import sys

import numpy as np

import servobench
from servobench.experts import point_ibvs

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_collect_writes_the_shards_its_manifest_names(tmp_path):
    manifest = servobench.collect(tmp_path / "data", scenario="poster", episodes=2, seed=4, depth=True, shard_size=40,
                                  episode={"timeout_s": 2})
    assert manifest["seeds"] == [4, 5] and manifest["expert"] == "servobench.experts.point_ibvs"
    assert json.loads((tmp_path / "data" / "manifest.json").read_text()) == manifest
    assert sum(s["samples"] for s in manifest["shards"]) == manifest["samples"] > 40
    assert all(s["samples"] <= 40 for s in manifest["shards"]) and len(manifest["shards"]) >= 2
    _, data = servobench.load_dataset(tmp_path / "data")
    n = manifest["samples"]
    assert data["image"].shape == (n, 240, 320, 3) and data["image"].dtype == np.uint8
    assert data["desired"].shape == (n, 240, 320, 3) and data["depth_m"].shape == (n, 240, 320)
    assert data["twist"].shape == (n, 6) and data["pose_error"].shape == (n, 6)
    assert set(data["episode"]) == {0, 1} and data["cycle"][0] == 0
    # every depth is the poster's distance or the floor's, never empty
    assert 0.3 < data["depth_m"].min() and data["depth_m"].max() < 2


def test_pose_errors_from_the_trace_agree_with_the_loops_final_pose_error():
    env = servobench.make("poster", depth="dense", episode={"timeout_s": 4, "converged_cycles": 30})
    obs, info = env.reset(seed=1)
    done = False
    while not done:
        obs, reward, terminated, truncated, step_info = env.step(point_ibvs(obs, info))
        info.update(step_info)
        done = terminated or truncated
    record = env.record()
    env.close()
    errors = servobench.datasets.pose_errors(record)
    assert len(errors) == len(record["trace"])
    metrics = record["metrics"]
    assert metrics["reason"] == "converged"
    # the last cycle's pose, one control period before the end: converged, it hardly moves
    assert abs(np.linalg.norm(errors[-1, :3]) * 1000 - metrics["final_position_error_mm"]) < 0.05
    assert abs(np.degrees(np.linalg.norm(errors[-1, 3:])) - metrics["final_rotation_error_deg"]) < 0.01
    # and the first is the start's distance from the goal
    assert np.linalg.norm(errors[0, :3]) > 0.1


def test_the_collect_command_refuses_bad_input_with_exit_2(tmp_path):
    run = subprocess.run([sys.executable, "-m", "servobench", "collect", "--out", str(tmp_path / "d"), "--episodes", "0"],
                         capture_output=True, text=True)
    assert run.returncode == 2 and "--episodes" in run.stderr
    run = subprocess.run([sys.executable, "-m", "servobench", "collect", "--out", str(tmp_path / "d"),
                          "--scenario", "nowhere"], capture_output=True, text=True)
    assert run.returncode == 2 and "unknown scenario 'nowhere'" in run.stderr, run.stderr
    assert not (tmp_path / "d" / "manifest.json").exists()


def test_the_learned_example_closes_the_loop(tmp_path):
    sys.path.insert(0, str(ROOT / "examples" / "python_learned"))
    import train_and_servo

    # measured (12 episodes, the camera's pose error): 18.4 -> 1.7 mm and 13.7 -> 2.8 mm
    # from the first two unseen starts (38.2 -> 7.2 and 13.8 -> 4.6 from the next two), the
    # rotation to 0.2–0.9°: a linear model, closer than its starts, not to the strict goal
    for before, after in train_and_servo.main([str(tmp_path), "--episodes", "12", "--tests", "2"]):
        assert after[0] < 0.5 * before[0], (before, after)
        assert after[0] < 50 and after[1] < 10, (before, after)   # loose pose success
