#!/usr/bin/python3
"""shm_truncating.py MARK sealed|any: a protocol-2 law on images that, given the shared
memory of its first observation, tries to grow it and to shrink it under the harness
(ftruncate to twice its size, to a page, to 0: left shrunk where that works), and says on
stderr what the kernel let it do. A harness that
mapped memory the law can shrink would die of SIGBUS on its next write; servobench's must
not. It answers every cycle with a zero twist (a background `sleep MARK` waits meanwhile)
and exits 8 on the third, before its reply: the episode ends controller_error ("exited
with status 8"),
its stderr saying "refused" (sealed memory) or "shrank" (a copy the harness never maps).
"sealed" exits 9 at once where the kernel let it shrink the memory."""
import json
import os
import subprocess
import sys

mark, want = sys.argv[1], sys.argv[2]
sleeper = subprocess.Popen(["sleep", mark], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)   # must not outlive the episode either
hello = json.loads(sys.stdin.readline())
print(json.dumps({"protocol": hello["protocol"]}), flush=True)
said = None
for cycle, line in enumerate(sys.stdin):
    observation = json.loads(line)
    if "shm" in observation and said is None:
        path = observation["shm"]["path"]
        results = []
        try:
            fd = os.open(path, os.O_RDWR)
        except OSError as e:
            fd = os.open(path, os.O_RDONLY)
            results.append(f"open for writing: {e.strerror}")
        for size in (observation["shm"]["bytes"] * 2, 4096, 0):   # left shrunk where it may be
            try:
                os.ftruncate(fd, size)
                results.append(f"ftruncate {size}: done")
            except OSError as e:
                results.append(f"ftruncate {size}: {e.strerror}")
        os.close(fd)
        shrank = any(r in ("ftruncate 0: done", "ftruncate 4096: done") for r in results)
        said = ("shm: shrank " if shrank else "shm: refused ") + "; ".join(results)
        print(said, file=sys.stderr, flush=True)
        if shrank and want == "sealed":
            sys.exit(9)
    if cycle == 2:   # before its reply: the harness has delivered this cycle and waits for it
        print(said or "shm: none given", file=sys.stderr, flush=True)
        sys.exit(8)
    print(json.dumps({"twist_E": [0, 0, 0, 0, 0, 0]}), flush=True)
