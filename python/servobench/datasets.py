"""Datasets for learned servoing: an expert law run through the environment over sampled
starts, each control cycle one sample (current image, desired image, depth if asked, the
expert's twist, the camera's pose error), written into sharded .npz files with a manifest.

    manifest = servobench.collect("data", scenario="poster", episodes=8)
    python3 -m servobench collect --out data --scenario poster --episodes 8

Each shard `shard-00000.npz` holds, for its N samples: image (N, H, W, 3) uint8 RGB, the
first camera's; desired (N, H, W, 3); depth_m (N, H, W) float32 with depth=True; twist
(N, 6), the expert's (v, ω) of E in m/s and rad/s; pose_error (N, 6), the camera's pose
in the goal's frame (translation m, then θu rad: pose_errors); episode and cycle (N,).
manifest.json names the configuration, the seeds, the expert, the build and the shards.
"""
import json
import pathlib

import numpy as np

from . import env as env_module
from . import experts


def _rotation(thetau):
    theta = np.linalg.norm(thetau)
    if theta < 1e-15:
        return np.eye(3)
    k = np.asarray(thetau) / theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * K @ K


def _log(R):
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if angle < 1e-12:
        return np.zeros(3)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if np.pi - angle < 1e-6:   # near a half turn: the axis from R + I
        axis = np.sqrt(np.maximum((np.diag(R) + 1) / 2, 0))
        axis *= np.sign(w + (w == 0))
        return angle * axis / np.linalg.norm(axis)
    return angle * w / (2 * np.sin(angle))


def pose_errors(record):
    """Per cycle of a dots-type record (start and goal as the target's pose in E), the
    camera's pose against the goal's, X_E*E = X_WE*⁻¹ X_WE(k): its translation (m, in the
    goal's frame E*) and rotation (θu, rad), shape (cycles, 6). The goal X_WE* = X_WT
    X_ET*⁻¹, with X_WT = X_WE(0) X_ET(0) from the trace's first pose and the start drawn."""
    params = record["config"]["scenario_params"]
    start = record["start"]
    R_ET0, t_ET0 = _rotation(np.radians(start["thetau_deg"])), np.asarray(start["t_m"])
    goal = params["goal"]
    R_ETg, t_ETg = _rotation(np.radians(goal["thetau_deg"])), np.asarray(goal["t_m"])
    trace = record["trace"]
    R_WE0, p_WE0 = _rotation(trace[0]["r_WE"]), np.asarray(trace[0]["p_WE"])
    R_WT, p_WT = R_WE0 @ R_ET0, R_WE0 @ t_ET0 + p_WE0
    R_WEg = R_WT @ R_ETg.T
    p_WEg = p_WT - R_WEg @ t_ETg
    out = []
    for cycle in trace:
        R_WE, p_WE = _rotation(cycle["r_WE"]), np.asarray(cycle["p_WE"])
        out.append(np.concatenate([R_WEg.T @ (p_WE - p_WEg), _log(R_WEg.T @ R_WE)]))
    return np.asarray(out)


def collect(out, scenario="poster", expert=None, episodes=8, seed=1, depth=False, shard_size=256, episode=None,
            **scenario_params):
    """Runs `expert` (a callable (obs, info) -> twist; default experts.point_ibvs, which
    takes the true points) from `episodes` sampled starts (seeds seed, seed + 1, …) of the
    scenario, and writes the samples into `out`. Returns the manifest (a dict). What the
    command line refuses is refused here too (ValueError), before anything is written."""
    for name, value in (("episodes", episodes), ("shard_size", shard_size)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ValueError(f"collect: {name} is {value!r}, at least 1")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"collect: seed is {seed!r}, an integer from 0")
    if not isinstance(depth, bool):
        raise ValueError(f"collect: depth is {depth!r}, not True or False")
    if expert is not None and not callable(expert):
        raise ValueError(f"collect: expert is {expert!r}, not a callable (obs, info) -> twist")
    out = pathlib.Path(out)
    expert = expert or experts.point_ibvs
    start = dict(scenario_params.pop("start", {}))
    start.setdefault("sampled", True)
    env = env_module.make(scenario, episode=episode, depth="dense", start=start, **scenario_params)
    out.mkdir(parents=True, exist_ok=True)
    buffer = {"image": [], "desired": [], "depth_m": [], "twist": [], "pose_error": [], "episode": [], "cycle": []}
    shards, seeds, build, total = [], [], None, 0

    def flush():
        nonlocal buffer
        if not buffer["twist"]:
            return
        name = f"shard-{len(shards):05d}.npz"
        arrays = {k: np.asarray(v) for k, v in buffer.items() if v}
        np.savez_compressed(out / name, **arrays)
        shards.append({"file": name, "samples": len(buffer["twist"])})
        buffer = {k: [] for k in buffer}

    try:
        for e in range(episodes):
            obs, info = env.reset(seed=seed + e)
            seeds.append(seed + e)
            samples = []
            done = False
            while not done:
                twist = np.asarray(expert(obs, info), dtype=np.float64)
                samples.append((np.array(obs["images"][0]), np.array(obs["depth_m"][0]) if depth else None, twist))
                obs, reward, terminated, truncated, step_info = env.step(twist)
                info.update(step_info)
                done = terminated or truncated
            record = env.record()
            build = record["metadata"].get("build", build)
            errors = pose_errors(record)
            desired = np.array(info["desired_images"][0])
            for k, (image, depth_map, twist) in enumerate(samples):
                buffer["image"].append(image)
                buffer["desired"].append(desired)
                if depth:
                    buffer["depth_m"].append(depth_map)
                buffer["twist"].append(twist)
                buffer["pose_error"].append(errors[k])
                buffer["episode"].append(e)
                buffer["cycle"].append(k)
                total += 1
                if len(buffer["twist"]) >= shard_size:
                    flush()
        flush()
    finally:
        env.close()
    manifest = {"format": 1, "scenario": scenario, "config": env._config, "seeds": seeds,
                "expert": f"{getattr(expert, '__module__', '?')}.{getattr(expert, '__qualname__', '?')}",
                "build": build, "samples": total, "shards": shards,
                "fields": {"image": "uint8 (H, W, 3) RGB, the first camera's", "desired": "uint8 (H, W, 3) RGB",
                           "depth_m": "float32 (H, W), metres (with depth)", "twist": "float64 (6,), m/s and rad/s",
                           "pose_error": "float64 (6,): X_E*E, translation (m) and θu (rad)", "episode": "int", "cycle": "int"}}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return manifest


def load_dataset(folder):
    """A collected dataset's manifest and its samples, every shard's arrays concatenated."""
    folder = pathlib.Path(folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    arrays = {}
    for shard in manifest["shards"]:
        with np.load(folder / shard["file"]) as data:
            for key in data.files:
                arrays.setdefault(key, []).append(data[key])
    return manifest, {k: np.concatenate(v) for k, v in arrays.items()}
