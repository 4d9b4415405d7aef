#!/usr/bin/python3
"""servobench report over a folder that is out to run script (issue 33), in a real headless
Chromium, and the report's bad inputs:

- a sweep folder whose every free-text field holds a script: its path, its spec's name, an
  unlabelled external law's command, a Python callable's name, a calibration's name (all
  run for real), and, forged afterwards, its summary's group keys, reasons, metric names,
  build, a record's course and a scorecard's suite, law, task and condition names;
- the page is built; in Chromium (--dump-dom, and again with an episode's drill-down open)
  the DOM shows each script as text, holds no element the scripts would make (no <img>, no
  on* attribute, only the page's own <script> elements), the title is the page's, the
  page logs nothing on the console (a script that the Content-Security-Policy stopped would
  be logged), the policy is there and allows only the page's own script (a hash), and no
  link is a javascript: URL;
- the checks can fail: the same folder through report.py with its escaping undone
  (script_json as json.dumps, html.escape as nothing) fails them;
- bad input is one line and a documented exit code, leaving nothing: --out a folder (2), a
  malformed summary (2), a scorecard that is not one (2), a full disk (3, root only: a
  4 KiB tmpfs).

    hostile_report_test.py SERVOBENCH SCRATCH
"""
import json
import os
import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
# what each free-text field holds: closes the data element, opens a script, an image whose
# error runs script, and a line break JavaScript would end a string at
PAYLOAD = "</script><script>document.title='pwned'</script><img src=x onerror=\"document.title='pwned'\">\u2028&amp;"
MARK = "document.title='pwned'"   # the text each payload shows where it is shown as text

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)


def chromium(*args, timeout=120):
    binary = shutil.which("chromium") or shutil.which("chromium-browser")
    if not binary:
        print("hostile_report_test: no chromium (apt-get install chromium)", file=sys.stderr)
        sys.exit(1)
    return subprocess.run([binary, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr", "--v=0",
                           "--disable-background-networking", *args], capture_output=True, text=True,
                          timeout=timeout)


