#!/usr/bin/python3
"""servobench report, in a real headless Chromium (Debian's chromium, run by ctest):
- the page loads with no console message (the page logs nothing unless something fails);
- every number the page shows equals the one in the file it names (summary.json or
  scorecard.json, by JSON pointer; a suite's per-task medians recomputed from the summary's
  episodes here), read from the DOM after the page's script ran (--dump-dom);
- the drill-down opens (the page's #episode= route), and its numbers are the episode's;
- a page with one number changed fails the same check (the check can fail);
- a screenshot is written (scripts/leaderboard.sh commits the default suite's).

    report_test.py SERVOBENCH SCRATCH
"""
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
from html.parser import HTMLParser

FORMATS = {"rate": "{:.2f}", "g4": "{:.4g}", "int": "{:d}"}


def fail(message):
    print(f"report_test: {message}", file=sys.stderr)
    sys.exit(1)


def chromium(*args, timeout=120):
    binary = shutil.which("chromium") or shutil.which("chromium-browser")
    if not binary:
        fail("no chromium (apt-get install chromium)")
    return subprocess.run([binary, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr", "--v=0",
                           *args], capture_output=True, text=True, timeout=timeout)


class Numbers(HTMLParser):
    """Every element of class num: its attributes and its text."""

    def __init__(self):
        super().__init__()
        self.found, self._open, self.drilldown = [], [], None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if a.get("id") == "drilldown":
            self.drilldown = a.get("data-episode")
        if "num" in (a.get("class") or "").split():
            self._open.append([a, ""])

    def handle_data(self, data):
        for entry in self._open:
            entry[1] += data

    def handle_endtag(self, tag):
        if self._open and tag in ("span", "td"):
            self.found.append(self._open.pop())


def resolve(document, pointer):
    value = document
    for part in pointer.lstrip("/").split("/"):
        part = part.replace("~1", "/").replace("~0", "~")
        value = value[int(part)] if isinstance(value, list) else value[part]
    return value


def shown(value, kind):
    if kind == "g4js":   # the page's script: toPrecision(4), trailing zeros dropped
        return None
    return FORMATS[kind].format(int(value) if kind == "int" else value)


def check_numbers(dom, files):
    """Each number against its source; returns (checked, mismatches)."""
    parser = Numbers()
    parser.feed(dom)
    mismatches, checked = [], 0
    for attrs, text in parser.found:
        text = text.strip()
        document = files[attrs["data-file"]]
        if attrs.get("data-query") == "median":
            name = attrs["data-metric"]   # a scenario's own metric ("task.x") is in the task block

            def measured(e):
                m = e["metrics"]
                return m.get("task", {}).get(name[5:]) if name.startswith("task.") else m.get(name)
            values = [measured(e) for e in document["episodes"]
                      if e.get("law") == attrs["data-law"] and e.get("tags", {}).get("task") == attrs["data-task"]
                      and e.get("converged") and isinstance(measured(e), (int, float))]
            value = statistics.median(values)
        else:
            value = resolve(document, attrs["data-src"])
        checked += 1
        if attrs["data-fmt"] == "g4js":
            ok = math.isclose(float(text), value, rel_tol=5e-4, abs_tol=1e-12)
        else:
            ok = text == shown(value, attrs["data-fmt"])
        if not ok:
            mismatches.append(f"{attrs.get('data-src', attrs.get('data-metric'))}: page {text!r}, file {value!r}")
    return checked, mismatches, parser.drilldown


