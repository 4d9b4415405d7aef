#!/usr/bin/python3
"""logging MARK BYTES_PER_CYCLE [BURST_BYTES]: the numpy blob2d
(examples/python_controller/blob2d.py, unchanged), which also writes a line of
BYTES_PER_CYCLE bytes to stderr before every cycle's reply, and BURST_BYTES more on the
first cycle. It must converge: the harness drains stderr all along (a harness that read
it only on failure filled the pipe's 64 KiB and then saw no reply within its timeout)."""
import builtins
import importlib.util
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
mark, per_cycle = sys.argv[1], int(sys.argv[2])
burst = int(sys.argv[3]) if len(sys.argv) > 3 else 0
if os.environ.get("SERVOBENCH_SOAK_DIR"):
    with open(os.path.join(os.environ["SERVOBENCH_SOAK_DIR"], "tokens"), "a") as f:
        f.write(f"logging {mark} {os.environ.get('SERVOBENCH_CONTROLLER_TOKEN', '')}\n")
spec = importlib.util.spec_from_file_location(
    "blob2d", os.path.join(here, "..", "..", "examples", "python_controller", "blob2d.py"))
blob2d = importlib.util.module_from_spec(spec)
spec.loader.exec_module(blob2d)
replies = 0


def logging_print(*args, **kwargs):
    """blob2d's print: before each reply on stdout (the handshake's excepted), a log line"""
    global replies
    if kwargs.get("file") in (None, sys.stdout):
        if replies > 0:
            head = f"logging.py cycle {replies}: reply {str(args[0])[:60]} "
            text = head + "." * max(0, per_cycle - len(head) - 1) + "\n"
            if replies == 1 and burst:
                text = ("burst " + "#" * 94 + "\n") * (burst // 101) + text
            sys.stderr.write(text)
            sys.stderr.flush()
        replies += 1
    builtins.print(*args, **kwargs)


blob2d.print = logging_print   # module globals come before builtins
sys.exit(blob2d.main())
