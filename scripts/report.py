#!/usr/bin/python3
"""servobench report DIR... --out report.html: one self-contained HTML page of sweep folders
(what `servobench report` runs; docs/report.md).

The page holds, per folder: its scorecard (a suite's folder), success against condition,
performance profiles of the time to converge, the headline metrics the scenarios declare
(describe --json's, passed as --declarations), every group's success, a comparison of the folders' common groups, and a
drill-down to each episode (its metrics, its course drawn from its record, the record's
path and the command that replays it with video). Inline CSS, JS and SVG; no network.

Every number the page shows is written by num(): an element carrying the number's source
(data-file: the folder's index and summary or scorecard; data-src: a JSON pointer into it)
and its format, so that a test can check each against the file it came from
(tests/report/report_test.py). Episodes are embedded as compact rows and drawn by the page's
script on demand, so a report of 10^5 episodes stays a page a browser opens; the courses of
at most --max-courses episodes are read from their records and inlined.
"""
import argparse
import base64
import hashlib
import html
import json
import math
import os
import statistics
import sys

FORMATS = {"rate": "{:.2f}", "g4": "{:.4g}", "int": "{:d}"}
COLOURS = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666", "#1f78b4",
           "#b2df8a", "#fb9a99", "#cab2d6"]
# every declaration (describe --json's, which servobench report passes as --declarations):
# which metrics each scenario declares its headline. Run by hand without it, the page has
# no headline table.
DECLARED = {"scenarios": [], "metrics": []}


def headline_metrics(groups):
    """The headline metrics the groups' scenarios declare, in their declared order."""
    by_scenario = {s["name"]: s.get("headline_metrics", []) for s in DECLARED.get("scenarios", [])}
    names = []
    for g in groups:
        for m in by_scenario.get(g.get("scenario"), []):
            if m not in names:
                names.append(m)
    return names


def stat_path(name):
    """Where a declared metric lives in a record's metrics or a group: a scenario's own
    ("task.x") in its task block."""
    return ("task", name[len("task."):]) if name.startswith("task.") else (name,)


def metric_value(metrics, name):
    for part in stat_path(name):
        metrics = metrics.get(part) if isinstance(metrics, dict) else None
    return metrics


def group_stat(group, name):
    """A group's statistics of a declared metric ({median, q1, q3, n}), or None."""
    stat = metric_value(group, name)
    return stat if isinstance(stat, dict) else None


class Malformed(Exception):
    """A summary or scorecard that is not what servobench writes: exit 2, naming it."""


def script_json(value):
    """JSON for a <script type="application/json"> element: what a record, spec or folder
    name says can neither close the element nor open a comment or CDATA (<, >, & as JSON
    escapes) nor end a line where JavaScript would (U+2028, U+2029)."""
    text = json.dumps(value, separators=(",", ":"))
    for raw, escaped in (("<", "\\u003c"), (">", "\\u003e"), ("&", "\\u0026"), ("\u2028", "\\u2028"),
                         ("\u2029", "\\u2029")):
        text = text.replace(raw, escaped)
    return text


def fmt(value, kind):
    return FORMATS[kind].format(int(value) if kind == "int" else value)


def pointer(*parts):
    return "/" + "/".join(str(p).replace("~", "~0").replace("/", "~1") for p in parts)


def num(value, file, src, kind="g4"):
    """A number the page shows, with where it came from."""
    return (f'<span class="num" data-file="{html.escape(file)}" data-src="{html.escape(src)}" '
            f'data-fmt="{kind}">{fmt(value, kind)}</span>')


def rate_cell(rate, file, src):
    """k/n, the rate and its 95% interval, from a {k, n, rate, ci95} object."""
    if rate is None:
        return '<td class="absent">-</td>'
    return (f"<td>{num(rate['k'], file, src + '/k', 'int')}/{num(rate['n'], file, src + '/n', 'int')} "
            f"{num(rate['rate'], file, src + '/rate', 'rate')} "
            f"[{num(rate['ci95'][0], file, src + '/ci95/0', 'rate')}, "
            f"{num(rate['ci95'][1], file, src + '/ci95/1', 'rate')}]</td>")


def group_rate(group, file, index):
    src = pointer("groups", index)
    k, n = group["converged"], group["recorded"]
    lo, hi = group["success_rate_ci95"]
    return (f"<td>{num(k, file, src + '/converged', 'int')}/{num(n, file, src + '/recorded', 'int')} "
            f"{num(group['success_rate'], file, src + '/success_rate', 'rate')} "
            f"[{num(lo, file, src + '/success_rate_ci95/0', 'rate')}, "
            f"{num(hi, file, src + '/success_rate_ci95/1', 'rate')}]</td>")


def svg_frame(title, width, height, left, plot_w, plot_h):
    """An SVG chart's opening, its title and the grid of a 0..1 y axis (the plot 30 px down)."""
    out = [f'<svg class="chart" viewBox="0 0 {width} {height}" role="img" aria-label="{html.escape(title)}">',
           f'<text x="{left}" y="16" class="title">{html.escape(title)}</text>']
    for tick in (0, 0.25, 0.5, 0.75, 1):
        y = 30 + plot_h * (1 - tick)
        out.append(f'<line x1="{left}" x2="{left + plot_w}" y1="{y:.1f}" y2="{y:.1f}" class="grid"/>'
                   f'<text x="{left - 6}" y="{y + 4:.1f}" class="tick" text-anchor="end">{tick:g}</text>')
    return out