def main():
    servobench, scratch = sys.argv[1], sys.argv[2]
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    # two folders: a suite's quick form with two laws (a scorecard), and a plain sweep. The
    # suite: servobench-v1's first two tasks (their pinned starts as they are) under two of
    # its conditions, to keep the test short
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../suites/servobench-v1.json")) as f:
        v1 = json.load(f)
    v1["suite"] = "report-test"
    v1["tasks"] = v1["tasks"][:2]
    v1["conditions"] = {k: v1["conditions"][k] for k in ("none", "mild")}
    suite_file = os.path.join(scratch, "report-test.json")
    with open(suite_file, "w") as f:
        json.dump(v1, f)
    suite = os.path.join(scratch, "suite")
    run = subprocess.run([servobench, "suite", "run", suite_file, "--quick", "--controller", "point_ibvs",
                          "--controller", "pbvs", "--out", suite, "-j", "2", "--quiet"], capture_output=True, text=True)
    if run.returncode != 0:
        fail(f"suite run: {run.stderr}")
    spec = os.path.join(scratch, "gains.json")
    with open(spec, "w") as f:
        json.dump({"format": 1, "name": "gains", "scenario": "free_camera",
                   "controllers": [{"name": "point_ibvs", "gains": [0.1, 0.3]}],
                   "start": {"sampled": {"count": 4}}, "episode": {"timeout_s": 10, "perception": "ideal"}}, f)
    sweep = os.path.join(scratch, "gains")
    run = subprocess.run([servobench, "sweep", spec, "--out", sweep, "--quiet"], capture_output=True, text=True)
    if run.returncode != 0:
        fail(f"sweep: {run.stderr}")
    page = os.path.join(scratch, "report.html")
    run = subprocess.run([servobench, "report", suite, sweep, "--out", page], capture_output=True, text=True)
    if run.returncode != 0:
        fail(f"report: {run.stderr}")
    files = {}
    for i, folder in enumerate((suite, sweep)):
        with open(os.path.join(folder, "summary.json")) as f:
            files[f"{i}:summary"] = json.load(f)
        if os.path.exists(os.path.join(folder, "scorecard.json")):
            with open(os.path.join(folder, "scorecard.json")) as f:
                files[f"{i}:scorecard"] = json.load(f)

    # 1. loads with no console message, and every number is its file's
    loaded = chromium("--dump-dom", "file://" + page)
    if loaded.returncode != 0:
        fail(f"chromium: {loaded.stderr[-500:]}")
    console = [line for line in loaded.stderr.splitlines() if ":CONSOLE" in line]
    if console:
        fail("console messages: " + " | ".join(console[:5]))
    checked, mismatches, _ = check_numbers(loaded.stdout, files)
    if mismatches:
        fail(f"{len(mismatches)} of {checked} numbers differ from their files: " + "; ".join(mismatches[:5]))
    if checked < 100:
        fail(f"only {checked} numbers found on the page")

    # 2. the drill-down opens on an episode, with the episode's metrics
    episode = files["0:summary"]["episodes"][3]
    opened = chromium("--dump-dom", "file://" + page + "#episode=0:" + episode["id"])
    console = [line for line in opened.stderr.splitlines() if ":CONSOLE" in line]
    if console:
        fail("console messages with the drill-down open: " + " | ".join(console[:5]))
    more, mismatches, drilldown = check_numbers(opened.stdout, files)
    if drilldown != episode["id"]:
        fail(f"the drill-down did not open on {episode['id']} (found {drilldown})")
    shown_metrics = more - checked
    measured = sum(isinstance(v, (int, float)) for v in episode["metrics"].values())
    if mismatches or shown_metrics != measured:
        fail(f"the drill-down shows {shown_metrics} of the episode's {measured} metrics; mismatches: {mismatches[:5]}")
    if "servobench run --from " not in opened.stdout or "--video" not in opened.stdout:
        fail("the drill-down gives no replay command")

    # 3. the check can fail: one number changed on the page
    with open(page) as f:
        text = f.read()
    marker = 'data-fmt="rate">'
    at = text.index(marker) + len(marker)
    broken = text[:at] + ("0.99" if text[at:at + 4] != "0.99" else "0.98") + text[at + 4:]
    broken_page = os.path.join(scratch, "broken.html")
    with open(broken_page, "w") as f:
        f.write(broken)
    _, mismatches, _ = check_numbers(chromium("--dump-dom", "file://" + broken_page).stdout, files)
    if len(mismatches) != 1:
        fail(f"a changed number gave {len(mismatches)} mismatches, not 1")

    # 4. a screenshot
    shot = os.path.join(scratch, "report.png")
    chromium("--window-size=1280,2400", f"--screenshot={shot}", "file://" + page)
    if not os.path.exists(shot) or os.path.getsize(shot) < 10000:
        fail("no screenshot written")
    print(f"report_test: {checked} numbers equal their files; the drill-down shows {shown_metrics} metrics of "
          f"episode {episode['id']}; a changed number is caught; screenshot {shot}")


if __name__ == "__main__":
    main()
