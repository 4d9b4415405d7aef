#!/bin/sh
# daemon MARK keep|close working|stuck: starts a daemon that escapes the law's process
# group and session (a subshell forks it and exits; the daemon calls setsid and execs
# `sleep MARK`, about 400 s, SIGTERM ignored) and waits until it has. "keep": the daemon
# holds the law's stdin, stdout and stderr (the harness's pipes); "close": /dev/null.
# Then the law: "working" execs the numpy blob2d (it converges), "stuck" answers the
# handshake and never replies (stuck.sh). Only SERVOBENCH_CONTROLLER_TOKEN, which the
# daemon inherits, finds it.
here=$(dirname "$0")
if [ "$1" = --daemon ]; then   # the daemon, in its own session: fd 3 and 4 are the law's stdout and stdin
  trap '' TERM HUP INT
  echo up
  if [ "$3" = keep ]; then exec sleep "$2" <&4 >&3 3>&- 4<&-; fi
  exec sleep "$2" </dev/null >/dev/null 2>&1 3>&- 4<&-
fi
mark=$1
[ -n "${SERVOBENCH_SOAK_DIR:-}" ] && echo "daemon $mark ${SERVOBENCH_CONTROLLER_TOKEN:-}" >>"$SERVOBENCH_SOAK_DIR/tokens"
exec 3>&1 4<&0
# $(...) returns once the daemon has said "up" (after setsid) and its exec has closed
# the substitution's pipe
up=$( (setsid /bin/sh "$0" --daemon "$mark" "$2" & ) )
exec 3>&- 4<&-
if [ "$up" != up ]; then
  echo "daemon.sh: the daemon did not start" >&2
  exit 9
fi
if [ "$3" = working ]; then
  exec /usr/bin/python3 "$here/../../examples/python_controller/blob2d.py"
fi
exec /bin/sh "$here/stuck.sh" "$mark" one