def svg_bars(series, title, ylabel):
    """Grouped bars with interval whiskers: series = [(label, [(category, rate, lo, hi)])]."""
    categories = []
    for _, bars in series:
        for c, *_ in bars:
            if c not in categories:
                categories.append(c)
    if not categories:
        return ""
    width, height, left, bottom = 860, 260, 50, 40
    plot_w, plot_h = width - left - 280, height - bottom - 30
    slot = plot_w / len(categories)
    bar = slot * 0.8 / max(1, len(series))
    out = svg_frame(title, width, height, left, plot_w, plot_h)
    out.append(f'<text x="12" y="{30 + plot_h / 2}" class="axis" transform="rotate(-90 12 {30 + plot_h / 2})" '
               f'text-anchor="middle">{html.escape(ylabel)}</text>')
    for ci, c in enumerate(categories):
        out.append(f'<text x="{left + slot * (ci + 0.5):.1f}" y="{height - bottom + 18}" class="tick" '
                   f'text-anchor="middle">{html.escape(c)}</text>')
    for si, (label, bars) in enumerate(series):
        colour = COLOURS[si % len(COLOURS)]
        for c, rate, lo, hi in bars:
            x = left + slot * categories.index(c) + slot * 0.1 + bar * si
            y = 30 + plot_h * (1 - rate)
            out.append(f'<rect x="{x:.1f}" y="{y:.1f}" width="{bar * 0.9:.1f}" height="{plot_h * rate:.1f}" '
                       f'fill="{colour}"><title>{html.escape(label)} {html.escape(c)}: {rate:.2f} '
                       f'[{lo:.2f}, {hi:.2f}]</title></rect>')
            xm = x + bar * 0.45
            out.append(f'<line x1="{xm:.1f}" x2="{xm:.1f}" y1="{30 + plot_h * (1 - hi):.1f}" '
                       f'y2="{30 + plot_h * (1 - lo):.1f}" class="whisker"/>')
        ly = 34 + 16 * si
        out.append(f'<rect x="{left + plot_w + 16}" y="{ly - 9}" width="10" height="10" fill="{colour}"/>'
                   f'<text x="{left + plot_w + 30}" y="{ly}" class="legend">{html.escape(label[:40])}</text>')
    out.append("</svg>")
    return "".join(out)


def svg_profiles(curves, title):
    """Performance profiles: per law the fraction of its episodes converged within t."""
    finite = [t for _, times, _ in curves for t in times]
    if not finite:
        return ""
    t_max = max(finite) * 1.05 or 1.0
    width, height, left, bottom = 860, 280, 50, 40
    plot_w, plot_h = width - left - 280, height - bottom - 30
    out = svg_frame(title, width, height, left, plot_w, plot_h)
    for k in range(5):
        t = t_max * k / 4
        x = left + plot_w * k / 4
        out.append(f'<text x="{x:.1f}" y="{height - bottom + 18}" class="tick" text-anchor="middle">{t:.3g}</text>')
    out.append(f'<text x="{left + plot_w / 2}" y="{height - 6}" class="axis" text-anchor="middle">'
               'time to converge t (s, simulated)</text>')
    out.append(f'<text x="12" y="{30 + plot_h / 2}" class="axis" transform="rotate(-90 12 {30 + plot_h / 2})" '
               'text-anchor="middle">fraction converged within t</text>')
    for si, (label, times, total) in enumerate(curves):
        colour = COLOURS[si % len(COLOURS)]
        points, done = [f"{left:.1f},{30 + plot_h:.1f}"], 0
        for t in sorted(times):
            x = left + plot_w * t / t_max
            points.append(f"{x:.1f},{30 + plot_h * (1 - done / total):.1f}")
            done += 1
            points.append(f"{x:.1f},{30 + plot_h * (1 - done / total):.1f}")
        points.append(f"{left + plot_w:.1f},{30 + plot_h * (1 - done / total):.1f}")
        out.append(f'<polyline points="{" ".join(points)}" fill="none" stroke="{colour}" stroke-width="2"/>')
        ly = 34 + 16 * si
        out.append(f'<line x1="{left + plot_w + 14}" x2="{left + plot_w + 26}" y1="{ly - 4}" y2="{ly - 4}" '
                   f'stroke="{colour}" stroke-width="3"/><text x="{left + plot_w + 30}" y="{ly}" class="legend">'
                   f'{html.escape(label[:40])}</text>')
    out.append("</svg>")
    return "".join(out)


def law_of(episode, groups_by_key):
    if "law" in episode:
        return episode["law"]
    g = groups_by_key.get(episode["group"])
    return g["controller"] if g else episode["group"].split(" ")[0]


