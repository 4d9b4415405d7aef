#!/usr/bin/python3
"""flooding MARK endless|long: answers the handshake, then
  endless: writes one line to stdout that never ends (no newline), 64 KiB every 2 ms, until
           its pipe breaks;
  long:    answers the first cycle with a valid {"twist_E": [...], "pad": "..."} of 2 MiB
           and its newline, then every cycle a zero twist.
A reply line longer than 1 MiB fails the episode with controller_error ("longer than"),
and the harness's memory stays bounded. The rate limit keeps a harness that buffers
without bound (the bug) to about 32 MB/s."""
import os
import sys
import time

mark = sys.argv[1]
if os.environ.get("SERVOBENCH_SOAK_DIR"):
    with open(os.path.join(os.environ["SERVOBENCH_SOAK_DIR"], "tokens"), "a") as f:
        f.write(f"flooding {mark} {os.environ.get('SERVOBENCH_CONTROLLER_TOKEN', '')}\n")
out = sys.stdout.buffer
try:
    sys.stdin.readline()
    out.write(b'{"protocol": "servobench.controller/1"}\n')
    out.flush()
    if sys.argv[2] == "endless":
        out.write(b'{"twist_E": [0')
        chunk = b", 0" * 21845
        while True:
            out.write(chunk)
            out.flush()
            time.sleep(0.002)
    else:
        sys.stdin.readline()
        out.write(b'{"twist_E": [0, 0, 0, 0, 0, 0], "pad": "' + b"x" * (2 << 20) + b'"}\n')
        out.flush()
        for line in sys.stdin:
            out.write(b'{"twist_E": [0, 0, 0, 0, 0, 0]}\n')
            out.flush()
except (BrokenPipeError, OSError):
    pass
os._exit(0)
