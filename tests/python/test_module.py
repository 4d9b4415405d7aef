"""`import servobench` (python/): the registries from the descriptions the CLI uses, a run's
record equal to the CLI's, an in-process Python law equal to the built-in one it
re-implements, its failures as reasons, sweeps into a DataFrame, bad input as ValueError.

Run by ctest (tests/CMakeLists.txt): pytest with SERVOBENCH_EXECUTABLE the CLI and
PYTHONPATH the build's package.
"""
import json
import os
import subprocess

import numpy as np
import pytest

import servobench
from servobench.experts import point_ibvs

SERVOBENCH = os.environ["SERVOBENCH_EXECUTABLE"]

# what differs run to run, or names the process: left out of the comparison
VOLATILE = ("timings", "metadata")


def stable(record):
    r = {k: v for k, v in record.items() if k not in VOLATILE}
    for cycle in r.get("trace", []):
        cycle.pop("ms", None)
    return r


def test_laws_and_scenarios_are_the_descriptions_describe_prints():
    laws = {law["name"]: law for law in servobench.laws()}
    assert {"point_ibvs", "moments_ibvs", "photometric", "projection_jacobian", "python"} <= set(laws)
    described = subprocess.run([SERVOBENCH, "describe", "point_ibvs"], capture_output=True, text=True, check=True).stdout
    paths = [line.split()[0] for line in described.splitlines()[2:] if line.strip()]
    assert [p["path"] for p in laws["point_ibvs"]["parameters"]] == paths
    depth = next(p for p in laws["point_ibvs"]["parameters"] if p["path"] == "depth")
    assert depth["default"] == "goal" and depth["range"] == "goal | stereo | truth"
    scenarios = {s["name"]: s for s in servobench.scenarios()}
    assert scenarios["peg_in_hole"]["command"] == "tcp_increment"
    assert scenarios["free_camera"]["default_controller"] == "point_ibvs"
    perturbations = {p["name"]: p for p in servobench.image_perturbations()}
    jpeg = perturbations["jpeg"]["parameters"]
    assert perturbations["jpeg"]["stage"] == "encoding"
    assert [p["path"] for p in jpeg] == ["episode.perturbation.image.jpeg_quality"] and jpeg[0]["range"] == "0 or [1, 100]"


def test_a_runs_record_is_the_clis(tmp_path):
    out = tmp_path / "cli.json"
    subprocess.run([SERVOBENCH, "run", "--scenario", "free_camera", "--controller", "point_ibvs",
                    "--perception", "ideal", "--out", str(out)], check=True, capture_output=True)
    cli = json.loads(out.read_text())
    record = servobench.run(cli["config"])
    assert stable(record) == stable(cli)
    assert record["metrics"]["reason"] == "converged"


def test_a_python_law_in_process_equals_the_built_in_law_it_re_implements():
    # rendered: the true points come with dense depth, which only rendering gives
    config = {"scenario": "free_camera", "episode": {"timeout_s": 10}}
    builtin = servobench.run({**config, "controller": {"name": "point_ibvs", "depth": "truth"}})
    mine = servobench.run(config, law=point_ibvs)
    assert mine["config"]["controller"]["callable"] == "servobench.experts.point_ibvs"
    assert mine["metrics"]["reason"] == builtin["metrics"]["reason"] == "converged"
    assert len(mine["trace"]) == len(builtin["trace"]) > 10
    for a, b in zip(mine["trace"], builtin["trace"]):
        assert np.max(np.abs(np.subtract(a["twist_E"], b["twist_E"]))) < 1e-9


def test_a_law_that_fails_ends_its_episode_with_a_reason():
    config = {"scenario": "free_camera", "episode": {"perception": "ideal", "timeout_s": 1}}

    def raises(obs):
        raise ZeroDivisionError("no twist today")

    record = servobench.run(config, law=raises)
    assert record["metrics"]["reason"] == "controller_error"
    assert "ZeroDivisionError: no twist today" in record["metrics"]["reason_detail"]
    assert "\n" not in record["metrics"]["reason_detail"]
    for answer, why in [(np.zeros(5), "twist has 5 numbers, not 6"), (np.full(6, np.nan), "not finite")]:
        record = servobench.run(config, law=lambda obs, a=answer: a)
        assert record["metrics"]["reason"] == "controller_error"
        assert why in record["metrics"]["reason_detail"]
    # and the next episode runs as if nothing happened
    assert servobench.run(config, law=lambda obs: np.zeros(6))["metrics"]["reason"] == "timeout"


def test_images_reach_a_python_law_as_numpy_arrays():
    seen = []

    def looks(obs):
        seen.append((obs["images"][0].shape, obs["images"][0].dtype, obs["images"][0].flags.writeable,
                     obs["desired_images"][0].shape, obs["depth_prior_m"]))
        return np.zeros(6)

    looks.images, looks.depth = True, "scalar"
    record = servobench.run({"scenario": "poster", "episode": {"timeout_s": 0.2}}, law=looks)
    assert record["config"]["controller"]["images"] is True
    assert seen and seen[0] == ((240, 320, 3), np.uint8, False, (240, 320, 3), 0.5)


def test_a_sweep_from_python_loads_into_a_data_frame(tmp_path):
    spec = {"format": 1, "scenario": "free_camera", "controllers": [
        {"name": "point_ibvs", "gains": [0.1, 0.3]},
        {"name": "python", "callable": "zero", "gains": [0.1]}],
        "episode": {"perception": "ideal", "timeout_s": 2}}
    records = servobench.sweep(spec, out=tmp_path / "sweep", jobs=2, laws={"zero": lambda obs: np.zeros(6)})
    assert len(records) == 3
    frame = records.frame()
    assert len(frame) == 3
    reasons = dict(zip(frame["config.controller.name"] + frame["config.controller.gains"].astype(str),
                       frame["metrics.reason"]))
    assert sorted(reasons.values()) == ["converged", "converged", "timeout"]
    summary = records.summary
    assert len(summary["episodes"]) == 3 and len(summary["groups"]) == 3
    assert sorted(e["id"] for e in summary["episodes"]) == sorted(frame["id"])


def test_bad_input_raises_a_value_error_naming_it():
    with pytest.raises(ValueError, match="unknown scenario 'nowhere'"):
        servobench.run({"scenario": "nowhere"})
    with pytest.raises(ValueError, match="gains"):
        servobench.run({"scenario": "free_camera", "controller": {"name": "point_ibvs", "gains": [5]}})
    with pytest.raises(ValueError, match="in-process law is 'python'"):
        servobench.run({"scenario": "free_camera", "controller": {"name": "pbvs"}}, law=lambda obs: np.zeros(6))