def read_courses(folder, ids, limit):
    """The courses of up to limit episodes, from their records (files layout)."""
    courses = {}
    directory = os.path.join(folder, "episodes")
    for episode_id in ids[:limit]:
        path = os.path.join(directory, episode_id + ".json")
        try:
            with open(path) as f:
                record = json.load(f)
        except (OSError, ValueError):
            continue
        if is_course(record.get("course") if isinstance(record, dict) else None):
            courses[episode_id] = record["course"]
    return courses


def is_course(course):
    """A record's course as the page draws it: rows of image_features, the same even number
    of finite numbers each (anything else is not drawn)."""
    if not isinstance(course, list) or not course:
        return False
    sizes = set()
    for row in course:
        features = row.get("image_features") if isinstance(row, dict) else None
        if not isinstance(features, list) or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in features):
            return False
        sizes.add(len(features))
    return len(sizes) == 1 and sizes.pop() % 2 == 0 and len(course[0]["image_features"]) > 0


def folder_section(index, folder, summary, scorecard, max_courses, max_inline):
    file_s, file_c = f"{index}:summary", f"{index}:scorecard"
    meta = summary.get("metadata", {})
    groups = summary.get("groups", [])
    groups_by_key = {g["key"]: g for g in groups}
    episodes = summary.get("episodes", [])
    parts = [f'<section class="folder" id="folder-{index}"><h2>{html.escape(folder)}</h2>',
             f'<p>spec <code>{html.escape(str(meta.get("spec_name", "?")))}</code>, '
             f'{num(meta.get("episodes", len(episodes)), file_s, "/metadata/episodes", "int")} episodes, '
             f'{num(meta.get("recorded", len(episodes)), file_s, "/metadata/recorded", "int")} recorded; build '
             f'<code>{html.escape(str(meta.get("git_commit", "?")))}</code></p>']

    if scorecard:
        suite = scorecard["suite"]
        parts.append(f'<h3 id="scorecard-{index}">Scorecard: {html.escape(suite["name"])} '
                     f'({html.escape(suite["form"])} form, hash <code>{html.escape(suite["hash"])}</code>)</h3>')
        parts.append('<table class="scores"><tr><th>law</th><th>score [95%]</th><th>cells</th>'
                     '<th>by rotation third (success)</th></tr>')
        for law, card in scorecard["laws"].items():
            src = pointer("laws", law)
            s = card["score"]
            thirds = " ".join(f'{html.escape(t)}: ' + rate_cell(r, file_c, src + pointer("by_third", t))[4:-5]
                              for t, r in card["by_third"].items())
            parts.append(f"<tr><td>{html.escape(law)}</td><td>{num(s['value'], file_c, src + '/score/value', 'rate')} "
                         f"[{num(s['ci95'][0], file_c, src + '/score/ci95/0', 'rate')}, "
                         f"{num(s['ci95'][1], file_c, src + '/score/ci95/1', 'rate')}]</td>"
                         f"<td>{num(s['cells'], file_c, src + '/score/cells', 'int')}</td><td>{thirds}</td></tr>")
        parts.append("</table>")
        for law, card in scorecard["laws"].items():
            src = pointer("laws", law)
            parts.append(f'<details><summary>{html.escape(law)}: every task and condition</summary>'
                         '<table><tr><th>task</th><th>condition</th><th>success</th><th>pose loose</th>'
                         '<th>pose strict</th><th>time to converge, IQM [95%]</th></tr>')
            for ci, cell in enumerate(card["cells"]):
                csrc = src + pointer("cells", ci)
                time = cell["time_to_converge_s"]
                time_html = "-" if time is None else (
                    f"{num(time['iqm'], file_c, csrc + '/time_to_converge_s/iqm')} s "
                    f"[{num(time['ci95'][0], file_c, csrc + '/time_to_converge_s/ci95/0')}, "
                    f"{num(time['ci95'][1], file_c, csrc + '/time_to_converge_s/ci95/1')}]")
                parts.append(f"<tr><td>{html.escape(cell['task'])}</td><td>{html.escape(cell['condition'])}</td>"
                             f"{rate_cell(cell['success'], file_c, csrc + '/success')}"
                             f"{rate_cell(cell['pose_success_loose'], file_c, csrc + '/pose_success_loose')}"
                             f"{rate_cell(cell['pose_success_strict'], file_c, csrc + '/pose_success_strict')}"
                             f"<td>{time_html}</td></tr>")
            parts.append("</table></details>")
        if scorecard.get("probability_of_improvement"):
            parts.append('<details><summary>Probability of improvement, each law over each other</summary>'
                         '<table><tr><th>law</th><th>over</th><th>P [95%]</th><th>pairs</th></tr>')
            for pi, p in enumerate(scorecard["probability_of_improvement"]):
                src = pointer("probability_of_improvement", pi)
                parts.append(f"<tr><td>{html.escape(p['law'])}</td><td>{html.escape(p['over'])}</td>"
                             f"<td>{num(p['probability'], file_c, src + '/probability', 'rate')} "
                             f"[{num(p['ci95'][0], file_c, src + '/ci95/0', 'rate')}, "
                             f"{num(p['ci95'][1], file_c, src + '/ci95/1', 'rate')}]</td>"
                             f"<td>{num(p['pairs'], file_c, src + '/pairs', 'int')}</td></tr>")
            parts.append("</table></details>")
        series = [(law, [(c, r["rate"], r["ci95"][0], r["ci95"][1]) for c, r in card.get("by_condition", {}).items()])
                  for law, card in scorecard["laws"].items()]
        parts.append(f'<h3 id="conditions-{index}">Success against condition</h3>')
        parts.append(svg_bars(series, "success rate by condition (all tasks), 95% Wilson intervals", "success rate"))
        parts.append('<table><tr><th>law</th>' + "".join(
            f"<th>{html.escape(c)}</th>" for c in scorecard["laws"][next(iter(scorecard["laws"]))]["by_condition"])
            + "</tr>")
        for law, card in scorecard["laws"].items():
            parts.append(f"<tr><td>{html.escape(law)}</td>" + "".join(
                rate_cell(r, file_c, pointer("laws", law, "by_condition", c)) for c, r in card["by_condition"].items())
                + "</tr>")
        parts.append("</table>")
    else:
        # success against the perturbation: each group's own
        series = {}
        for g in groups:
            condition = json.dumps({k: v for k, v in g.get("perturbation", {}).items() if v not in (0, 0.0, "hold", {})})
            condition = "none" if condition == "{}" else condition
            series.setdefault(g["controller"], []).append(
                (condition[:24], g["success_rate"], g["success_rate_ci95"][0], g["success_rate_ci95"][1]))
        parts.append(f'<h3 id="conditions-{index}">Success against condition</h3>')
        parts.append(svg_bars([(k, v[:12]) for k, v in series.items()],
                              "success rate by perturbation (the groups'), 95% Wilson intervals", "success rate"))

    # performance profiles: per law, the fraction of its recorded episodes converged within t
    by_law = {}
    for e in episodes:
        times, total = by_law.setdefault(law_of(e, groups_by_key), ([], [0]))
        total[0] += 1
        # the time to converge where the scenario records it, else the time at the end (the
        # scorecard's rule: docs/suite.md)
        m = e.get("metrics", {})
        t = m.get("time_to_converge_s", m.get("sim_time_s"))
        if e.get("converged") and isinstance(t, (int, float)):
            times.append(t)
    parts.append(f'<h3 id="profiles-{index}">Performance profiles</h3>')
    parts.append(svg_profiles([(law, t, total[0]) for law, (t, total) in sorted(by_law.items())],
                              "fraction of episodes converged within t"))

    # the metrics the scenarios declare their headline (the point tasks': retreat, excursion,
    # straightness): a suite's per law and task (medians over its converged episodes:
    # data-query says which), else each group's
    headline = headline_metrics(groups)
    canonical = [(i, g) for i, g in enumerate(groups) if any(group_stat(g, m) for m in headline)]
    tagged = [e for e in episodes if "tags" in e and "law" in e]
    if canonical and tagged:
        cells = {}
        for e in tagged:
            if e.get("converged"):
                for m in headline:
                    value = metric_value(e["metrics"], m)
                    if isinstance(value, (int, float)) and not isinstance(value, bool):
                        cells.setdefault((e["law"], e["tags"]["task"]), {}).setdefault(m, []).append(value)
        parts.append(f'<h3 id="canonical-{index}">Headline metrics (medians over converged '
                     'episodes, every condition)</h3><table><tr><th>law</th><th>task</th>' +
                     "".join(f"<th>{html.escape(m)}</th>" for m in headline) + "</tr>")
        for (law, task), values in sorted(cells.items()):
            row = "".join(
                f'<td><span class="num" data-file="{index}:summary" data-query="median" data-law="{html.escape(law)}" '
                f'data-task="{html.escape(task)}" data-metric="{html.escape(m)}" data-fmt="g4">'
                f'{fmt(statistics.median(values[m]), "g4")}</span></td>' if m in values else '<td class="absent">-</td>'
                for m in headline)
            parts.append(f"<tr><td>{html.escape(law)}</td><td>{html.escape(task)}</td>{row}</tr>")
        parts.append("</table>")
    elif canonical:
        parts.append(f'<h3 id="canonical-{index}">Headline metrics (medians over converged '
                     'episodes)</h3><table><tr><th>group</th>' +
                     "".join(f"<th>{html.escape(m)}</th>" for m in headline) + "</tr>")
        for i, g in canonical[:400]:
            row = []
            for m in headline:
                stat, path = group_stat(g, m), stat_path(m)
                row.append(f"<td>{num(stat['median'], file_s, pointer('groups', i, *path, 'median'))}</td>"
                           if stat and isinstance(stat.get("median"), (int, float)) else '<td class="absent">-</td>')
            parts.append(f"<tr><td>{html.escape(g['key'])}</td>{''.join(row)}</tr>")
        parts.append("</table>")
        if len(canonical) > 400:
            parts.append(f"<p>{len(canonical) - 400} more groups: summary.json has them.</p>")

    parts.append(f'<details id="groups-{index}"><summary>Every group ({len(groups)})</summary><table><tr><th>group'
                 '</th><th>success [95% Wilson]</th></tr>')
    for i, g in enumerate(groups[:2000]):
        parts.append(f"<tr><td>{html.escape(g['key'])}</td>{group_rate(g, file_s, i)}</tr>")
    parts.append("</table></details>")

    # the drill-down: every episode as a compact row; the page's script lists and opens them
    reasons = sorted({e.get("reason", "") for e in episodes})
    group_keys = [g["key"] for g in groups]
    group_index = {k: i for i, k in enumerate(group_keys)}
    rows = [[e["id"], group_index.get(e["group"], -1), 1 if e.get("converged") else 0,
             reasons.index(e.get("reason", ""))] for e in episodes]
    courses = read_courses(folder, [e["id"] for e in episodes], max_courses)
    data = {"folder": folder, "index": index, "groups": group_keys, "reasons": reasons, "episodes": rows,
            "courses": courses, "records": os.path.isdir(os.path.join(folder, "episodes"))}
    parts.append(f'<h3 id="episodes-{index}">Episodes</h3><div class="episodes" data-index="{index}"></div>'
                 f'<script type="application/json" id="data-{index}">{script_json(data)}</script>')
    # the first max_inline episodes' metrics, for the drill-down (the summary's numbers); the
    # others' drill-down links their record (a page of 10^5 episodes' metrics is too heavy)
    metrics = [e.get("metrics", {}) for e in episodes[:max_inline]]
    parts.append(f'<script type="application/json" id="metrics-{index}">'
                 f'{script_json(metrics)}</script></section>')
    return "".join(parts)


