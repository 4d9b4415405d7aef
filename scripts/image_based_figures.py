#!/usr/bin/python3
"""The image-based laws on the textured poster, with point IBVS on the dots as the
reference (scripts/reproduce_image_based.sh runs the sweeps): success by the initial
rotation's thirds with 95% Wilson intervals, ideal and under image perturbation, and the
canonical tasks per law.

    image_based_figures.py OUT DECLARATIONS SWEEP_DIR...

DECLARATIONS is `servobench describe --json`'s output (the image perturbations' defaults).

Success is the image-based papers' loose pose success (the final pose within 10% of the
target's distance and 10 degrees: pose_success_loose) reached by a converged episode. The
initial rotation is the angle between the camera's start and goal orientations. Writes
OUT/success_by_rotation.png, OUT/table.md and OUT/canonical.md.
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


def rotation(thetau_deg):
    v = np.radians(np.asarray(thetau_deg, dtype=float))
    angle = np.linalg.norm(v)
    if angle == 0:
        return np.eye(3)
    k = v / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def angle_between_deg(thetau_a, thetau_b):
    R = rotation(thetau_a).T @ rotation(thetau_b)
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2))))


def wilson(k, n, z=1.959963984540054):
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (centre - half, centre + half)


def law_label(record):
    c = record["config"]["controller"]
    name = c["name"]
    if name == "feature_ibvs":
        name += " " + c["detector"]
    if name == "moments_ibvs":
        # on the irregular dots, 0.25 m across (results/specs/image_based_moments_*.json)
        name += " " + c["moments"]
    scenario = record["config"]["scenario"]
    return name + (" (dots)" if scenario != "poster" else "")


IMAGE_PREFIX = "episode.perturbation.image."


def image_defaults(declarations):
    """episode.perturbation.image at its defaults: every registered perturbation's fields,
    as the declarations give them."""
    return {p["path"][len(IMAGE_PREFIX):]: p["default"]
            for entry in declarations["image_perturbations"] for p in entry["parameters"]}


def condition(record, defaults):
    image = record["config"]["episode"]["perturbation"]["image"]
    return "perturbed" if any(image.get(k, v) != v for k, v in defaults.items()) else "ideal"


def main():
    out, declarations_path, sweeps = sys.argv[1], sys.argv[2], sys.argv[3:]
    with open(declarations_path) as f:
        defaults = image_defaults(json.load(f))
    os.makedirs(out, exist_ok=True)
    sampled, canonical = [], []
    for sweep in sweeps:
        for path in sorted(glob.glob(os.path.join(sweep, "episodes", "*.json"))):
            with open(path) as f:
                r = json.load(f)
            p = r["config"]["scenario_params"]
            m = r["metrics"]
            row = {
                "law": law_label(r),
                "condition": condition(r, defaults),
                "rotation_deg": angle_between_deg(p["goal"]["thetau_deg"], r["start"]["thetau_deg"]),
                "success": bool(m["converged"]) and m.get("pose_success_loose") == 1,
                "reason": m["reason"],
                "mm": m.get("final_position_error_mm"),
                "deg": m.get("final_rotation_error_deg"),
                "task": p["canonical"]["task"] + "(" + format(p["canonical"]["amount"], "g") + ")",
            }
            (sampled if p["canonical"]["task"] == "none" else canonical).append(row)
    spread = 45.0
    thirds = [(0, spread / 3), (spread / 3, 2 * spread / 3), (2 * spread / 3, spread + 1e-9)]
    laws = sorted({r["law"] for r in sampled + canonical}, key=lambda s: (s.endswith("(dots)"), s))

    # success by third, per law and condition
    lines = ["# Image-based laws on the poster: success by initial rotation", "",
             "Loose pose success (final pose within 10% of the target distance and 10°) of converged",
             "episodes from sampled starts (offset ±5 cm per axis, a turn of up to 45° about a random",
             "axis), by the initial rotation's thirds; 95% Wilson intervals; point_ibvs on the dots",
             "(free_camera) as the reference. Perturbed: read noise 2 DN and defocus σ 1 px.", "",
             "| law | condition | " + " | ".join(f"{a:.0f}–{b:.0f}°" for a, b in thirds) + " |",
             "| --- | --- |" + " --- |" * len(thirds)]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
    width = 0.8 / max(1, len(laws))
    for ax, cond in zip(axes, ["ideal", "perturbed"]):
        for i, law in enumerate(laws):
            rates, lo, hi, cells = [], [], [], []
            for a, b in thirds:
                rows = [r for r in sampled if r["law"] == law and r["condition"] == cond and a <= r["rotation_deg"] < b]
                k, n = sum(r["success"] for r in rows), len(rows)
                rate = k / n if n else 0.0   # no episode there: no bar (the table says —)
                l, h = wilson(k, n)
                rates.append(rate)
                lo.append(max(0.0, rate - l) if n else 0)   # rounding can put l a hair above rate
                hi.append(max(0.0, h - rate) if n else 0)
                cells.append(f"{k}/{n} [{l:.2f}, {h:.2f}]" if n else "—")
            lines.append(f"| {law} | {cond} | " + " | ".join(cells) + " |")
            x = np.arange(len(thirds)) + (i - (len(laws) - 1) / 2) * width
            ax.bar(x, rates, width, yerr=[lo, hi], capsize=3, color=f"C{i}", label=law)
        ax.set_xticks(np.arange(len(thirds)))
        ax.set_xticklabels([f"{a:.0f}–{b:.0f}°" for a, b in thirds])
        ax.set_xlabel("initial rotation")
        ax.set_title(cond)
        ax.set_ylim(0, 1.05)
    axes[0].set_ylabel("loose pose success (95% Wilson)")
    # below the panels, not over the bars
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(laws), fontsize=9)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(os.path.join(out, "success_by_rotation.png"), dpi=110)
    with open(os.path.join(out, "table.md"), "w") as f:
        f.write("\n".join(lines) + "\n")

    # the canonical tasks
    tasks = sorted({r["task"] for r in canonical})
    lines = ["# Image-based laws on the poster: the canonical tasks", "",
             "Each cell: the reason the episode ended and, converged, its final pose error (mm, °);",
             "ideal / perturbed (read noise 2 DN, defocus σ 1 px).", "",
             "| task | " + " | ".join(laws) + " |", "| --- |" + " --- |" * len(laws)]

    def cell(rows):
        if not rows:
            return "—"
        r = rows[0]
        return f"{r['mm']:.1f} mm {r['deg']:.2f}°" if r["success"] else r["reason"]

    for task in tasks:
        cells = []
        for law in laws:
            ideal = [r for r in canonical if r["task"] == task and r["law"] == law and r["condition"] == "ideal"]
            perturbed = [r for r in canonical if r["task"] == task and r["law"] == law and r["condition"] == "perturbed"]
            cells.append(cell(ideal) + " / " + cell(perturbed))
        lines.append(f"| {task} | " + " | ".join(cells) + " |")
    with open(os.path.join(out, "canonical.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"image_based_figures: {len(sampled)} sampled and {len(canonical)} canonical episodes into {out}")


if __name__ == "__main__":
    main()
