#!/usr/bin/python3
"""Writes suites/servobench-v1.json: the suite's tasks, conditions and pinned starts.

The starts were sampled once, here, from fixed seeds, and are committed: the suite file is
what every lab runs, and `servobench suite describe servobench-v1` checks the starts' hash
(a hand-edited start is refused). Run again only to make a new version (servobench-v2),
never to change v1.

Each task's starts are stratified by their initial rotation into thirds of the task's own
range (third 1 the smallest), the same count in each; the quick form takes the first start
of each third. A start's rotation is the angle of the target's turn from the goal's (deg).
"""
import json
import os

import numpy as np

STARTS_PER_THIRD = 8


def stable_hash(value):
    """servobench's StableHash (64-bit FNV-1a, 16 hex digits) of the value's compact JSON with
    sorted keys: the text nlohmann::json's dump() writes, so that the C++ side checks it."""
    h = 1469598103934665603
    for byte in json.dumps(value, sort_keys=True, separators=(",", ":")).encode():
        h = ((h ^ byte) * 1099511628211) % (1 << 64)
    return f"{h:016x}"


def thirds(low, high):
    step = (high - low) / 3
    return [(low + k * step, low + (k + 1) * step) for k in range(3)]


def pose_starts(rng, goal_z, max_rotation_deg, lateral_m, depth_m):
    """Free-camera and arm starts: the target's origin in E (t_m) and its rotation (θu, deg)
    about an axis near the optical axis, the angle uniform within each third."""
    out = []
    for third, (lo, hi) in enumerate(thirds(0.0, max_rotation_deg), start=1):
        for _ in range(STARTS_PER_THIRD):
            angle = rng.uniform(lo, hi)
            axis = np.array([rng.normal(0, 0.3), rng.normal(0, 0.3), 1.0])
            axis /= np.linalg.norm(axis)
            t = [rng.uniform(-lateral_m, lateral_m), rng.uniform(-lateral_m, lateral_m),
                 goal_z + rng.uniform(depth_m[0], depth_m[1])]
            out.append({"third": third, "rotation_deg": round(angle, 3),
                        "start": {"t_m": [round(x, 4) for x in t], "thetau_deg": [round(angle * a, 4) for a in axis]}})
    return out


def canonical_starts(rng, task, low, high, rotation_of):
    """A canonical task's amounts, uniform within each third of its range."""
    out = []
    for third, (lo, hi) in enumerate(thirds(low, high), start=1):
        for _ in range(STARTS_PER_THIRD):
            amount = round(rng.uniform(lo, hi), 4)
            out.append({"third": third, "rotation_deg": round(rotation_of(amount), 3),
                        "canonical": {"task": task, "amount": amount}})
    return out


def pliers_starts(rng):
    out = []
    for third, (lo, hi) in enumerate(thirds(0.0, 60.0), start=1):
        for _ in range(STARTS_PER_THIRD):
            angle = rng.uniform(lo, hi)
            out.append({"third": third, "rotation_deg": round(angle, 3),
                        "start": {"rotation_deg": round(angle, 3),
                                  "axis_T": [round(rng.normal(0, 0.25), 4), round(rng.normal(0, 0.25), 4), 1.0],
                                  "offset_E": [round(rng.uniform(-0.03, 0.03), 4) for _ in range(3)]}})
    return out


def main():
    rng = np.random.default_rng(20261218)
    general_rotation = 52.0   # the free camera's default start turns the target by 52° (scale 1)
    tasks = [
        {"name": "fc_rotation", "scenario": "free_camera", "doc": "a turn about the optical axis (canonical)",
         "starts": canonical_starts(rng, "optical_axis_rotation", 10, 170, lambda a: a)},
        {"name": "fc_translation", "scenario": "free_camera", "doc": "a move along the optical axis (canonical)",
         "starts": canonical_starts(rng, "optical_axis_translation", -0.2, 0.5, lambda a: 0.0)},
        {"name": "fc_perpendicular", "scenario": "free_camera",
         "doc": "a turn about an axis perpendicular to the optical axis (canonical)",
         "starts": canonical_starts(rng, "perpendicular_rotation", 5, 60, lambda a: a)},
        {"name": "fc_general", "scenario": "free_camera", "doc": "the default start scaled (canonical)",
         "starts": canonical_starts(rng, "general", 0.2, 2.0, lambda a: a * general_rotation)},
        {"name": "dots_arm", "scenario": "dots", "doc": "the eye-in-hand arm onto four dots",
         "starts": pose_starts(rng, 0.4, 60.0, 0.05, (0.05, 0.2))},
        {"name": "poster", "scenario": "poster", "doc": "the textured poster under the free camera",
         "starts": pose_starts(rng, 0.5, 60.0, 0.06, (0.05, 0.25))},
        {"name": "clutter", "scenario": "clutter", "doc": "the poster among textured objects and a distractor",
         "starts": pose_starts(rng, 0.5, 60.0, 0.06, (0.05, 0.25))},
        {"name": "pliers", "scenario": "pliers", "doc": "Cervera et al.'s pliers (oriented-blob laws)",
         "starts": pliers_starts(rng)},
        {"name": "peg_in_hole", "scenario": "peg_in_hole", "doc": "Pauli et al.'s peg-in-hole (TCP-increment laws)",
         # its phases take 8-10 s unperturbed, more with latency; each phase's goal test as Pauli's
         "episode": {"timeout_s": 60, "converged_cycles": 5},
         "starts": [{"third": 1, "rotation_deg": 0.0, "params": {"peg": peg}} for peg in ("cylinder", "cuboid")]},
    ]
    for t in tasks:
        t["starts_hash"] = stable_hash(t["starts"])
    suite = {
        "suite": "servobench-v1",
        "doc": "servobench's standard suite, version 1: nine tasks x three conditions x pinned starts in rotation "
               "thirds. A law runs on the tasks whose scenario takes it; the others are not applicable.",
        # the goal test holds for 50 cycles (1.7 s): what the strict pose criterion looks at.
        # Each scenario renders at its own image size (the head's cameras see the peg at theirs)
        "episode": {"timeout_s": 15, "converged_cycles": 50},
        "seeds": [1],
        "quick": {"starts_per_third": 1},
        "conditions": {
            "none": {"doc": "exact calibration, no perturbation"},
            "mild": {"doc": "small calibration error, 0.25 px point noise, one cycle of latency, sensor noise; "
                            "the goal test at 1.5 px (under 0.25 px noise a 0.5 px test holding 50 cycles fails by "
                            "chance alone)",
                     "episode": {"converged_px": 1.5},
                     "calibration": {"name": "mild", "preset": "exact", "focal_rel": 0.01, "principal_px": 1,
                                     "rotation_deg": 0.2, "translation_mm": 1},
                     "perturbation": {"pixel_noise_px": 0.25, "latency_cycles": 1, "image": {"read_noise_dn": 2}}},
            "hard": {"doc": "the coarse calibration, 1 px point noise, two cycles of latency, defocus and sensor noise; "
                            "the goal test at 4 px (under 1 px noise a 0.5 px test holds by chance only)",
                     "calibration": "coarse",
                     "episode": {"converged_px": 4.0},
                     "perturbation": {"pixel_noise_px": 1.0, "latency_cycles": 2,
                                      "image": {"defocus_sigma_px": 1.0, "read_noise_dn": 5}}},
        },
        "tasks": tasks,
    }
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "servobench-v1.json")
    with open(path, "w") as f:
        json.dump(suite, f, indent=1)
        f.write("\n")
    print(path)


if __name__ == "__main__":
    main()