def comparison_section(summaries, folders):
    if len(summaries) < 2:
        return ""
    keys = [set(g["key"] for g in s.get("groups", [])) for s in summaries]
    common = sorted(set.intersection(*keys))
    out = [f'<section id="comparison"><h2>Comparison of {len(summaries)} folders</h2>']
    if not common:
        out.append("<p>The folders have no group in common (compare --pair pairs groups that differ in a field).</p>")
        return "".join(out) + "</section>"
    out.append("<table><tr><th>group</th>" + "".join(f"<th>{html.escape(f)}</th>" for f in folders) + "</tr>")
    index = [{g["key"]: i for i, g in enumerate(s["groups"])} for s in summaries]
    for key in common[:2000]:
        out.append(f"<tr><td>{html.escape(key)}</td>" + "".join(
            group_rate(summaries[f]["groups"][index[f][key]], f"{f}:summary", index[f][key])
            for f in range(len(summaries))) + "</tr>")
    out.append("</table></section>")
    return "".join(out)


STYLE = """
body{font:14px/1.45 system-ui,sans-serif;margin:0 2em 4em;color:#222;max-width:1200px;overflow-wrap:anywhere}
h1{margin-top:.8em} h2{border-bottom:2px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.6em 0;font-size:13px} td,th{border:1px solid #ddd;padding:2px 8px;
text-align:left;vertical-align:top} th{background:#f3f3f3} td.absent{color:#999}
code{background:#f4f4f4;padding:0 3px} details{margin:.5em 0} summary{cursor:pointer;font-weight:600}
svg.chart{width:100%;max-width:860px;display:block;margin:.5em 0} .title{font-size:14px;font-weight:600}
.tick,.legend{font-size:12px} .axis{font-size:12px} .grid{stroke:#e5e5e5} .whisker{stroke:#000;stroke-width:1.5}
.episodes button{margin:0 4px} .episode-list td{cursor:pointer} .episode-list tr:hover{background:#eef}
#drilldown{border:2px solid #88a;padding:.5em 1em;margin:1em 0;background:#fafaff}
nav a{margin-right:1em}
"""

