#!/usr/bin/python3
"""The canonical tasks' table and figures (scripts/reproduce_canonical.sh).

  canonical_figures.py SWEEP_DIR RUNS_DIR OUT_DIR

SWEEP_DIR: the sweep of results/specs/canonical.json (its episodes/ records);
RUNS_DIR: `servobench run` records with traces, named LAW__TASK_AMOUNT.json;
OUT_DIR: writes table.md, retreat_vs_rotation.png and one image-trajectory figure per task
run. Needs Debian's python3-matplotlib and python3-numpy.
"""
import glob
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

TASK_UNITS = {"optical_axis_rotation": "°", "optical_axis_translation": " m", "perpendicular_rotation": "°",
              "general": "×"}


def law_name(config):
    c = config["controller"]
    name = c["name"]
    if name == "point_ibvs":
        name += f" (L at {c['interaction']})"
    return name


def condition(config):
    p, e = config["scenario_params"], config["episode"]["perturbation"]
    noisy = p["calibration"] != "exact" or e["pixel_noise_px"] > 0
    return "non-ideal" if noisy else "ideal"


def load_sweep(sweep):
    rows = {}
    for path in glob.glob(os.path.join(sweep, "episodes", "*.json")):
        r = json.load(open(path))
        c = r["config"]
        task = c["scenario_params"]["canonical"]
        key = (task["task"], task["amount"], law_name(c), condition(c))
        rows.setdefault(key, []).append(r["metrics"])
    return rows


def median(values):
    values = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return float(np.median(values)) if values else float("nan")


def cell(metrics, name, fmt, scale=1):
    ok = [m for m in metrics if m["converged"]]
    value = median([m.get(name) for m in (ok or metrics)]) * scale
    return fmt.format(value) if not math.isnan(value) else "–"


def reasons(metrics):
    counts = {}
    for m in metrics:
        if not m["converged"]:
            counts[m["reason"]] = counts.get(m["reason"], 0) + 1
    return ", ".join(f"{n} {r}" for r, n in sorted(counts.items())) or "–"


def write_table(rows, out):
    tasks = sorted({(k[0], k[1]) for k in rows}, key=lambda t: (list(TASK_UNITS).index(t[0]), t[1]))
    laws = sorted({k[2] for k in rows})
    lines = ["# The canonical tasks (Gans, Corke & Hutchinson 2003), every law", "",
             "Made by `bash scripts/reproduce_canonical.sh` from `results/specs/canonical.json`: the free camera",
             "(mono, 320×240 rendered images, 45° vertical field of view) over four coloured dots in a 0.1 m square",
             "0.5 m ahead at the goal; gains 0.1 per cycle at 30 Hz; converged when every dot is within 1 px of its",
             "goal for 5 cycles; 20 s (600 cycles) at most. *Ideal*: exact calibration, no pixel noise (one",
             "episode). *Non-ideal*: coarse calibration and/or 0.25 px Gaussian pixel noise (9 episodes: 3 seeds",
             "each of coarse, noise, both). Cycles, retreat, excursion and straightness: medians over the",
             "converged episodes (over all where none converged). Retreat: how far the target's depth in the",
             "camera frame grew beyond both its start and goal depths. Excursion: the largest distance of a dot",
             "from the image centre (160 px is the image's half width; the dots start 41 px out). Path: the camera",
             "centre's path length. Straightness: its chord over its length (1 = straight; – where start and goal",
             "positions coincide, as in the rotations about the optical axis).", ""]
    for task, amount in tasks:
        lines += [f"## {task} {amount:g}{TASK_UNITS[task]}", "",
                  "| law | ideal: result | cycles | retreat m | excursion px | path mm | straightness | "
                  "non-ideal: converged | cycles | retreat m | excursion px | failures |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for law in laws:
            ideal = rows.get((task, amount, law, "ideal"), [])
            noisy = rows.get((task, amount, law, "non-ideal"), [])
            if not ideal and not noisy:
                continue
            result = ideal[0]["reason"] if ideal else "–"
            lines.append(
                f"| {law} | {result} | {cell(ideal, 'iterations', '{:.0f}')} | "
                f"{cell(ideal, 'max_camera_retreat_m', '{:.3f}')} | {cell(ideal, 'max_feature_excursion_px', '{:.0f}')} | "
                f"{cell(ideal, 'path_length_m', '{:.0f}', 1e3)} | {cell(ideal, 'camera_path_straightness', '{:.3f}')} | "
                f"{sum(m['converged'] for m in noisy)}/{len(noisy)} | {cell(noisy, 'iterations', '{:.0f}')} | "
                f"{cell(noisy, 'max_camera_retreat_m', '{:.3f}')} | {cell(noisy, 'max_feature_excursion_px', '{:.0f}')} | "
                f"{reasons(noisy)} |")
        lines.append("")
    open(os.path.join(out, "table.md"), "w").write("\n".join(lines))


def retreat_figure(rows, out):
    fig, ax = plt.subplots(figsize=(6, 4))
    for law in sorted({k[2] for k in rows}):
        points = sorted((k[1], ms[0]) for k, ms in rows.items()
                        if k[0] == "optical_axis_rotation" and k[2] == law and k[3] == "ideal")
        if not points:
            continue
        x = [a for a, _ in points]
        y = [m.get("max_camera_retreat_m", float("nan")) for _, m in points]
        failed = [(a, m.get("max_camera_retreat_m", float("nan"))) for a, m in points if not m["converged"]]
        line, = ax.plot(x, y, "o-", label=law)
        if failed:
            ax.plot(*zip(*failed), "x", color=line.get_color(), markersize=10)
    ax.set_yscale("symlog", linthresh=0.01)
    ax.set_xlabel("rotation about the optical axis at the start (°)")
    ax.set_ylabel("largest camera retreat (m)")
    ax.set_title("Retreat along the optical axis (ideal conditions; × = did not converge)", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "retreat_vs_rotation.png"), dpi=120)
    plt.close(fig)


