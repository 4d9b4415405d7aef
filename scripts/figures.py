#!/usr/bin/python3
"""servobench figures: the panels of Cervera et al.'s Fig. 6 (2D) and Fig. 7 (3D) from run
records (schema servobench.run/2), one PNG per run, plus a comparison when given several;
for the head scenarios of Pauli et al. the course of the measurements towards their goals
per servo phase (for optical_axis: the detected hand tip towards the image centre, the
paper's Fig. 4); and, from a sweep's summary.json (servobench.summary/2 or /3), success rate
(95% Wilson intervals) and iterations to converge against gain for each controller, one line
per calibration-noise level, and (summary/3, which lists its episodes) performance profiles:
per group, the fraction of its episodes that converged within tau cycles, against tau, with
95% bootstrap bands.

  /usr/bin/python3 scripts/figures.py --out DIR RUN.json [RUN.json ...]
  /usr/bin/python3 scripts/figures.py --out DIR SWEEP/summary.json   (or the SWEEP folder)

Bad input is one line on stderr and exit 2, a missing matplotlib or unwritable output
exit 3; nothing is left behind.

Panels per run: image feature errors (pixels; line angles in degrees), the controller's own
feature errors for 3D runs, linear and angular velocities, the image trajectories of both
cameras in one plot, and the end-effector's 3D trajectory. Uses Debian's python3-matplotlib.
"""
import argparse
import json
import math
import os
import shutil
import sys

EXIT_USAGE, EXIT_ENVIRONMENT = 2, 3   # as servobench's own


def fail(message, code=EXIT_USAGE):
    """One line on stderr and the exit code servobench documents."""
    print(f"servobench figures: {message}", file=sys.stderr)
    sys.exit(code)


try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    fail("matplotlib is missing (apt-get install python3-matplotlib)", EXIT_ENVIRONMENT)


def load_json(path):
    if os.path.isdir(path):   # a sweep folder: its summary
        if not os.path.isfile(os.path.join(path, "summary.json")):
            fail(f"'{path}' is a folder without a summary.json (run 'servobench summary {path}')")
        path = os.path.join(path, "summary.json")
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as e:
        fail(f"cannot read '{path}': {e.strerror}", EXIT_ENVIRONMENT)
    except ValueError as e:
        fail(f"'{path}' is not valid JSON: {e}")


def check_run(run, path):
    if run.get("schema") != "servobench.run/2" or "trace" not in run:
        fail(f"'{path}' is not a servobench.run/2 record with a trace, nor a sweep summary")
    if not run["trace"]:
        fail(f"'{path}' has an empty trace")
    return run


def columns(trace, key):
    return list(zip(*[c[key] for c in trace]))


def title_of(run):
    c = run["config"]["controller"]
    gains = c["gains"]
    gain = f"λ = {gains[0]:g}" if len(set(gains)) == 1 else "Λ = diag(" + ", ".join(f"{g:g}" for g in gains) + ")"
    m = run["metrics"]
    return (f"{c['name']}, {gain}, calibration {run['config']['scenario_params']['calibration']}: "
            f"{m['reason']} after {len(run['trace'])} cycles")


def image_trajectories(ax, run):
    trace = run["trace"]
    features = columns(trace, "image_features")
    desired = run["desired"]["image_features"]
    n = len(desired) // 3
    blobs = n // 2
    for j in range(n):
        camera = "L" if j < blobs else "R"
        u, v = features[3 * j], features[3 * j + 1]
        ax.plot(u, v, "-", lw=1, color=f"C{j}", label=f"blob {j % blobs + 1} {camera}")
        ax.plot(u[0], v[0], "o", ms=4, color=f"C{j}")
        ax.plot(desired[3 * j], desired[3 * j + 1], "x", ms=6, color="k")
    k = run["calibration"]["true"]["left"]
    ax.set_xlim(0, 2 * k["u0"] + 1)
    ax.set_ylim(2 * k["v0"] + 1, 0)
    ax.set_aspect("equal")
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    ax.set_title("image trajectories, both cameras (o start, x goal)")
    ax.legend(fontsize=6, loc="best")


