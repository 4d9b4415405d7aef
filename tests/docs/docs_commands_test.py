#!/usr/bin/python3
"""Every command docs/ shows is run, so the docs cannot drift from the code.

Each ```sh block of docs/*.md runs as one bash script (set -e, so every line must
succeed) in a scratch folder that sees the checkout's build/, specs/, scripts/, models/,
examples/ and results/ (as symlinks; the commands write only into the scratch folder),
with PYTHONPATH the build's Python package (python/).
Synopses (placeholders, [options], a|b) are ```text blocks, not commands. A block may be
preceded by one annotation line:
  <!-- docs-test: exit N -->            the block's last command exits N (a refusal shown)
  <!-- docs-test: skip: REASON -->      not run here (too long for CI, needs a cluster):
                                        the scripts and subcommands it names must exist
Usage: docs_commands_test.py SOURCE_DIR BUILD_DIR SCRATCH_DIR
"""
import os
import re
import shutil
import subprocess
import sys

BLOCK = re.compile(r"(?:<!-- docs-test: (?P<note>[^>]*?) -->\n)?```sh\n(?P<body>.*?)```", re.S)


def subcommands(servobench):
    out = subprocess.run([servobench, "--help"], capture_output=True, text=True).stdout
    names, in_list = set(), False
    for line in out.splitlines():
        if line.strip().upper().startswith("SUBCOMMANDS"):
            in_list = True
            continue
        if in_list and line.startswith("  "):
            names.add(line.split()[0])
        elif in_list and line.strip():
            in_list = False
    return names


def check_skipped(doc, body, reason, source, known):
    problems = []
    if not reason.strip():
        problems.append(f"{doc}: a skipped block gives no reason")
    for script in re.findall(r"bash (scripts/[\w./-]+)", body):
        if not os.path.exists(os.path.join(source, script)):
            problems.append(f"{doc}: {script} does not exist")
    for sub in re.findall(r"servobench (\w[\w-]*)", body):
        if sub not in known:
            problems.append(f"{doc}: servobench has no subcommand '{sub}'")
    return problems


def main():
    source, build, scratch = sys.argv[1:4]
    servobench = os.path.join(build, "bench", "servobench")
    known = subcommands(servobench)
    if not known:
        print("docs: servobench --help lists no subcommands")
        return 1
    problems, ran, skipped, synopses = [], 0, 0, 0
    for name in sorted(os.listdir(os.path.join(source, "docs"))):
        if not name.endswith(".md"):
            continue
        doc = "docs/" + name
        text = open(os.path.join(source, doc), encoding="utf-8").read()
        # a synopsis is not run, but what it names must exist
        for m in re.finditer(r"```text\n(.*?)```", text, re.S):
            synopses += 1
            where = f"{doc}:{text.count(chr(10), 0, m.start(1))}"
            problems += check_skipped(where, m.group(1), "a synopsis", source, known)
        for i, m in enumerate(BLOCK.finditer(text)):
            note, body = (m.group("note") or ""), m.group("body")
            line = text.count("\n", 0, m.start("body"))
            where = f"{doc}:{line}"
            if note.startswith("skip:"):
                skipped += 1
                problems += check_skipped(where, body, note[len("skip:"):], source, known)
                continue
            expected = int(note.split()[1]) if note.startswith("exit") else 0
            work = os.path.join(scratch, f"{name[:-3]}-{i}")
            shutil.rmtree(work, ignore_errors=True)
            os.makedirs(work)
            os.symlink(build, os.path.join(work, "build"))
            for folder in ("specs", "scripts", "models", "examples", "results"):
                os.symlink(os.path.join(source, folder), os.path.join(work, folder))
            script = ("set -e\n" if expected == 0 else "") + body
            # `import servobench` imports this build's package, not one installed earlier
            environment = dict(os.environ, PYTHONPATH=os.path.join(build, "python"))
            r = subprocess.run(["bash", "-c", script], cwd=work, capture_output=True, text=True, timeout=600,
                               env=environment)
            ran += 1
            if r.returncode != expected:
                tail = (r.stderr or r.stdout).strip().splitlines()[-3:]
                problems.append(f"{where}: exit {r.returncode}, expected {expected}: " + " | ".join(tail))
    for p in problems:
        print("docs:", p)
    print(f"docs: {ran} blocks ran, {skipped} skipped with a reason, {synopses} synopses checked, "
          f"{len(problems)} problems")
    return 1 if problems or ran == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