class Dom(HTMLParser):
    """The tags, attributes and text of a page."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tags, self.text, self.title, self._in_title = [], [], None, False

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        # the page's title: the first <title> (the charts' <title> elements are tooltips)
        self._in_title = tag == "title" and self.title is None
        if self._in_title:
            self.title = ""

    def handle_endtag(self, tag):
        self._in_title = False

    def handle_data(self, data):
        self.text.append(data)
        if self._in_title:
            self.title += data


def inspect(page, fragment="", folders=1):
    """What is wrong with the page as Chromium ran it: a list of findings (empty: none)."""
    found = []
    run = chromium("--dump-dom", "file://" + page + fragment)
    if run.returncode != 0:
        return [f"chromium exited {run.returncode}: {run.stderr[-300:]}"], ""
    console = [line for line in run.stderr.splitlines() if ":CONSOLE" in line]
    if console:
        found.append("console: " + " | ".join(console[:3]))
    dom = Dom()
    dom.feed(run.stdout)
    if dom.title != "servobench report":
        found.append(f"the title is {dom.title!r}")
    scripts = [attrs for tag, attrs in dom.tags if tag == "script"]
    # the page's own: its script, and each folder's two data elements
    if len(scripts) != 1 + 2 * folders or sum(a.get("type") == "application/json" for a in scripts) != 2 * folders:
        found.append(f"{len(scripts)} <script> elements, not {1 + 2 * folders}: {scripts[:5]}")
    if any(tag == "img" for tag, _ in dom.tags):
        found.append("an <img> element")
    handlers = [(tag, k) for tag, attrs in dom.tags for k in attrs if k.lower().startswith("on")]
    if handlers:
        found.append(f"event-handler attributes: {handlers[:3]}")
    links = [attrs.get("href", "") for tag, attrs in dom.tags if tag == "a"]
    if any(h.strip().lower().startswith("javascript:") for h in links):
        found.append("a javascript: link")
    text = "".join(dom.text)
    if text.count(MARK) < 3:
        found.append(f"the payloads' text is shown {text.count(MARK)} times, not as text where it belongs")
    return found, run.stdout


def make_folder(servobench, scratch):
    """The hostile sweep folder, run for real, then forged further."""
    # the folder's path: its '/' make folders of the pieces between them
    folder = os.path.join(scratch, "p" + PAYLOAD)
    law = os.path.join(scratch, "zero_law.py")
    with open(law, "w") as f:
        f.write("import json, sys\n"
                "hello = json.loads(sys.stdin.readline())\n"
                "print(json.dumps({'protocol': hello['protocol']}), flush=True)\n"
                "for line in sys.stdin:\n"
                "    print(json.dumps({'twist_E': [0, 0, 0, 0, 0, 0]}), flush=True)\n")
    command = f"/usr/bin/python3 {law} '{PAYLOAD.replace(chr(39), '')}'"
    spec = {"format": 1, "name": "n" + PAYLOAD, "scenario": "pliers",
            "controllers": [{"name": "external", "gains": [0.2], "command": command},
                            {"name": "python", "gains": [0.2], "callable": "c" + PAYLOAD}],
            "calibration": [{"preset": "coarse", "name": "k" + PAYLOAD}],
            "start": {"poses": [{"rotation_deg": 10}]},
            "episode": {"perception": "ideal", "timeout_s": 0.3}}
    code = ("import json, sys, numpy as np, servobench\n"
            "spec, folder, name = json.loads(sys.argv[1]), sys.argv[2], sys.argv[3]\n"
            "servobench.sweep(spec, out=folder, laws={name: lambda obs: np.zeros(6)}, allow_commands=True)\n")
    run = subprocess.run(["/usr/bin/python3", "-c", code, json.dumps(spec), folder, "c" + PAYLOAD],
                         capture_output=True, text=True)
    if run.returncode != 0:
        print(f"hostile_report_test: the sweep failed: {run.stderr[-800:]}", file=sys.stderr)
        sys.exit(1)
    path = os.path.join(folder, "summary.json")
    with open(path) as f:
        summary = json.load(f)
    check(any(MARK in g["key"] for g in summary["groups"]), "no group key holds the payload as run")
    # forged: what a shared folder may say of itself
    summary["metadata"]["git_commit"] = "g" + PAYLOAD
    for g in summary["groups"]:
        g["reasons"] = {"r" + PAYLOAD: g["recorded"]}
    for e in summary["episodes"]:
        e["reason"] = "r" + PAYLOAD
        e["metrics"]["m" + PAYLOAD] = 1.5
    with open(path, "w") as f:
        json.dump(summary, f)
    records = sorted(os.listdir(os.path.join(folder, "episodes")))
    forged = {0: [{"image_features": [1, 2, PAYLOAD]}], 1: PAYLOAD}
    for i, name in enumerate(records[:2]):
        record_path = os.path.join(folder, "episodes", name)
        with open(record_path) as f:
            record = json.load(f)
        record["course"] = forged[i]
        with open(record_path, "w") as f:
            json.dump(record, f)
    rate = {"k": 1, "n": 2, "rate": 0.5, "ci95": [0.1, 0.9]}
    cell = {"task": "t" + PAYLOAD, "condition": "c" + PAYLOAD, "success": rate, "pose_success_loose": rate,
            "pose_success_strict": None, "time_to_converge_s": {"iqm": 1.0, "ci95": [0.5, 2.0]}}
    card = {"suite": {"name": "s" + PAYLOAD, "form": "f" + PAYLOAD, "hash": "h" + PAYLOAD},
            "laws": {"l" + PAYLOAD: {"score": {"value": 0.5, "ci95": [0.1, 0.9], "cells": 1},
                                     "by_third": {"t" + PAYLOAD: rate}, "cells": [cell],
                                     "by_condition": {"c" + PAYLOAD: rate}}},
            "probability_of_improvement": [{"law": "l" + PAYLOAD, "over": "o" + PAYLOAD, "probability": 0.5,
                                            "ci95": [0.1, 0.9], "pairs": 3}]}
    with open(os.path.join(folder, "scorecard.json"), "w") as f:
        json.dump(card, f)
    return folder, summary


def report(servobench, folder, page):
    return subprocess.run([servobench, "report", folder, "--out", page], capture_output=True, text=True)


def unescaped_report(folder, page):
    """The page report.py makes with its escaping undone."""
    code = ("import html, json, sys\n"
            f"sys.path.insert(0, {os.path.join(ROOT, 'scripts')!r})\n"
            "import report\n"
            "report.script_json = lambda v: json.dumps(v, separators=(',', ':'), ensure_ascii=False)\n"
            "class NoEscape:\n"
            "    escape = staticmethod(lambda s, quote=True: s)\n"
            "report.html = NoEscape\n"
            "sys.exit(report.main(sys.argv[1:]))\n")
    return subprocess.run(["/usr/bin/python3", "-c", code, folder, "--out", page], capture_output=True, text=True)


def one_line_refusal(run, code, what):
    lines = run.stderr.strip().splitlines()
    check(run.returncode == code and len(lines) == 1 and "Traceback" not in run.stderr,
          f"{what}: exit {run.returncode} (want {code}), stderr {run.stderr[-300:]!r}")


def leftovers(directory):
    return [n for n in os.listdir(directory) if n.endswith(".partial") or n.startswith(".tmp-")]


def bad_inputs(servobench, scratch, folder):
    # --out a folder: exit 2
    target = os.path.join(scratch, "a_folder")
    os.makedirs(target)
    one_line_refusal(report(servobench, folder, target), 2, "--out a folder")
    check(os.listdir(target) == [], "--out a folder: something was written into it")
    # a malformed summary, a malformed scorecard: exit 2, nothing written
    for name, mutate, what in (
            ("summary.json", lambda s: s["groups"][0].update(success_rate="high"), "a malformed summary"),
            ("summary.json", lambda s: s.update(episodes={"not": "a list"}), "a summary whose episodes are no list"),
            ("scorecard.json", lambda s: s["laws"].update(x={"score": 1}), "a malformed scorecard")):
        bad = os.path.join(scratch, "bad_" + what.replace(" ", "_"))
        shutil.copytree(folder, bad)
        with open(os.path.join(bad, name)) as f:
            document = json.load(f)
        mutate(document)
        with open(os.path.join(bad, name), "w") as f:
            json.dump(document, f)
        page = os.path.join(scratch, "bad.html")
        one_line_refusal(report(servobench, bad, page), 2, what)
        check(not os.path.exists(page) and not leftovers(scratch), f"{what}: it left {leftovers(scratch)}")
    with open(os.path.join(scratch, "not_json"), "w") as f:
        f.write("{")
    os.makedirs(os.path.join(scratch, "broken"))
    shutil.copy(os.path.join(scratch, "not_json"), os.path.join(scratch, "broken", "summary.json"))
    one_line_refusal(report(servobench, os.path.join(scratch, "broken"), os.path.join(scratch, "b.html")), 2,
                     "a summary that is not JSON")
    # a full disk (a tmpfs of one page): exit 3, nothing left on it
    small = os.path.join(scratch, "small")
    os.makedirs(small)
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4k", "tmpfs", small]).returncode:
        print("hostile_report_test: note: not root, the full-disk case is not run")
        return
    try:
        run = report(servobench, folder, os.path.join(small, "page.html"))
        one_line_refusal(run, 3, "a full disk")
        check("No space left" in run.stderr, f"a full disk: the message does not say why: {run.stderr!r}")
        check(os.listdir(small) == [], f"a full disk: it left {os.listdir(small)}")
    finally:
        subprocess.run(["umount", small])


def main():
    servobench, scratch = sys.argv[1], sys.argv[2]
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    folder, summary = make_folder(servobench, scratch)

    page = os.path.join(scratch, "report.html")
    run = report(servobench, folder, page)
    if run.returncode != 0:
        print(f"hostile_report_test: report: {run.stderr}", file=sys.stderr)
        sys.exit(1)
    with open(page) as f:
        text = f.read()
    policy = re.search(r'<meta http-equiv="Content-Security-Policy" content="([^"]*)">', text)
    check(policy is not None, "no Content-Security-Policy")
    if policy:
        check("script-src 'sha256-" in policy.group(1) and "unsafe-inline" not in policy.group(1)
              and "default-src 'none'" in policy.group(1), f"the policy allows more: {policy.group(1)}")

    found, dom = inspect(page)
    check(not found, "the page: " + "; ".join(found))
    episode = summary["episodes"][0]["id"]
    found, dom = inspect(page, f"#episode=0:{episode}")
    check(not found, "the drill-down: " + "; ".join(found))
    check('id="drilldown"' in dom, "the drill-down did not open")
    check("servobench run --from '" in dom, "the replay command does not quote the folder's path as one shell word")

    # the checks can fail: the page without its escaping
    broken = os.path.join(scratch, "unescaped.html")
    run = unescaped_report(folder, broken)
    check(run.returncode == 0, f"report.py without escaping: {run.stderr[-300:]}")
    if run.returncode == 0:
        found, _ = inspect(broken)
        # each check sees it: the console (the policy's refusals), the elements, the handlers
        for finding in ("console: ", "<script> elements", "an <img> element", "event-handler attributes"):
            check(any(f.startswith(finding) or finding in f for f in found),
                  f"the unescaped page passed the check for {finding!r} ({found})")

    bad_inputs(servobench, scratch, folder)

    if failures:
        for f in failures:
            print("FAIL: " + f)
        sys.exit(1)
    print("hostile_report_test: every script shown as text, none run; the unescaped page fails the checks; "
          "bad input is one line")


if __name__ == "__main__":
    main()
