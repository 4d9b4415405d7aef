#!/usr/bin/python3
"""fdcheck MARK: the numpy blob2d (it converges), if the process starts with no file
descriptor but 0, 1 and 2 open; else it reads the handshake, names every other open
descriptor and its target on stderr and exits 7 (controller_error, "exited with status 7
(its stderr: fdcheck: leaked ...)"). soak_test.sh starts servobench with only 0-2 open,
so anything more leaked from servobench (the sweep's coordinator/worker pipes, say)."""
import os
import runpy
import sys

leaked = []
for fd in range(3, 4096):
    try:
        os.fstat(fd)
    except OSError:
        continue
    try:
        target = os.readlink(f"/proc/self/fd/{fd}")
    except OSError:
        target = "?"
    leaked.append(f"{fd}->{target}")
if os.environ.get("SERVOBENCH_SOAK_DIR"):
    with open(os.path.join(os.environ["SERVOBENCH_SOAK_DIR"], "tokens"), "a") as f:
        f.write(f"fdcheck {sys.argv[1]} {os.environ.get('SERVOBENCH_CONTROLLER_TOKEN', '')}\n")
if leaked:
    sys.stdin.readline()
    print("fdcheck: leaked " + " ".join(leaked), file=sys.stderr, flush=True)
    sys.exit(7)
here = os.path.dirname(os.path.abspath(__file__))
sys.argv = [sys.argv[0]]
runpy.run_path(os.path.join(here, "..", "..", "examples", "python_controller", "blob2d.py"), run_name="__main__")