def trajectory_figures(runs, out):
    by_task = {}
    for path in sorted(glob.glob(os.path.join(runs, "*.json"))):
        law, task = os.path.basename(path)[:-5].split("__")
        by_task.setdefault(task, []).append((law, json.load(open(path))))
    for task, records in by_task.items():
        fig, axes = plt.subplots(2, len(records), figsize=(3.2 * len(records), 6), squeeze=False)
        for col, (law, r) in enumerate(records):
            trace = r["trace"]
            goal = np.array(r["desired"]["image_features"])
            f = np.array([c["image_features"] for c in trace]).reshape(-1, len(goal))
            ax = axes[0][col]
            for i in range(f.shape[1] // 2):
                ax.plot(f[:, 2 * i], f[:, 2 * i + 1], "-", linewidth=1)
                ax.plot(f[0, 2 * i], f[0, 2 * i + 1], "o", markersize=4, color="k")
                ax.plot(goal[2 * i], goal[2 * i + 1], "+", markersize=8, color="r")
            ax.set_xlim(0, 319)
            ax.set_ylim(239, 0)
            ax.set_aspect("equal")
            ax.set_title(f"{law}\n{r['metrics']['reason']}, {len(trace)} cycles", fontsize=8)
            # the target's depth in the camera frame over the cycles
            p_WT = None
            depth = []
            for c in trace:
                R = rotation(np.array(c["r_WE"]))
                if p_WT is None:
                    p_WT = np.array(c["p_WE"]) + R @ np.array(r["start"]["t_m"])
                depth.append((R.T @ (p_WT - np.array(c["p_WE"])))[2])
            axes[1][col].plot(depth)
            axes[1][col].set_xlabel("cycle")
            axes[1][col].set_ylabel("target depth (m)")
            axes[1][col].grid(True, alpha=0.3)
        fig.suptitle(f"{task}: image trajectories (o start, + goal) and the target's depth", fontsize=10)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"trajectories_{task}.png"), dpi=110)
        plt.close(fig)


def rotation(r):
    angle = np.linalg.norm(r)
    if angle < 1e-15:
        return np.eye(3)
    k = r / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    sweep, runs, out = sys.argv[1:]
    os.makedirs(out, exist_ok=True)
    rows = load_sweep(sweep)
    if not rows:
        sys.exit(f"canonical_figures.py: no episode records under {sweep}/episodes")
    write_table(rows, out)
    retreat_figure(rows, out)
    trajectory_figures(runs, out)


if __name__ == "__main__":
    main()
