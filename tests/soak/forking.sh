#!/bin/sh
# forking MARK [plain|detached]: starts a background `sleep MARK` (about 400 s), then execs
# the numpy blob2d law, which converges. "plain": the sleeper keeps the law's stdout and
# stderr (the harness's pipes); "detached": nohup, SIGTERM ignored, output to /dev/null.
# Either way the sleeper must not outlive the sweep.
here=$(dirname "$0")
mark=$1
[ -n "${SERVOBENCH_SOAK_DIR:-}" ] && echo "forking $mark ${SERVOBENCH_CONTROLLER_TOKEN:-}" >>"$SERVOBENCH_SOAK_DIR/tokens"
if [ "${2:-plain}" = plain ]; then
  sleep "$mark" &
else
  (trap '' TERM; exec nohup sleep "$mark" </dev/null >/dev/null 2>&1) &
fi
exec /usr/bin/python3 "$here/../../examples/python_controller/blob2d.py"