def point_count(run):
    """(cameras, points) of a record whose features are (u, v) per point and camera, the
    cameras' in turn: what its scenario declares it observes (the record's "observed")."""
    observed = run.get("observed", {})
    cameras = observed.get("cameras") or 1
    return cameras, observed.get("points") or len(run["desired"]["image_features"]) // (2 * cameras)


# the declarations servobench passes (--declarations: describe --json's); without them
# (the script run by hand) metrics are named without their units
DECLARED = {"metrics": []}


def headline(run, limit=4):
    """What the record's scenario declares says most of how its episode went (its
    "headline_metrics"), as "name value unit" for those it measured, with the declared units."""
    units = {m["name"]: m.get("unit", "") for m in DECLARED.get("metrics", [])}
    shown = []
    for name in run.get("headline_metrics") or []:
        value = measured(run["metrics"], {"name": name})
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            unit = units.get(name, "")
            shown.append(f"{name} {value:.3g}" + (f" {unit}" if unit and unit != "1" else ""))
    return shown[:limit]


def figures_of(run):
    """The figures the record's scenario declares it is drawn as (its "figures"); none:
    the generic figure."""
    figures = run.get("figures")
    return figures if isinstance(figures, list) and figures else ["generic"]


def units_of(run, cycle):
    """The units of a trace row's image features, as its phase's record says ("features":
    px, deg or other per component), or None where the record does not say."""
    phase = cycle.get("phase") or "servo"
    return ((run.get("features") or {}).get(phase) or {}).get("units")


def generic_figure(run, path):
    """Any scenario's run: each feature error against the cycle, one panel per unit the
    record declares its features in (one panel where it declares none), and the tool's path."""
    trace = run["trace"]
    fig = plt.figure(figsize=(11, 4.2))
    fig.suptitle(f"{run['config']['scenario']}, {run['config']['controller']['name']}: "
                 f"{run['metrics']['reason']} after {len(run['trace'])} cycles" +
                 ("\n" + ", ".join(headline(run)) if headline(run) else ""), fontsize=10)
    # (unit → component → [(k, error)]), each row by its own phase's units
    series = {}
    for c in trace:
        units = units_of(run, c)
        for i, e in enumerate(c.get("image_error") or []):
            unit = units[i] if units and i < len(units) else "the scenario's units"
            series.setdefault(unit, {}).setdefault(i, []).append((c["k"], e))
    panels = max(1, len(series))
    for p_i, (unit, by_component) in enumerate(sorted(series.items())):
        ax = fig.add_subplot(1, panels + 1, p_i + 1)
        for i, points in sorted(by_component.items()):
            ax.plot([q[0] for q in points], [q[1] for q in points], lw=1, color=f"C{i % 10}")
        ax.set_title(f"feature errors against the goal ({unit})", fontsize=9)
        ax.set_xlabel("iteration")
    ax = fig.add_subplot(1, panels + 1, panels + 1, projection="3d")
    p = columns(trace, "p_WE")
    ax.plot(p[0], p[1], p[2], lw=1.5)
    ax.set_title("tool path (m, world)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def point_trajectories(ax, run, title=True):
    """Each point's image course, both cameras where there are two (o start, x goal)."""
    features = columns(run["trace"], "image_features")
    desired = run["desired"]["image_features"]
    cameras, points = point_count(run)
    for c in range(cameras):
        for j in range(points):
            i = c * points + j
            u, v = features[2 * i], features[2 * i + 1]
            label = f"point {j + 1}" + (f" {'LR'[c]}" if cameras == 2 else "")
            ax.plot(u, v, "-" if c == 0 else "--", lw=1.2, color=f"C{j}", label=label)
            ax.plot(u[0], v[0], "o", ms=4, color=f"C{j}")
            ax.plot(desired[2 * i], desired[2 * i + 1], "x", ms=7, color="k")
    k = run["calibration"]["true"]["left"] if "left" in run["calibration"]["true"] else None
    if k:
        ax.set_xlim(0, 2 * k["u0"] + 1)
        ax.set_ylim(2 * k["v0"] + 1, 0)
    else:
        ax.invert_yaxis()
    ax.set_aspect("equal")
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    if title:
        ax.set_title("image trajectories (o start, x goal)", fontsize=9)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))


