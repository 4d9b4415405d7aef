#!/usr/bin/python3
"""The docs test is a gate that can fail: on a docs/ folder with a failing command, a
refusal whose exit code is not the one annotated, a skipped block without a reason, a
synopsis naming a script that does not exist and a subcommand servobench does not have,
it must exit 1 naming each; on the same folder with those fixed, 0.
Usage: docs_test_can_fail.py SOURCE_DIR BUILD_DIR SCRATCH_DIR"""
import os
import shutil
import subprocess
import sys

source, build, scratch = sys.argv[1:4]
test = os.path.join(source, "tests", "docs", "docs_commands_test.py")
BAD = """# bad
```sh
build/bench/servobench describe pliers
build/bench/servobench describe no_such_law
```

<!-- docs-test: exit 3 -->
```sh
build/bench/servobench run --scenario pliers --controller blob2d --peg cuboid --out never.json
```

<!-- docs-test: skip: -->
```sh
build/bench/servobench scenes
```

```text
bash scripts/no_such_script.sh
build/bench/servobench no-such-subcommand
```
"""
GOOD = """# good
```sh
build/bench/servobench describe pliers
```

<!-- docs-test: exit 2 -->
```sh
build/bench/servobench run --scenario pliers --controller blob2d --peg cuboid --out never.json
```

<!-- docs-test: skip: a cluster command -->
```sh
build/bench/servobench slurm SPEC.json --out /shared/x
```

```text
bash scripts/quickstart.sh benchmark|test
```
"""


def run(doc_text, name):
    fake = os.path.join(scratch, name)
    shutil.rmtree(fake, ignore_errors=True)
    os.makedirs(os.path.join(fake, "docs"))
    for folder in ("specs", "scripts", "models", "examples", "results"):
        os.symlink(os.path.join(source, folder), os.path.join(fake, folder))
    with open(os.path.join(fake, "docs", "page.md"), "w") as f:
        f.write(doc_text)
    return subprocess.run([sys.executable, test, fake, build, os.path.join(scratch, name + "-work")],
                          capture_output=True, text=True)


failures = []
bad = run(BAD, "bad")
if bad.returncode != 1:
    failures.append(f"bad docs: exit {bad.returncode}, expected 1")
for expected in ("exit 2, expected 0", "exit 2, expected 3", "gives no reason", "no_such_script.sh does not exist",
                 "no subcommand 'no-such-subcommand'"):
    if expected not in bad.stdout:
        failures.append(f"bad docs: the report does not say '{expected}'")
good = run(GOOD, "good")
if good.returncode != 0:
    failures.append(f"good docs: exit {good.returncode}: {good.stdout.strip()}")
for f in failures:
    print("docs gate:", f)
print(bad.stdout.strip())
sys.exit(1 if failures else 0)