SCRIPT = r"""
(function () {
  const PAGE = 50;
  function data(i) { return JSON.parse(document.getElementById('data-' + i).textContent); }
  function metrics(i) { return JSON.parse(document.getElementById('metrics-' + i).textContent); }
  function cell(row, text) { const td = document.createElement('td'); td.textContent = text; row.appendChild(td); return td; }
  function pathUrl(path) {
    // a file's path as a URL relative to the page, each part percent-encoded: a folder named
    // "javascript:..." or holding '#' or '?' stays a path
    const url = path.split('/').map(encodeURIComponent).join('/');
    return path.startsWith('/') ? url : './' + url;
  }
  function shellWord(word) {
    // the path as one shell word, so that the command copied from the page runs nothing it names
    return /^[A-Za-z0-9_\/.,:=@%+-]+$/.test(word) ? word : "'" + word.replace(/'/g, "'\\''") + "'";
  }
  function format(v) { return Number(v).toPrecision(4).replace(/\.?0+(e|$)/, '$1'); }
  function course(svgParent, rows) {
    // the image features' course: each point's (u, v), start to end
    const ns = 'http://www.w3.org/2000/svg';
    const svg = document.createElementNS(ns, 'svg');
    svg.setAttribute('viewBox', '0 0 330 250');
    svg.setAttribute('class', 'chart');
    svg.style.maxWidth = '420px';
    const n = rows[0].image_features.length / 2;
    let umin = Infinity, umax = -Infinity, vmin = Infinity, vmax = -Infinity;
    rows.forEach(r => { for (let j = 0; j < n; j++) { const u = r.image_features[2 * j], v = r.image_features[2 * j + 1];
      umin = Math.min(umin, u); umax = Math.max(umax, u); vmin = Math.min(vmin, v); vmax = Math.max(vmax, v); } });
    const s = Math.min(300 / Math.max(1, umax - umin), 220 / Math.max(1, vmax - vmin));
    for (let j = 0; j < n; j++) {
      const line = document.createElementNS(ns, 'polyline');
      line.setAttribute('points', rows.map(r => (15 + (r.image_features[2 * j] - umin) * s).toFixed(1) + ',' +
                                                (15 + (r.image_features[2 * j + 1] - vmin) * s).toFixed(1)).join(' '));
      line.setAttribute('fill', 'none'); line.setAttribute('stroke', '#1b9e77'); line.setAttribute('stroke-width', '2');
      svg.appendChild(line);
      const end = rows[rows.length - 1];
      const dot = document.createElementNS(ns, 'circle');
      dot.setAttribute('cx', 15 + (end.image_features[2 * j] - umin) * s); dot.setAttribute('cy', 15 + (end.image_features[2 * j + 1] - vmin) * s);
      dot.setAttribute('r', 3); svg.appendChild(dot);
    }
    svgParent.appendChild(svg);
  }
  function open(i, id) {
    const d = data(i), m = metrics(i);
    const k = d.episodes.findIndex(e => e[0] === id);
    if (k < 0) return false;
    const e = d.episodes[k];
    let box = document.getElementById('drilldown');
    if (box) box.remove();
    box = document.createElement('div');
    box.id = 'drilldown';
    box.dataset.episode = id;
    const h = document.createElement('h3');
    h.textContent = 'Episode ' + id + ': ' + (e[2] ? 'converged' : d.reasons[e[3]]);
    box.appendChild(h);
    const p = document.createElement('p');
    p.textContent = 'group: ' + (e[1] >= 0 ? d.groups[e[1]] : '?');
    box.appendChild(p);
    if (d.courses[id]) {
      const c = document.createElement('div');
      c.textContent = 'image points from the start to the end (its record\'s course):';
      box.appendChild(c); course(box, d.courses[id]);
    } else {
      const c = document.createElement('p');
      c.textContent = 'Its course is not inlined: the command below replays it with its trace and video.';
      box.appendChild(c);
    }
    const t = document.createElement('table');
    t.className = 'metrics';
    if (k >= m.length) {
      const c = document.createElement('p');
      c.textContent = 'Its metrics are in its record (the page inlines the first ' + m.length + ' episodes\' only).';
      box.appendChild(c);
    }
    Object.keys(k < m.length ? m[k] : {}).sort().forEach(name => { const v = m[k][name]; if (typeof v !== 'number') return;
      const r = document.createElement('tr'); cell(r, name); const td = cell(r, format(v));
      td.className = 'num'; td.dataset.file = i + ':summary'; td.dataset.src = '/episodes/' + k + '/metrics/' + name;
      td.dataset.fmt = 'g4js'; t.appendChild(r); });
    box.appendChild(t);
    const record = d.folder + '/episodes/' + id + '.json';
    const a = document.createElement('p');
    a.innerHTML = 'record: <a></a><br>replay with video: <code></code>';
    a.querySelector('a').textContent = record; a.querySelector('a').href = d.records ? pathUrl(record) : '#';
    a.querySelector('code').textContent = 'servobench run --from ' + shellWord(record) + ' --video ' + id + '.avi --out ' +
                                          id + '.run.json';
    box.appendChild(a);
    document.querySelector('.episodes[data-index="' + i + '"]').prepend(box);
    return true;
  }
  function list(i, page, filter) {
    const d = data(i);
    const host = document.querySelector('.episodes[data-index="' + i + '"]');
    let table = host.querySelector('table.episode-list');
    if (table) table.remove();
    let bar = host.querySelector('.bar');
    if (!bar) {
      bar = document.createElement('div'); bar.className = 'bar';
      bar.innerHTML = '<input placeholder="filter: id, group or reason"> <button data-step="-1">previous</button>' +
                      '<button data-step="1">next</button> <span></span>';
      host.appendChild(bar);
      bar.querySelector('input').addEventListener('input', ev => list(i, 0, ev.target.value));
      bar.querySelectorAll('button').forEach(b => b.addEventListener('click', () =>
        list(i, Math.max(0, Number(host.dataset.page || 0) + Number(b.dataset.step)), bar.querySelector('input').value)));
    }
    const rows = d.episodes.filter(e => !filter || e[0].includes(filter) || (e[1] >= 0 && d.groups[e[1]].includes(filter)) ||
                                        d.reasons[e[3]].includes(filter));
    const pages = Math.max(1, Math.ceil(rows.length / PAGE));
    page = Math.min(page, pages - 1);
    host.dataset.page = page;
    bar.querySelector('span').textContent = 'page ' + (page + 1) + ' of ' + pages + ' (' + rows.length + ' episodes)';
    table = document.createElement('table'); table.className = 'episode-list';
    rows.slice(page * PAGE, (page + 1) * PAGE).forEach(e => {
      const r = document.createElement('tr');
      cell(r, e[0]); cell(r, e[2] ? 'converged' : d.reasons[e[3]]); cell(r, e[1] >= 0 ? d.groups[e[1]] : '?');
      r.addEventListener('click', () => { location.hash = 'episode=' + i + ':' + e[0]; });
      table.appendChild(r);
    });
    host.appendChild(table);
  }
  function route() {
    const m = /^#episode=(\d+):([0-9a-f]+)$/.exec(location.hash);
    if (m) open(Number(m[1]), m[2]);
  }
  document.querySelectorAll('.episodes').forEach(h => list(Number(h.dataset.index), 0, ''));
  window.addEventListener('hashchange', route);
  route();
})();
"""