def point_figure(run, path):
    """A point scenario's run (free camera, dots, poster, clutter): its points' pixel errors,
    the twist, the points' image trajectories with their excursion, and the camera's path
    with its retreat."""
    trace = run["trace"]
    k = [c["k"] for c in trace]
    fig = plt.figure(figsize=(12, 10))
    fig.suptitle(title_of(run) + "\n" + ", ".join(headline(run)), fontsize=10)
    e = columns(trace, "image_error")
    cameras, points = point_count(run)
    ax = fig.add_subplot(3, 2, 1)
    for i in range(cameras * points):
        ax.plot(k, e[2 * i], lw=1, color=f"C{i % points}")
        ax.plot(k, e[2 * i + 1], lw=1, ls="--", color=f"C{i % points}")
    ax.set_title("pixel errors (px; u solid, v dashed, a colour per point)", fontsize=9)
    ax.set_xlabel("iteration")
    twist = columns(trace, "twist_E")
    for panel, (offset, what) in enumerate(((0, "linear velocity (m/s, E)"), (3, "angular velocity (rad/s, E)"))):
        ax = fig.add_subplot(3, 2, 3 + panel)
        for a, name in enumerate("xyz"):
            ax.plot(k, twist[offset + a], lw=1, label=("v" if offset == 0 else "ω") + name)
        ax.set_title(what, fontsize=9)
        ax.set_xlabel("iteration")
        ax.legend(fontsize=8)
    point_trajectories(fig.add_subplot(3, 2, 2), run)
    ax = fig.add_subplot(3, 2, (5, 6), projection="3d")
    p = columns(trace, "p_WE")
    ax.plot(p[0], p[1], p[2], lw=1.5)
    ax.scatter([p[0][0]], [p[1][0]], [p[2][0]], marker="o", s=14)
    ax.scatter([p[0][-1]], [p[1][-1]], [p[2][-1]], marker="x", s=24, color="k")
    ax.set_title("camera path (m, world; o start, x end)", fontsize=9)
    ax.set_xlabel("x"); ax.set_ylabel("y"); ax.set_zlabel("z")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def run_figure(run, path):
    trace = run["trace"]
    k = [c["k"] for c in trace]
    is3d = run["config"]["controller"]["name"] == "blob3d"
    rows = 4 if is3d else 3
    fig = plt.figure(figsize=(11, 3.2 * rows))
    fig.suptitle(title_of(run) + "\n" + ", ".join(headline(run)), fontsize=10)
    e = columns(trace, "image_error")
    n = len(e) // 3
    panel = 1
    if is3d:
        own = columns(trace, "error")
        ax = fig.add_subplot(rows, 2, panel); panel += 1
        for j in range(0, len(own), 6):
            for a in range(3):
                ax.plot(k, [1e3 * x for x in own[j + a]], lw=1)
        ax.set_title("3D point errors (mm)"); ax.set_xlabel("iteration")
        ax = fig.add_subplot(rows, 2, panel); panel += 1
        for j in range(0, len(own), 6):
            for a in range(3, 6):
                ax.plot(k, own[j + a], lw=1)
        ax.set_title("3D line direction errors"); ax.set_xlabel("iteration")
    ax = fig.add_subplot(rows, 2, panel); panel += 1
    for j in range(n):
        ax.plot(k, e[3 * j], lw=1)
        ax.plot(k, e[3 * j + 1], lw=1)
    ax.set_title("pixel errors (px)"); ax.set_xlabel("iteration")
    ax = fig.add_subplot(rows, 2, panel); panel += 1
    for j in range(n):
        ax.plot(k, e[3 * j + 2], lw=1)   # the trace keeps line angles in degrees
    ax.set_title("line orientation errors (deg)"); ax.set_xlabel("iteration")
    twist = columns(trace, "twist_E")
    ax = fig.add_subplot(rows, 2, panel); panel += 1
    for a, name in enumerate("xyz"):
        ax.plot(k, twist[a], lw=1, label=f"v{name}")
    ax.set_title("linear velocity (m/s, end-effector frame)"); ax.set_xlabel("iteration")
    ax.legend(fontsize=7)
    ax = fig.add_subplot(rows, 2, panel); panel += 1
    for a, name in enumerate("xyz"):
        ax.plot(k, twist[3 + a], lw=1, label=f"ω{name}")
    ax.set_title("angular velocity (rad/s, end-effector frame)"); ax.set_xlabel("iteration")
    ax.legend(fontsize=7)
    ax = fig.add_subplot(rows, 2, panel); panel += 1
    image_trajectories(ax, run)
    ax = fig.add_subplot(rows, 2, panel, projection="3d")
    p = columns(trace, "p_WE")
    ax.plot(p[0], p[1], p[2], lw=1)
    ax.scatter([p[0][0]], [p[1][0]], [p[2][0]], marker="o", s=12)
    ax.scatter([p[0][-1]], [p[1][-1]], [p[2][-1]], marker="x", s=20, color="k")
    ax.set_title("end-effector trajectory (m, world)")
    ax.set_xlabel("x"); ax.set_ylabel("y"); ax.set_zlabel("z")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def comparison_figure(runs, names, path):
    fig, axes = plt.subplots(1, len(runs), figsize=(6 * len(runs), 4.6), squeeze=False)
    for ax, run, name in zip(axes[0], runs, names):
        points = "points" in figures_of(run)
        (point_trajectories(ax, run, title=False) if points else image_trajectories(ax, run))
        # what its scenario declares as its headline and the record measured (a metric it
        # lacks is left out, never a KeyError)
        ax.set_title(f"{run['config']['controller']['name']} ({name})\n" +
                     ",\n".join(headline(run) + [f"{len(run['trace'])} cycles"]), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def flat(value, prefix=""):
    """A JSON value as {"path": value text}, objects flattened with dots."""
    if isinstance(value, dict) and value:
        out = {}
        for k, v in value.items():
            out.update(flat(v, f"{prefix}.{k}" if prefix else k))
        return out
    return {prefix: json.dumps(value) if not isinstance(value, str) else value}


def varying(dicts):
    """The paths whose values differ between these flattened dicts, in first-seen order."""
    paths = list(dict.fromkeys(p for d in dicts for p in d))
    return [p for p in paths if len({d.get(p) for d in dicts}) > 1]


def setting_of(group):
    """What a group's episodes share but the law: a suite's tags (its task and condition
    decide the rest), else its scenario settings (but the start) and perturbation, flattened."""
    if group.get("tags"):
        return {k: v for k, v in group["tags"].items() if k != "third"} | {"third": group["tags"].get("third", "-")}
    return {**flat(group.get("settings", {})), **flat(group.get("perturbation", {}), "perturbation")}


def law_label(group):
    """The law and its gain, as a legend says it."""
    gains = group.get("parameters", {}).get("gains")
    if isinstance(gains, list) and gains:
        gain = f"{gains[0]:g}" if len(set(map(str, gains))) == 1 else "[" + ", ".join(f"{x:g}" for x in gains) + "]"
        return f"{group['controller']} gains={gain}"
    return group["controller"]


def colour(i):
    """Distinct colours: tab10's, then tab20's odd shades (tab20 alone pairs two blues)."""
    return plt.cm.tab10(i % 10) if i < 10 else plt.cm.tab20((2 * (i - 10) + 1) % 20)


def performance_profiles(summary, out_dir):
    """Per group, P(converged within tau cycles) against tau, as Dolan & More's performance
    profiles read for one metric (a failed episode never counts), with a 95% percentile
    bootstrap band over the group's episodes (1000 resamples, seeded: the same figure every
    time). One panel per setting (the scenario's settings but the law)."""
    import numpy as np
    episodes = summary.get("episodes")
    if not episodes:
        return []
    by_group = {}
    for e in episodes:
        cycles = e["metrics"].get("iterations") if e["converged"] else None
        by_group.setdefault(e["group"], []).append(math.inf if cycles is None else cycles)
    groups = [g for g in summary["groups"] if g["key"] in by_group]
    key_of = {g["key"]: json.dumps(setting_of(g), sort_keys=True) for g in groups}
    settings = list(dict.fromkeys(key_of[g["key"]] for g in groups))
    # a panel is named by what tells its setting from the others
    named = varying([json.loads(x) for x in settings])
    finite = [c for v in by_group.values() for c in v if c != math.inf]
    if not finite:
        return []
    # cycles to converge span decades (20 for a fast law, 2000 for a slow one): log tau
    taus = np.geomspace(max(1.0, 0.9 * min(finite)), 1.1 * max(finite), 300)
    rng = np.random.default_rng(12345)
    columns_ = min(3, len(settings))
    rows_ = math.ceil(len(settings) / columns_)
    fig, axes = plt.subplots(rows_, columns_, figsize=(6.5 * columns_, 5.2 * rows_), squeeze=False)
    for ax in axes.flat[len(settings):]:
        ax.axis("off")
    for ax, setting in zip(axes.flat, settings):
        for i, g in enumerate(x for x in groups if key_of[x["key"]] == setting):
            v = np.array(by_group[g["key"]])
            profile = (v[None, :] <= taus[:, None]).mean(axis=1)
            resamples = rng.choice(v, size=(1000, len(v)), replace=True)
            bands = np.stack([(resamples <= t).mean(axis=1) for t in taus])   # tau x resample
            lo, hi = np.percentile(bands, 2.5, axis=1), np.percentile(bands, 97.5, axis=1)
            color = colour(i)
            ax.step(taus, profile, where="post", color=color, label=f"{law_label(g)} (n={len(v)})")
            ax.fill_between(taus, lo, hi, step="post", color=color, alpha=0.15)
        ax.set_xscale("log")
        ax.set_xlabel("tau: control cycles")
        ax.set_ylabel("fraction converged within tau")
        ax.set_ylim(-0.02, 1.02)
        values = json.loads(setting)
        ax.set_title(", ".join(f"{p}={values.get(p, '-')}" for p in named) or "every group", fontsize=9)
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    fig.suptitle(f"sweep {summary['metadata'].get('spec_name', '')}: performance profiles "
                 "(95% bootstrap bands)", fontsize=10)
    fig.tight_layout()
    path = os.path.join(out_dir, "performance_profiles.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return [path]


def categorical_figures(summary, groups, axis, out_dir):
    """Success against the swept axis when it is not the gain (a task, a perturbation, a
    calibration): a bar per law at each value, with its 95% Wilson interval."""
    import numpy as np
    controllers = list(dict.fromkeys(g["controller"] for g in groups))
    values = list(dict.fromkeys(", ".join(setting_of(g).get(p, "-") for p in axis) for g in groups))
    fig, ax = plt.subplots(figsize=(max(6, 1.2 * len(values) * max(1, len(controllers)) / 2 + 3), 4.8))
    width = 0.8 / len(controllers)
    for c, controller in enumerate(controllers):
        for v, value in enumerate(values):
            rows = [g for g in groups if g["controller"] == controller and
                    ", ".join(setting_of(g).get(p, "-") for p in axis) == value]
            if not rows:
                continue
            k, n = sum(g.get("converged", 0) for g in rows), sum(g.get("recorded", 0) for g in rows)
            rate = k / n if n else 0.0
            lo, hi = rows[0].get("success_rate_ci95", [rate, rate]) if len(rows) == 1 else (rate, rate)
            ax.bar(v + c * width, rate, width * 0.9, color=colour(c), label=controller if v == 0 else None)
            ax.errorbar(v + c * width, rate, yerr=[[rate - lo], [hi - rate]], color="k", capsize=3, lw=1)
    ax.set_xticks(np.arange(len(values)) + width * (len(controllers) - 1) / 2)
    ax.set_xticklabels(values, rotation=20, ha="right", fontsize=8)
    ax.set_xlabel(", ".join(axis))
    ax.set_ylabel("success rate (95% Wilson interval)")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.set_title(f"sweep {summary['metadata'].get('spec_name', '')}: success against {', '.join(axis)}", fontsize=10)
    fig.tight_layout()
    path = os.path.join(out_dir, "success_rate.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return [path]


def sweep_figures(summary, out_dir):
    written = performance_profiles(summary, out_dir)
    groups = [g for g in summary["groups"] if "gains" in g.get("parameters", {})]
    gains_swept = any(len({json.dumps(g["parameters"]["gains"]) for g in groups if g["controller"] == c}) > 1
                      for c in {g["controller"] for g in groups})
    axis = varying([setting_of(g) for g in summary["groups"]])
    if not gains_swept and axis:   # the swept axis is a task, a perturbation, a calibration
        return written + categorical_figures(summary, summary["groups"], axis, out_dir)
    if not groups:   # laws without gains (the head scenarios'): no curves against gain
        return written
    controllers = list(dict.fromkeys(g["controller"] for g in groups))
    for g in groups:   # the law's first gain; the scenario's calibration name and the perturbation
        g["gain"] = g["parameters"]["gains"][0]
        pert = g.get("perturbation", {})
        perturbed = [f"{k}={v}" for k, v in pert.items()
                     if v not in (0, 0.0, "hold") and (k != "on_dropout" or pert.get("dropout", 0) > 0)]
        g["calibration"] = g["settings"].get("calibration", "") + (", " + ", ".join(perturbed) if perturbed else "")
    calibrations = list(dict.fromkeys(g["calibration"] for g in groups))
    for field, label, name in (("success_rate", "success rate (95% Wilson interval)", "success_rate.png"),
                               ("iterations", "median iterations to converge (IQR)", "convergence.png")):
        fig, axes = plt.subplots(1, len(controllers), figsize=(5.5 * len(controllers), 4), squeeze=False)
        for ax, controller in zip(axes[0], controllers):
            for c, calibration in enumerate(calibrations):
                rows = sorted((g for g in groups if g["controller"] == controller and g["calibration"] == calibration),
                              key=lambda g: g["gain"])
                if not rows:
                    continue
                x = [g["gain"] for g in rows]
                if field == "success_rate":
                    rate = [g["success_rate"] for g in rows]
                    # the 95% Wilson interval of each rate (n episodes per group)
                    ci = [g.get("success_rate_ci95", [r, r]) for g, r in zip(rows, rate)]
                    ax.errorbar(x, rate, yerr=[[r - lo for r, (lo, _) in zip(rate, ci)],
                                               [hi - r for r, (_, hi) in zip(rate, ci)]],
                                fmt="o-", color=colour(c), capsize=3, label=calibration)
                else:
                    # a group where nothing converged has no iterations statistic at all
                    stats = [g.get("iterations", {}) for g in rows]
                    med = [st.get("median") for st in stats]
                    keep = [i for i, m in enumerate(med) if m is not None]
                    ax.errorbar([x[i] for i in keep], [med[i] for i in keep],
                                yerr=[[med[i] - stats[i]["q1"] for i in keep],
                                      [stats[i]["q3"] - med[i] for i in keep]],
                                fmt="o-", color=colour(c), capsize=3, label=calibration)
            ax.set_xscale("log")
            ax.set_xlabel("gain per cycle" + (" (translation entry of Λ)" if controller == "blob3d" else ""))
            ax.set_ylabel(label)
            if field == "success_rate":
                ax.set_ylim(-0.05, 1.05)
            ax.set_title(controller)
            ax.legend(fontsize=8, title="calibration, perturbation", loc="upper left", bbox_to_anchor=(1.0, 1.0))
        fig.suptitle(f"sweep {summary['metadata'].get('spec_name', '')}: {label} against gain and noise", fontsize=10)
        fig.tight_layout()
        path = os.path.join(out_dir, name)
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    return written


def head_title(run):
    c = run["config"]
    p = c["scenario_params"]
    m = run["metrics"]
    extra = p.get("peg", "") if "optical_axis" not in figures_of(run) else ""
    return (f"{c['scenario']} {extra}, {c['controller']['name']} s = {c['controller']['servo_factor']:g}, "
            f"zoom {p['head']['zoom']:g}: {m['reason']} after {len(run['trace'])} cycles")


def head_figure(run, path):
    """Per phase: the measured image points' course towards their goal (a line per
    measured point, the goal as a cross); the last panel the error norm per cycle."""
    trace = run["trace"]
    phases = []
    for c in trace:
        if not phases or phases[-1][0] != c.get("phase", ""):
            phases.append((c.get("phase", ""), []))
        phases[-1][1].append(c)
    width, height = run["config"]["episode"]["width"], run["config"]["episode"]["height"]
    fig, axes = plt.subplots(1, len(phases) + 1, figsize=(4.2 * (len(phases) + 1), 4.2))
    for ax, (name, rows) in zip(axes, phases):
        q = columns(rows, "image_features")
        err = columns(rows, "image_error")
        goal = [qi[-1] - ei[-1] for qi, ei in zip(q, err)]
        dims = len(q)
        # (u, v) pairs, skipping angle components (cuboid: u, v, θ per camera)
        step = 3 if dims == 6 else 2
        if dims < 2:   # a scalar servo: finger width or tilt against the cycle
            ax.plot(range(len(rows)), q[0], "o-", ms=3)
            ax.axhline(goal[0], color="r", ls="--", label="goal")
            ax.set_xlabel("cycle")
            ax.set_ylabel("finger width (px)" if name == "inspect_approach" else "finger tilt (deg)")
            ax.legend(fontsize=8)
        else:
            for i in range(0, dims - 1, step):
                ax.plot(q[i], q[i + 1], "o-", ms=3, label=f"point {i // step}")
                ax.plot([q[i][0]], [q[i + 1][0]], "ks", ms=5)
                ax.plot([goal[i]], [goal[i + 1]], "r+", ms=14, mew=2)
            if "optical_axis" in figures_of(run):
                ax.set_xlim(0, width)
                ax.set_ylim(height, 0)
                ax.set_aspect("equal")
            else:
                ax.invert_yaxis()
            ax.set_xlabel("u (px)")
            ax.set_ylabel("v (px)")
        ax.set_title(name, fontsize=10)
        ax.grid(alpha=0.3)
    ax = axes[-1]
    ax.semilogy([c["k"] for c in trace], [max(1e-3, math.sqrt(sum(e * e for e in c["error"]))) for c in trace])
    ax.set_xlabel("cycle")
    ax.set_ylabel("‖Q* − Q‖")
    ax.grid(alpha=0.3)
    fig.suptitle(head_title(run), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def axis_figure(run, path):
    """Pauli et al.'s Fig. 4: the course of the detected hand tip towards the image centre,
    for each plane, in the image."""
    trace = run["trace"]
    width, height = run["config"]["episode"]["width"], run["config"]["episode"]["height"]
    fig, ax = plt.subplots(figsize=(7, 7 * height / width))
    for name in dict.fromkeys(c["phase"] for c in trace):
        rows = [c for c in trace if c["phase"] == name]
        u, v = columns(rows, "image_features")
        ax.plot(u, v, "o-", ms=3, label=f"{name.replace('_', ' ')} ({len(rows)} cycles)")
    ax.plot([(width - 1) / 2], [(height - 1) / 2], "r+", ms=18, mew=2, label="image centre")
    ax.set_xlim(0, width)
    ax.set_ylim(height, 0)
    ax.set_aspect("equal")
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    t = run["metrics"].get("task", {})
    ax.set_title(f"Course of the detected hand tip towards the image centre\n"
                 f"axis error: left {t.get('axis_angle_deg_left', float('nan')):.3f}°, "
                 f"right {t.get('axis_angle_deg_right', float('nan')):.3f}°", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--declarations", help="every declaration (describe --json's; servobench figures passes it)")
    parser.add_argument("runs", nargs="+")
    args = parser.parse_args()
    if args.declarations:
        DECLARED.update(load_json(args.declarations))
    declared = DECLARED["metrics"]
    # everything is read and checked before anything is written
    inputs = [load_json(p) for p in args.runs]
    summary = len(inputs) == 1 and inputs[0].get("schema") in ("servobench.summary/2", "servobench.summary/3")
    if not summary:
        for run, path in zip(inputs, args.runs):
            check_run(run, path)
    created = not os.path.exists(args.out)
    try:
        os.makedirs(args.out, exist_ok=True)
        if summary:
            for path in sweep_figures(inputs[0], args.out):
                print(f"wrote {path}")
            print_groups(inputs[0], declared)
            return
        draw_runs(inputs, args.runs, args.out)
        for run, path in zip(inputs, args.runs):
            print_run(run, path, declared)
    except BrokenPipeError:   # whoever read what it prints stopped reading: the figures are written
        sys.stderr.close()
        sys.exit(0)
    except OSError as e:   # the folder: nothing partial left behind, nothing there before removed
        if created:
            shutil.rmtree(args.out, ignore_errors=True)
        fail(f"cannot write into '{args.out}': {e.strerror or e}", EXIT_ENVIRONMENT)
    except (KeyError, IndexError, TypeError, ValueError) as e:   # a record without what a panel draws
        if created:
            shutil.rmtree(args.out, ignore_errors=True)
        what = f"the field {e}" if isinstance(e, KeyError) else str(e)
        fail(f"a record lacks what its figure draws ({what}); drawing nothing into '{args.out}'")


def measured(metrics, spec):
    """A record's value of a declared metric ("task.x" in its task block), or None."""
    name = spec["name"]
    if name.startswith("task."):
        return metrics.get("task", {}).get(name[len("task."):])
    return metrics.get(name)


def print_run(run, path, declared):
    """Every declared metric the record measured, with its unit: what the run measured."""
    m = run["metrics"]
    print(f"{path}: {m['reason']} after {len(run['trace'])} cycles")
    for spec in declared:
        value = measured(m, spec)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            print(f"  {spec['name']:40s} {value:12.6g} {spec['unit']:8s} {spec['better']}")


def print_groups(summary, declared):
    """Per group: its success rate and the median of every declared metric it has."""
    for g in summary.get("groups", []):
        print(f"{g['key']}: {g.get('converged', 0)} of {g.get('episodes', 0)} converged")
        for spec in declared:
            stat = g.get(spec["name"])
            if isinstance(stat, dict) and "median" in stat:
                print(f"  {spec['name']:40s} median {stat['median']:12.6g} {spec['unit']:8s} "
                      f"(n {stat.get('n', '?')}, {spec['better']})")


# each figure kind a scenario may declare (harness/scenario.h's ScenarioEntry::figures):
# its function and the suffix of its file
FIGURES = {
    "oriented_blobs": (lambda run, path: run_figure(run, path), ""),
    "points": (lambda run, path: point_figure(run, path), ""),
    "head_phases": (lambda run, path: head_figure(run, path), ""),
    "optical_axis": (lambda run, path: axis_figure(run, path), "_fig4"),
    "generic": (lambda run, path: generic_figure(run, path), ""),
}


def draw_runs(runs, paths, out_dir):
    names = [os.path.splitext(os.path.basename(p))[0] for p in paths]
    for run, name in zip(runs, names):   # every kind known before anything is drawn
        for kind in figures_of(run):
            if kind not in FIGURES:
                fail(f"'{name}': a figure '{kind}' this script does not draw (known: {', '.join(sorted(FIGURES))})")
    for run, name in zip(runs, names):
        for kind in figures_of(run):
            draw, suffix = FIGURES[kind]
            out = os.path.join(out_dir, name + suffix + ".png")
            draw(run, out)
            print(f"wrote {out}")
    # the image courses side by side, for the records drawn as blobs or points
    compared = [(r, n) for r, n in zip(runs, names) if {"oriented_blobs", "points"} & set(figures_of(r))]
    runs, names = [r for r, _ in compared], [n for _, n in compared]
    if len(runs) > 1:
        out = os.path.join(out_dir, "comparison.png")
        comparison_figure(runs, names, out)
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
