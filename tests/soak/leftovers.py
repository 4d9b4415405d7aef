#!/usr/bin/python3
"""leftovers.py list|kill RUN MARKER [IGNORED_PID ...]: the processes a soak run left, from
the process table (/proc; entries that vanish or cannot be read are skipped), one line each:
  marker PID CMDLINE   its command line holds MARKER (every controller and sleeper of the run)
  token PID CMDLINE    its environment has SERVOBENCH_CONTROLLER_TOKEN and is this run's
                       (SERVOBENCH_SOAK_RUN=RUN, or MARKER in its command line)
  sweep PID CMDLINE    this run's environment, no token: a servobench process of the run
  foreign PID CMDLINE  SERVOBENCH_CONTROLLER_TOKEN from something else (a test beside this one)
kill sends SIGKILL to every one but the foreign, until none is left (a few rounds)."""
import os
import signal
import sys
import time


def scan(run, marker, ignored):
    found = []
    for name in os.listdir("/proc"):
        if not name.isdigit() or int(name) in ignored:
            continue
        try:
            with open(f"/proc/{name}/cmdline", "rb") as f:
                cmdline = f.read().replace(b"\0", b" ").decode(errors="replace").strip()
        except OSError:
            continue
        try:
            with open(f"/proc/{name}/environ", "rb") as f:
                environ = f.read().split(b"\0")
        except OSError:
            environ = []
        has_token = any(e.startswith(b"SERVOBENCH_CONTROLLER_TOKEN=") for e in environ)
        ours = (b"SERVOBENCH_SOAK_RUN=" + run.encode()) in environ
        if marker in cmdline:
            found.append(("marker", int(name), cmdline))
        if has_token:
            found.append(("token" if ours or marker in cmdline else "foreign", int(name), cmdline))
        elif ours and marker not in cmdline:
            found.append(("sweep", int(name), cmdline))
    return found


def main():
    mode, run, marker = sys.argv[1:4]
    ignored = {os.getpid(), os.getppid()} | {int(p) for p in sys.argv[4:]}
    if mode == "list":
        for kind, pid, cmdline in scan(run, marker, ignored):
            print(kind, pid, cmdline[:200])
        return 0
    for _ in range(10):
        pids = {pid for kind, pid, _ in scan(run, marker, ignored) if kind != "foreign"}
        if not pids:
            return 0
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        time.sleep(0.2)
    return 1


if __name__ == "__main__":
    sys.exit(main())