def source_hash(text):
    """A CSP source of an inline element's text: its SHA-256, base64."""
    return "'sha256-" + base64.b64encode(hashlib.sha256(text.encode()).digest()).decode() + "'"


# The page runs its own script and style only (their hashes): should a value from a record
# ever escape its escaping, the browser refuses to run it (and says so on the console).
# Nothing is loaded from anywhere; forms and <base> are refused.
CONTENT_SECURITY_POLICY = (f"default-src 'none'; script-src {source_hash(SCRIPT)}; style-src {source_hash(STYLE)}; "
                           "img-src data:; base-uri 'none'; form-action 'none'")


# --- what a summary and a scorecard must hold for the page (else exit 2, naming where) ---

def need(value, kind, where):
    """value as the page reads it, or Malformed naming its JSON path."""
    ok = {"str": lambda v: isinstance(v, str),
          "int": lambda v: isinstance(v, int) and not isinstance(v, bool),
          "num": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v),
          "bool": lambda v: isinstance(v, bool),
          "dict": lambda v: isinstance(v, dict),
          "list": lambda v: isinstance(v, list),
          "pair": lambda v: isinstance(v, list) and len(v) == 2 and all(
              isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)}[kind]
    if not ok(value):
        names = {"str": "a string", "int": "an integer", "num": "a finite number", "bool": "true or false",
                 "dict": "an object", "list": "a list", "pair": "[low, high]"}
        raise Malformed(f"{where} is {json.dumps(value)[:40]}, not {names[kind]}")
    return value


