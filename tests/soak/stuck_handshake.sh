#!/bin/sh
# stuck_handshake MARK [read|deaf]: never answers the handshake. "read" reads it, says
# so on stderr and sleeps MARK seconds (about 400) ignoring SIGTERM; "deaf" never even
# reads its stdin.
mark=$1
[ -n "${SERVOBENCH_SOAK_DIR:-}" ] && echo "stuck_handshake $mark ${SERVOBENCH_CONTROLLER_TOKEN:-}" >>"$SERVOBENCH_SOAK_DIR/tokens"
trap '' TERM HUP INT
if [ "${2:-read}" = read ]; then
  read -r hello
  echo "stuck_handshake: got the handshake, not answering" >&2
fi
sleep "$mark"