def need_keys(document, where, **kinds):
    need(document, "dict", where)
    for key, kind in kinds.items():
        optional = kind.endswith("?")
        if key not in document:
            if optional:
                continue
            raise Malformed(f"{where} has no {key}")
        if not (optional and document[key] is None):
            need(document[key], kind.rstrip("?"), f"{where}.{key}")


def check_rate(rate, where):
    if rate is not None:
        need_keys(rate, where, k="int", n="int", rate="num", ci95="pair")


def check_summary(summary):
    need_keys(summary, "$", groups="list", episodes="list", metadata="dict?")
    meta = summary.get("metadata") or {}
    need_keys(meta, "$.metadata", episodes="int?", recorded="int?")
    for i, g in enumerate(summary["groups"]):
        where = f"$.groups[{i}]"
        need_keys(g, where, key="str", controller="str", converged="int", recorded="int", success_rate="num",
                  success_rate_ci95="pair", perturbation="dict?")
        for m in headline_metrics([g]):
            if group_stat(g, m) is not None:
                need_keys(group_stat(g, m), f"{where}.{m}", median="num?")
    for i, e in enumerate(summary["episodes"]):
        need_keys(e, f"$.episodes[{i}]", id="str", group="str", converged="bool?", reason="str?", metrics="dict?",
                  law="str?", tags="dict?")
        if "tags" in e:
            need_keys(e["tags"], f"$.episodes[{i}].tags", task="str")


def check_scorecard(card):
    need_keys(card, "$", suite="dict", laws="dict", probability_of_improvement="list?")
    need_keys(card["suite"], "$.suite", name="str", form="str", hash="str")
    conditions = None
    for law, entry in card["laws"].items():
        where = f"$.laws[{json.dumps(law)}]"
        need_keys(entry, where, score="dict", by_third="dict", cells="list", by_condition="dict")
        need_keys(entry["score"], where + ".score", value="num", ci95="pair", cells="int")
        for name in ("by_third", "by_condition"):
            for key, rate in entry[name].items():
                check_rate(rate, f"{where}.{name}[{json.dumps(key)}]")
        if conditions is not None and list(entry["by_condition"]) != conditions:
            raise Malformed(f"{where}.by_condition names other conditions than the first law's")
        conditions = list(entry["by_condition"])
        for ci, cell in enumerate(entry["cells"]):
            cwhere = f"{where}.cells[{ci}]"
            need_keys(cell, cwhere, task="str", condition="str")
            if "time_to_converge_s" not in cell:
                raise Malformed(f"{cwhere} has no time_to_converge_s")
            need_keys(cell, cwhere, time_to_converge_s="dict?")
            for name in ("success", "pose_success_loose", "pose_success_strict"):
                if name not in cell:
                    raise Malformed(f"{cwhere} has no {name}")
                check_rate(cell[name], f"{cwhere}.{name}")
            if cell.get("time_to_converge_s") is not None:
                need_keys(cell["time_to_converge_s"], cwhere + ".time_to_converge_s", iqm="num", ci95="pair")
    for i, p in enumerate(card.get("probability_of_improvement") or []):
        need_keys(p, f"$.probability_of_improvement[{i}]", law="str", over="str", probability="num", ci95="pair",
                  pairs="int")


def read_folder(folder):
    """A folder's summary and scorecard (None without one), checked; Malformed names what is wrong."""
    documents = []
    for name, check, required in (("summary.json", check_summary, True), ("scorecard.json", check_scorecard, False)):
        path = os.path.join(folder, name)
        if not required and not os.path.exists(path):
            documents.append(None)
            continue
        try:
            with open(path, encoding="utf-8") as f:
                document = json.load(f)
        except (OSError, ValueError) as e:
            raise Malformed(f"cannot read '{path}': {getattr(e, 'strerror', None) or e}") from None
        except RecursionError:
            raise Malformed(f"cannot read '{path}': nested deeper than Python reads") from None
        try:
            check(document)
        except Malformed as e:
            raise Malformed(f"'{path}' is not a servobench {name[:-5]} (servobench.summary/3): {e}") from None
        documents.append(document)
    return documents


def write_page(out, page):
    """The page at out, whole or not at all: written beside it, then renamed; an error
    removes what it wrote."""
    temporary = out + ".partial"
    try:
        with open(temporary, "w", encoding="utf-8") as f:
            f.write(page)
            f.flush()
            os.fsync(f.fileno())
        os.replace(temporary, out)
    except BaseException:
        try:
            os.remove(temporary)
        except OSError:
            pass
        raise


def one_line(text):
    return " ".join(str(text).split())


def main(argv=None):
    parser = argparse.ArgumentParser(prog="servobench report")
    parser.add_argument("folders", nargs="+")
    parser.add_argument("--out", required=True)
    parser.add_argument("--declarations", help="every declaration, as describe --json prints it (servobench passes it)")
    parser.add_argument("--max-courses", type=int, default=300, help="episodes whose course is inlined, per folder")
    parser.add_argument("--max-inline", type=int, default=5000,
                        help="episodes whose metrics are inlined for the drill-down, per folder")
    args = parser.parse_args(argv)
    # exit 2: what it was given (a folder, a summary, --out); 3: the machine (a full or
    # unwritable disk); 4: a bug. One line each, and nothing left at --out or beside it.
    if os.path.isdir(args.out):
        print(f"servobench report: --out '{one_line(args.out)}' is a folder, not the page's file", file=sys.stderr)
        return 2
    try:
        if args.declarations:
            with open(args.declarations, encoding="utf-8") as f:
                DECLARED.update(json.load(f))
        summaries, cards = [], []
        for folder in args.folders:
            summary, card = read_folder(folder)
            summaries.append(summary)
            cards.append(card)
        page = build_page(args, summaries, cards)
    except Malformed as e:
        print(f"servobench report: {one_line(e)}", file=sys.stderr)
        return 2
    except Exception as e:  # noqa: BLE001 - a bug, in one line
        print(f"servobench report: internal error: {type(e).__name__}: {one_line(e)}", file=sys.stderr)
        return 4
    try:
        out_dir = os.path.dirname(os.path.abspath(args.out))
        os.makedirs(out_dir, exist_ok=True)
        write_page(args.out, page)
    except OSError as e:
        print(f"servobench report: cannot write '{one_line(args.out)}': {e.strerror or e}", file=sys.stderr)
        return 3
    print(f"wrote {args.out} ({os.path.getsize(args.out) / 1e6:.2f} MB)")
    return 0


def build_page(args, summaries, cards):
    nav = "".join(f'<a href="#folder-{i}">{html.escape(os.path.basename(os.path.normpath(f)) or f)}</a>'
                  for i, f in enumerate(args.folders))
    body = [f"<h1>servobench report</h1><nav>{nav}" + ('<a href="#comparison">comparison</a>'
                                                      if len(args.folders) > 1 else "") + "</nav>"]
    for i, folder in enumerate(args.folders):
        body.append(folder_section(i, folder, summaries[i], cards[i], args.max_courses, args.max_inline))
    body.append(comparison_section(summaries, args.folders))
    return (f'<!doctype html><html lang="en"><head><meta charset="utf-8">'
            f'<meta http-equiv="Content-Security-Policy" content="{CONTENT_SECURITY_POLICY}">'
            f'<title>servobench report</title>'
            f'<meta name="viewport" content="width=device-width, initial-scale=1"><style>{STYLE}</style></head>'
            f'<body>{"".join(body)}<script>{SCRIPT}</script></body></html>\n')


if __name__ == "__main__":
    sys.exit(main())
